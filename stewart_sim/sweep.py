"""Parameter sweeps and Monte Carlo over a ``simulate`` TOML file, on the local cores or on a
Dask distributed cluster: the Python API behind ``stewart-sim sweep FILE.toml``.

The file is a ``simulate`` file (examples/simulate.toml) plus a ``[sweep]`` table
(examples/sweep.toml)::

    [sweep]                                   # a product sweep: the Cartesian product of the arrays
    "params.platform_mass" = [1.0, 1.5]       # dotted names of the run file's keys
    "controller.kp" = [2e4, 4e4]

    [sweep.random]                            # Monte Carlo: `samples` draws of each distribution
    seed = 1
    samples = 100
    "params.platform_inertia_z" = {distribution = "normal", mean = 0.005, std = 2e-4}
    "controller.kd" = {distribution = "uniform", low = 0.0, high = 50.0}

Runs: with both tables, every point of the product is run with every sample (the same samples
at every point: common random numbers); run index = point * samples + sample, points in the
order of ``itertools.product`` over the names in the file's order.  Sample i is drawn by
``numpy.random.default_rng(SeedSequence(seed, spawn_key=(i,)))``, the names in sorted order,
so it depends on the seed, i and the distributions only (not on the chunks, the workers, the
number of samples or the order of the keys).

Each run is the file's tables with its values substituted (a copy), built and checked by
``config.config_from_data`` as ``simulate`` would; all runs are checked before any starts, a bad
value is refused naming its run index and key.  A run is ``machine.track`` (tracking inputs) or
``machine.simulate`` (voltages) as in ``runs.run_config``, without files; its metrics are one
row of ``sweep.csv`` (``COLUMNS``).  Rows are appended to ``sweep.partial.csv`` as runs end; a
later call with the same definition skips the runs already there, and when every run is done
sweep.csv, sweep.json and sweep.png appear together (files.RunFolder) and the partial file goes.

    from stewart_sim import sweep
    outcome = sweep.run_sweep("examples/sweep.toml", out="sweep_results")            # local threads
    outcome = sweep.run_sweep("examples/sweep.toml", scheduler="tcp://10.0.0.5:8786")  # Dask
    print(sweep.sweep_summary(outcome))
"""
import copy
import csv
import hashlib
import io
import itertools
import json
import math
import os
import signal
import threading
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np

from .checks import ArgumentError, count
from .config import ConfigError, Section, config_from_data, read_toml
from .files import RunFolder, atomic_open, parameters_record, write_json
from .machine import SimulationError
from .metrics import cost
from .runs import TRANSIENT_S

SWEPT_SECTIONS = ("model", "params", "trajectory", "input", "controller", "run")
"""The tables whose keys a sweep may vary."""
DISTRIBUTIONS = {"normal": ("mean", "std"), "uniform": ("low", "high")}
"""Monte Carlo distributions and their parameters (numpy Generator.normal, .uniform)."""
MAX_RUNS = 1_000_000
"""Sweeps of more runs are refused before any is built."""
FORMAT = 1
"""Version of the partial file and of the row format; part of the sweep's hash."""
PARTIAL_NAME = "sweep.partial.csv"

METRICS = {
    "E_mm": ("mm", "cost E [70] of the integrated leg lengths against the (clipped) reference, tracking inputs"),
    "rms_error_mm": ("mm", f"RMS leg-length tracking error over t >= {TRANSIENT_S:g} s, all legs (runs.TRANSIENT_S)"),
    "max_error_mm": ("mm", f"largest |leg-length tracking error| over t >= {TRANSIENT_S:g} s"),
    "peak_voltage_V": ("V", "largest |motor voltage| over the records"),
    "peak_current_A": ("A", "largest |motor current| over the records"),
    "peak_thrust_N": ("N", "largest |K_t i / K_a| over the records: the screw thrust of the motor torque, "
                           "the leg force plus the actuator's own inertial and damping forces (the leg force "
                           "itself needs Xdd at each record, which the results do not hold)"),
    **{f"final_l{i}_mm": ("mm", f"integrated length of leg {i} about its home length at the end") for i in range(1, 7)},
    "end_stop_legs": ("", "how many legs touched their end stops"),
}
"""Metric columns of sweep.csv: name -> (unit, meaning).  A cell is empty where the metric does
not apply: E and the tracking errors for voltage inputs, the tracking errors for runs shorter
than TRANSIENT_S, every metric of a failed run (its status says why)."""


