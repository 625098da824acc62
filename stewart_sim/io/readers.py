"""Reading files: measured leg lengths, poses and voltage inputs (CSV), measured records, and
the series files that ``io.series`` writes (CSV, NPZ), back into SI arrays and typed objects.
A bad file is an ArgumentError naming the file (and the line and column where it can)."""

from __future__ import annotations

import csv
import json
import math
import os
import sys
import warnings
import zipfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, cast

import numpy as np

if sys.version_info >= (3, 11):
    import tomllib
else:  # Python 3.10
    import tomli as tomllib

from ..analysis.identification import MeasuredRecord
from ..core.checks import file_path
from ..core.errors import ArgumentError, ConfigError
from ..machine.fields import OPTIONAL_SERIES_FIELDS, REFERENCE, SERIES_FIELDS, TIME_COLUMN
from ..model.params import Params
from ..motion.trajectories import LegLengthSamples, PoseSamples

__all__ = [
    "read_toml",
    "read_measured_csv",
    "read_pose_csv",
    "read_voltage_csv",
    "read_series_npz",
    "read_series_csv",
    "read_record_csv",
    "read_params",
    "read_pose_samples",
    "read_leg_length_samples",
    "PLAUSIBLE_LEG_MM",
    "POSE_UNITS",
    "RECORD_TIME_COLUMN",
    "RECORD_VOLTAGE_COLUMNS",
    "RECORD_LENGTH_COLUMNS",
    "RECORD_CURRENT_COLUMNS",
    "PARAMS_KEY",
]

Path_ = str | os.PathLike[str]
"""A file path: text or path-like."""


# -- input files ------------------------------------------------------------------------
_Problem = Callable[[str, int, int, list[str], int], ArgumentError]
"""``problem(kind, index, line, row, column)``: the error of data row ``index`` (0-based) at
file line ``line``; kind "width" (wrong number of cells), "number" (cell ``column`` is not a
number) or "finite" (cell ``column`` is not finite)."""


def _line_capacity(path: Path) -> int:
    """The number of lines of the file (its newlines, plus one): the rows to allocate at first."""
    count = 1
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            count += block.count(b"\n")
    return count


def _header_problem(path: Path, header: list[str]) -> _Problem:
    """The ``_Problem`` of a file with a header: a bad cell named by its line and column."""

    def problem(kind: str, index: int, line: int, row: list[str], column: int) -> ArgumentError:
        if kind == "width":
            return ArgumentError(
                "path", f"{path}: line {line} has {len(row)} columns, the header {len(header)}"
            )
        what = "a number" if kind == "number" else "finite"
        return ArgumentError(
            "path",
            f"{path}: line {line}, column {column + 1} ({header[column]}) is not {what}: "
            f"{row[column]!r}",
        )

    return problem


def _data_rows(
    path: Path, reader: Iterator[list[str]], width: int, problem: _Problem
) -> tuple[np.ndarray, np.ndarray]:
    """The rows left in ``reader`` (a csv.reader of ``path``) as floats, blank rows skipped.

    One pass, straight into a preallocated (rows, width) array (memory: the array and one
    line number per row); the first bad row in file order is ``problem``'s error.

    Returns
    -------
    data : numpy.ndarray, shape (rows, width)
        The finite values.
    lines : numpy.ndarray of int, shape (rows,)
        The file line of each row (as ``csv.reader.line_num`` counts).
    """
    line_num = cast(Any, reader)  # a csv.reader: its line_num is that of the row just read
    capacity = _line_capacity(path)
    data = np.empty((capacity, width))
    lines = np.empty(capacity, dtype=np.int64)
    r = 0
    for row in reader:
        try:
            values = list(map(float, row))
        except ValueError:
            if not any(c.strip() for c in row):
                continue  # a blank row
            if len(row) != width:
                raise problem("width", r, line_num.line_num, row, -1) from None
            column, kind = next(
                (k, "finite" if finite is not None else "number")
                for k, finite in enumerate(map(_finite_or_none, row))
                if finite is not True
            )
            raise problem(kind, r, line_num.line_num, row, column) from None
        if len(values) != width:
            if not values:
                continue  # an empty row
            raise problem("width", r, line_num.line_num, row, -1)
        if not math.isfinite(sum(values)):  # one test a row; a sum of finite values may overflow
            column = next((k for k, v in enumerate(values) if not math.isfinite(v)), -1)
            if column >= 0:
                raise problem("finite", r, line_num.line_num, row, column)
        if r == capacity:  # more rows than newlines (lines ended by a lone carriage return)
            capacity *= 2
            data = np.resize(data, (capacity, width))
            lines = np.resize(lines, capacity)
        data[r] = values
        lines[r] = line_num.line_num
        r += 1
    if r < capacity // 2:  # do not keep a buffer twice the data (many blank lines)
        return data[:r].copy(), lines[:r].copy()
    return data[:r], lines[:r]


