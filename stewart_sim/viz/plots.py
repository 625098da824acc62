"""Figures of a run (matplotlib's Agg canvas: no display needed), each returned as a
matplotlib Figure (so it shows in a notebook) and written by ``save_figure`` as PNG, PDF or SVG.

For an ``io.series.RunSeries`` (one run: time, simulations, reference, measured series):

- ``leg_figure``: six panels (legs 1-6, 3 rows x 2), each leg's length about its home length
  (mm) against time (s), one line per series (reference dashed, simulations, measured); under
  each leg, when the run has a reference, a panel of each simulation minus the reference (mm).
- ``pose_figure``: the platform's pose x, y, z (mm) and alpha, beta, gamma (deg), per simulation.
- ``voltage_figure``, ``current_figure``: each leg's motor voltage (V) and current (A).

Every simulation has its own colour AND line style AND marker (``simulation_style``), so that
simulations that lie on top of each other (Sim-A and Sim-B follow the same encoder lengths)
stay distinguishable, in print and in grey scale.
"""

from __future__ import annotations

import math
import os
import pickle
import subprocess
import sys
from collections.abc import Callable, Iterable, Mapping, Sequence
from numbers import Real
from pathlib import Path
from typing import Any, Literal, cast

import numpy as np
from matplotlib import rc_context
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from numpy.typing import ArrayLike

from ..core.errors import ArgumentError
from ..io.files import RunFolder, atomic_open
from ..io.series import RunSeries

__all__ = [
    "FIGURE_FORMATS",
    "FigureFormat",
    "FigureKind",
    "DEFAULT_DPI",
    "DPI_RANGE",
    "simulation_style",
    "lines_figure",
    "leg_errors",
    "leg_figure",
    "pose_figure",
    "voltage_figure",
    "current_figure",
    "check_formats",
    "check_dpi",
    "save_figure",
    "save_png",
    "FIGURE_KINDS",
    "DRAW_COST",
    "check_kinds",
    "figure_names",
    "write_figures",
]

FIGURE_FORMATS = ("png", "pdf", "svg")
"""The figure formats: PNG (raster, at ``dpi``), PDF and SVG (vector: dpi is ignored)."""
FigureFormat = Literal["png", "pdf", "svg"]
"""The names of FIGURE_FORMATS."""
FigureKind = Literal["legs", "pose", "voltage", "current"]
"""The names of FIGURE_KINDS."""
Lines = Mapping[str, tuple[ArrayLike, ArrayLike]]
"""Series of a leg figure: {label: (t s (n,), values m (n, 6))}."""
DEFAULT_DPI = 150
"""Dots per inch of a PNG unless told."""
DPI_RANGE = (10, 600)
"""The dpi accepted: at 600 dpi the leg figure is 6000 x 6600 pixels (160 MB in memory)."""

STYLES = {
    "reference": dict(color="black", linestyle="--", linewidth=1.2),
    "measured": dict(
        color="tab:gray",
        linestyle="-",
        linewidth=0.8,
        marker="o",
        markersize=3,
        markevery=(0.0, 0.05),
        fillstyle="none",
    ),
}
"""Styles of the series that are not simulations."""
SIMULATION_COLORS = (
    "tab:blue",
    "tab:orange",
    "tab:green",
    "tab:red",
    "tab:purple",
    "tab:brown",
    "tab:pink",
    "tab:olive",
    "tab:cyan",
    "darkblue",
)
SIMULATION_LINESTYLES = ("-", "-.", ":", (0, (5, 1.5, 1, 1.5, 1, 1.5)), (0, (1, 1)))
SIMULATION_MARKERS = ("o", "^", "s", "D", "v", "P", "X", "*", "<", ">")
"""The simulations' colours, line styles (never the reference's dash) and markers, in turn."""