def columns(names) -> list:
    """The header of sweep.csv: run, the swept dotted names, status, the METRICS."""
    return ["run", *names, "status", *METRICS]


# -- the definition ---------------------------------------------------------------------
@dataclass
class SweepPlan:
    """A checked sweep: the run tables, the swept names and the values of every run."""
    path: Path
    data: dict              # the file's run tables, without [sweep] and [output]
    product: dict           # dotted name -> list of values (file order)
    random: dict            # dotted name -> {"distribution": ..., parameters} (file order)
    seed: int | None
    samples: int            # Monte Carlo samples per point of the product (1 without [sweep.random])
    values: list            # run index -> {dotted name: value}
    digest: str             # hash of the definition: rows of another definition are never reused
    out: Path               # [output] dir, else "results"
    plot: bool              # [output] plot

    @property
    def names(self) -> list:
        return [*self.product, *self.random]

    @property
    def kind(self) -> str:
        return {(True, False): "product", (False, True): "monte-carlo", (True, True): "product x monte-carlo"}[
            (bool(self.product), bool(self.random))]

    def definition(self) -> dict:
        return {"product": self.product, "random": ({"seed": self.seed, "samples": self.samples, **self.random}
                                                    if self.random else {})}


def _toml_type(value):
    return {bool: "boolean", int: "integer", float: "float", str: "string", list: "array", dict: "table"}.get(
        type(value), type(value).__name__)


def _check_name(path, where, name):
    parts = name.split(".")
    if len(parts) < 2 or not all(parts):
        raise ConfigError(f'{path}: {where}."{name}" must be a dotted name section.key of the run file '
                          f'(e.g. "params.platform_mass")')
    if parts[0] not in SWEPT_SECTIONS:
        raise ConfigError(f'{path}: {where}."{name}": {parts[0]} is not a table a sweep may vary '
                          f"(allowed: {', '.join(SWEPT_SECTIONS)})")


def _flatten(table, prefix="", leaf=lambda value: type(value) is not dict):
    """[(dotted name, value)] of a table whose keys may be quoted dotted names or nested tables."""
    items = []
    for key, value in table.items():
        name = f"{prefix}{key}"
        if leaf(value):
            items.append((name, value))
        else:
            items += _flatten(value, f"{name}.", leaf)
    return items


def _distribution(path, name, table):
    where = f'{path}: sweep.random."{name}"'
    kind = table.get("distribution")
    if kind not in DISTRIBUTIONS:
        raise ConfigError(f"{where}.distribution must be one of {', '.join(map(repr, DISTRIBUTIONS))}, got {kind!r}")
    keys = DISTRIBUTIONS[kind]
    for key in table:
        if key != "distribution" and key not in keys:
            raise ConfigError(f"{where}.{key} is not a parameter of distribution = {kind!r} (allowed: {', '.join(keys)})")
    values = {}
    for key in keys:
        if key not in table:
            raise ConfigError(f"{where}.{key} is missing: distribution = {kind!r} needs {', '.join(keys)}")
        value = table[key]
        if type(value) not in (int, float) or not math.isfinite(value):
            raise ConfigError(f"{where}.{key} must be a finite number, got {_toml_type(value)} {value!r}")
        values[key] = float(value)
    if kind == "normal" and not values["std"] >= 0:
        raise ConfigError(f"{where}.std must be >= 0, got {values['std']!r}")
    if kind == "uniform" and not values["low"] < values["high"]:
        raise ConfigError(f"{where}.low must be < high, got low = {values['low']!r}, high = {values['high']!r}")
    return {"distribution": kind, **values}


def sample_values(random, seed, index) -> dict:
    """Monte Carlo sample ``index``: {dotted name: value} drawn from ``random`` {name:
    distribution}; depends on the seed, the index and the distributions only."""
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(index,)))
    drawn = {}
    for name in sorted(random):
        d = random[name]
        if d["distribution"] == "normal":
            drawn[name] = float(rng.normal(d["mean"], d["std"]))
        else:
            drawn[name] = float(rng.uniform(d["low"], d["high"]))
    return {name: drawn[name] for name in random}


