"""Writing a run's series: one registry of writers (CSV, NPZ, PNG) over the same fields, and
the cost table (CSV).

The fields of a run: ``t`` (s), ``reference`` leg lengths (m, for a tracking run), and per
simulation every array of its SimulationResult (``SERIES_FIELDS``).  The NPZ holds them in SI
units under ``t``, ``reference`` and ``<simulation>/<field>``, plus the run's metadata
(``Series.metadata``: e.g. ``dt``, ``home``, and ``params``, the JSON of every Params field of
the run, ``params_metadata``, from which ``animation.read_params`` rebuilds the Params); the CSV
holds the same fields, one column per component, with the unit in each header.
Adding an output format means a function ``write_<format>(path, series)`` and an entry in
``SERIES_WRITERS`` (and a reader in ``readers`` if it is read back).
"""
import csv
import dataclasses
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import plots
from .checks import ArgumentError
from .files import atomic_open

LEG_NUMBERS = range(1, 7)


@dataclass(frozen=True)
class SeriesField:
    """How one (n, 6) field appears in a CSV: a column suffix per component, and the scale
    from SI to the column's unit."""
    columns: tuple
    scale: float = 1.0


def _per_leg(pattern):
    return tuple(pattern.format(i=i) for i in LEG_NUMBERS)


SERIES_FIELDS = {
    "leg_lengths": SeriesField(_per_leg("l{i}_mm"), 1e3),
    "leg_lengths_integrated": SeriesField(_per_leg("l{i}_integrated_mm"), 1e3),
    "x": SeriesField(("x_m", "y_m", "z_m", "alpha_rad", "beta_rad", "gamma_rad")),
    "xd": SeriesField(("vx_m_s", "vy_m_s", "vz_m_s", "alpha_rate_rad_s", "beta_rate_rad_s", "gamma_rate_rad_s")),
    "voltage": SeriesField(_per_leg("voltage{i}_V")),
    "current": SeriesField(_per_leg("current{i}_A")),
}
"""The fields of each simulation (SimulationResult), in the order of the CSV columns."""
REFERENCE = SeriesField(_per_leg("reference_l{i}_mm"), 1e3)
TIME_COLUMN = "t_s"


@dataclass
class Series:
    """One run's series, as every writer takes them."""
    t: np.ndarray                    # (n,) s
    results: dict                    # simulation name -> SimulationResult
    reference: np.ndarray | None     # (n, 6) m, or None
    title: str                       # for figures
    home: np.ndarray                 # (6,) home leg lengths, m
    lengths: str = "leg_lengths_integrated"   # the leg lengths a figure shows
    measured: dict = field(default_factory=dict)   # label -> (t (m,), lengths (m, 6) m), figures only
    metadata: dict = field(default_factory=dict)   # scalars or arrays stored in the NPZ beside the series

    def arrays(self) -> dict:
        """{key: SI array}: t, reference, <simulation>/<field>."""
        arrays = {"t": np.asarray(self.t)}
        if self.reference is not None:
            arrays["reference"] = np.asarray(self.reference)
        for name, result in self.results.items():
            for key in SERIES_FIELDS:
                arrays[f"{name}/{key}"] = np.asarray(getattr(result, key))
        return arrays


def csv_columns(series) -> dict:
    """{column header: (n,) values} of the series' fields, in the CSV's units."""
    columns = {TIME_COLUMN: np.asarray(series.t)}
    if series.reference is not None:
        columns.update(zip(REFERENCE.columns, REFERENCE.scale * np.asarray(series.reference).T))
    for name, result in series.results.items():
        for key, spec in SERIES_FIELDS.items():
            values = spec.scale * np.asarray(getattr(result, key)).T
            columns.update((f"{name}_{suffix}", v) for suffix, v in zip(spec.columns, values))
    return columns


def write_csv(path, series):
    """CSV of ``csv_columns``: a header row, then one row per record."""
    columns = csv_columns(series)
    with atomic_open(path, "w") as f:
        np.savetxt(f, np.column_stack(list(columns.values())), delimiter=",", fmt="%.10g",
                   header=",".join(columns), comments="")


def params_metadata(params) -> dict:
    """{"params": JSON text of {field: value} of every Params field (SI; arrays as nested
    lists)}: the run's geometry and parameters in its NPZ, about 2 kB, read back without pickle
    (a 0-d unicode array; ``Params(**json.loads(str(npz["params"])))``, exact: floats by repr)."""
    values = {f.name: np.asarray(getattr(params, f.name)).tolist() for f in dataclasses.fields(params)}
    return {"params": json.dumps(values)}


def write_npz(path, series):
    """NPZ of ``Series.arrays`` (SI units) plus the metadata, each under its own key (the keys
    without "/": the run's ``dt``, ``home`` leg lengths, ``experiment``, ``omega``, and
    ``params``, the JSON of the run's Params, ``params_metadata``)."""
    arrays = series.arrays()
    arrays.update({k: np.asarray(v) for k, v in series.metadata.items()})
    with atomic_open(path, "wb") as f:
        np.savez(f, **arrays)