def simulation_style(k: int) -> dict[str, Any]:
    """The style of the k-th simulation: its own colour, line style and marker.

    The (colour, line style) pairs are distinct for the first 50.  The first is drawn wide and
    light so that a second one on top of it shows; the markers of each are offset along the
    line.

    Parameters
    ----------
    k : int
        The simulation's index, 0-based.

    Returns
    -------
    dict
        Keyword arguments of ``Axes.plot``.
    """
    n_colors, n_styles = len(SIMULATION_COLORS), len(SIMULATION_LINESTYLES)
    style: dict[str, Any] = dict(
        color=SIMULATION_COLORS[k % n_colors],
        linestyle=SIMULATION_LINESTYLES[(k + k // n_colors) % n_styles],
        marker=SIMULATION_MARKERS[k % len(SIMULATION_MARKERS)],
        markersize=4,
        markevery=(0.02 + 0.023 * (k % 4), 0.1),
        linewidth=1.2,
    )
    if k == 0:
        style.update(linewidth=2.4, alpha=0.55, markersize=5)
    return style


def _styles(labels: list[str]) -> dict[str, dict[str, Any]]:
    """The style of each label: STYLES for the reference and the measured series, else the
    simulations' in turn."""
    simulations = [label for label in labels if label not in STYLES]
    return {
        label: STYLES.get(label) or simulation_style(simulations.index(label)) for label in labels
    }


def _figure(figsize: tuple[float, float]) -> Figure:
    """A Figure on an Agg canvas, laid out by ``_finish`` (fixed margins: matplotlib's
    constrained layout took about half of the time of drawing a run's figures)."""
    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    return fig


_MARGINS_IN = {"left": 0.85, "right": 0.15, "top": 0.6, "bottom": 0.55, "legend_row": 0.27}
"""The fixed margins of a run's figures, inches: beside the axes, above them (the title), under
them (the time axis), and per row of the legend under that."""


def _finish(
    fig: Figure, axes: list[Axes], title: str, legend_ax: Axes, hspace: float = 0.15
) -> Figure:
    """Grids, t on the bottom row (the last two axes), one legend for the figure under it, the
    fixed margins (``hspace`` between rows, of the axes' mean height)."""
    for ax in axes:
        ax.grid(True, alpha=0.3)
    for ax in axes[-2:]:
        ax.set_xlabel("$t$ (s)")
    handles, labels = legend_ax.get_legend_handles_labels()
    columns = min(len(labels), 6)
    if handles:
        fig.legend(handles, labels, loc="lower center", ncols=columns, fontsize=9)
    fig.suptitle(title)
    width, height = fig.get_size_inches()
    rows = -(-len(labels) // columns) if handles else 0
    m = _MARGINS_IN
    fig.subplots_adjust(
        left=m["left"] / width,
        right=1 - m["right"] / width,
        top=1 - m["top"] / height,
        bottom=(m["bottom"] + m["legend_row"] * rows + 0.1 * bool(rows)) / height,
        wspace=0.25,
        hspace=hspace,
    )
    return fig


def lines_figure(title: str, home: ArrayLike, lines: Lines, errors: Lines | None = None) -> Figure:
    """The leg figure of some series of leg lengths, each leg's length about its home length.

    Parameters
    ----------
    title : str
        The figure's title.
    home : array_like, shape (6,)
        The home leg lengths, m.
    lines : dict of str to (array_like, array_like)
        {label: (t s (n,), leg lengths m (n, 6))}, drawn in mm about ``home``.
    errors : dict of str to (array_like, array_like), optional
        {label: (t s, error m (n, 6))}: a panel of them under each leg.

    Returns
    -------
    matplotlib.figure.Figure
        12 axes with ``errors`` (for leg i, ``axes[2 * i]`` the lengths and ``axes[2 * i + 1]``
        the errors, in that order in ``fig.axes``), else 6 axes.
    """
    home = np.asarray(home, dtype=float)
    fig = _figure((10, 11) if errors else (10, 8))
    styles = _styles(list(lines) + [label for label in (errors or {}) if label not in lines])
    length_axes: list[Axes] = []
    error_axes: list[Axes] = []
    if errors:
        grid = fig.add_gridspec(6, 2, height_ratios=(3, 1.3) * 3)
        for i in range(6):
            row, col = 2 * (i // 2), i % 2
            ax = fig.add_subplot(grid[row, col], sharex=length_axes[0] if length_axes else None)
            err = fig.add_subplot(grid[row + 1, col], sharex=ax)
            ax.tick_params(labelbottom=False)
            err.tick_params(labelbottom=i >= 4)
            length_axes.append(ax)
            error_axes.append(err)
    else:
        length_axes = list(fig.subplots(3, 2, sharex=True).ravel())
    for i, ax in enumerate(length_axes):
        for label, (t, lengths) in lines.items():
            ax.plot(t, 1e3 * (np.asarray(lengths)[:, i] - home[i]), label=label, **styles[label])
        ax.set_title(f"leg {i + 1}", fontsize=10)
        ax.set_ylabel(f"$l_{i + 1} - l_{{{i + 1},0}}$ (mm)")
    for i, ax in enumerate(error_axes):
        ax.axhline(0.0, color="black", linewidth=0.6)
        for label, (t, error) in (errors or {}).items():
            ax.plot(
                t, 1e3 * np.asarray(error)[:, i], label=f"{label} $-$ reference", **styles[label]
            )
        ax.set_ylabel(f"$l_{i + 1} - l_{{{i + 1},\\mathrm{{ref}}}}$ (mm)", fontsize=9)
    axes = (
        [a for pair in zip(length_axes, error_axes, strict=True) for a in pair]
        if error_axes
        else length_axes
    )
    bottom = error_axes[-2:] if error_axes else length_axes[-2:]
    return _finish(
        fig,
        [a for a in axes if a not in bottom] + bottom,
        title,
        length_axes[0],
        hspace=0.45 if error_axes else 0.3,  # room for the titles of the legs
    )


def _series_lines(series: RunSeries) -> dict[str, tuple[Any, Any]]:
    """The series of a run's leg figure: the reference, the simulations, the measured."""
    lines: dict[str, tuple[Any, Any]] = (
        {"reference": (series.t, series.reference)} if series.reference is not None else {}
    )
    lines.update(
        {name: (series.t, getattr(r, series.lengths)) for name, r in series.results.items()}
    )
    lines.update(series.measured)
    return lines


def leg_errors(series: RunSeries) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Each simulation's leg lengths minus the reference.

    Parameters
    ----------
    series : RunSeries
        The run's series (its ``lengths`` field is compared).

    Returns
    -------
    dict of str to (numpy.ndarray, numpy.ndarray)
        {simulation: (t s (n,), error m (n, 6))}; empty without a reference.
    """
    if series.reference is None:
        return {}
    reference = np.asarray(series.reference)
    return {
        name: (series.t, np.asarray(getattr(r, series.lengths)) - reference)
        for name, r in series.results.items()
    }


def leg_figure(
    series: RunSeries | str, home: ArrayLike | None = None, lines: Lines | None = None
) -> Figure:
    """The leg-length figure of a run.

    For each leg, its length about home (mm) of the reference (dashed), of every simulation
    (the exact model's too when the run has it) and of the measured series, with, when the run
    has a reference, a panel under it of each simulation minus the reference (mm).

    Parameters
    ----------
    series : RunSeries or str
        The run's series; or, in the older form ``leg_figure(title, home, lines)``, the title
        (``lines_figure``, without error panels).
    home : array_like, shape (6,), optional
        The older form only: the home leg lengths, m.
    lines : dict of str to (array_like, array_like), optional
        The older form only: {label: (t, lengths m)}.

    Returns
    -------
    matplotlib.figure.Figure
        12 axes with a reference (lengths then error, leg by leg), else 6.

    Raises
    ------
    ArgumentError
        In the older form, if ``home`` or ``lines`` is missing.
    """
    if isinstance(series, str):
        if home is None or lines is None:
            raise ArgumentError("lines", "leg_figure(title, home, lines) needs home and lines")
        return lines_figure(series, home, lines)
    return lines_figure(
        series.title, series.home, _series_lines(series), leg_errors(series) or None
    )


POSE_LABELS = (
    "$x$ (mm)",
    "$y$ (mm)",
    "$z$ (mm)",
    "$\\alpha$ (deg)",
    "$\\beta$ (deg)",
    "$\\gamma$ (deg)",
)
POSE_SCALES = (1e3, 1e3, 1e3, 180 / math.pi, 180 / math.pi, 180 / math.pi)
"""The pose components' labels and scales from SI (m, rad) to the figure's units (mm, deg)."""


def _six_panels(
    series: RunSeries,
    field: str,
    labels: Sequence[str],
    scales: Sequence[float],
    title: str,
    order: Sequence[tuple[int, int]],
) -> Figure:
    """Six panels (3 rows x 2) of a field (n, 6) of each simulation against t, component i in
    the panel ``order[i]``, scaled by ``scales[i]``."""
    fig = _figure((10, 8))
    axes = fig.subplots(3, 2, sharex=True)
    styles = _styles(list(series.results))
    flat = [axes[row, col] for row, col in order]
    for i, ax in enumerate(flat):
        for name, result in series.results.items():
            ax.plot(
                series.t,
                scales[i] * np.asarray(getattr(result, field))[:, i],
                label=name,
                **styles[name],
            )
        ax.set_ylabel(labels[i])
    return _finish(fig, list(axes.ravel()), f"{series.title}: {title}", flat[0])


def pose_figure(series: RunSeries) -> Figure:
    """The platform's pose of each simulation against t.

    Parameters
    ----------
    series : RunSeries
        The run's series.

    Returns
    -------
    matplotlib.figure.Figure
        x, y, z (mm, left column) and alpha, beta, gamma (deg, right column); ``fig.axes`` in
        the order x, alpha, y, beta, z, gamma.
    """
    order = [(0, 0), (1, 0), (2, 0), (0, 1), (1, 1), (2, 1)]
    return _six_panels(series, "x", POSE_LABELS, POSE_SCALES, "platform pose", order)


_LEG_ORDER = [(i // 2, i % 2) for i in range(6)]
"""The panels of legs 1-6: 3 rows x 2, row by row."""


def voltage_figure(series: RunSeries) -> Figure:
    """Each leg's motor voltage V_i (V) of each simulation against t.

    Parameters
    ----------
    series : RunSeries
        The run's series.

    Returns
    -------
    matplotlib.figure.Figure
        Legs 1-6 in 3 rows x 2.
    """
    return _six_panels(
        series,
        "voltage",
        [f"$V_{i}$ (V)" for i in range(1, 7)],
        (1.0,) * 6,
        "motor voltages",
        _LEG_ORDER,
    )


def current_figure(series: RunSeries) -> Figure:
    """Each leg's motor current I_i (A) of each simulation against t.

    Parameters
    ----------
    series : RunSeries
        The run's series.

    Returns
    -------
    matplotlib.figure.Figure
        Legs 1-6 in 3 rows x 2.
    """
    return _six_panels(
        series,
        "current",
        [f"$I_{i}$ (A)" for i in range(1, 7)],
        (1.0,) * 6,
        "motor currents",
        _LEG_ORDER,
    )


def check_formats(formats: Any, argument: str = "formats") -> tuple[FigureFormat, ...]:
    """Figure formats, checked.

    Parameters
    ----------
    formats : str or iterable of str
        A name or names of FIGURE_FORMATS, any case, with or without a leading ".".
    argument : str, optional
        The argument an error names.

    Returns
    -------
    tuple of str
        The distinct lower-case names, in order.

    Raises
    ------
    ArgumentError
        Naming ``argument``, for no names, or a name that is not a figure format.
    """
    if isinstance(formats, str):
        formats = (formats,)
    try:
        formats = list(formats)
    except TypeError:
        raise ArgumentError(
            argument,
            f"{argument} must be names of figure formats "
            f"({', '.join(FIGURE_FORMATS)}), got {formats!r}",
        ) from None
    if not formats:
        raise ArgumentError(
            argument, f"{argument} must name at least one of {', '.join(FIGURE_FORMATS)}"
        )
    checked = []
    for fmt in formats:
        name = fmt.lower().lstrip(".") if isinstance(fmt, str) else fmt
        if name not in FIGURE_FORMATS:
            raise ArgumentError(
                argument,
                f"{argument}: unknown figure format {fmt!r}; allowed: {', '.join(FIGURE_FORMATS)}",
            )
        checked.append(name)
    return cast(tuple[FigureFormat, ...], tuple(dict.fromkeys(checked)))


def check_dpi(dpi: Any, argument: str = "dpi") -> float:
    """Dots per inch, checked.

    Parameters
    ----------
    dpi : float
        A real number in DPI_RANGE.
    argument : str, optional
        The argument an error names.

    Returns
    -------
    float
        ``dpi``.

    Raises
    ------
    ArgumentError
        Naming ``argument``, for what is not a number in DPI_RANGE (booleans, strings, NaN and
        inf included).
    """
    low, high = DPI_RANGE
    if (
        isinstance(dpi, bool)
        or not isinstance(dpi, Real)
        or not math.isfinite(dpi)
        or not low <= float(dpi) <= high
    ):
        raise ArgumentError(
            argument,
            f"{argument} must be a number of dots per inch in [{low}, {high}], got {dpi!r}",
        )
    return float(dpi)


_METADATA = {"png": None, "pdf": {"CreationDate": None}, "svg": {"Date": None}}
"""No dates in the vector files (and a fixed salt of the SVG's ids), so that the same figure
writes the same bytes."""


def save_figure(
    fig: Figure,
    path: str | os.PathLike[str],
    format: FigureFormat | None = None,
    dpi: float = DEFAULT_DPI,
) -> None:
    """Write the figure to ``path`` atomically, with no dates (the same figure, the same bytes).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    path : str or os.PathLike
        The file.
    format : {"png", "pdf", "svg"}, optional
        The format (any case; default the path's suffix): PNG at ``dpi`` (its pixels are the
        figure's size in inches times dpi), PDF or SVG (dpi ignored).
    dpi : float, optional
        Dots per inch of a PNG, in DPI_RANGE (default DEFAULT_DPI).

    Raises
    ------
    ArgumentError
        For an unknown format (naming "format") or a dpi out of DPI_RANGE.
    """
    fmt = check_formats(format if format is not None else str(path).rsplit(".", 1)[-1], "format")[0]
    dpi = check_dpi(dpi)
    with atomic_open(path, "wb") as f, rc_context({"svg.hashsalt": "stewart-sim"}):
        fig.savefig(f, format=fmt, dpi=dpi if fmt == "png" else 72, metadata=_METADATA[fmt])


def save_png(fig: Figure, path: str | os.PathLike[str], dpi: float = 120) -> None:
    """Write the figure to ``path`` as PNG, atomically (the analyses' figures).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    path : str or os.PathLike
        The file.
    dpi : float, optional
        Dots per inch (default 120; not checked).
    """
    with atomic_open(path, "wb") as f:
        fig.savefig(f, format="png", dpi=dpi)


FIGURE_KINDS: dict[str, tuple[str, Callable[[RunSeries], Figure]]] = {
    "legs": ("", leg_figure),
    "pose": ("_pose", pose_figure),
    "voltage": ("_voltage", voltage_figure),
    "current": ("_current", current_figure),
}
"""The figures of a run: kind -> (suffix of the file's stem, the function of a RunSeries that
draws it).  The leg figure keeps the run's stem (<stem>.png)."""
_ALL_KINDS = cast(tuple[FigureKind, ...], tuple(FIGURE_KINDS))
"""Every figure kind, in order (the default of ``write_figures``)."""


def check_kinds(kinds: Any, argument: str = "kinds") -> tuple[FigureKind, ...]:
    """Figure kinds, checked.

    Parameters
    ----------
    kinds : str or iterable of str
        A name or names of FIGURE_KINDS.
    argument : str, optional
        The argument an error names.

    Returns
    -------
    tuple of str
        The distinct names, in order.

    Raises
    ------
    ArgumentError
        Naming ``argument``, for a name that is not a figure kind.
    """
    if isinstance(kinds, str):
        kinds = (kinds,)
    kinds = tuple(dict.fromkeys(kinds))
    for kind in kinds:
        if kind not in FIGURE_KINDS:
            raise ArgumentError(
                argument, f"{argument}: unknown figure {kind!r}; allowed: {', '.join(FIGURE_KINDS)}"
            )
    return cast(tuple[FigureKind, ...], kinds)


def figure_names(
    stem: str,
    formats: FigureFormat | Iterable[FigureFormat] = ("png",),
    kinds: FigureKind | Iterable[FigureKind] = _ALL_KINDS,
) -> list[str]:
    """The file names ``write_figures`` writes.

    Parameters
    ----------
    stem : str
        The run's stem.
    formats : str or iterable of str, optional
        Names of FIGURE_FORMATS (any case; default "png").
    kinds : str or iterable of str, optional
        Names of FIGURE_KINDS (default all).

    Returns
    -------
    list of str
        ``<stem><suffix>.<format>``, kind by kind.

    Raises
    ------
    ArgumentError
        For an unknown format or kind.
    """
    return [
        f"{stem}{FIGURE_KINDS[kind][0]}.{fmt}"
        for kind in check_kinds(kinds)
        for fmt in check_formats(formats)
    ]


def write_figures(
    folder: RunFolder | str | os.PathLike[str],
    stem: str,
    series: RunSeries,
    formats: FigureFormat | Iterable[FigureFormat] = ("png",),
    dpi: float = DEFAULT_DPI,
    kinds: FigureKind | Iterable[FigureKind] = _ALL_KINDS,
) -> list[Path]:
    """Write the figures of a run; each figure is drawn once for all formats.

    Parameters
    ----------
    folder : RunFolder or str or os.PathLike
        An ``io.files.RunFolder``, or a folder path (made if missing).
    stem : str
        The run's stem: ``<stem>.<format>`` the leg figure, ``<stem>_pose``,
        ``<stem>_voltage``, ``<stem>_current`` the others.
    series : RunSeries
        The run's series.
    formats : str or iterable of str, optional
        Names of FIGURE_FORMATS (any case; default "png").
    dpi : float, optional
        Dots per inch of a PNG (vector formats ignore it), in DPI_RANGE.
    kinds : str or iterable of str, optional
        Names of FIGURE_KINDS (default all).

    Returns
    -------
    list of pathlib.Path
        The paths written.

    Raises
    ------
    ArgumentError
        For an unknown format or kind, or a dpi out of DPI_RANGE.
    """
    checked_formats = check_formats(formats)
    dpi = check_dpi(dpi)
    checked_kinds = check_kinds(kinds)
    path_of: Callable[[str], Path]
    if isinstance(folder, RunFolder):
        path_of = folder.path
    else:
        Path(folder).mkdir(parents=True, exist_ok=True)

        def path_of(name: str) -> Path:
            """The path of ``name`` in the folder."""
            return Path(folder) / name

    written = []
    for kind in checked_kinds:
        suffix, draw = FIGURE_KINDS[kind]
        fig = draw(series)
        for fmt in checked_formats:
            path = path_of(f"{stem}{suffix}.{fmt}")
            save_figure(fig, path, fmt, dpi)
            written.append(path)
    return written


def write_figures_of(
    folder: RunFolder | str | os.PathLike[str],
    runs: Sequence[tuple[str, RunSeries]],
    formats: FigureFormat | Iterable[FigureFormat] = ("png",),
    dpi: float = DEFAULT_DPI,
    workers: int | None = None,
    draw: Callable[..., list[Path]] | None = None,
) -> list[Path]:
    """``write_figures`` of several runs, the figures shared out among worker processes
    (matplotlib holds the GIL, so threads would draw one at a time).

    One run's figures are drawn here; with several runs, ``workers`` processes (default every
    core this process may use) draw them, each a fresh ``python -c`` that imports
    ``stewart_sim`` (not the caller's script, which a multiprocessing worker would run again).
    A worker that cannot start or fails leaves its figures to this process, which draws them
    (and raises what failed).  The files are the same either way.

    Parameters
    ----------
    folder : RunFolder or str or os.PathLike
        An ``io.files.RunFolder``, or a folder path (made if missing).
    runs : sequence of (str, RunSeries)
        Each run's stem and series.
    formats : str or iterable of str, optional
        Names of FIGURE_FORMATS (any case; default "png").
    dpi : float, optional
        Dots per inch of a PNG, in DPI_RANGE.
    workers : int, optional
        Processes that draw (default every usable core; 1 draws here).
    draw : callable, optional
        What draws one run's figures, with ``write_figures``' arguments (default
        ``write_figures``; any other function draws in this process).

    Returns
    -------
    list of pathlib.Path
        The paths written, run by run and kind by kind.

    Raises
    ------
    ArgumentError
        For runs that are not (stem, RunSeries) pairs, an unknown format, a dpi out of
        DPI_RANGE or a workers count below 1.
    """
    runs = list(runs) if isinstance(runs, (list, tuple)) else [None]  # type: ignore[list-item]
    for run in runs:
        if not (
            isinstance(run, tuple)
            and len(run) == 2
            and isinstance(run[0], str)
            and isinstance(run[1], RunSeries)
        ):
            raise ArgumentError(
                "runs", f"runs must be a list of (stem, RunSeries) pairs, got {run!r:.80}"
            )
    checked_formats = check_formats(formats)
    dpi = check_dpi(dpi)
    if workers is None:
        workers = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else 1
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ArgumentError("workers", f"workers must be a whole number >= 1, got {workers!r}")
    draw = write_figures if draw is None else draw
    if len(runs) < 2 or workers < 2 or draw is not write_figures:
        return [p for stem, series in runs for p in draw(folder, stem, series, formats, dpi)]
    if isinstance(folder, RunFolder):
        target = folder.staging
        for stem, _ in runs:  # the run's files, in order
            for name in figure_names(stem, checked_formats):
                folder.path(name)
    else:
        target = Path(folder)
        target.mkdir(parents=True, exist_ok=True)
    jobs = [
        (str(target), stem, series, checked_formats, dpi, kind)
        for stem, series in runs
        for kind in _ALL_KINDS
    ]
    for share in _draw_in_workers(_shares(jobs, min(workers, len(jobs)))):  # undrawn: here
        for job in share:
            write_figures(*job)
    return [target / name for stem, _ in runs for name in figure_names(stem, checked_formats)]


DRAW_COST = {"legs": 2.0, "pose": 1.1, "voltage": 1.0, "current": 0.9}
"""The time each figure kind takes to draw, relative to the voltage figure's, by which
``write_figures_of`` shares the figures out.  As measured, an experiment's leg figure takes
1.6 s, its pose 0.9 s, voltage 0.8 s and current 0.75 s."""


def _shares(jobs: list[tuple], n: int) -> list[list[tuple]]:
    """``jobs`` (their last item the figure kind) in n shares of about equal drawing time: the
    costliest first, each to the share with the least so far."""
    shares: list[list[tuple]] = [[] for _ in range(n)]
    loads = [0.0] * n
    for job in sorted(jobs, key=lambda job: -DRAW_COST[job[-1]]):  # stable: ties keep order
        k = loads.index(min(loads))
        shares[k].append(job)
        loads[k] += DRAW_COST[job[-1]]
    return shares


_DRAW_WORKER = "import sys; from stewart_sim.viz import plots; plots._draw_jobs(sys.stdin.buffer)"
"""A drawing worker of ``write_figures_of``: it reads its pickled jobs from standard input."""


def _draw_jobs(stream: Any) -> None:
    """Draw the pickled list of ``write_figures`` argument tuples read from ``stream``."""
    for job in pickle.load(stream):
        write_figures(*job)


def _draw_in_workers(shares: list[list[tuple]]) -> list[list[tuple]]:
    """Each share of jobs drawn by a worker process of its own, at once; the shares whose worker
    could not start or failed.  Workers still running when this is interrupted are stopped."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in sys.path if p)}
    started: list[tuple[subprocess.Popen, list[tuple]]] = []
    undrawn: list[list[tuple]] = []
    try:
        for share in shares:
            try:
                worker = subprocess.Popen(
                    [sys.executable, "-c", _DRAW_WORKER],
                    stdin=subprocess.PIPE,
                    stdout=subprocess.DEVNULL,
                    stderr=subprocess.DEVNULL,
                    env=env,
                )
            except OSError:
                undrawn.append(share)
                continue
            started.append((worker, share))
        for worker, share in started:  # every worker started first: their imports overlap
            assert worker.stdin is not None
            try:
                with worker.stdin:
                    worker.stdin.write(pickle.dumps(share))
            except OSError:  # it died before reading: its share is drawn here
                pass
        for worker, share in started:
            if worker.wait() != 0:
                undrawn.append(share)
    finally:
        for worker, _ in started:
            if worker.poll() is None:
                worker.kill()
                worker.wait()
    return undrawn