def substitute(data, values) -> dict:
    """A deep copy of the TOML tables ``data`` with each dotted name of ``values`` set."""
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


def _digest(data, product, random, seed, samples) -> str:
    record = {"format": FORMAT, "tables": data, "product": [[k, v] for k, v in product.items()],
              "random": {"seed": seed, "samples": samples, "distributions": random}, "columns": columns(
                  [*product, *random])}
    text = json.dumps(record, sort_keys=True, default=str, allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def plan_sweep(path, data=None) -> SweepPlan:
    """Read and check the sweep of the TOML file ``path`` (its tables ``data`` if already read):
    the names, the values of every run, and every run's Config; ConfigError naming the file,
    the key and, for a bad value, the run index."""
    path = Path(path)
    data = read_toml(path) if data is None else data
    if "sweep" not in data:
        raise ConfigError(f"{path}: a sweep needs a [sweep] table (dotted names of the run file's keys = arrays "
                          "of values, and/or [sweep.random]); see examples/sweep.toml")
    table = data["sweep"]
    if type(table) is not dict:
        raise ConfigError(f"{path}: sweep must be a table ([sweep]), got {_toml_type(table)}")
    if type(data.get("output", {})) is not dict:
        raise ConfigError(f"{path}: output must be a table ([output]), got {_toml_type(data['output'])}")
    o = Section(path, "output", data.get("output", {}), ("dir", "csv", "npz", "plot"))
    out_dir, plot = o.get("dir", "string", None), o.get("plot", "boolean", True)
    run_data = {k: v for k, v in data.items() if k not in ("sweep", "output")}

    product = {}
    for name, values in _flatten({k: v for k, v in table.items() if k != "random"}):
        _check_name(path, "sweep", name)
        if name in product:
            raise ConfigError(f'{path}: sweep."{name}" is given twice')
        if type(values) is not list or not values:
            raise ConfigError(f'{path}: sweep."{name}" must be a non-empty array of values, got '
                              f"{_toml_type(values)} {values!r}")
        product[name] = values

    random, seed, samples = {}, None, 1
    if "random" in table:
        rtable = table["random"]
        if type(rtable) is not dict:
            raise ConfigError(f"{path}: sweep.random must be a table ([sweep.random]), got {_toml_type(rtable)}")
        for key in ("seed", "samples"):
            if key not in rtable:
                raise ConfigError(f"{path}: sweep.random.{key} is missing: Monte Carlo needs an integer seed "
                                  "(reproducible samples) and the number of samples")
            value = rtable[key]
            if type(value) is not int or value < (0 if key == "seed" else 1):
                raise ConfigError(f"{path}: sweep.random.{key} must be an integer >= {0 if key == 'seed' else 1}, "
                                  f"got {_toml_type(value)} {value!r}")
        seed, samples = rtable["seed"], rtable["samples"]
        leaf = lambda value: type(value) is not dict or "distribution" in value
        for name, dist in _flatten({k: v for k, v in rtable.items() if k not in ("seed", "samples")}, leaf=leaf):
            _check_name(path, "sweep.random", name)
            if type(dist) is not dict:
                raise ConfigError(f'{path}: sweep.random."{name}" must be a distribution table, e.g. '
                                  f'{{distribution = "normal", mean = 1.0, std = 0.1}}, got {_toml_type(dist)} {dist!r}')
            if name in product or name in random:
                raise ConfigError(f'{path}: sweep.random."{name}" is swept twice (in [sweep] or [sweep.random])')
            random[name] = _distribution(path, name, dist)
        if not random:
            raise ConfigError(f"{path}: sweep.random has no distribution: give one per dotted name, e.g. "
                              '"params.platform_mass" = {distribution = "normal", mean = 1.1324, std = 0.05}')
    if not product and not random:
        raise ConfigError(f"{path}: [sweep] varies nothing: give dotted names = arrays, and/or [sweep.random]")
    n_runs = math.prod(len(v) for v in product.values()) * samples
    if n_runs > MAX_RUNS:
        raise ConfigError(f"{path}: the sweep has {n_runs:.3g} runs, more than {MAX_RUNS:.0e}")

    drawn = [sample_values(random, seed, s) for s in range(samples)] if random else [{}]
    values = [{**dict(zip(product, point)), **sample}
              for point in itertools.product(*product.values()) for sample in drawn]
    plan = SweepPlan(path, run_data, product, random, seed, samples, values,
                     _digest(run_data, product, random, seed, samples),
                     Path("results") if out_dir is None else path.resolve().parent / out_dir, plot)
    for index in range(len(values)):
        run_config_of(plan.path, plan.data, index, values[index])
    return plan


def run_config_of(path, data, index, values):
    """The Config of run ``index``: ``data`` with ``values`` substituted, checked as ``simulate``
    checks a file; ConfigError naming the run index, its values and the key."""
    try:
        return config_from_data(substitute(data, values), path)
    except ConfigError as e:
        message = str(e).removeprefix(f"{path}: ")
        shown = ", ".join(f"{k} = {v!r}" for k, v in values.items())
        raise ConfigError(f"{path}: sweep run {index} ({shown}): {message}") from None


# -- one run ----------------------------------------------------------------------------
class RunRow(NamedTuple):
    """What a run gives: its index, "ok" or why it stopped, and the METRICS (None: not applicable)."""
    index: int
    status: str
    metrics: dict


def run_one(path, data, index, values) -> RunRow:
    """Run ``index`` of a sweep (run tables ``data`` of the file ``path``, its ``values``) as
    runs.run_config runs a file, without files; a SimulationError is its row's status."""
    config = run_config_of(path, data, index, values)
    machine, inp, n_steps = config.machine, config.input, config.n_steps
    tracking = config.trajectory is not None
    try:
        if tracking:
            result = machine.track(config.trajectory, config.dt, controller=config.controller, n_steps=n_steps,
                                   record_every=config.record_every, progress=False)
        else:
            voltages = inp["voltages"]
            result = machine.simulate(voltages if callable(voltages) else voltages[:n_steps], config.dt,
                                      n_steps=n_steps, record_every=config.record_every, progress=False)
    except SimulationError as e:
        return RunRow(index, " ".join(str(e).split()) or "SimulationError", dict.fromkeys(METRICS))
    return RunRow(index, "ok", run_metrics(machine, result, tracking))


def run_metrics(machine, result, tracking) -> dict:
    """The METRICS of one SimulationResult (``tracking``: it has a reference to compare)."""
    model = machine.model
    home = model.leg_lengths(model.params.home_pose)
    lengths = result.leg_lengths_integrated
    metrics = dict.fromkeys(METRICS)
    if tracking:
        metrics["E_mm"] = cost(lengths, result.reference)
        keep = result.t >= TRANSIENT_S
        if keep.any():
            error = (lengths - result.reference)[keep]
            metrics["rms_error_mm"] = 1e3 * float(np.sqrt(np.mean(error**2)))
            metrics["max_error_mm"] = 1e3 * float(np.abs(error).max())
    metrics["peak_voltage_V"] = float(np.abs(result.voltage).max())
    metrics["peak_current_A"] = float(np.abs(result.current).max())
    act = machine.actuator
    metrics["peak_thrust_N"] = act.K_t / act.K_a * metrics["peak_current_A"]
    for i in range(6):
        metrics[f"final_l{i + 1}_mm"] = 1e3 * float(lengths[-1, i] - home[i])
    metrics["end_stop_legs"] = len(result.events.get("end_stop") or {})
    for key, value in metrics.items():
        if value is not None and not math.isfinite(value):
            raise FloatingPointError(f"sweep metric {key} is {value!r}: the result is not finite")
    return metrics


def run_chunk(path, data, jobs) -> list:
    """[run_one(path, data, index, values) for (index, values) in jobs]: one Dask task."""
    return [run_one(path, data, index, values) for index, values in jobs]


# -- rows and the partial file ------------------------------------------------------------
def _cell(value) -> str:
    if value is None:
        return ""
    if type(value) is bool:
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (int, str)):
        return str(value)
    return json.dumps(value, default=str)


