"""The figures of the analyses' results, each returned as a matplotlib Figure (Agg canvas, no
display needed), and ``figure_of(result)``, which finds the one of a result by its type
(``FIGURES``; a new analysis adds its entry).  SI results are drawn in mm and degrees."""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from typing import Any, Literal

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..analysis.identification import Identification
from ..analysis.linearization import FrequencyResponse, LinearizationResults
from ..analysis.metrics import METRICS
from ..analysis.poses import PosesFromLengths
from ..analysis.sizing import SizingReport
from ..analysis.workspace import (
    COORDINATES,
    ConditioningMap,
    ConstantOrientationWorkspace,
    OrientationWorkspace,
)
from ..model.model import Model
from .plots import lines_figure

__all__ = [
    "bode_figure",
    "linearization_figure",
    "sizing_figure",
    "constant_orientation_figure",
    "orientation_figure",
    "conditioning_figure",
    "identification_figure",
    "poses_figure",
    "sweep_figure",
    "FIGURES",
    "figure_of",
]


def _figure(
    figsize: tuple[float, float],
    layout: Literal["constrained", "compressed", "tight"] | None = "constrained",
) -> Figure:
    """A Figure on an Agg canvas (no display needed)."""
    fig = Figure(figsize=figsize, layout=layout)
    FigureCanvasAgg(fig)
    return fig


def _unit_of(name: str) -> str:
    """The unit of a name with its unit as suffix ("l1_m" -> "m"; "1" without one)."""
    return name.split("_", 1)[1] if "_" in name else "1"


def bode_figure(response: FrequencyResponse, title: str = "frequency response") -> Figure:
    """Bode plots of a frequency response: magnitude (dB) and phase (deg) against Hz.

    Parameters
    ----------
    response : FrequencyResponse
        The response.
    title : str, optional
        The figure's title.

    Returns
    -------
    matplotlib.figure.Figure
        Two axes (magnitude, phase) on a log frequency axis, of ``response.pairs()``: the
        diagonal, and the largest off-diagonal pair dashed.
    """
    fig = _figure((9, 7))
    magnitude_ax, phase_ax = fig.subplots(2, 1, sharex=True)
    magnitude, phase = response.magnitude_db, response.phase_deg
    for o, i in response.pairs():
        label = f"{response.output_names[o]} / {response.input_names[i]}"
        style: dict[str, Any] = (
            dict(linewidth=1.2) if o == i else dict(linewidth=1.6, linestyle="--", color="black")
        )
        magnitude_ax.semilogx(response.frequencies_hz, magnitude[:, o, i], label=label, **style)
        phase_ax.semilogx(response.frequencies_hz, phase[:, o, i], **style)
    units = _unit_of(response.output_names[0]) + "/" + _unit_of(response.input_names[0])
    magnitude_ax.set_ylabel(f"magnitude (dB of {units})")
    phase_ax.set_ylabel("phase (deg)")
    phase_ax.set_xlabel("frequency (Hz)")
    for ax in (magnitude_ax, phase_ax):
        ax.grid(True, which="both", alpha=0.3)
    magnitude_ax.legend(fontsize=8, loc="best")
    fig.suptitle(title)
    return fig


def linearization_figure(results: LinearizationResults) -> Figure | None:
    """The Bode plots of a linearization (``bode_figure``).

    Parameters
    ----------
    results : LinearizationResults
        The linearization.

    Returns
    -------
    matplotlib.figure.Figure or None
        None without a frequency response (python-control not installed).
    """
    if results.response is None:
        return None
    title = ", ".join(str(v) for v in results.system.description.values())
    return bode_figure(
        results.response, f"frequency response: {title}" if title else "frequency response"
    )