def _finite_or_none(cell: str) -> bool | None:
    """Whether the number ``cell`` is finite; None if it is not a number."""
    try:
        return math.isfinite(float(cell))
    except ValueError:
        return None


def _first_row(reader: Iterator[list[str]]) -> list[str] | None:
    """The first non-blank row of ``reader`` (None for none)."""
    for row in reader:
        if row and any(c.strip() for c in row):
            return row
    return None


def _read_numeric_csv(path: Path_, n_columns: int, what: str) -> np.ndarray:
    """(rows, n_columns) floats of a CSV with one header row; ArgumentError naming the file.

    Rows are counted as non-blank rows (the header is row 1); read in one pass, time and memory
    linear in the rows."""
    path = file_path(path)

    def problem(kind: str, index: int, line: int, row: list[str], column: int) -> ArgumentError:
        if kind == "width":
            return ArgumentError(
                "path",
                f"{path}: row {index + 2} has {len(row)} columns, {what} needs {n_columns}",
            )
        adjective = "numeric" if kind == "number" else "finite"
        return ArgumentError("path", f"{path}: row {index + 2} is not {adjective}: {','.join(row)}")

    needs = f"{path}: {what} needs a header row and at least one data row"
    with open(path, newline="", encoding="utf-8") as f:
        reader = csv.reader(f)
        header = _first_row(reader)
        if header is None:
            raise ArgumentError("path", needs)
        if _numeric(header):
            raise ArgumentError(
                "path",
                f"{path}: the first row is numbers, not a header: {what} needs a header row "
                "(its first row would otherwise be lost)",
            )
        data = _data_rows(path, reader, n_columns, problem)[0]
    if len(data) == 0:
        raise ArgumentError("path", needs)
    return data


def _numeric(row: list[str]) -> bool:
    """Whether every cell of ``row`` is a number."""
    try:
        [float(c) for c in row]
        return True
    except ValueError:
        return False


PLAUSIBLE_LEG_MM = (10.0, 10000.0)
"""Absolute leg lengths outside this range (mm) are most likely in another unit."""


def read_measured_csv(path: Path_) -> tuple[np.ndarray, np.ndarray]:
    """Read measured leg lengths from a CSV.

    Parameters
    ----------
    path : str or os.PathLike
        A CSV: a header row, then rows of time (s) and the six leg lengths (mm, absolute, not
        about home), time strictly increasing.

    Returns
    -------
    t : numpy.ndarray, shape (n,)
        The times, s.
    lengths : numpy.ndarray, shape (n, 6)
        The leg lengths, m.

    Raises
    ------
    ArgumentError
        Naming the file (and the row) for a missing header, a wrong number of columns, a cell
        that is not a finite number, or time that is not strictly increasing.

    Warns
    -----
    UserWarning
        If the lengths are outside ``PLAUSIBLE_LEG_MM`` (most likely in another unit).
    """
    data = _read_numeric_csv(path, 7, "a measured file (time in s, six legs in mm)")
    t = _increasing_time(path, data[:, 0])
    lengths_mm = data[:, 1:]
    if lengths_mm.min() < PLAUSIBLE_LEG_MM[0] or lengths_mm.max() > PLAUSIBLE_LEG_MM[1]:
        warnings.warn(
            f"{path}: leg lengths from {lengths_mm.min():g} to {lengths_mm.max():g} mm are "
            "implausible "
            "for absolute lengths in mm (in metres they would be "
            f"{lengths_mm.min() * 1e3:g} to {lengths_mm.max() * 1e3:g} mm)",
            stacklevel=2,
        )
    return t, 1e-3 * lengths_mm


def _increasing_time(path: Path_, t: np.ndarray) -> np.ndarray:
    """The time column t (s), refused unless strictly increasing (rows counted as in the file)."""
    if np.any(np.diff(t) <= 0):
        k = int(np.argmax(np.diff(t) <= 0))
        raise ArgumentError(
            "path",
            f"{path}: time is not strictly increasing at row {k + 3} ({t[k + 1]:g} s after "
            f"{t[k]:g} s)",
        )
    return t