def _parse_metric(text):
    if text == "":
        return None
    value = float(text)
    return int(value) if value.is_integer() and "." not in text and "e" not in text else value


def _line(cells) -> str:
    buffer = io.StringIO()
    csv.writer(buffer, lineterminator="\n").writerow(cells)
    return buffer.getvalue()


class _PartialFile:
    """sweep.partial.csv: a "# stewart-sim sweep <digest> <runs>" line, the header, then a row
    per finished run in the order they end; rows of another digest are not read."""

    def __init__(self, out, plan):
        self.path = Path(out) / PARTIAL_NAME
        self.plan = plan
        self.header = columns(plan.names)
        self.lock = threading.Lock()
        self.on_row = None
        self.discarded = False

    def read(self) -> dict:
        """{index: RunRow} of the rows already there for this definition."""
        try:
            lines = self.path.read_text(encoding="utf-8").splitlines(keepends=True)
        except FileNotFoundError:
            return {}
        except (OSError, UnicodeDecodeError):
            self.discarded = True
            return {}
        if len(lines) < 2 or lines[0].split()[3:5] != [self.plan.digest, str(len(self.plan.values))]:
            self.discarded = True
            return {}
        done = {}
        names, n = self.plan.names, len(self.plan.values)
        for line in lines[2:]:
            if not line.endswith("\n"):                  # cut off by the interruption
                continue
            try:
                cells = next(csv.reader([line]))
                if len(cells) != len(self.header):
                    continue
                index = int(cells[0])
                status = cells[1 + len(names)]
                metrics = {k: _parse_metric(c) for k, c in zip(METRICS, cells[2 + len(names):])}
            except (ValueError, StopIteration):
                continue
            if 0 <= index < n and status:
                done[index] = RunRow(index, status, metrics)
        return done

    def start(self, done):
        """Rewrite the file with the rows ``done`` (dropping a cut-off line), ready to append."""
        with atomic_open(self.path) as f:
            f.write(f"# stewart-sim sweep {self.plan.digest} {len(self.plan.values)} (a partial sweep: "
                    f"{self.plan.path.name}; rows in the order the runs ended)\n")
            f.write(_line(self.header))
            for index in sorted(done):
                f.write(self.format(done[index]))
        self.file = open(self.path, "a", encoding="utf-8", newline="")

    def format(self, row) -> str:
        values = self.plan.values[row.index]
        return _line([str(row.index), *(_cell(values[k]) for k in self.plan.names), row.status,
                      *(_cell(row.metrics[k]) for k in METRICS)])

    def append(self, row):
        line = self.format(row)
        with self.lock:
            self.file.write(line)
            self.file.flush()
            os.fsync(self.file.fileno())
            if self.on_row is not None:
                self.on_row(row)

    def close(self):
        if getattr(self, "file", None) is not None:
            self.file.close()
            self.file = None


