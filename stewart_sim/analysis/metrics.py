"""The cost E [70] between leg-length series, tables of it for any set of simulations, and the
metrics of a run (tracking errors, peaks, final lengths)."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from itertools import combinations
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..core.checks import real_array
from ..core.errors import ArgumentError, NonFiniteError
from ..machine.machine import Machine, SimulationResult

__all__ = [
    "cost",
    "cost_table",
    "format_cost_table",
    "TRANSIENT_S",
    "tracking_rows",
    "tracking_table",
    "METRICS",
    "run_metrics",
]

TRANSIENT_S = 0.5
"""Tracking errors are measured from this time on, past the start transient (s)."""


def cost(a: ArrayLike, b: ArrayLike) -> float:
    """The cost E [70] between two leg-length series.

    Parameters
    ----------
    a, b : array_like, shape (N, 6)
        Two leg-length series, m (N >= 1 samples).

    Returns
    -------
    float
        ``E = 1/N sum_k sum_i |e_i(k)|`` [70], e = a - b, in mm.

    Raises
    ------
    ArgumentError
        If the series differ in shape, are not (N >= 1, 6), or are not finite.
    NonFiniteError
        If the cost overflows (the series are not leg lengths in metres).
    """
    a, b = real_array("a", a), real_array("b", b)
    if a.shape != b.shape:
        raise ArgumentError("b", f"leg-length series differ in shape: {a.shape} and {b.shape}")
    if a.ndim != 2 or a.shape[0] == 0 or a.shape[1] != 6:
        raise ArgumentError("a", f"leg-length series must have shape (n >= 1, 6), got {a.shape}")
    if not (np.isfinite(a).all() and np.isfinite(b).all()):
        raise ArgumentError("a", "leg-length series must be finite")
    with np.errstate(over="ignore"):
        e = float(np.mean(np.sum(np.abs(a - b), axis=1)) * 1e3)
    if not math.isfinite(e):
        raise NonFiniteError(
            "a", "the cost of these series overflows: they are not leg lengths in metres"
        )
    return e


def cost_table(
    runs: Iterable[Any],
    lengths: str = "leg_lengths_integrated",
    measured: dict[int, Any] | None = None,
    simulations: Sequence[str] | None = None,
) -> list[tuple[int, str, float]]:
    """The costs E [70] of a set of runs: against the reference, each other and measurements.

    Parameters
    ----------
    runs : iterable
        Objects with ``number``, ``t`` (n,) s, ``reference`` (n, 6) m and ``results`` {name:
        SimulationResult} (e.g. ``app.runs.ExperimentRun``).
    lengths : str, optional
        The SimulationResult field compared (default "leg_lengths_integrated").
    measured : dict of int to (numpy.ndarray, numpy.ndarray), optional
        Measured lengths {experiment: (t s, lengths m (k, 6))}, interpolated onto the run's
        times and compared where the records overlap them.
    simulations : sequence of str, optional
        The names to compare (default every simulation of the run), in order.

    Returns
    -------
    list of (int, str, float)
        Rows (experiment, comparison, E in mm): each simulation against the reference, each
        pair of simulations against each other, and each against the measured lengths.
    """
    rows: list[tuple[int, str, float]] = []
    for run in runs:
        names = list(run.results) if simulations is None else list(simulations)
        series = {name: getattr(run.results[name], lengths) for name in names}
        rows += [
            (run.number, f"{name} vs reference", cost(s, run.reference))
            for name, s in series.items()
        ]
        rows += [
            (run.number, f"{a} vs {b}", cost(series[a], series[b]))
            for a, b in combinations(names, 2)
        ]
        if measured and run.number in measured:
            t_m, l_m = measured[run.number]
            on_grid = np.column_stack([np.interp(run.t, t_m, l_m[:, i]) for i in range(6)])
            inside = (run.t >= t_m[0]) & (run.t <= t_m[-1])
            rows += [
                (run.number, f"{name} vs measured", cost(s[inside], on_grid[inside]))
                for name, s in series.items()
            ]
    return rows


def format_cost_table(
    rows: list[tuple[int, str, float]],
    names: dict[int, str] | None = None,
    title: str = "Cost E [70] in mm",
    reference_columns: dict[str, dict[int, float]] | None = None,
) -> str:
    """The costs as a text table.

    Parameters
    ----------
    rows : list of (int, str, float)
        (experiment, comparison, E in mm), as ``cost_table`` gives them.
    names : dict of int to str, optional
        The experiments' row labels (default the numbers).
    title : str, optional
        The first line.
    reference_columns : dict of str to dict of int to float, optional
        Further columns {header: {experiment: E}}, e.g. the paper's Table 5.

    Returns
    -------
    str
        A row per experiment, a column per comparison (in the order they first appear), then
        the reference columns; "-" where a value is missing.
    """
    values = {(n, c): e for n, c, e in rows}
    experiments = list(dict.fromkeys(n for n, _, _ in rows))
    columns = list(dict.fromkeys(c for _, c, _ in rows))
    reference_columns = reference_columns or {}
    headers = ["Experiment"] + columns + list(reference_columns)
    body = []
    for n in experiments:
        cells = [values.get((n, c)) for c in columns] + [
            col.get(n) for col in reference_columns.values()
        ]
        body.append(
            [(names or {}).get(n, str(n))] + ["-" if v is None else f"{v:.4f}" for v in cells]
        )
    widths = [max([len(h)] + [len(r[k]) for r in body]) for k, h in enumerate(headers)]

    def line(cells: list[str]) -> str:
        """One row: the first cell left-aligned, the others right-aligned."""
        return "  ".join(
            c.ljust(w) if k == 0 else c.rjust(w)
            for k, (c, w) in enumerate(zip(cells, widths, strict=True))
        )

    rule = "-" * len(line(headers))
    return "\n".join([title, rule, line(headers), rule, *map(line, body), rule])


def tracking_rows(
    runs: Iterable[Any], lengths: str = "leg_lengths_integrated", after: float = TRANSIENT_S
) -> list[tuple[int, str, float, float]]:
    """The leg-length tracking errors of a set of runs.

    Parameters
    ----------
    runs : iterable
        Objects with ``number``, ``t``, ``reference`` and ``results`` (as for ``cost_table``).
    lengths : str, optional
        The SimulationResult field compared (default "leg_lengths_integrated").
    after : float, optional
        The errors are taken over t >= ``after`` (s), past the start transient (default
        TRANSIENT_S).

    Returns
    -------
    list of (int, str, float, float)
        Rows (experiment, run, RMS mm, max mm) of each run's leg-length error against the
        reference, all legs together.
    """
    rows = []
    for run in runs:
        keep = run.t >= after
        for name, result in run.results.items():
            error = (getattr(result, lengths) - run.reference)[keep]
            rows.append(
                (
                    run.number,
                    name,
                    1e3 * float(np.sqrt(np.mean(error**2))),
                    1e3 * float(np.abs(error).max()),
                )
            )
    return rows


def tracking_table(rows: list[tuple[int, str, float, float]]) -> str:
    """The tracking errors as text: a row per experiment and run.

    Parameters
    ----------
    rows : list of (int, str, float, float)
        As ``tracking_rows`` gives them.

    Returns
    -------
    str
        The table, titled for t >= TRANSIENT_S.
    """
    lines = [
        f"Leg-length tracking error against the reference for t >= {TRANSIENT_S:g} s (mm)",
        f"{'experiment':<10}  {'run':<28}  {'RMS':>8}  {'max':>8}",
    ]
    lines += [f"{n:<10}  {name:<28}  {rms:8.4f}  {worst:8.4f}" for n, name, rms, worst in rows]
    return "\n".join(lines)


METRICS = {
    "E_mm": (
        "mm",
        "cost E [70] of the integrated leg lengths against the (clipped) reference, tracking "
        "inputs",
    ),
    "rms_error_mm": (
        "mm",
        f"RMS leg-length tracking error over t >= {TRANSIENT_S:g} s, all legs (TRANSIENT_S)",
    ),
    "max_error_mm": ("mm", f"largest |leg-length tracking error| over t >= {TRANSIENT_S:g} s"),
    "peak_voltage_V": ("V", "largest |motor voltage| over the records"),
    "peak_current_A": ("A", "largest |motor current| over the records"),
    "peak_thrust_N": (
        "N",
        "largest |K_t i / K_a| over the records: the screw thrust of the motor torque, "
        "the leg force plus the actuator's own inertial and damping forces (the leg force "
        "itself needs Xdd at each record, which the results do not hold)",
    ),
    **{
        f"final_l{i}_mm": ("mm", f"integrated length of leg {i} about its home length at the end")
        for i in range(1, 7)
    },
    "end_stop_legs": ("", "how many legs touched their end stops"),
}
"""The metrics of a run: name -> (unit, meaning).  None where a metric does not apply: E and the
tracking errors for voltage inputs, the tracking errors for runs shorter than TRANSIENT_S."""


def run_metrics(
    machine: Machine, result: SimulationResult, tracking: bool
) -> dict[str, float | int | None]:
    """The METRICS of one SimulationResult.

    Parameters
    ----------
    machine : Machine
        The machine that ran it.
    result : SimulationResult
        The run.
    tracking : bool
        Whether it has a reference to compare (a tracking run, not voltage inputs).

    Returns
    -------
    dict of str to float, int or None
        Every key of METRICS, None where a metric does not apply.

    Raises
    ------
    ArgumentError
        If ``tracking`` is true but the result has no reference.
    NonFiniteError
        If a metric is not finite.
    """
    model = machine.model
    home = model.leg_lengths(model.params.home_pose)
    lengths = result.leg_lengths_integrated
    metrics: dict[str, float | int | None] = dict.fromkeys(METRICS)
    if tracking:
        reference = result.reference
        if reference is None:
            raise ArgumentError("result", "result has no reference to compare (tracking=True)")
        metrics["E_mm"] = cost(lengths, reference)
        keep = result.t >= TRANSIENT_S
        if keep.any():
            error = (lengths - reference)[keep]
            metrics["rms_error_mm"] = 1e3 * float(np.sqrt(np.mean(error**2)))
            metrics["max_error_mm"] = 1e3 * float(np.abs(error).max())
    metrics["peak_voltage_V"] = float(np.abs(result.voltage).max())
    peak_current = float(np.abs(result.current).max())
    metrics["peak_current_A"] = peak_current
    act = machine.actuator
    metrics["peak_thrust_N"] = act.K_t / act.K_a * peak_current
    for i in range(6):
        metrics[f"final_l{i + 1}_mm"] = 1e3 * float(lengths[-1, i] - home[i])
    metrics["end_stop_legs"] = len(result.events.get("end_stop") or {})
    for key, value in metrics.items():
        if value is not None and not math.isfinite(value):
            raise NonFiniteError(
                key, f"the run's metric {key} is {value!r}: the result is not finite"
            )
    return metrics