POSE_UNITS = {"m": 1.0, "mm": 1e-3, "rad": 1.0, "deg": math.pi / 180.0}
"""SI units per unit of a pose column, by the suffix of its header (``x_mm``, ``alpha_deg``)."""
POSE_COLUMN_UNITS = (("s",),) + (("m", "mm"),) * 3 + (("rad", "deg"),) * 3
"""The units a pose file allows in each column: time, three translations, three angles."""


def _header(path: Path_) -> list[str]:
    """The first non-empty row of a CSV, its cells stripped."""
    with open(path, newline="", encoding="utf-8") as f:
        for row in csv.reader(f):
            if row and any(c.strip() for c in row):
                return [c.strip() for c in row]
    return []


def read_pose_csv(path: Path_) -> tuple[np.ndarray, np.ndarray]:
    """Read poses from a CSV.

    Parameters
    ----------
    path : str or os.PathLike
        A CSV: a header row, then rows of time and the pose X = [Px, Py, Pz, alpha, beta,
        gamma], time strictly increasing.  The header gives each column's unit by its suffix:
        ``_s`` for time, ``_m`` or ``_mm`` for the translations, ``_rad`` or ``_deg`` for the
        angles, e.g. ``t_s,x_mm,y_mm,z_mm,alpha_deg,beta_deg,gamma_deg``; a column without a
        unit is refused.

    Returns
    -------
    t : numpy.ndarray, shape (n,)
        The times, s.
    poses : numpy.ndarray, shape (n, 6)
        The poses, m and rad.

    Raises
    ------
    ArgumentError
        Naming the file (and the row or column) for a bad header or unit, a bad cell, or time
        that is not strictly increasing.
    """
    path = file_path(path)
    data = _read_numeric_csv(path, 7, "a pose file (time in s, then x, y, z, alpha, beta, gamma)")
    scale = np.empty(7)
    for k, (cell, units) in enumerate(zip(_header(path), POSE_COLUMN_UNITS, strict=True)):
        unit = cell.rsplit("_", 1)[1] if "_" in cell else ""
        if unit not in units:
            what = "time" if k == 0 else ("a translation" if k < 4 else "an angle")
            raise ArgumentError(
                "path",
                f"{path}: row 1, column {k + 1} {cell!r}: {what} needs its unit as the suffix "
                f"{' or '.join('_' + u for u in units)} "
                "(e.g. t_s,x_mm,y_mm,z_mm,alpha_deg,beta_deg,gamma_deg)",
            )
        scale[k] = 1.0 if unit == "s" else POSE_UNITS[unit]
    t = _increasing_time(path, data[:, 0])
    return t, data[:, 1:] * scale[1:]


def read_voltage_csv(path: Path_) -> np.ndarray:
    """Read motor voltages from a CSV.

    Parameters
    ----------
    path : str or os.PathLike
        A CSV: a header row, then one row per time step of six voltages (V).

    Returns
    -------
    numpy.ndarray, shape (n, 6)
        The voltages, V.

    Raises
    ------
    ArgumentError
        Naming the file (and the row) for a missing header or a bad row.
    """
    return _read_numeric_csv(path, 6, "a voltage file (six voltages in V per step)")


_NPZ_NUMBER_KINDS = "biuf"
"""The dtype kinds of a series array in an NPZ (bool, integers, floats): what ``np.load`` may read;
anything else (text, objects) is refused by name."""


def _open_npz(path: Path_, argument: str) -> Any:
    """``np.load(path)`` as an NpzFile, refused unless the file is a zip archive (never a pickle,
    nor a lone .npy); ArgumentError naming ``argument``."""
    try:
        with open(path, "rb") as f:
            magic = f.read(6)
    except FileNotFoundError:
        raise ArgumentError(argument, f"{path}: no such file") from None
    except IsADirectoryError:
        raise ArgumentError(argument, f"{path}: a folder, not an NPZ") from None
    except OSError as e:
        raise ArgumentError(argument, f"{path}: cannot be read: {e.strerror or e}") from None
    if magic.startswith(b"\x93NUMPY"):
        raise ArgumentError(
            argument,
            f"{path}: a single .npy array, not an NPZ (a zip of .npy arrays, as "
            "io.series.write_npz writes)",
        )
    if not magic.startswith(b"PK"):
        raise ArgumentError(
            argument,
            f"{path}: not an NPZ (a zip of .npy arrays): it does not start as a zip archive "
            f"(its first bytes are {magic!r})",
        )
    try:
        return np.load(path, allow_pickle=False)
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as e:
        raise ArgumentError(
            argument, f"{path}: not a readable NPZ (zip of .npy arrays): {e}"
        ) from None