def sizing_figure(report: SizingReport) -> Figure:
    """The figure of an actuator sizing.

    Parameters
    ----------
    report : SizingReport
        The report.

    Returns
    -------
    matplotlib.figure.Figure
        Per-leg force, voltage (with the limit), current and motor speed against time, and bars
        of their peak and RMS per leg.
    """
    r = report.result
    fig = _figure((13, 11))
    axes = fig.subplots(4, 2, width_ratios=(2.2, 1))
    panels = (
        ("force", "force (N)", r.force),
        ("voltage", "voltage (V)", r.voltage),
        ("current", "current (A)", r.current),
        ("speed", "motor speed (rad/s)", r.motor_speed),
    )
    legs = np.arange(1, 7)
    for (name, label, values), (ax, bar) in zip(panels, axes, strict=True):
        for i in range(6):
            ax.plot(r.t, values[:, i], linewidth=1.0, label=f"leg {i + 1}")
        if name == "voltage" and math.isfinite(report.voltage_limit):
            for sign in (1, -1):
                ax.axhline(
                    sign * report.voltage_limit, color="black", linestyle="--", linewidth=1.0
                )
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        bar.bar(legs - 0.2, report.peak[name], width=0.4, label="peak |.|")
        bar.bar(legs + 0.2, report.rms[name], width=0.4, label="RMS")
        bar.set_xticks(legs)
        bar.set_ylabel(label)
        bar.grid(True, axis="y", alpha=0.3)
    axes[0, 0].legend(fontsize=8, ncol=3, loc="best")
    axes[0, 1].legend(fontsize=8, loc="best")
    axes[-1, 0].set_xlabel("t (s)")
    axes[-1, 1].set_xlabel("leg")
    fig.suptitle(f"actuator sizing ({r.machine.model!r}, electrical {r.electrical!r})")
    return fig


