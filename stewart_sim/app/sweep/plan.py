"""The definition of a sweep: the [sweep] table of a ``simulate`` TOML file read and checked,
the values of every run (a Cartesian product and/or reproducible Monte Carlo samples), and the
hash of the definition that decides whether a partial file's rows may be reused."""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ...analysis.metrics import METRICS
from ..config import Config, ConfigError, Section, config_from_data, read_toml

__all__ = [
    "SWEPT_SECTIONS",
    "DISTRIBUTIONS",
    "MAX_RUNS",
    "NORMAL_REACH",
    "FORMAT",
    "PARTIAL_NAME",
    "columns",
    "SweepPlan",
    "sample_values",
    "substitute",
    "checked_runs",
    "input_files",
    "plan_sweep",
    "run_config_of",
]

SWEPT_SECTIONS = ("model", "params", "trajectory", "input", "controller", "run")
"""The tables whose keys a sweep may vary."""
DISTRIBUTIONS = {"normal": ("mean", "std"), "uniform": ("low", "high")}
"""Monte Carlo distributions and their parameters (numpy Generator.normal, .uniform)."""
NORMAL_REACH = 40.0
"""A normal distribution's mean + NORMAL_REACH std must be a float (a draw past 40 std does not
happen)."""
MAX_RUNS = 1_000_000
"""Sweeps of more runs are refused before any is built."""
FORMAT = 1
"""Version of the partial file and of the row format; part of the sweep's hash."""
PARTIAL_NAME = "sweep.partial.csv"
"""The file of the rows of an unfinished sweep (``partial.PartialFile``)."""


def columns(names: list[str]) -> list[str]:
    """The header of sweep.csv.

    Parameters
    ----------
    names : list of str
        The swept dotted names.

    Returns
    -------
    list of str
        run, the swept dotted names, status, the METRICS.
    """
    return ["run", *names, "status", *METRICS]


# -- the definition ---------------------------------------------------------------------
@dataclass
class SweepPlan:
    """A checked sweep: the run tables, the swept names and the values of every run.

    Parameters
    ----------
    path : pathlib.Path
        The TOML file.
    data : dict
        The file's run tables, without [sweep] and [output].
    product : dict of str to list
        Dotted name -> its values (file order).
    random : dict of str to dict
        Dotted name -> {"distribution": ..., parameters} (file order).
    seed : int or None
        The Monte Carlo seed (None without [sweep.random]).
    samples : int
        Monte Carlo samples per point of the product (1 without [sweep.random]).
    values : list of dict
        Run index -> {dotted name: value}.
    digest : str
        The hash of the definition: rows of another definition are never reused.
    out : pathlib.Path
        [output] dir, else "results".
    plot : bool
        [output] plot: whether sweep.png is drawn.
    checked : list of int, optional
        The runs whose Configs were checked before any run starts (``checked_runs``).
    """

    path: Path
    data: dict[str, Any]  # the file's run tables, without [sweep] and [output]
    product: dict[str, list[Any]]  # dotted name -> list of values (file order)
    random: dict[str, dict[str, Any]]  # dotted name -> {"distribution": ..., parameters}
    seed: int | None
    samples: int  # Monte Carlo samples per point of the product (1 without [sweep.random])
    values: list[dict[str, Any]]  # run index -> {dotted name: value}
    digest: str  # hash of the definition: rows of another definition are never reused
    out: Path  # [output] dir, else "results"
    plot: bool  # [output] plot
    checked: list[int] = field(default_factory=list)  # the runs checked before any starts

    @property
    def names(self) -> list[str]:
        """The swept dotted names: the product's, then the random ones."""
        return [*self.product, *self.random]

    @property
    def kind(self) -> str:
        """ "product", "monte-carlo" or "product x monte-carlo"."""
        return {
            (True, False): "product",
            (False, True): "monte-carlo",
            (True, True): "product x monte-carlo",
        }[(bool(self.product), bool(self.random))]

    def definition(self) -> dict[str, Any]:
        """The sweep's definition, for the record.

        Returns
        -------
        dict
            {"product": ..., "random": {"seed", "samples", the distributions} or {}}.
        """
        return {
            "product": self.product,
            "random": (
                {"seed": self.seed, "samples": self.samples, **self.random} if self.random else {}
            ),
        }