def _npz_array(data: Any, key: str, path: Path_, argument: str, kinds: str) -> np.ndarray:
    """Member ``key`` of an NpzFile, its header checked before anything is allocated: a dtype
    of ``kinds``, and a declared shape that the member's stored bytes hold (so that a header
    declaring 1e12 rows is refused, not allocated)."""
    member = key if key in data.zip.namelist() else f"{key}.npy"
    try:
        info = data.zip.getinfo(member)
        with data.zip.open(info) as f:
            version = np.lib.format.read_magic(f)
            if version == (1, 0):
                shape, fortran, dtype = np.lib.format.read_array_header_1_0(f)
            elif version == (2, 0):
                shape, fortran, dtype = np.lib.format.read_array_header_2_0(f)
            else:
                raise ValueError(f"format version {version} (a series array is 1.0 or 2.0)")
            header_bytes = f.tell()
    except (KeyError, OSError, ValueError, EOFError, zipfile.BadZipFile) as e:
        raise ArgumentError(
            argument, f"{path}: member {member!r} is not a readable .npy array: {e}"
        ) from None
    if dtype.kind not in kinds or dtype.hasobject or dtype.fields is not None:
        raise ArgumentError(
            argument,
            f"{path}: member {member!r} holds {dtype} values; it must hold "
            + ("numbers" if kinds == _NPZ_NUMBER_KINDS else "text"),
        )
    declared = math.prod(shape) * dtype.itemsize
    stored = info.file_size - header_bytes
    if declared != stored:
        raise ArgumentError(
            argument,
            f"{path}: member {member!r} declares shape {shape} of {dtype} ({declared:.3g} "
            f"bytes), but holds {stored} bytes of data: a damaged or forged file",
        )
    try:
        return np.asarray(data[key])
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as e:
        raise ArgumentError(argument, f"{path}: member {member!r} is not readable: {e}") from None


def read_series_npz(path: Path_) -> dict[str, np.ndarray]:
    """Read the series of an NPZ written by ``io.series.write_npz``.

    Parameters
    ----------
    path : str or os.PathLike
        The NPZ.

    Returns
    -------
    dict of str to numpy.ndarray
        {t, reference, <simulation>/<field>}, SI units (the metadata left out).

    Raises
    ------
    ArgumentError
        Naming the file (and the member) for a file that is not an NPZ (a .npy renamed, text,
        a pickle), a series member that is not numbers, whose header declares more data than
        it holds (checked before anything is allocated), or whose rows are not those of "t".
    """
    with _open_npz(path, "path") as data:
        keys = [k for k in data.files if k in ("t", "reference") or "/" in k]
        series = {k: _npz_array(data, k, path, "path", _NPZ_NUMBER_KINDS) for k in keys}
    if "t" in series:
        n = series["t"].shape
        if len(n) != 1:
            raise ArgumentError("path", f"{path}: member 't.npy' must be (n,) times, got {n}")
        for key, values in series.items():
            if values.ndim < 1 or len(values) != n[0]:
                raise ArgumentError(
                    "path",
                    f"{path}: member {key + '.npy'!r} has shape {values.shape}: {n[0]} rows "
                    "(those of 't') expected",
                )
    return series


