"""Writing a run's series: one registry of data formats (CSV, NPZ) over the same fields, and
the cost and tracking tables (CSV).

The fields of a run: ``t`` (s), ``reference`` leg lengths (m, for a tracking run), and per
simulation every array of its SimulationResult (``machine.fields.SERIES_FIELDS``).  The NPZ
holds them in SI units under ``t``, ``reference`` and ``<simulation>/<field>``, plus the run's
metadata (``RunSeries.metadata``: e.g. ``dt``, ``home``, and ``params``, the JSON of every
Params field of the run, ``params_metadata``, from which ``readers.read_params`` rebuilds the
Params); the CSV holds the same fields, one column per component, with the unit in each header.
Adding a data format means a function ``write_<format>(path, series)`` and an entry in
``SERIES_WRITERS`` (and a reader in ``readers`` if it is read back); the figures of a run are
``viz.plots``'.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import os
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..machine.fields import (
    OPTIONAL_SERIES_FIELDS,
    REFERENCE,
    SERIES_FIELDS,
    TIME_COLUMN,
    SeriesField,
)
from .files import RunFolder, atomic_open

__all__ = [
    "RunSeries",
    "csv_columns",
    "write_csv",
    "write_npz",
    "params_metadata",
    "SERIES_WRITERS",
    "write_series",
    "write_cost_csv",
    "write_tracking_csv",
]


@dataclass
class RunSeries:
    """One run's series, as every writer (and every figure of a run) takes them.

    Parameters
    ----------
    t : numpy.ndarray, shape (n,)
        The record times, s.
    results : dict of str to SimulationResult
        Simulation name -> its result.
    reference : numpy.ndarray, shape (n, 6), or None
        The reference leg lengths, m (a tracking run), or None.
    title : str
        The figures' title.
    home : numpy.ndarray, shape (6,)
        The home leg lengths, m.
    lengths : str, optional
        The leg lengths a figure shows (a SimulationResult field; default
        "leg_lengths_integrated").
    measured : dict, optional
        Label -> (t (m,) s, lengths (m, 6) m): measured lengths, for the figures only.
    metadata : dict, optional
        Scalars or arrays stored in the NPZ beside the series.
    """

    t: np.ndarray  # (n,) s
    results: dict[str, Any]  # simulation name -> SimulationResult
    reference: np.ndarray | None  # (n, 6) m, or None
    title: str  # for figures
    home: np.ndarray  # (6,) home leg lengths, m
    lengths: str = "leg_lengths_integrated"  # the leg lengths a figure shows
    measured: dict[str, Any] = field(
        default_factory=dict
    )  # label -> (t (m,), lengths (m, 6) m), figures only
    metadata: dict[str, Any] = field(
        default_factory=dict
    )  # scalars or arrays stored in the NPZ beside the series

    def arrays(self) -> dict[str, np.ndarray]:
        """The series as arrays in SI units, as the NPZ holds them.

        Returns
        -------
        dict of str to numpy.ndarray
            {key: array}: ``t``, ``reference`` (where there is one), ``<simulation>/<field>``
            for every field of ``SERIES_FIELDS`` (and of ``OPTIONAL_SERIES_FIELDS`` it has).
        """
        arrays = {"t": np.asarray(self.t)}
        if self.reference is not None:
            arrays["reference"] = np.asarray(self.reference)
        for name, result in self.results.items():
            for key in _fields_of(result):
                arrays[f"{name}/{key}"] = np.asarray(getattr(result, key))
        return arrays


def _fields_of(result: Any) -> dict[str, SeriesField]:
    """The series fields of one simulation: every one of SERIES_FIELDS, then those of
    OPTIONAL_SERIES_FIELDS that ``result`` has (not None)."""
    optional = {
        k: v for k, v in OPTIONAL_SERIES_FIELDS.items() if getattr(result, k, None) is not None
    }
    return {**SERIES_FIELDS, **optional}


def csv_columns(series: RunSeries) -> dict[str, np.ndarray]:
    """The series' fields as the CSV's columns.

    Parameters
    ----------
    series : RunSeries
        The run's series.

    Returns
    -------
    dict of str to numpy.ndarray, shape (n,)
        {column header: values} in the CSV's units: t_s, the reference, then
        ``<simulation>_<column>`` for every field of ``SERIES_FIELDS`` (and of
        ``OPTIONAL_SERIES_FIELDS`` it has).
    """
    columns = {TIME_COLUMN: np.asarray(series.t)}
    if series.reference is not None:
        columns.update(
            zip(REFERENCE.columns, REFERENCE.scale * np.asarray(series.reference).T, strict=True)
        )
    for name, result in series.results.items():
        for key, spec in _fields_of(result).items():
            values = spec.scale * np.asarray(getattr(result, key)).T
            columns.update(
                (f"{name}_{suffix}", v) for suffix, v in zip(spec.columns, values, strict=True)
            )
    return columns


def write_csv(path: str | os.PathLike[str], series: RunSeries) -> None:
    """Write the CSV of ``csv_columns``, atomically: a header row, then one row per record.

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    series : RunSeries
        The run's series.
    """
    columns = csv_columns(series)
    with atomic_open(path, "w") as f:
        np.savetxt(
            f,
            np.column_stack(list(columns.values())),
            delimiter=",",
            fmt="%.10g",
            header=",".join(columns),
            comments="",
        )


def params_metadata(params: Any) -> dict[str, str]:
    """The run's geometry and parameters as NPZ metadata, about 2 kB.

    Parameters
    ----------
    params : Params
        The parameters.

    Returns
    -------
    dict of str to str
        ``{"params": JSON text of {field: value}}`` of every Params field (SI; arrays as nested
        lists), read back without pickle (a 0-d unicode array;
        ``Params(**json.loads(str(npz["params"])))``, exact: floats by repr).
    """
    values = {
        f.name: np.asarray(getattr(params, f.name)).tolist() for f in dataclasses.fields(params)
    }
    return {"params": json.dumps(values)}


def write_npz(path: str | os.PathLike[str], series: RunSeries) -> None:
    """Write the NPZ of ``RunSeries.arrays`` (SI units) plus the metadata, atomically.

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    series : RunSeries
        The run's series.  Each metadata entry is under its own key (the keys without "/": the
        run's ``dt``, ``home`` leg lengths, ``experiment``, ``omega``, and ``params``, the JSON
        of the run's Params, ``params_metadata``).
    """
    arrays: dict[str, Any] = series.arrays()
    arrays.update({k: np.asarray(v) for k, v in series.metadata.items()})
    with atomic_open(path, "wb") as f:
        np.savez(f, **arrays)


SERIES_WRITERS: dict[str, Callable[[str | os.PathLike[str], RunSeries], None]] = {
    "csv": write_csv,
    "npz": write_npz,
}
"""The data formats of a run's series, by file suffix."""