def _toml_type(value: Any) -> str:
    """The TOML name of a value's type, for messages."""
    return {
        bool: "boolean",
        int: "integer",
        float: "float",
        str: "string",
        list: "array",
        dict: "table",
    }.get(type(value), type(value).__name__)


def _check_name(path: Path, where: str, name: str) -> None:
    """ConfigError unless ``name`` is a dotted name of a table a sweep may vary."""
    parts = name.split(".")
    if len(parts) < 2 or not all(parts):
        raise ConfigError(
            f'{path}: {where}."{name}" must be a dotted name section.key of the run file '
            f'(e.g. "params.platform_mass")'
        )
    if parts[0] not in SWEPT_SECTIONS:
        raise ConfigError(
            f'{path}: {where}."{name}": {parts[0]} is not a table a sweep may vary '
            f"(allowed: {', '.join(SWEPT_SECTIONS)})"
        )


def _flatten(
    table: dict[str, Any],
    prefix: str = "",
    leaf: Callable[[Any], bool] = lambda value: type(value) is not dict,
) -> list[tuple[str, Any]]:
    """[(dotted name, value)] of a table whose keys may be quoted dotted names or nested
    tables."""
    items: list[tuple[str, Any]] = []
    for key, value in table.items():
        name = f"{prefix}{key}"
        if leaf(value):
            items.append((name, value))
        else:
            items += _flatten(value, f"{name}.", leaf)
    return items


def _distribution(path: Path, name: str, table: dict[str, Any]) -> dict[str, Any]:
    """A [sweep.random] distribution table, checked: {"distribution": kind, parameters}."""
    where = f'{path}: sweep.random."{name}"'
    kind = table.get("distribution")
    if kind not in DISTRIBUTIONS:
        raise ConfigError(
            f"{where}.distribution must be one of {', '.join(map(repr, DISTRIBUTIONS))}, got "
            f"{kind!r}"
        )
    keys = DISTRIBUTIONS[kind]
    for key in table:
        if key != "distribution" and key not in keys:
            raise ConfigError(
                f"{where}.{key} is not a parameter of distribution = {kind!r} (allowed: "
                f"{', '.join(keys)})"
            )
    values = {}
    for key in keys:
        if key not in table:
            raise ConfigError(
                f"{where}.{key} is missing: distribution = {kind!r} needs {', '.join(keys)}"
            )
        value = table[key]
        if type(value) not in (int, float) or not math.isfinite(_as_float(value)):
            raise ConfigError(
                f"{where}.{key} must be a finite number, got {_toml_type(value)} {_short(value)}"
            )
        values[key] = float(value)
    if kind == "normal" and not values["std"] >= 0:
        raise ConfigError(f"{where}.std must be >= 0, got {values['std']!r}")
    if kind == "uniform" and not values["low"] < values["high"]:
        raise ConfigError(
            f"{where}.low must be < high, got low = {values['low']!r}, high = {values['high']!r}"
        )
    if kind == "uniform" and not math.isfinite(values["high"] - values["low"]):
        raise ConfigError(
            f"{where}: high - low = {values['high']!r} - {values['low']!r} overflows a float "
            f"(at most {np.finfo(float).max:.4g})"
        )
    if kind == "normal" and not math.isfinite(abs(values["mean"]) + NORMAL_REACH * values["std"]):
        raise ConfigError(
            f"{where}: mean = {values['mean']!r}, std = {values['std']!r} draws values that "
            f"overflow a float (|mean| + {NORMAL_REACH:g} std must be at most "
            f"{np.finfo(float).max:.4g})"
        )
    return {"distribution": kind, **values}


def _as_float(value: int | float) -> float:
    """A TOML number as a float; inf for an integer too large for one."""
    try:
        return float(value)
    except OverflowError:
        return math.inf


def _short(value: Any) -> str:
    """``repr(value)``, shortened past 40 characters (a huge integer in a message)."""
    text = repr(value)
    return text if len(text) <= 40 else f"{text[:20]}...({len(text)} digits)"


def _nonfinite(value: Any) -> Any:
    """The first number in a (nested) value that is not a finite float (nan, inf, an integer too
    large for a float), else None."""
    if type(value) in (int, float):
        return None if math.isfinite(_as_float(value)) else value
    if type(value) is list:
        return next((bad for v in value if (bad := _nonfinite(v)) is not None), None)
    if type(value) is dict:
        return next((bad for v in value.values() if (bad := _nonfinite(v)) is not None), None)
    return None


