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
from numbers import Real
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib import rc_context
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..core.errors import ArgumentError
from ..io.files import RunFolder, atomic_open
from ..io.series import RunSeries

__all__ = [
    "FIGURE_FORMATS",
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
    "check_kinds",
    "figure_names",
    "write_figures",
]

FIGURE_FORMATS = ("png", "pdf", "svg")
"""The figure formats: PNG (raster, at ``dpi``), PDF and SVG (vector: dpi is ignored)."""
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


def simulation_style(k) -> dict:
    """The style of the k-th simulation (0-based): its own colour, line style and marker; the
    (colour, line style) pairs are distinct for the first 50.  The first is drawn wide and light
    so that a second one on top of it shows; the markers of each are offset along the line."""
    n_colors, n_styles = len(SIMULATION_COLORS), len(SIMULATION_LINESTYLES)
    style = dict(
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


def _styles(labels):
    simulations = [label for label in labels if label not in STYLES]
    return {
        label: STYLES.get(label) or simulation_style(simulations.index(label)) for label in labels
    }


def _figure(figsize):
    fig = Figure(figsize=figsize, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _finish(fig, axes, title, legend_ax):
    """Grids, t on the bottom row (the last two axes), one legend for the figure under it."""
    for ax in axes:
        ax.grid(True, alpha=0.3)
    for ax in axes[-2:]:
        ax.set_xlabel("$t$ (s)")
    handles, labels = legend_ax.get_legend_handles_labels()
    if handles:
        fig.legend(
            handles, labels, loc="outside lower center", ncols=min(len(labels), 6), fontsize=9
        )
    fig.suptitle(title)
    return fig


def lines_figure(title, home, lines, errors=None):
    """The leg figure of ``lines`` {label: (t s (n,), leg lengths m (n, 6))} about ``home`` (6,) m;
    with ``errors`` {label: (t s, error m (n, 6))}, a panel of them under each leg (12 axes:
    for leg i, ``axes[2 * i]`` the lengths and ``axes[2 * i + 1]`` the errors, in that order in
    ``fig.axes``), else 6 axes."""
    home = np.asarray(home, dtype=float)
    fig = _figure((10, 11) if errors else (10, 8))
    styles = _styles(list(lines) + [label for label in (errors or {}) if label not in lines])
    if errors:
        grid = fig.add_gridspec(6, 2, height_ratios=(3, 1.3) * 3)
        length_axes, error_axes = [], []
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
        error_axes = []
    for i, ax in enumerate(length_axes):
        for label, (t, lengths) in lines.items():
            ax.plot(t, 1e3 * (np.asarray(lengths)[:, i] - home[i]), label=label, **styles[label])
        ax.set_title(f"leg {i + 1}", fontsize=10)
        ax.set_ylabel(f"$l_{i + 1} - l_{{{i + 1},0}}$ (mm)")
    for i, ax in enumerate(error_axes):
        ax.axhline(0.0, color="black", linewidth=0.6)
        for label, (t, error) in errors.items():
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
    return _finish(fig, [a for a in axes if a not in bottom] + bottom, title, length_axes[0])


def _series_lines(series):
    lines = {"reference": (series.t, series.reference)} if series.reference is not None else {}
    lines.update(
        {name: (series.t, getattr(r, series.lengths)) for name, r in series.results.items()}
    )
    lines.update(series.measured)
    return lines


def leg_errors(series) -> dict:
    """{simulation: (t s, its leg lengths minus the reference, m (n, 6))}; empty without a reference."""
    if series.reference is None:
        return {}
    reference = np.asarray(series.reference)
    return {
        name: (series.t, np.asarray(getattr(r, series.lengths)) - reference)
        for name, r in series.results.items()
    }


def leg_figure(series, home=None, lines=None):
    """The leg-length figure of a ``writers.Series``: for each leg, its length about home (mm)
    of the reference (dashed), of every simulation (the exact model's too when the run has it)
    and of the measured series, with, when the run has a reference, a panel under it of each
    simulation minus the reference (mm).  12 axes with a reference (lengths then error, leg by
    leg), else 6.  ``leg_figure(title, home, lines)`` (lines {label: (t, lengths m)}) is the
    older form, without error panels (``lines_figure``)."""
    if isinstance(series, str):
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


def _six_panels(series, field, labels, scales, title, order):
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


def pose_figure(series):
    """The platform's pose of each simulation against t: x, y, z (mm, left column) and alpha,
    beta, gamma (deg, right column); ``fig.axes`` in the order x, alpha, y, beta, z, gamma."""
    order = [(0, 0), (1, 0), (2, 0), (0, 1), (1, 1), (2, 1)]
    return _six_panels(series, "x", POSE_LABELS, POSE_SCALES, "platform pose", order)


_LEG_ORDER = [(i // 2, i % 2) for i in range(6)]


def voltage_figure(series):
    """Each leg's motor voltage $V_i$ (V) of each simulation against t (legs 1-6, 3 rows x 2)."""
    return _six_panels(
        series,
        "voltage",
        [f"$V_{i}$ (V)" for i in range(1, 7)],
        (1.0,) * 6,
        "motor voltages",
        _LEG_ORDER,
    )


def current_figure(series):
    """Each leg's motor current $I_i$ (A) of each simulation against t (legs 1-6, 3 rows x 2)."""
    return _six_panels(
        series,
        "current",
        [f"$I_{i}$ (A)" for i in range(1, 7)],
        (1.0,) * 6,
        "motor currents",
        _LEG_ORDER,
    )


def check_formats(formats, argument="formats") -> tuple:
    """``formats`` (a name or names of FIGURE_FORMATS, any case) as a tuple of distinct lower-case
    names; ArgumentError naming ``argument`` otherwise."""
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
    return tuple(dict.fromkeys(checked))


def check_dpi(dpi, argument="dpi") -> float:
    """``dpi`` as a float in DPI_RANGE; ArgumentError naming ``argument`` otherwise (booleans,
    strings, NaN and inf included)."""
    low, high = DPI_RANGE
    if (
        isinstance(dpi, bool)
        or not isinstance(dpi, Real)
        or not math.isfinite(dpi)
        or not low <= dpi <= high
    ):
        raise ArgumentError(
            argument,
            f"{argument} must be a number of dots per inch in [{low}, {high}], got {dpi!r}",
        )
    return float(dpi)


_METADATA = {"png": None, "pdf": {"CreationDate": None}, "svg": {"Date": None}}
"""No dates in the vector files (and a fixed salt of the SVG's ids), so that the same figure
writes the same bytes."""


def save_figure(fig, path, format=None, dpi=DEFAULT_DPI):
    """Write the figure to ``path`` atomically as ``format`` (default the path's suffix): PNG at
    ``dpi`` (its pixels are the figure's size in inches times dpi), PDF or SVG (dpi ignored)."""
    fmt = check_formats(format if format is not None else str(path).rsplit(".", 1)[-1], "format")[0]
    dpi = check_dpi(dpi)
    with atomic_open(path, "wb") as f, rc_context({"svg.hashsalt": "stewart-sim"}):
        fig.savefig(f, format=fmt, dpi=dpi if fmt == "png" else 72, metadata=_METADATA[fmt])


def save_png(fig, path, dpi=120):
    """Write the figure to ``path`` as PNG, atomically (the analyses' figures)."""
    with atomic_open(path, "wb") as f:
        fig.savefig(f, format="png", dpi=dpi)


FIGURE_KINDS = {
    "legs": ("", leg_figure),
    "pose": ("_pose", pose_figure),
    "voltage": ("_voltage", voltage_figure),
    "current": ("_current", current_figure),
}
"""The figures of a run: kind -> (suffix of the file's stem, the function of a RunSeries that
draws it).  The leg figure keeps the run's stem (<stem>.png)."""


def check_kinds(kinds: Any, argument: str = "kinds") -> tuple[str, ...]:
    """``kinds`` (names of FIGURE_KINDS) as a tuple; ArgumentError naming ``argument`` otherwise."""
    if isinstance(kinds, str):
        kinds = (kinds,)
    kinds = tuple(dict.fromkeys(kinds))
    for kind in kinds:
        if kind not in FIGURE_KINDS:
            raise ArgumentError(
                argument, f"{argument}: unknown figure {kind!r}; allowed: {', '.join(FIGURE_KINDS)}"
            )
    return kinds


def figure_names(stem: str, formats: Any = ("png",), kinds: Any = tuple(FIGURE_KINDS)) -> list[str]:
    """The file names ``write_figures`` writes: <stem><suffix>.<format>, kind by kind."""
    return [
        f"{stem}{FIGURE_KINDS[kind][0]}.{fmt}"
        for kind in check_kinds(kinds)
        for fmt in check_formats(formats)
    ]


def write_figures(
    folder: RunFolder | str | os.PathLike[str],
    stem: str,
    series: RunSeries,
    formats: Any = ("png",),
    dpi: float = DEFAULT_DPI,
    kinds: Any = tuple(FIGURE_KINDS),
) -> list[Path]:
    """Write each figure of ``kinds`` in each of ``formats`` (FIGURE_FORMATS) into ``folder``
    (an io.files.RunFolder, or a folder path): <stem>.<format> the leg figure, <stem>_pose,
    <stem>_voltage, <stem>_current the others; PNG at ``dpi`` (vector formats ignore it).  Each
    figure is drawn once for all formats.  Returns the paths written."""
    formats = check_formats(formats)
    dpi = check_dpi(dpi)
    kinds = check_kinds(kinds)
    if isinstance(folder, RunFolder):
        path_of = folder.path
    else:
        Path(folder).mkdir(parents=True, exist_ok=True)

        def path_of(name: str) -> Path:
            return Path(folder) / name

    written = []
    for kind in kinds:
        suffix, draw = FIGURE_KINDS[kind]
        fig = draw(series)
        for fmt in formats:
            path = path_of(f"{stem}{suffix}.{fmt}")
            save_figure(fig, path, fmt, dpi)
            written.append(path)
    return written