def read_series_csv(path: Path_) -> dict[str, np.ndarray]:
    """Read the series of a CSV written by ``io.series.write_csv``.

    Parameters
    ----------
    path : str or os.PathLike
        The CSV.

    Returns
    -------
    dict of str to numpy.ndarray
        The series in the NPZ's keys (``read_series_npz``) and SI units.

    Raises
    ------
    ArgumentError
        Naming the file (and the line and column) for a missing or repeated column, columns
        that are not series fields, or a cell that is not a finite number.
    """
    path = file_path(path)
    with open(path, newline="", encoding="utf-8") as f:
        reader = csv.reader(f)
        first = _first_row(reader)
        if first is None:
            raise ArgumentError("path", f"{path}: a series CSV needs a header row")
        header_line, header = reader.line_num, [c.strip() for c in first]
        for k, name in enumerate(header):
            if header.index(name) != k:
                raise ArgumentError(
                    "path",
                    f"{path}: line {header_line}, column {k + 1} {name!r} repeats column "
                    f"{header.index(name) + 1}",
                )
        if TIME_COLUMN not in header:
            raise ArgumentError(
                "path", f"{path}: line {header_line}: the header lacks the column {TIME_COLUMN}"
            )

        problem = _header_problem(path, header)
        data = _data_rows(path, reader, len(header), problem)[0]
    column = {name: data[:, k] for k, name in enumerate(header)}

    def columns(names: tuple[str, ...]) -> np.ndarray:
        missing = [c for c in names if c not in column]
        if missing:
            raise ArgumentError(
                "path", f"{path}: line {header_line}: the header lacks {', '.join(missing)}"
            )
        return np.column_stack([column.pop(c) for c in names])

    series = {"t": column.pop(TIME_COLUMN).copy()}
    if REFERENCE.columns[0] in column:
        series["reference"] = columns(REFERENCE.columns) / REFERENCE.scale
    names = [
        h[: -len("_" + SERIES_FIELDS["x"].columns[0])]
        for h in header
        if h.endswith("_" + SERIES_FIELDS["x"].columns[0])
    ]
    for name in names:
        for key, spec in {**SERIES_FIELDS, **OPTIONAL_SERIES_FIELDS}.items():
            if key in OPTIONAL_SERIES_FIELDS and f"{name}_{spec.columns[0]}" not in column:
                continue
            series[f"{name}/{key}"] = (
                columns(tuple(f"{name}_{c}" for c in spec.columns)) / spec.scale
            )
    if column:
        raise ArgumentError("path", f"{path}: columns {', '.join(column)} are not series fields")
    return series


# -- measured records (identification) ---------------------------------------------------
RECORD_TIME_COLUMN = "t_s"
RECORD_VOLTAGE_COLUMNS = tuple(f"voltage{i}_V" for i in range(1, 7))
RECORD_LENGTH_COLUMNS = tuple(f"l{i}_mm" for i in range(1, 7))
RECORD_CURRENT_COLUMNS = tuple(f"current{i}_A" for i in range(1, 7))
"""The header of a measured record (``read_record_csv``), in any order; the currents are
optional."""


def _check_record_header(path: Path, header_line: int, header: list[str]) -> None:
    """Refuse a record header with an unknown, repeated or missing column (naming the line)."""
    known = (
        RECORD_TIME_COLUMN,
        *RECORD_VOLTAGE_COLUMNS,
        *RECORD_LENGTH_COLUMNS,
        *RECORD_CURRENT_COLUMNS,
    )
    for k, name in enumerate(header):
        if name not in known:
            raise ArgumentError(
                "path",
                f"{path}: line {header_line}, column {k + 1} {name!r} is not a record column "
                f"(allowed: t_s, voltage1_V..voltage6_V, l1_mm..l6_mm, current1_A..current6_A)",
            )
        if header.index(name) != k:
            raise ArgumentError(
                "path",
                f"{path}: line {header_line}, column {k + 1} {name!r} repeats column "
                f"{header.index(name) + 1}",
            )
    required = (RECORD_TIME_COLUMN, *RECORD_VOLTAGE_COLUMNS, *RECORD_LENGTH_COLUMNS)
    missing = [name for name in required if name not in header]
    if missing:
        raise ArgumentError(
            "path",
            f"{path}: line {header_line}: the header lacks the column(s) {', '.join(missing)}",
        )
    currents = [name in header for name in RECORD_CURRENT_COLUMNS]
    if any(currents) and not all(currents):
        missing = [
            name for name, here in zip(RECORD_CURRENT_COLUMNS, currents, strict=True) if not here
        ]
        raise ArgumentError(
            "path",
            f"{path}: line {header_line}: the currents need all six columns; missing "
            f"{', '.join(missing)}",
        )