def sample_values(
    random: dict[str, dict[str, Any]], seed: int | None, index: int
) -> dict[str, float]:
    """Monte Carlo sample ``index``; it depends on the seed, the index and the distributions
    only.

    Parameters
    ----------
    random : dict of str to dict
        {dotted name: distribution} (``SweepPlan.random``).
    seed : int
        The seed.
    index : int
        The sample.

    Returns
    -------
    dict of str to float
        {dotted name: value}, in the order of ``random``; drawn by
        ``numpy.random.default_rng(SeedSequence(seed, spawn_key=(index,)))``, the names in
        sorted order.
    """
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(index,)))
    drawn = {}
    for name in sorted(random):
        d = random[name]
        if d["distribution"] == "normal":
            drawn[name] = float(rng.normal(d["mean"], d["std"]))
        else:
            drawn[name] = float(rng.uniform(d["low"], d["high"]))
    return {name: drawn[name] for name in random}


def substitute(data: dict[str, Any], values: dict[str, Any]) -> dict[str, Any]:
    """A deep copy of TOML tables with each dotted name of ``values`` set.

    Parameters
    ----------
    data : dict
        The TOML tables (not changed).
    values : dict
        {dotted name: value}.

    Returns
    -------
    dict
        The copy, with the tables of the names made where missing.

    Raises
    ------
    ConfigError
        If a name's part is a value, not a table, of the run file.
    """
    data = copy.deepcopy(data)
    for name, value in values.items():
        parts = name.split(".")
        table = data
        for part in parts[:-1]:
            table = table.setdefault(part, {})
            if type(table) is not dict:
                raise ConfigError(f'sweep."{name}": {part} is not a table of the run file')
        table[parts[-1]] = copy.deepcopy(value)
    return data