def write_png(path, series, dpi=plots.DEFAULT_DPI):
    """The leg figure (``plots.leg_figure``) as PNG: reference, simulations, measured, errors."""
    plots.save_figure(plots.leg_figure(series), path, "png", dpi)


SERIES_WRITERS = {"csv": write_csv, "npz": write_npz, "png": write_png}
"""The series formats by file suffix; "png" stands for the figures (``write_figures``) in
``write_series``."""
FIGURES = "png"
"""The SERIES_WRITERS key that asks ``write_series`` for the figures."""

FIGURE_KINDS = {"legs": ("", plots.leg_figure), "pose": ("_pose", plots.pose_figure),
                "voltage": ("_voltage", plots.voltage_figure), "current": ("_current", plots.current_figure)}
"""The figures of a run: kind -> (suffix of the file's stem, the function of a Series that
draws it).  The leg figure keeps the run's stem (<stem>.png)."""


def check_kinds(kinds, argument="kinds") -> tuple:
    """``kinds`` (names of FIGURE_KINDS) as a tuple; ArgumentError naming ``argument`` otherwise."""
    if isinstance(kinds, str):
        kinds = (kinds,)
    kinds = tuple(dict.fromkeys(kinds))
    for kind in kinds:
        if kind not in FIGURE_KINDS:
            raise ArgumentError(argument, f"{argument}: unknown figure {kind!r}; allowed: {', '.join(FIGURE_KINDS)}")
    return kinds


def figure_names(stem, formats=("png",), kinds=tuple(FIGURE_KINDS)) -> list:
    """The file names ``write_figures`` writes: <stem><suffix>.<format>, kind by kind."""
    return [f"{stem}{FIGURE_KINDS[kind][0]}.{fmt}" for kind in check_kinds(kinds)
            for fmt in plots.check_formats(formats)]


def write_figures(folder, stem, series, formats=("png",), dpi=plots.DEFAULT_DPI, kinds=tuple(FIGURE_KINDS)) -> list:
    """Write each figure of ``kinds`` in each of ``formats`` (plots.FIGURE_FORMATS) into
    ``folder`` (a files.RunFolder, or a folder path): <stem>.<format> the leg figure,
    <stem>_pose, <stem>_voltage, <stem>_current the others; PNG at ``dpi`` (vector formats
    ignore it).  Each figure is drawn once for all formats.  Returns the paths written."""
    formats = plots.check_formats(formats)
    dpi = plots.check_dpi(dpi)
    kinds = check_kinds(kinds)
    if isinstance(folder, (str, Path)):
        Path(folder).mkdir(parents=True, exist_ok=True)
        path_of = lambda name: Path(folder) / name
    else:
        path_of = folder.path
    written = []
    for kind in kinds:
        suffix, draw = FIGURE_KINDS[kind]
        fig = draw(series)
        for fmt in formats:
            path = path_of(f"{stem}{suffix}.{fmt}")
            plots.save_figure(fig, path, fmt, dpi)
            written.append(path)
    return written


def write_series(folder, stem, series, formats=tuple(SERIES_WRITERS), figure_formats=("png",),
                 dpi=plots.DEFAULT_DPI, figure_kinds=tuple(FIGURE_KINDS)):
    """Write ``<stem>.<format>`` for each data format of ``formats`` into ``folder`` (a
    files.RunFolder) and, if ``formats`` holds "png" (``FIGURES``), the figures
    (``write_figures`` with ``figure_formats``, ``dpi`` and ``figure_kinds``)."""
    for fmt in formats:
        if fmt == FIGURES:
            write_figures(folder, stem, series, figure_formats, dpi, figure_kinds)
        else:
            SERIES_WRITERS[fmt](folder.path(f"{stem}.{fmt}"), series)


def write_cost_csv(path, rows):
    """CSV with columns experiment, comparison, E_mm: the rows of ``metrics.cost_table``."""
    with atomic_open(path, "w") as f:
        writer = csv.writer(f, lineterminator="\n")
        writer.writerow(("experiment", "comparison", "E_mm"))
        writer.writerows((n, comparison, f"{e:.6f}") for n, comparison, e in rows)


def write_tracking_csv(path, rows):
    """CSV with columns experiment, run, rms_mm, max_mm: the rows of ``runs.tracking_rows``."""
    with atomic_open(path, "w") as f:
        writer = csv.writer(f, lineterminator="\n")
        writer.writerow(("experiment", "run", "rms_error_mm", "max_error_mm"))
        writer.writerows((n, name, f"{rms:.6f}", f"{worst:.6f}") for n, name, rms, worst in rows)