def read_record_csv(path: Path_) -> MeasuredRecord:
    """Read a measured record (for ``analysis.identify``) from a CSV.

    Parameters
    ----------
    path : str or os.PathLike
        A CSV: a header row naming the columns (any order) ``t_s``,
        ``voltage1_V``..``voltage6_V``, ``l1_mm``..``l6_mm`` (absolute encoder lengths) and
        optionally ``current1_A``..``current6_A`` (all six or none), then one row per sample
        (at least two), time strictly increasing.

    Returns
    -------
    MeasuredRecord
        In SI units (lengths in m), its source the path.

    Raises
    ------
    ArgumentError
        (A ValueError) naming the file, the line and the column of a bad header or cell, time
        that is not strictly increasing, or a length that is not positive.

    Warns
    -----
    UserWarning
        If the lengths are outside ``PLAUSIBLE_LEG_MM`` (most likely in another unit).
    """
    path = file_path(path)
    needs = f"{path}: a record needs a header row and at least two data rows"
    with open(path, newline="", encoding="utf-8") as f:
        reader = csv.reader(f)
        first = _first_row(reader)
        if first is None:
            raise ArgumentError("path", needs)
        header_line, header = reader.line_num, [c.strip() for c in first]
        _check_record_header(path, header_line, header)

        problem = _header_problem(path, header)
        data, lines = _data_rows(path, reader, len(header), problem)
    if len(data) < 2:
        raise ArgumentError("path", needs)
    currents = [name in header for name in RECORD_CURRENT_COLUMNS]
    column = {name: data[:, k] for k, name in enumerate(header)}
    t = column[RECORD_TIME_COLUMN]
    if np.any(np.diff(t) <= 0):
        r = int(np.argmax(np.diff(t) <= 0)) + 1
        raise ArgumentError(
            "path",
            f"{path}: line {lines[r]}, column {header.index(RECORD_TIME_COLUMN) + 1} "
            f"({RECORD_TIME_COLUMN}): time is not strictly increasing ({t[r]:g} s after "
            f"{t[r - 1]:g} s)",
        )
    lengths_mm = np.column_stack([column[c] for c in RECORD_LENGTH_COLUMNS])
    if lengths_mm.min() <= 0:
        bad, leg = (int(v) for v in np.unravel_index(np.argmin(lengths_mm), lengths_mm.shape))
        name = RECORD_LENGTH_COLUMNS[leg]
        raise ArgumentError(
            "path",
            f"{path}: line {lines[bad]}, column {header.index(name) + 1} "
            f"({name}): a leg length must be positive, got {lengths_mm[bad, leg]:g} mm",
        )
    if lengths_mm.min() < PLAUSIBLE_LEG_MM[0] or lengths_mm.max() > PLAUSIBLE_LEG_MM[1]:
        warnings.warn(
            f"{path}: leg lengths from {lengths_mm.min():g} to {lengths_mm.max():g} mm are "
            "implausible "
            "for absolute lengths in mm",
            stacklevel=2,
        )
    return MeasuredRecord(
        t=t.copy(),
        voltages=np.column_stack([column[c] for c in RECORD_VOLTAGE_COLUMNS]),
        lengths=1e-3 * lengths_mm,
        currents=np.column_stack([column[c] for c in RECORD_CURRENT_COLUMNS])
        if all(currents)
        else None,
        source=str(path),
    )


def read_pose_samples(path: Path_, name: str | None = None) -> PoseSamples:
    """Read a ``PoseSamples`` trajectory from a pose CSV (``read_pose_csv``).

    Parameters
    ----------
    path : str or os.PathLike
        The pose CSV.
    name : str, optional
        The trajectory's name (default the file's stem).

    Returns
    -------
    PoseSamples
        The trajectory through the poses.

    Raises
    ------
    ArgumentError
        As ``read_pose_csv``, or as ``PoseSamples`` for samples it refuses.
    """
    t, poses = read_pose_csv(path)
    return PoseSamples(t, poses, Path(path).stem if name is None else name)


def read_leg_length_samples(path: Path_, name: str | None = None) -> LegLengthSamples:
    """Read a ``LegLengthSamples`` reference from a measured file (``read_measured_csv``).

    Parameters
    ----------
    path : str or os.PathLike
        The CSV: t s, six absolute leg lengths mm.
    name : str, optional
        The reference's name (default the file's stem).

    Returns
    -------
    LegLengthSamples
        The reference through the lengths (m).

    Raises
    ------
    ArgumentError
        As ``read_measured_csv``, or as ``LegLengthSamples`` for samples it refuses.
    """
    t, lengths = read_measured_csv(path)
    return LegLengthSamples(t, lengths, Path(path).stem if name is None else name)


PARAMS_KEY = "params"
"""The NPZ entry of the run's parameters (``io.series.params_metadata``): JSON of every Params
field."""