@contextmanager
def _exclusive(out):
    """Only one sweep at a time writes into ``out`` (fcntl; no lock where it is missing)."""
    try:
        import fcntl
    except ImportError:
        yield
        return
    with open(Path(out) / ".stewart-sim-sweep.lock", "a") as f:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            raise ArgumentError("out", f"another sweep is writing into {out}") from None
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


# -- execution ----------------------------------------------------------------------------
@contextmanager
def _stop_on_interrupt(stop):
    """Ctrl-C sets ``stop`` (the runs not started are then skipped) before KeyboardInterrupt."""
    if threading.current_thread() is not threading.main_thread() or \
            signal.getsignal(signal.SIGINT) is not signal.default_int_handler:
        yield
        return

    def handler(number, frame):
        stop.set()
        signal.default_int_handler(number, frame)
    signal.signal(signal.SIGINT, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)


def _run_local(plan, jobs, partial, workers):
    from .batch import run_many
    stop = threading.Event()
    path, data = plan.path, plan.data

    def call(index, values):
        if stop.is_set():
            return None
        try:
            row = run_one(path, data, index, values)
        except BaseException:
            stop.set()
            raise
        partial.append(row)
        return row
    calls = [lambda index=index, values=values: call(index, values) for index, values in jobs]
    with _stop_on_interrupt(stop):
        run_many(calls, workers=workers, errors="raise")
    return workers_for_local(workers, len(jobs))


def workers_for_local(workers, n_runs):
    from .batch import workers_for
    return workers_for(workers, max(1, n_runs))


def _distributed():
    try:
        import distributed
    except ImportError:
        raise ImportError('a sweep on a Dask cluster needs dask.distributed: pip install "stewart-sim[sweep]" '
                          '(or pip install "dask[distributed]")') from None
    return distributed