def write_series(
    folder: RunFolder,
    stem: str,
    series: RunSeries,
    formats: Iterable[str] = tuple(SERIES_WRITERS),
) -> None:
    """Write ``<stem>.<format>`` for each data format of ``formats`` into ``folder``.

    Parameters
    ----------
    folder : RunFolder
        The run's folder (committed by the caller).
    stem : str
        The files' name without the suffix.
    series : RunSeries
        The run's series.
    formats : iterable of str, optional
        Keys of ``SERIES_WRITERS`` (default all: "csv", "npz").

    Raises
    ------
    KeyError
        For a format that is not in ``SERIES_WRITERS``.
    """
    for fmt in formats:
        SERIES_WRITERS[fmt](folder.path(f"{stem}.{fmt}"), series)


def write_cost_csv(path: str | os.PathLike[str], rows: list[tuple[int, str, float]]) -> None:
    """Write a CSV with columns experiment, comparison, E_mm, atomically.

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    rows : list of (int, str, float)
        The rows of ``analysis.metrics.cost_table`` (E in mm).
    """
    with atomic_open(path, "w") as f:
        writer = csv.writer(f, lineterminator="\n")
        writer.writerow(("experiment", "comparison", "E_mm"))
        writer.writerows((n, comparison, f"{e:.6f}") for n, comparison, e in rows)


def write_tracking_csv(
    path: str | os.PathLike[str], rows: list[tuple[int, str, float, float]]
) -> None:
    """Write a CSV with columns experiment, run, rms_error_mm, max_error_mm, atomically.

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    rows : list of (int, str, float, float)
        The rows of ``analysis.metrics.tracking_rows`` (mm).
    """
    with atomic_open(path, "w") as f:
        writer = csv.writer(f, lineterminator="\n")
        writer.writerow(("experiment", "run", "rms_error_mm", "max_error_mm"))
        writer.writerows((n, name, f"{rms:.6f}", f"{worst:.6f}") for n, name, rms, worst in rows)