class _RepeatedKey(ValueError):
    """A key given twice in a JSON object (its message: the key)."""


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    """A JSON object's pairs as a dict; _RepeatedKey for a key given twice (json keeps the last
    silently)."""
    values: dict[str, Any] = {}
    for key, value in pairs:
        if key in values:
            raise _RepeatedKey(key)
        values[key] = value
    return values


def read_params(npz_path: Path_, experiment_default: Params | None = None) -> Params:
    """Read the Params a NPZ of ``io.series.write_npz`` records (its "params" entry).

    Parameters
    ----------
    npz_path : str or os.PathLike
        The NPZ.
    experiment_default : Params, optional
        What an experiment's NPZ written before the entry existed gets (the paper's parameters,
        which the experiments use), with a warning.

    Returns
    -------
    Params
        The run's parameters.

    Raises
    ------
    ArgumentError
        Naming the file: an NPZ without the entry (other than such an experiment's), or with
        one that is not a Params record (not JSON, unknown or missing fields, invalid values).

    Warns
    -----
    UserWarning
        When ``experiment_default`` is used.
    """
    with _open_npz(npz_path, "npz_path") as data:
        if PARAMS_KEY in data.files:
            entry = _npz_array(data, PARAMS_KEY, npz_path, "npz_path", "U")
            if entry.shape != ():
                raise ArgumentError(
                    "npz_path",
                    f"{npz_path}: its {PARAMS_KEY!r} entry must be one JSON text (a 0-d string "
                    f"array), got shape {entry.shape}",
                )
            text: str | None = str(entry)
        else:
            text = None
            experiment = "experiment" in data.files
    if text is None:
        if experiment and experiment_default is not None:
            warnings.warn(
                f"{npz_path}: no {PARAMS_KEY!r} entry (written by an older stewart-sim): using the "
                "paper's parameters, which the experiments use",
                stacklevel=2,
            )
            return experiment_default
        raise ArgumentError(
            "npz_path",
            f"{npz_path}: the NPZ records no parameters (no {PARAMS_KEY!r} entry; written "
            "by an older stewart-sim): run it again",
        )
    try:
        values = json.loads(text, object_pairs_hook=_unique_keys)
    except _RepeatedKey as e:
        raise ArgumentError(
            "npz_path", f"{npz_path}: its {PARAMS_KEY!r} entry gives the field {e} twice"
        ) from None
    except (ValueError, RecursionError) as e:
        what = "nested too deeply" if isinstance(e, RecursionError) else str(e)
        raise ArgumentError(
            "npz_path", f"{npz_path}: its {PARAMS_KEY!r} entry is not JSON: {what}"
        ) from None
    if not isinstance(values, dict):
        raise ArgumentError(
            "npz_path",
            f"{npz_path}: its {PARAMS_KEY!r} entry must be a JSON object of Params fields, "
            f"got {type(values).__name__}",
        )
    known = set(Params.__dataclass_fields__)
    unknown = sorted(set(values) - known)
    if unknown:
        raise ArgumentError(
            "npz_path",
            f"{npz_path}: its {PARAMS_KEY!r} entry has fields this stewart-sim does not know "
            f"({', '.join(unknown)}): it was written by a newer version",
        )
    missing = [f for f in Params.required_fields() if f not in values]
    if missing:
        raise ArgumentError(
            "npz_path", f"{npz_path}: its {PARAMS_KEY!r} entry lacks {', '.join(missing)}"
        )
    try:
        return Params(**values)
    except ArgumentError as e:
        raise ArgumentError(
            "npz_path", f"{npz_path}: its {PARAMS_KEY!r} entry is not valid Params: {e}"
        ) from None


def read_toml(path: str | os.PathLike[str]) -> dict[str, Any]:
    """The tables of a TOML file.

    Parameters
    ----------
    path : str or os.PathLike
        The file.

    Returns
    -------
    dict
        Its tables, as ``tomllib`` gives them.

    Raises
    ------
    ConfigError
        Naming the file if it cannot be read or parsed.
    ArgumentError
        Naming ``path`` if it is not a file path (``core.checks.file_path``).
    """
    path = file_path(path)
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except OSError as e:
        raise ConfigError(f"cannot read {path}: {e.strerror or e}", path) from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise ConfigError(f"{path}: not valid TOML: {' '.join(str(e).split())}", path) from None