def _client(scheduler):
    """(client, whether we opened it) for a scheduler address or a distributed.Client."""
    distributed = _distributed()
    if isinstance(scheduler, distributed.Client):
        return scheduler, False
    if not isinstance(scheduler, str) or not scheduler:
        raise ArgumentError("scheduler", f"must be a scheduler address such as tcp://host:8786 or a "
                                         f"distributed.Client, got {scheduler!r}")
    try:
        return distributed.Client(scheduler, timeout="20s"), True
    except (OSError, TimeoutError, ValueError) as e:
        raise ArgumentError("scheduler", f"cannot connect to the Dask scheduler {scheduler}: {e}") from None


def _run_dask(plan, jobs, partial, scheduler, workers, chunk_size):
    distributed = _distributed()
    client, own = _client(scheduler)
    try:
        if workers is None:
            info = client.scheduler_info(n_workers=-1) if _takes_n_workers(client) else client.scheduler_info()
            workers = max(1, sum(w.get("nthreads", 1) for w in info.get("workers", {}).values()))
        if chunk_size is None:
            chunk_size = max(1, len(jobs) // (4 * workers))
        chunks = [jobs[k:k + chunk_size] for k in range(0, len(jobs), chunk_size)]
        futures = [client.submit(run_chunk, str(plan.path), plan.data, chunk, pure=False) for chunk in chunks]
        try:
            for _, rows in distributed.as_completed(futures, with_results=True):
                for row in rows:
                    partial.append(row)
        except BaseException:
            client.cancel(futures)
            raise
        address = getattr(client.scheduler, "address", None) if not isinstance(scheduler, str) else scheduler
        return workers, chunk_size, len(chunks), address
    finally:
        if own:
            client.close()


def _takes_n_workers(client):
    import inspect
    try:
        return "n_workers" in inspect.signature(client.scheduler_info).parameters
    except (TypeError, ValueError):
        return False


@dataclass
class SweepOutcome:
    plan: SweepPlan
    rows: list              # run index -> {"run", dotted names..., "status", METRICS...} (None: empty cell)
    written: list           # paths of sweep.csv, sweep.json, sweep.png
    computed: int           # runs computed by this call
    reused: int             # rows taken from the partial file of an interrupted call
    elapsed_s: float        # wall time of the runs of this call
    settings: dict = field(default_factory=dict)

    @property
    def failed(self) -> int:
        return sum(row["status"] != "ok" for row in self.rows)

    @property
    def runs_per_s(self):
        return self.computed / self.elapsed_s if self.computed and self.elapsed_s > 0 else None


def run_sweep(path, out=None, scheduler=None, workers=None, chunk_size=None, progress=None, log=None) -> SweepOutcome:
    """Run the sweep of the TOML file ``path`` and write DIR/sweep.csv, sweep.json, sweep.png.

    ``out``: DIR (default the file's [output] dir, else "results").  ``scheduler``: None for
    the local cores (threads, batch.run_many; ``workers`` threads, default every core), or a
    Dask scheduler address "tcp://host:port" or a ``distributed.Client``: chunks of
    ``chunk_size`` runs per task (default max(1, runs // (4 * workers)), ``workers`` default
    the cluster's threads).  The table is the same either way, to the bit.  An interrupted
    sweep keeps its rows in DIR/sweep.partial.csv and the next call resumes from them.
    ``progress``: a tqdm bar that counts runs.  ``log``: a function of one line."""
    log = log or (lambda line: None)
    if workers is not None:
        try:
            workers = count(workers, "workers", minimum=1)
        except ValueError as e:
            raise ArgumentError("workers", str(e)) from None
    if chunk_size is not None:
        try:
            chunk_size = count(chunk_size, "chunk_size", minimum=1)
        except ValueError as e:
            raise ArgumentError("chunk_size", str(e)) from None
    if scheduler is not None:                          # a clear error before any work
        distributed = _distributed()
        if not (isinstance(scheduler, distributed.Client) or (isinstance(scheduler, str) and scheduler)):
            raise ArgumentError("scheduler", f"must be a scheduler address such as tcp://host:8786 or a "
                                             f"distributed.Client, got {scheduler!r}")
    t0 = time.perf_counter()
    plan = plan_sweep(path)
    checked_s = time.perf_counter() - t0
    out = Path(plan.out if out is None else out)
    if out.exists() and not out.is_dir():
        raise ArgumentError("out", f"{out} is a file, not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise ArgumentError("out", f"cannot write into {out}: {e.strerror or e}") from None
    n_runs = len(plan.values)
    with _exclusive(out):
        partial = _PartialFile(out, plan)
        done = partial.read()
        if partial.discarded:
            log(f"{partial.path}: rows of another sweep definition, not reused")
        elif done:
            log(f"resuming: {len(done)} of {n_runs} runs already in {partial.path}")
        reused = len(done)
        jobs = [(index, plan.values[index]) for index in range(n_runs) if index not in done]
        bar = None
        if progress:
            from tqdm import tqdm
            bar = tqdm(total=n_runs, initial=reused, unit="run", leave=False)
        rows = dict(done)

        def on_row(row):
            rows[row.index] = row
            if bar is not None:
                bar.update(1)
        partial.on_row = on_row
        settings = {"scheduler": None, "workers": None, "chunk_size": None, "tasks": None}
        start = time.perf_counter()
        try:
            partial.start(done)
            if jobs and scheduler is None:
                settings["workers"] = _run_local(plan, jobs, partial, workers)
            elif jobs:
                w, size, tasks, address = _run_dask(plan, jobs, partial, scheduler, workers, chunk_size)
                settings.update(scheduler=address, workers=w, chunk_size=size, tasks=tasks)
        finally:
            partial.close()
            if bar is not None:
                bar.close()
        elapsed = time.perf_counter() - start
        missing = [index for index in range(n_runs) if index not in rows]
        if missing:
            raise RuntimeError(f"sweep: runs {missing[:5]} did not report a row")
        table = [_row_dict(plan, rows[index]) for index in range(n_runs)]
        outcome = SweepOutcome(plan, table, [], len(jobs), reused, elapsed, settings)
        written = _write(outcome, out, checked_s)
        partial.path.unlink(missing_ok=True)
    outcome.written = written
    return outcome


def _row_dict(plan, row) -> dict:
    return {"run": row.index, **plan.values[row.index], "status": row.status, **row.metrics}


def sweep_csv_text(outcome) -> str:
    """sweep.csv: the header (``columns``), then a row per run by run index."""
    names = outcome.plan.names
    return _line(columns(names)) + "".join(
        _line([str(row["run"]), *(_cell(row[k]) for k in names), row["status"], *(_cell(row[k]) for k in METRICS)])
        for row in outcome.rows)


def _write(outcome, out, checked_s):
    plan = outcome.plan
    folder = RunFolder(out)
    with folder:
        with atomic_open(folder.path("sweep.csv")) as f:
            f.write(sweep_csv_text(outcome))
        base = run_config_of(plan.path, plan.data, 0, plan.values[0])
        record = parameters_record(
            base.machine.model.params, command="sweep", config=str(plan.path), kind=plan.kind,
            definition=plan.definition(), tables=plan.data, digest=plan.digest, runs=len(plan.values), names=plan.names,
            model=base.model, dt_s=base.dt, duration_s=base.n_steps * base.dt, record_every=base.record_every,
            columns={k: {"unit": u, "doc": d} for k, (u, d) in METRICS.items()},
            execution={**outcome.settings, "computed": outcome.computed, "reused": outcome.reused,
                       "failed": outcome.failed, "elapsed_s": outcome.elapsed_s, "checked_s": checked_s,
                       "runs_per_s": outcome.runs_per_s},
            sampling=("sample i: numpy default_rng(SeedSequence(seed, spawn_key=(i,))), names in sorted order; "
                      "run index = point of the product * samples + sample") if plan.random else None,
            params_note="the parameters of run 0; each run's swept values are in sweep.csv")
        write_json(folder.path("sweep.json"), record)
        if plan.plot:
            from .plots import save_png
            save_png(sweep_figure(outcome), folder.path("sweep.png"))
    return [folder.final(n) for n in folder.names]


# -- figure and summary --------------------------------------------------------------------
PLOTTED = ("E_mm", "rms_error_mm", "peak_voltage_V", "peak_current_A", "peak_thrust_N")


def _plotted(rows):
    return [k for k in PLOTTED if any(row[k] is not None for row in rows)]


def sweep_figure(outcome):
    """Monte Carlo: a histogram per metric; product: each metric against each swept value
    (each run a point, the mean over the other names a line)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    plan, rows = outcome.plan, outcome.rows
    metrics = _plotted(rows)
    ok = sum(row["status"] == "ok" for row in rows)
    title = f"{plan.path.name}: {plan.kind} sweep, {len(rows)} runs ({len(rows) - ok} failed)"
    if not metrics:
        fig = Figure(figsize=(6, 3), layout="constrained")
        FigureCanvasAgg(fig)
        fig.text(0.5, 0.5, "no completed run", ha="center", va="center")
        fig.suptitle(title)
        return fig
    units = {k: METRICS[k][0] for k in metrics}
    if plan.random:
        n_cols = min(3, len(metrics))
        n_rows = math.ceil(len(metrics) / n_cols)
        fig = Figure(figsize=(4 * n_cols, 3 * n_rows), layout="constrained")
        FigureCanvasAgg(fig)
        axes = np.atleast_1d(fig.subplots(n_rows, n_cols)).ravel()
        for ax, key in zip(axes, metrics):
            values = [row[key] for row in rows if row[key] is not None]
            ax.hist(values, bins=max(5, min(50, int(math.sqrt(len(values))) + 1)), color="tab:blue", alpha=0.8)
            ax.set_xlabel(f"{key.removesuffix('_' + units[key]) if units[key] else key} ({units[key]})")
            ax.set_ylabel("runs")
        for ax in axes[len(metrics):]:
            ax.set_visible(False)
    else:
        names = plan.names
        fig = Figure(figsize=(4 * len(names), 2.6 * len(metrics)), layout="constrained")
        FigureCanvasAgg(fig)
        axes = np.array(fig.subplots(len(metrics), len(names), squeeze=False))
        for j, name in enumerate(names):
            levels = plan.product[name]
            numeric = all(type(v) in (int, float) for v in levels)
            position = (lambda v: v) if numeric else (lambda v, keys=[_cell(x) for x in levels]: keys.index(_cell(v)))
            for i, key in enumerate(metrics):
                ax = axes[i, j]
                others = [k for k in names if k != name]
                groups = {}
                for row in rows:
                    if row[key] is not None:
                        label = ", ".join(f"{k.split('.')[-1]} = {_cell(row[k])}" for k in others)
                        groups.setdefault(label, []).append((position(row[name]), row[key]))
                if 0 < len(groups) <= 8:          # a line per combination of the other values
                    for label, points in groups.items():
                        ax.plot(*zip(*sorted(points)), "o-", markersize=4, linewidth=1, label=label or None)
                    if i == 0 and others:
                        ax.legend(fontsize=6)
                elif groups:                      # many: the runs as points, their mean as a line
                    points = [p for g in groups.values() for p in g]
                    ax.plot(*zip(*points), "o", color="tab:blue", alpha=0.4, markersize=3)
                    means = {}
                    for x, y in points:
                        means.setdefault(x, []).append(y)
                    xs = sorted(means)
                    ax.plot(xs, [np.mean(means[x]) for x in xs], "-", color="black", linewidth=1, label="mean")
                if not numeric:
                    ax.set_xticks(range(len(levels)), [_cell(v) for v in levels], rotation=20, fontsize=7)
                ax.set_ylabel(f"{key}")
                if i == len(metrics) - 1:
                    ax.set_xlabel(name)
    fig.suptitle(title)
    return fig


def sweep_summary(outcome) -> str:
    """Lines for the terminal: the runs, the throughput, each metric's range, the files."""
    rows = outcome.rows
    rate = outcome.runs_per_s
    lines = [f"{outcome.plan.path.name}: {outcome.plan.kind} sweep over {', '.join(outcome.plan.names)}: "
             f"{len(rows)} runs ({outcome.computed} computed, {outcome.reused} resumed, {outcome.failed} failed)"
             + (f" in {outcome.elapsed_s:.1f} s, {rate:.2f} runs/s" if rate else "")]
    for key in (*PLOTTED, "end_stop_legs"):
        values = [row[key] for row in rows if row[key] is not None]
        if values:
            lines.append(f"  {key:<16} min {min(values):12.6g}  mean {np.mean(values):12.6g}  max {max(values):12.6g}")
    for row in rows:
        if row["status"] != "ok":
            lines.append(f"  run {row['run']}: {row['status']}")
            break
    lines.append("wrote " + ", ".join(str(p) for p in outcome.written))
    return "\n".join(lines)