def _digest(
    data: dict[str, Any],
    product: dict[str, list[Any]],
    random: dict[str, dict[str, Any]],
    seed: int | None,
    samples: int,
    files: dict[str, str] | None = None,
) -> str:
    """The hash of a sweep's definition (its tables, names, values, seed and columns, and the
    contents of the files it names)."""
    record: dict[str, Any] = {
        "format": FORMAT,
        "tables": data,
        "product": [[k, v] for k, v in product.items()],
        "random": {"seed": seed, "samples": samples, "distributions": random},
        "columns": columns([*product, *random]),
    }
    if files:  # absent without files: the digests of the sweeps that name none are unchanged
        record["files"] = files
    text = json.dumps(record, sort_keys=True, default=str)  # a nan is refused by its run check
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def plan_sweep(path: str | os.PathLike[str], data: dict[str, Any] | None = None) -> SweepPlan:
    """Read and check the sweep of a TOML file.

    Parameters
    ----------
    path : str or os.PathLike
        The TOML file.
    data : dict, optional
        Its tables, if already read.

    Returns
    -------
    SweepPlan
        The names, the values of every run; the Configs of the runs of ``checked_runs``
        checked (every run is checked again as it starts).

    Raises
    ------
    ConfigError
        Naming the file, the key and, for a bad value, the run index: also for a swept value
        or a distribution's parameter that is not a finite number, or a distribution whose
        draws overflow a float.
    """
    path = Path(path)
    data = read_toml(path) if data is None else data
    if "sweep" not in data:
        raise ConfigError(
            f"{path}: a sweep needs a [sweep] table (dotted names of the run file's keys = arrays "
            "of values, and/or [sweep.random]); see examples/sweep.toml"
        )
    table = data["sweep"]
    if type(table) is not dict:
        raise ConfigError(f"{path}: sweep must be a table ([sweep]), got {_toml_type(table)}")
    if type(data.get("output", {})) is not dict:
        raise ConfigError(
            f"{path}: output must be a table ([output]), got {_toml_type(data['output'])}"
        )
    o = Section(path, "output", data.get("output", {}), ("dir", "csv", "npz", "plot"))
    out_dir, plot = o.get("dir", "string", None), o.get("plot", "boolean", True)
    run_data = {k: v for k, v in data.items() if k not in ("sweep", "output")}

    product: dict[str, list[Any]] = {}
    for name, values in _flatten({k: v for k, v in table.items() if k != "random"}):
        _check_name(path, "sweep", name)
        if name in product:
            raise ConfigError(f'{path}: sweep."{name}" is given twice')
        if type(values) is not list or not values:
            raise ConfigError(
                f'{path}: sweep."{name}" must be a non-empty array of values, got '
                f"{_toml_type(values)} {values!r}"
            )
        for position, value in enumerate(values):
            bad = _nonfinite(value)
            if bad is not None:
                raise ConfigError(
                    f'{path}: sweep."{name}"[{position}] = {_short(value)}: {_short(bad)} is not '
                    "a finite number (nan, inf and integers too large for a float are refused)",
                    path,
                    f"sweep.{name}",
                )
        product[name] = values

    random: dict[str, dict[str, Any]] = {}
    seed: int | None = None
    samples = 1
    if "random" in table:
        rtable = table["random"]
        if type(rtable) is not dict:
            raise ConfigError(
                f"{path}: sweep.random must be a table ([sweep.random]), got {_toml_type(rtable)}"
            )
        for key in ("seed", "samples"):
            if key not in rtable:
                raise ConfigError(
                    f"{path}: sweep.random.{key} is missing: Monte Carlo needs an integer seed "
                    "(reproducible samples) and the number of samples"
                )
            value = rtable[key]
            if type(value) is not int or value < (0 if key == "seed" else 1):
                raise ConfigError(
                    f"{path}: sweep.random.{key} must be an integer >= "
                    f"{0 if key == 'seed' else 1}, "
                    f"got {_toml_type(value)} {value!r}"
                )
        seed, samples = rtable["seed"], rtable["samples"]

        def leaf(value: Any) -> bool:
            """A distribution table, or a value, ends a dotted name."""
            return type(value) is not dict or "distribution" in value

        for name, dist in _flatten(
            {k: v for k, v in rtable.items() if k not in ("seed", "samples")}, leaf=leaf
        ):
            _check_name(path, "sweep.random", name)
            if type(dist) is not dict:
                raise ConfigError(
                    f'{path}: sweep.random."{name}" must be a distribution table, e.g. '
                    f'{{distribution = "normal", mean = 1.0, std = 0.1}}, got {_toml_type(dist)} '
                    f"{dist!r}"
                )
            if name in product or name in random:
                raise ConfigError(
                    f'{path}: sweep.random."{name}" is swept twice (in [sweep] or [sweep.random])'
                )
            random[name] = _distribution(path, name, dist)
        if not random:
            raise ConfigError(
                f"{path}: sweep.random has no distribution: give one per dotted name, e.g. "
                '"params.platform_mass" = {distribution = "normal", mean = 1.1324, std = 0.05}'
            )
    if not product and not random:
        raise ConfigError(
            f"{path}: [sweep] varies nothing: give dotted names = arrays, and/or [sweep.random]"
        )
    n_runs = math.prod(len(v) for v in product.values()) * samples
    if n_runs > MAX_RUNS:
        shown = f"{n_runs:.3g}" if n_runs < 1e300 else _short(n_runs)  # a float can show it
        raise ConfigError(
            f"{path}: the sweep has {shown} runs, more than {MAX_RUNS:.0e}", path, "sweep"
        )

    drawn = [sample_values(random, seed, s) for s in range(samples)] if random else [{}]
    values = [
        {**dict(zip(product, point, strict=True)), **sample}
        for point in itertools.product(*product.values())
        for sample in drawn
    ]
    plan = SweepPlan(
        path,
        run_data,
        product,
        random,
        seed,
        samples,
        values,
        _digest(run_data, product, random, seed, samples, input_files(path, run_data, product)),
        Path("results") if out_dir is None else path.resolve().parent / out_dir,
        plot,
    )
    plan.checked = checked_runs(product, random, drawn, path)
    for index in plan.checked:
        run_config_of(plan.path, plan.data, index, values[index])
    return plan


def _key(value: Any) -> str:
    """A swept value's identity: its JSON text (1 and 1.0, true and 1 differ)."""
    return json.dumps(value, sort_keys=True, default=str)


