"""The cost E [70] between leg-length series, and tables of it for any set of simulations."""
import math
from itertools import combinations

import numpy as np

from .checks import real_array


def cost(a, b) -> float:
    """E = 1/N sum_k sum_i |e_i(k)| [70], e the difference of two leg-length series (m), in mm."""
    a, b = real_array("a", a), real_array("b", b)
    if a.shape != b.shape:
        raise ValueError(f"leg-length series differ in shape: {a.shape} and {b.shape}")
    if a.ndim != 2 or a.shape[0] == 0 or a.shape[1] != 6:
        raise ValueError(f"leg-length series must have shape (n >= 1, 6), got {a.shape}")
    if not (np.isfinite(a).all() and np.isfinite(b).all()):
        raise ValueError("leg-length series must be finite")
    with np.errstate(over="ignore"):
        e = float(np.mean(np.sum(np.abs(a - b), axis=1)) * 1e3)
    if not math.isfinite(e):
        raise FloatingPointError("the cost of these series overflows: they are not leg lengths in metres")
    return e


def cost_table(runs, lengths="leg_lengths_integrated", measured=None, simulations=None) -> list:
    """Rows (experiment, comparison, E in mm) for each run (an object with number, t, reference
    and results {name: SimulationResult}): each simulation against the reference, each pair of
    simulations against each other, and each against measured lengths ({experiment: (t s,
    lengths m)}, compared where the records overlap them).  ``simulations``: the names to
    compare (default every simulation of the run), in order."""
    rows = []
    for run in runs:
        names = list(run.results) if simulations is None else list(simulations)
        series = {name: getattr(run.results[name], lengths) for name in names}
        rows += [(run.number, f"{name} vs reference", cost(s, run.reference)) for name, s in series.items()]
        rows += [(run.number, f"{a} vs {b}", cost(series[a], series[b])) for a, b in combinations(names, 2)]
        if measured and run.number in measured:
            t_m, l_m = measured[run.number]
            on_grid = np.column_stack([np.interp(run.t, t_m, l_m[:, i]) for i in range(6)])
            inside = (run.t >= t_m[0]) & (run.t <= t_m[-1])
            rows += [(run.number, f"{name} vs measured", cost(s[inside], on_grid[inside]))
                     for name, s in series.items()]
    return rows


def format_cost_table(rows, names=None, title="Cost E [70] in mm", reference_columns=None) -> str:
    """The costs as a text table: a row per experiment, a column per comparison (in the order
    they first appear), then ``reference_columns`` ({header: {experiment: E}}, e.g. the paper's
    Table 5)."""
    values = {(n, c): e for n, c, e in rows}
    experiments = list(dict.fromkeys(n for n, _, _ in rows))
    columns = list(dict.fromkeys(c for _, c, _ in rows))
    reference_columns = reference_columns or {}
    headers = ["Experiment"] + columns + list(reference_columns)
    body = []
    for n in experiments:
        cells = [values.get((n, c)) for c in columns] + [col.get(n) for col in reference_columns.values()]
        body.append([(names or {}).get(n, str(n))] + ["-" if v is None else f"{v:.4f}" for v in cells])
    widths = [max([len(h)] + [len(r[k]) for r in body]) for k, h in enumerate(headers)]

    def line(cells):
        return "  ".join(c.ljust(w) if k == 0 else c.rjust(w) for k, (c, w) in enumerate(zip(cells, widths)))

    rule = "-" * len(line(headers))
    return "\n".join([title, rule, line(headers), rule, *map(line, body), rule])
