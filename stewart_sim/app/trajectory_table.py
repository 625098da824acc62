"""Trajectories from a TOML [trajectory] table (a plain dict, as tomllib gives it):
``trajectory_from_table``.  Every key is checked by the object it builds, and an error is an
ArgumentError whose ``argument`` is the table's key (``"trajectory.duration"``)."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

from numpy.typing import ArrayLike

from ..core.checks import count, positive_step, real_number, rows, vector
from ..core.errors import ArgumentError
from ..io.readers import read_leg_length_samples, read_pose_samples
from ..motion.trajectories import (
    COORDINATES,
    LegLengthSamples,
    MinimumJerk,
    SumOfSines,
    Term,
    Trajectory,
    Waypoints,
    finite_seconds,
    increasing_times,
    mm_or_deg_scale,
    nonempty_string,
)
from ..presets import paper

__all__ = ["TABLE_KEYS", "TABLE_REQUIRED", "TERM_KEYS", "trajectory_from_table", "renamed"]

TABLE_KEYS = {
    "experiment": ("number", "omega"),
    "sum-of-sines": ("terms", "omega", "offset", "name", "fade_in"),
    "minimum-jerk": ("from", "to", "duration", "t0", "name"),
    "waypoints": ("times", "poses", "name", "stop"),
    "poses": ("file", "name", "smoothing"),
    "lengths": ("file", "name"),
}
"""The keys of a [trajectory] table besides ``kind``, by kind."""
TABLE_REQUIRED = {
    "experiment": ("number",),
    "sum-of-sines": ("terms",),
    "minimum-jerk": ("to", "duration"),
    "waypoints": ("times", "poses"),
    "poses": ("file",),
    "lengths": ("file",),
}
"""The keys a [trajectory] table of each kind must have."""
TERM_KEYS = ("coordinate", "amplitude", "amplitude_mm", "amplitude_deg", "function", "harmonic")
"""The keys of a term: one amplitude, in m or rad (``amplitude``), mm for x, y, z
(``amplitude_mm``) or degrees for alpha, beta, gamma (``amplitude_deg``)."""
"""The keys of a term of a "sum-of-sines" table."""


def trajectory_from_table(
    table: dict[str, Any], base: Path, home: ArrayLike
) -> Trajectory | LegLengthSamples:
    """The trajectory a TOML [trajectory] table (a plain dict) describes.

    The table, by ``kind`` (poses SI: m and rad; times s)::

        kind = "experiment"      number = 1 | 2 | 3, omega = rad/s (default pi): the paper's
                                 [67]-[69] about home
        kind = "sum-of-sines"    terms = [{coordinate = "z", amplitude_mm = 10, function =
                                 "sin", harmonic = 1}, ...] (one amplitude: amplitude in m or
                                 rad, amplitude_mm for x, y, z, amplitude_deg for the angles;
                                 function default "sin", harmonic default 1), omega = rad/s
                                 (default pi), offset = pose (default home), fade_in = s
                                 (default 0: the terms fade in from rest over it)
        kind = "minimum-jerk"    to = pose, from = pose (default home), duration = s (> 0),
                                 t0 = s (default 0)
        kind = "waypoints"       times = [s, ...] (strictly increasing, >= 2),
                                 poses = [[6 numbers], ...] (one per time), stop = true to
                                 stop at each (rest-to-rest segments; default false)
        kind = "poses"           file = "poses.csv": a pose file (io.readers.read_pose_csv:
                                 t_s, then x, y, z in _m or _mm, angles in _rad or _deg),
                                 smoothing = lam s^3 or "auto" (default 0: through the
                                 samples exactly; PoseSamples.smoothing)
        kind = "lengths"         file = "legs.csv": a measured file
                                 (io.readers.read_measured_csv: t s, six absolute leg
                                 lengths mm); gives a LegLengthSamples

    and ``name`` = "..." for every kind but experiment.

    Parameters
    ----------
    table : dict
        The table.
    base : pathlib.Path
        The folder that file names are relative to.
    home : array_like, shape (6,)
        The home pose (m, rad).

    Returns
    -------
    Trajectory or LegLengthSamples
        The motion.

    Raises
    ------
    ArgumentError
        (A ValueError) whose ``argument`` is the key it refuses ("trajectory.<key>").
    """
    if not isinstance(table, dict):
        raise ArgumentError("trajectory", f"trajectory must be a table, got {type(table).__name__}")
    home = vector("home", home)
    try:
        return _from_table(table, base, home)
    except ArgumentError as e:  # a trajectory's own field, named as the table's key
        owner, _, rest = e.argument.partition(".")
        if owner not in _TABLE_KEY_OF or not rest:
            raise
        field = rest.split("[", 1)[0]
        key = f"trajectory.{_TABLE_KEY_OF[owner].get(field, field)}{rest[len(field) :]}"
        raise renamed(e, key) from None


def renamed(error: ArgumentError, key: str) -> ArgumentError:
    """An object's ArgumentError named as a key of the table: ``key`` in place of the object's
    argument in the message (else before it).

    Parameters
    ----------
    error : ArgumentError
        The object's error (``"SumOfSines.omega"``).
    key : str
        The table's key (``"trajectory.omega"``).

    Returns
    -------
    ArgumentError
        Whose ``argument`` is ``key``.
    """
    message = str(error)
    if error.argument in message:
        message = message.replace(error.argument, key)
    elif not message.startswith(key):
        message = f"{key}: {message}"
    return ArgumentError(key, message)


_TABLE_KEY_OF = {
    "SumOfSines": {},
    "MinimumJerk": {"start": "from", "end": "to"},
    "Waypoints": {"waypoints": "poses"},
    "PoseSamples": {},
}
"""The table's key of each field of the trajectories it builds, where they differ
(``MinimumJerk.end`` is ``trajectory.to``; ``SumOfSines.omega`` is ``trajectory.omega``)."""


def _from_table(table: dict[str, Any], base: Path, home: Any) -> Trajectory | LegLengthSamples:
    """``trajectory_from_table`` of a table (a dict), its errors named by the objects."""
    if "kind" not in table:
        raise ArgumentError(
            "trajectory.kind",
            f"trajectory.kind is missing (one of {', '.join(map(repr, TABLE_KEYS))})",
        )
    kind = table["kind"]
    if not isinstance(kind, str) or kind not in TABLE_KEYS:
        raise ArgumentError(
            "trajectory.kind",
            f"trajectory.kind must be one of {', '.join(map(repr, TABLE_KEYS))}, got {kind!r}",
        )
    allowed = TABLE_KEYS[kind]
    for key in table:
        if key != "kind" and key not in allowed:
            raise ArgumentError(
                f"trajectory.{key}",
                f"trajectory.{key} is not a key of kind = {kind!r} (allowed: {', '.join(allowed)})",
            )
    for key in TABLE_REQUIRED[kind]:
        if key not in table:
            raise ArgumentError(
                f"trajectory.{key}", f"trajectory.{key} is missing: kind = {kind!r} needs {key}"
            )
    name = nonempty_string("trajectory.name", table.get("name", kind))

    if kind == "experiment":
        number = count(table["number"], "trajectory.number", minimum=1)
        if number not in paper.EXPERIMENTS:
            raise ArgumentError(
                "trajectory.number",
                f"trajectory.number must be one of {', '.join(map(str, paper.EXPERIMENTS))}, got "
                f"{number}",
            )
        return dataclasses.replace(
            paper.EXPERIMENTS[number],
            offset=tuple(home.tolist()),
            omega=_omega(table.get("omega", paper.DEFAULT_OMEGA)),
        )
    if kind == "sum-of-sines":
        terms = table["terms"]
        if not isinstance(terms, list) or not terms:
            raise ArgumentError(
                "trajectory.terms",
                f"trajectory.terms must be a non-empty array of tables, got {terms!r}",
            )
        return SumOfSines(
            name,
            tuple(_term(f"trajectory.terms[{k}]", term) for k, term in enumerate(terms)),
            omega=_omega(table.get("omega", paper.DEFAULT_OMEGA)),
            offset=tuple(vector("trajectory.offset", table.get("offset", home)).tolist()),
            fade_in=table.get("fade_in", 0.0),
        )
    if kind == "minimum-jerk":
        return MinimumJerk(
            vector("trajectory.from", table.get("from", home)),
            vector("trajectory.to", table["to"]),
            positive_step(table["duration"], "trajectory.duration"),
            finite_seconds("trajectory.t0", table.get("t0", 0.0)),
            name,
        )
    if kind == "waypoints":
        times = increasing_times("trajectory.times", table["times"])
        poses = rows("trajectory.poses", table["poses"])
        if len(poses) != len(times):
            raise ArgumentError(
                "trajectory.poses",
                f"trajectory.poses has {len(poses)} poses, trajectory.times has {len(times)} times",
            )
        return Waypoints(times, poses, name, stop=table.get("stop", False))
    path = Path(base) / nonempty_string("trajectory.file", table["file"])
    read = read_pose_samples if kind == "poses" else read_leg_length_samples
    try:
        samples = read(path, table.get("name"))
    except OSError as e:
        raise ArgumentError(
            "trajectory.file", f"trajectory.file: cannot read {path}: {e.strerror or e}"
        ) from None
    except (ValueError, UnicodeDecodeError) as e:
        raise ArgumentError("trajectory.file", f"trajectory.file: {e}") from None
    if "smoothing" in table:  # checked by PoseSamples, named as the table's key
        return dataclasses.replace(samples, smoothing=table["smoothing"])
    return samples


def _omega(value: Any) -> float:
    """``value`` as a positive finite rad/s; ArgumentError naming "trajectory.omega"."""
    omega = real_number("trajectory.omega", value)
    if not (math.isfinite(omega) and omega > 0):
        raise ArgumentError(
            "trajectory.omega",
            f"trajectory.omega must be a positive number of rad/s, got {value!r}",
        )
    return omega


def _term(name: str, table: Any) -> Term:
    """A Term from its TOML table; ArgumentError naming ``name``.key."""
    if not isinstance(table, dict):
        raise ArgumentError(
            name,
            f"{name} must be a table {{coordinate, amplitude, function, harmonic}}, got {table!r}",
        )
    for key in table:
        if key not in TERM_KEYS:
            raise ArgumentError(
                f"{name}.{key}",
                f"{name}.{key} is not a key of a term (allowed: {', '.join(TERM_KEYS)})",
            )
    if "coordinate" not in table:
        raise ArgumentError(f"{name}.coordinate", f"{name}.coordinate is missing")
    coordinate = table["coordinate"]
    if coordinate not in COORDINATES:
        raise ArgumentError(
            f"{name}.coordinate",
            f"{name}.coordinate must be one of {', '.join(COORDINATES)}, got {coordinate!r}",
        )
    angle = COORDINATES.index(coordinate) >= 3
    keys = [k for k in ("amplitude", "amplitude_mm", "amplitude_deg") if k in table]
    if len(keys) != 1:
        raise ArgumentError(
            name,
            f"{name}: give one amplitude: amplitude ({'rad' if angle else 'm'}) or "
            f"{'amplitude_deg' if angle else 'amplitude_mm'}"
            + (f", not {' and '.join(keys)}" if keys else ""),
        )
    key = keys[0]
    if key == ("amplitude_mm" if angle else "amplitude_deg"):
        raise ArgumentError(
            f"{name}.{key}",
            f"{name}.{key} is for {'x, y, z' if angle else 'alpha, beta, gamma'}: {coordinate} "
            f"takes amplitude ({'rad' if angle else 'm'}) or "
            f"{'amplitude_deg' if angle else 'amplitude_mm'}",
        )
    function = table.get("function", "sin")
    if function not in ("sin", "cos"):
        raise ArgumentError(
            f"{name}.function", f"{name}.function must be 'sin' or 'cos', got {function!r}"
        )
    amplitude = real_number(f"{name}.{key}", table[key])
    if not math.isfinite(amplitude):
        raise ArgumentError(f"{name}.{key}", f"{name}.{key} must be finite, got {amplitude!r}")
    if key != "amplitude":
        amplitude *= mm_or_deg_scale(coordinate)
    harmonic = count(table.get("harmonic", 1), f"{name}.harmonic", minimum=1)
    try:
        return Term(coordinate, amplitude, function, harmonic)
    except ArgumentError as e:  # Term's own checks, named as the table's key
        raise renamed(e, f"{name}.{e.field}" if e.argument.startswith("Term.") else name) from None