def checked_runs(
    product: dict[str, list[Any]],
    random: dict[str, dict[str, Any]],
    drawn: list[dict[str, float]],
    path: str | os.PathLike[str] = "",
) -> list[int]:
    """The runs whose Configs ``plan_sweep`` checks before any run starts.

    Building a run's Config takes about 10 ms, so checking each of 1e6 runs took hours; a run's
    check depends on its values, and most refusals are of one value out of range.  So checked
    are: run 0; for each name of the product, each of its distinct values once (the other names
    at their first value); for each random name, the samples of its smallest and largest draw
    (at the product's first point).  That is at most 1 + the product's values + 2 x the random
    names, whatever the number of runs; every run is built and checked again as it starts
    (``runs.run_one``), and a combination refused then stops the sweep with the same message.

    Parameters
    ----------
    product : dict of str to list
        Dotted name -> its values (``SweepPlan.product``).
    random : dict of str to dict
        Dotted name -> its distribution (``SweepPlan.random``).
    drawn : list of dict
        Sample -> {dotted name: value} (``sample_values`` of each sample; [{}] without random).
    path : str or os.PathLike, optional
        The TOML file, for the error.

    Returns
    -------
    list of int
        The run indices, ascending.

    Raises
    ------
    ConfigError
        Naming the key and the sample, for a draw that is not a finite number.
    """
    samples = len(drawn)
    lengths = [len(v) for v in product.values()]
    strides = [math.prod(lengths[j + 1 :]) for j in range(len(lengths))]
    points = {0}
    for stride, values in zip(strides, product.values(), strict=True):
        first: dict[str, int] = {}
        for position, value in enumerate(values):
            first.setdefault(_key(value), position)
        points.update(position * stride for position in first.values())
    chosen = {point * samples for point in points}
    for name in random:
        draws = np.array([sample[name] for sample in drawn], dtype=float)
        bad = np.flatnonzero(~np.isfinite(draws))
        if bad.size:
            raise ConfigError(
                f'{path}: sweep.random."{name}": sample {bad[0]} is {draws[bad[0]]!r}, not a '
                "finite number",
                path,
                f"sweep.random.{name}",
            )
        chosen.update((int(np.argmin(draws)), int(np.argmax(draws))))
    return sorted(chosen)


def input_files(
    path: str | os.PathLike[str], data: dict[str, Any], product: dict[str, list[Any]]
) -> dict[str, str]:
    """The files a sweep's tables name, with the hash of their contents (part of its digest).

    Every string of the run tables and of the product's values that names a file (relative to
    the TOML file's folder, or absolute) counts: a voltage CSV (input.file), a trajectory table
    (trajectory.file), whatever key names one.  A file edited between an interruption and the
    resume changes the digest, so the rows computed from the old contents are not reused.

    Parameters
    ----------
    path : str or os.PathLike
        The TOML file.
    data : dict
        Its run tables.
    product : dict of str to list
        The product's values.

    Returns
    -------
    dict of str to str
        {the string as written: the SHA-256 of the file's bytes, or "unreadable"}, sorted.
    """
    here = Path(path).resolve().parent
    strings: set[str] = set()

    def walk(value: Any) -> None:
        """Collect the strings of a (nested) value."""
        if type(value) is str:
            strings.add(value)
        elif type(value) is list:
            for v in value:
                walk(v)
        elif type(value) is dict:
            for v in value.values():
                walk(v)

    walk(data)
    walk(list(product.values()))
    files: dict[str, str] = {}
    for text in sorted(strings):
        if not text or len(text) > 4096:
            continue
        try:
            candidate = here / text
            if not candidate.is_file():
                continue
        except (OSError, ValueError):  # a string that is no path (a NUL, too long)
            continue
        digest = hashlib.sha256()
        try:
            with open(candidate, "rb") as f:
                while block := f.read(1 << 20):
                    digest.update(block)
        except OSError:
            files[text] = "unreadable"
            continue
        files[text] = digest.hexdigest()
    return files


def run_config_of(
    path: str | os.PathLike[str], data: dict[str, Any], index: int, values: dict[str, Any]
) -> Config:
    """The Config of one run of a sweep, checked as ``simulate`` checks a file.

    Parameters
    ----------
    path : str or os.PathLike
        The TOML file.
    data : dict
        Its run tables.
    index : int
        The run index.
    values : dict
        The run's {dotted name: value}, substituted into ``data``.

    Returns
    -------
    Config
        The run.

    Raises
    ------
    ConfigError
        Naming the run index, its values and the key.
    """
    try:
        return config_from_data(substitute(data, values), path)
    except ConfigError as e:
        message = str(e).removeprefix(f"{path}: ")
        shown = ", ".join(f"{k} = {v!r}" for k, v in values.items())
        raise ConfigError(f"{path}: sweep run {index} ({shown}): {message}") from None