def _slices_figure(
    title: str, axes: tuple[np.ndarray, ...], labels: tuple[str, ...], mask: np.ndarray
) -> Figure:
    """Three slices of ``mask`` (n0, n1, n2) through the cell nearest the centroid of its true
    cells, on the grid ``axes`` (in the figure's units), and a 3-D view of its boundary cells."""
    fig = _figure((11, 9))
    ax = fig.subplots(2, 2).ravel()
    centre = [
        int(round(np.mean(np.nonzero(mask)[k]))) if mask.any() else len(axes[k]) // 2
        for k in range(3)
    ]
    for panel, (u, v) in zip(ax[:3], ((0, 1), (0, 2), (1, 2)), strict=True):
        w = 3 - u - v
        section = np.take(mask, centre[w], axis=w)
        panel.pcolormesh(
            axes[u],
            axes[v],
            section.T.astype(float),
            cmap="Blues",
            vmin=0,
            vmax=1.3,
            shading="nearest",
        )
        panel.set_xlabel(labels[u])
        panel.set_ylabel(labels[v])
        panel.set_title(f"{labels[w].split(' ')[0]} = {axes[w][centre[w]]:.4g}", fontsize=10)
        panel.set_aspect("equal", adjustable="box")
    fig.delaxes(ax[3])
    view = fig.add_subplot(2, 2, 4, projection="3d")
    interior = mask.copy()
    for k in range(3):
        for step in (1, -1):
            interior &= np.roll(mask, step, axis=k)
    bi, bj, bk = np.nonzero(mask & ~interior)
    keep = slice(None, None, max(1, len(bi) // 4000))
    view.scatter(
        axes[0][bi[keep]],
        axes[1][bj[keep]],
        axes[2][bk[keep]],
        s=1,
        c=axes[2][bk[keep]],
        cmap="viridis",
    )
    view.set_xlabel(labels[0])
    view.set_ylabel(labels[1])
    view.set_zlabel(labels[2])
    view.set_title("boundary", fontsize=10)
    fig.suptitle(title)
    return fig


def constant_orientation_figure(ws: ConstantOrientationWorkspace) -> Figure:
    """The figure of a constant-orientation workspace.

    Parameters
    ----------
    ws : ConstantOrientationWorkspace
        The workspace.

    Returns
    -------
    matplotlib.figure.Figure
        xy, xz and yz slices through the centre of the reachable points, and a 3-D view of its
        boundary (mm).
    """
    title = (
        "constant-orientation workspace at (alpha, beta, gamma) = ("
        + ", ".join(f"{math.degrees(a):.3g}" for a in ws.orientation)
        + f") deg: {ws.volume:.5g} m^3"
    )
    return _slices_figure(
        title, (ws.x * 1e3, ws.y * 1e3, ws.z * 1e3), ("x (mm)", "y (mm)", "z (mm)"), ws.reachable
    )


def orientation_figure(ws: OrientationWorkspace) -> Figure:
    """The figure of an orientation workspace.

    Parameters
    ----------
    ws : OrientationWorkspace
        The workspace.

    Returns
    -------
    matplotlib.figure.Figure
        alpha-beta, alpha-gamma and beta-gamma slices through the centre of the reachable
        orientations, and a 3-D view of the boundary (deg).
    """
    title = (
        "orientation workspace at P = ("
        + ", ".join(f"{1e3 * v:.4g}" for v in ws.position)
        + f") mm: {ws.volume:.4g} rad^3"
    )
    return _slices_figure(
        title,
        tuple(np.degrees(a) for a in (ws.alpha, ws.beta, ws.gamma)),
        ("alpha (deg)", "beta (deg)", "gamma (deg)"),
        ws.reachable,
    )


def conditioning_figure(cm: ConditioningMap) -> Figure:
    """The figure of a conditioning map.

    Parameters
    ----------
    cm : ConditioningMap
        The map.

    Returns
    -------
    matplotlib.figure.Figure
        Filled contours of the condition number with the reach boundary in red (mm or deg).
    """
    scale = [1e3 if k < 3 else 180 / math.pi for k in cm.axes]
    labels = [f"{COORDINATES[k]} ({'mm' if k < 3 else 'deg'})" for k in cm.axes]
    fig = _figure((7, 6))
    ax = fig.subplots()
    u, v = cm.u * scale[0], cm.v * scale[1]
    shown = np.where(np.isfinite(cm.condition), cm.condition, np.nan)
    if np.isfinite(shown).any():
        filled = ax.contourf(u, v, np.ma.masked_invalid(shown).T, levels=20, cmap="viridis")
        fig.colorbar(filled, ax=ax, label="scaled condition number of J")
    if cm.reachable.any() and not cm.reachable.all():
        ax.contour(u, v, cm.reachable.T.astype(float), levels=[0.5], colors="red", linewidths=1.5)
    ax.set_xlabel(labels[0])
    ax.set_ylabel(labels[1])
    ax.set_title(
        f"conditioning, {cm.plane} plane through {np.array2string(cm.center, precision=4)}"
        "\n(red: reach boundary)",
        fontsize=10,
    )
    return fig


def identification_figure(ident: Identification) -> Figure:
    """The figure of an identification.

    Parameters
    ----------
    ident : Identification
        The result of ``identify``.

    Returns
    -------
    matplotlib.figure.Figure
        Six panels (``plots.lines_figure``): the measured, fitted and initial encoder lengths
        about home.
    """
    home_lengths = Model(params=ident.params).leg_lengths(ident.params.home_pose)
    return lines_figure(
        f"identification of {', '.join(ident.names)}: encoder RMS {1e6 * ident.initial_rms_m:.3g} "
        "um "
        f"-> {1e6 * ident.residual_rms_m:.3g} um",
        home_lengths,
        {
            "measured": (ident.t, ident.measured),
            "fitted": (ident.t, ident.fitted_lengths),
            "initial": (ident.t, ident.initial_lengths),
        },
    )


def poses_figure(result: PosesFromLengths, title: str = "poses by forward kinematics") -> Figure:
    """The figure of poses from leg lengths.

    Parameters
    ----------
    result : PosesFromLengths
        The poses.
    title : str, optional
        The figure's title.

    Returns
    -------
    matplotlib.figure.Figure
        The poses against time: x, y, z (mm) above, alpha, beta, gamma (deg) below.
    """
    fig = _figure((9, 5.5), layout=None)
    top, bottom = fig.subplots(2, 1, sharex=True)
    for k, name in enumerate(("x", "y", "z")):
        top.plot(result.t, 1e3 * result.poses[:, k], label=name)
    for k, name in enumerate(("alpha", "beta", "gamma")):
        bottom.plot(result.t, np.degrees(result.poses[:, 3 + k]), label=name)
    top.set_ylabel("position (mm)")
    bottom.set_ylabel("angle (deg)")
    bottom.set_xlabel("t (s)")
    for ax in (top, bottom):
        ax.legend(loc="upper right")
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    return fig


SWEEP_PLOTTED = ("E_mm", "rms_error_mm", "peak_voltage_V", "peak_current_A", "peak_thrust_N")
"""The metrics a sweep's figure shows (those that any run has)."""


def _label(value: Any) -> str:
    """A swept value as a tick or legend label."""
    if value is None:
        return ""
    if type(value) is bool:
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (int, str)):
        return str(value)
    return json.dumps(value, default=str)


def _plotted(rows: list[dict[str, Any]]) -> list[str]:
    """The metrics of SWEEP_PLOTTED that some row has."""
    return [k for k in SWEEP_PLOTTED if any(row[k] is not None for row in rows)]


def sweep_figure(plan: Any, rows: list[dict[str, Any]]) -> Figure:
    """The figure of a sweep.

    Parameters
    ----------
    plan : app.sweep.plan.SweepPlan
        The sweep's plan: its ``path``, ``kind``, ``names``, ``product`` and ``random``.
    rows : list of dict
        Its rows by run index: ``status`` and the metrics (None where missing) by name, and the
        swept values.

    Returns
    -------
    matplotlib.figure.Figure
        Monte Carlo: a histogram per metric; product: each metric against each swept value
        (each run a point, the mean over the other names a line); a note where no run
        completed.
    """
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
        for ax, key in zip(axes, metrics, strict=False):
            values = [row[key] for row in rows if row[key] is not None]
            ax.hist(
                values,
                bins=max(5, min(50, int(math.sqrt(len(values))) + 1)),
                color="tab:blue",
                alpha=0.8,
            )
            ax.set_xlabel(
                f"{key.removesuffix('_' + units[key]) if units[key] else key} ({units[key]})"
            )
            ax.set_ylabel("runs")
        for ax in axes[len(metrics) :]:
            ax.set_visible(False)
    else:
        names = plan.names
        fig = Figure(figsize=(4 * len(names), 2.6 * len(metrics)), layout="constrained")
        FigureCanvasAgg(fig)
        axes = np.array(fig.subplots(len(metrics), len(names), squeeze=False))
        for j, name in enumerate(names):
            levels = plan.product[name]
            numeric = all(type(v) in (int, float) for v in levels)
            keys = [_label(x) for x in levels]

            def position(v: Any, numeric: bool = numeric, keys: list[str] = keys) -> Any:
                """Where a swept value goes on the x axis: itself, or its level's index."""
                return v if numeric else keys.index(_label(v))

            for i, key in enumerate(metrics):
                ax = axes[i, j]
                others = [k for k in names if k != name]
                groups: dict[str, list[tuple[Any, Any]]] = {}
                for row in rows:
                    if row[key] is not None:
                        label = ", ".join(f"{k.split('.')[-1]} = {_label(row[k])}" for k in others)
                        groups.setdefault(label, []).append((position(row[name]), row[key]))
                if 0 < len(groups) <= 8:  # a line per combination of the other values
                    for label, points in groups.items():
                        ax.plot(
                            *zip(*sorted(points), strict=True),
                            "o-",
                            markersize=4,
                            linewidth=1,
                            label=label or None,
                        )
                    if i == 0 and others:
                        ax.legend(fontsize=6)
                elif groups:  # many: the runs as points, their mean as a line
                    points = [p for g in groups.values() for p in g]
                    ax.plot(
                        *zip(*points, strict=True), "o", color="tab:blue", alpha=0.4, markersize=3
                    )
                    means: dict[Any, list[Any]] = {}
                    for x, y in points:
                        means.setdefault(x, []).append(y)
                    xs = sorted(means)
                    ax.plot(
                        xs,
                        [np.mean(means[x]) for x in xs],
                        "-",
                        color="black",
                        linewidth=1,
                        label="mean",
                    )
                if not numeric:
                    ax.set_xticks(
                        range(len(levels)), [_label(v) for v in levels], rotation=20, fontsize=7
                    )
                ax.set_ylabel(f"{key}")
                if i == len(metrics) - 1:
                    ax.set_xlabel(name)
    fig.suptitle(title)
    return fig


FIGURES: dict[type, Callable[[Any], Figure | None]] = {
    LinearizationResults: linearization_figure,
    SizingReport: sizing_figure,
    ConstantOrientationWorkspace: constant_orientation_figure,
    OrientationWorkspace: orientation_figure,
    ConditioningMap: conditioning_figure,
    Identification: identification_figure,
    PosesFromLengths: poses_figure,
}
"""The figure of each analysis' result type."""


def figure_of(result: Any) -> Figure | None:
    """The figure of an analysis' result, found by its type in ``FIGURES``.

    Parameters
    ----------
    result : object
        A result of ``stewart_sim.analysis``.

    Returns
    -------
    matplotlib.figure.Figure or None
        Its figure, or None where it has none.
    """
    draw = FIGURES.get(type(result))
    return None if draw is None else draw(result)
