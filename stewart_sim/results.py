"""Result files: series (CSV, NPZ), the cost table (CSV and printed), the parameters (JSON),
and the readers of measured leg lengths and voltage inputs (CSV).

Every file is written atomically: into a temporary file in the target's folder, then moved
over the target with ``os.replace``, so a failure leaves no partial file.

Units: NPZ arrays are SI (s, m, rad, V, A); CSV columns carry their unit in the header
(leg lengths in mm, pose in m and rad, voltages in V, currents in A).
"""
import csv
import dataclasses
import json
import os
import tempfile
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from . import paper

POSE_COLUMNS = ("x_m", "y_m", "z_m", "alpha_rad", "beta_rad", "gamma_rad")
LEGS = range(1, 7)


@contextmanager
def atomic_open(path, mode="w"):
    """Open a temporary file beside ``path`` for writing ("w" text or "wb" binary); on a clean
    exit it replaces ``path``, on an exception it is removed and ``path`` is left untouched."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, mode, **({} if "b" in mode else {"newline": "", "encoding": "utf-8"})) as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o666 & ~_umask())      # mkstemp makes 0600 files: give the usual mode
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


# -- series -----------------------------------------------------------------------------
def series_arrays(t, results, reference=None):
    """{name: array} of one run in SI units: ``t`` (s), ``reference`` (m) and, for each
    simulation, ``<name>/<field>`` for every field of its SimulationResult but the reference."""
    arrays = {"t": np.asarray(t)}
    if reference is not None:
        arrays["reference"] = np.asarray(reference)
    for name, result in results.items():
        for field, value in result.arrays().items():
            if field not in ("t", "reference"):
                arrays[f"{name}/{field}"] = value
    return arrays


def write_series_npz(path, t, results, reference=None, **extra):
    """NPZ of ``series_arrays`` (SI units) plus ``extra`` scalars or arrays."""
    arrays = series_arrays(t, results, reference)
    arrays.update({k: np.asarray(v) for k, v in extra.items()})
    with atomic_open(path, "wb") as f:
        np.savez(f, **arrays)


def series_columns(t, results, reference=None):
    """{column header: (n,) values} of one run: t_s, the reference leg lengths in mm, and per
    simulation the leg lengths from X ([6]) and integrated from ldd ([66]) in mm, the pose
    (m, rad), the motor voltages (V) and currents (A)."""
    columns = {"t_s": np.asarray(t)}
    if reference is not None:
        columns.update({f"reference_l{i}_mm": 1e3 * reference[:, i - 1] for i in LEGS})
    for name, r in results.items():
        columns.update({f"{name}_l{i}_mm": 1e3 * r.leg_lengths[:, i - 1] for i in LEGS})
        columns.update({f"{name}_l{i}_integrated_mm": 1e3 * r.leg_lengths_integrated[:, i - 1] for i in LEGS})
        columns.update({f"{name}_{c}": r.x[:, k] for k, c in enumerate(POSE_COLUMNS)})
        columns.update({f"{name}_voltage{i}_V": r.voltage[:, i - 1] for i in LEGS})
        columns.update({f"{name}_current{i}_A": r.current[:, i - 1] for i in LEGS})
    return columns


def write_series_csv(path, t, results, reference=None):
    """CSV of ``series_columns``: a header row, then one row per record."""
    columns = series_columns(t, results, reference)
    with atomic_open(path, "w") as f:
        np.savetxt(f, np.column_stack(list(columns.values())), delimiter=",", fmt="%.10g",
                   header=",".join(columns), comments="")


# -- cost table -------------------------------------------------------------------------
COST_COLUMNS = ("Sim-A vs reference", "Sim-B vs reference", "Sim-A vs Sim-B",
                "Sim-A vs measured", "Sim-B vs measured")


def write_cost_csv(path, rows):
    """CSV with columns experiment, comparison, E_mm: the rows of ``experiments.cost_table``."""
    with atomic_open(path, "w") as f:
        writer = csv.writer(f, lineterminator="\n")
        writer.writerow(("experiment", "comparison", "E_mm"))
        writer.writerows((n, comparison, f"{e:.6f}") for n, comparison, e in rows)


def format_cost_table(rows, names=None, title="Cost E [70] in mm"):
    """The costs laid out like the paper's Table 5: a row per experiment, a column per
    comparison (the measured ones only when some row has them), then the paper's own Table 5
    (its simulations against its robot, whose data are not published) for reference."""
    values = {(n, c): e for n, c, e in rows}
    experiments = list(dict.fromkeys(n for n, _, _ in rows))
    columns = [c for c in COST_COLUMNS if any(c == k for _, k in values)]
    headers = ["Experiment"] + columns + ["paper T5: Sim-A vs robot", "paper T5: Sim-B vs robot"]
    body = []
    for n in experiments:
        table5 = paper.TABLE5_COST_MM.get(n, (None, None))
        cells = [values.get((n, c)) for c in columns] + list(table5)
        body.append([(names or {}).get(n, str(n))] + ["-" if v is None else f"{v:.4f}" for v in cells])
    widths = [max([len(h)] + [len(r[k]) for r in body]) for k, h in enumerate(headers)]

    def line(cells):
        return "  ".join(c.ljust(w) if k == 0 else c.rjust(w) for k, (c, w) in enumerate(zip(cells, widths)))

    rule = "-" * len(line(headers))
    return "\n".join([title, rule, line(headers), rule, *map(line, body), rule])


# -- parameters -------------------------------------------------------------------------
def _plain(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, Path):
        return str(value)
    return value


def parameters_record(params, **settings):
    """{"params": {field: {"value", "unit", "doc"}} of every Params field, **settings}, JSON-ready."""
    fields = {f.name: {"value": _plain(getattr(params, f.name)), "unit": f.metadata["unit"],
                       "doc": f.metadata["doc"]} for f in dataclasses.fields(params)}
    return {"params": fields, **_plain(settings)}


def write_json(path, record):
    with atomic_open(path, "w") as f:
        json.dump(record, f, indent=2, allow_nan=True)
        f.write("\n")


# -- input files ------------------------------------------------------------------------
def _read_numeric_csv(path, n_columns, what):
    """(rows, n_columns) floats of a CSV with one header row; ValueError naming the file."""
    path = Path(path)
    with open(path, newline="", encoding="utf-8") as f:
        lines = [r for r in csv.reader(f) if r and any(c.strip() for c in r)]
    if len(lines) < 2:
        raise ValueError(f"{path}: {what} needs a header row and at least one data row")
    data = np.empty((len(lines) - 1, n_columns))
    for k, row in enumerate(lines[1:]):
        if len(row) != n_columns:
            raise ValueError(f"{path}: row {k + 2} has {len(row)} columns, {what} needs {n_columns}")
        try:
            data[k] = [float(c) for c in row]
        except ValueError:
            raise ValueError(f"{path}: row {k + 2} is not numeric: {','.join(row)}") from None
        if not np.all(np.isfinite(data[k])):
            raise ValueError(f"{path}: row {k + 2} is not finite: {','.join(row)}")
    return data


def read_measured_csv(path):
    """Measured leg lengths: a header row, then rows of time (s) and the six leg lengths (mm,
    absolute, not about home), time strictly increasing.  Returns (t s (n,), lengths m (n, 6))."""
    data = _read_numeric_csv(path, 7, "a measured file (time in s, six legs in mm)")
    t = data[:, 0]
    if np.any(np.diff(t) <= 0):
        k = int(np.argmax(np.diff(t) <= 0))
        raise ValueError(f"{path}: time is not strictly increasing at row {k + 3} ({t[k + 1]:g} s after {t[k]:g} s)")
    return t, 1e-3 * data[:, 1:]


def read_voltage_csv(path):
    """Motor voltages: a header row, then one row per time step of six voltages (V)."""
    return _read_numeric_csv(path, 6, "a voltage file (six voltages in V per step)")
