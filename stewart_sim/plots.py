"""Figures of leg lengths against time (PNG, matplotlib's Agg canvas: no display needed).

One figure per run: six panels (legs 1-6, 3 rows x 2), each leg's length in mm about its
home length against time in s, one line per series (reference, simulations, measured).
"""
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .files import atomic_open

STYLES = {
    "reference": dict(color="black", linestyle="--", linewidth=1.2),
    "measured": dict(color="tab:gray", linestyle=":", linewidth=1.5),
}
"""Styles of the series that are not simulations."""
SIMULATION_STYLES = (
    dict(color="tab:blue", linewidth=2.2, alpha=0.6),     # wide and light, so that a second
    dict(color="tab:orange", linewidth=1.0),              # simulation on top of it shows
    dict(color="tab:green", linewidth=1.0),
    dict(color="tab:red", linewidth=1.0),
    dict(color="tab:purple", linewidth=1.0),
)
"""Styles of the simulations, in the order they are given."""


def _styles(labels):
    simulations = [label for label in labels if label not in STYLES]
    return {label: STYLES.get(label) or SIMULATION_STYLES[simulations.index(label) % len(SIMULATION_STYLES)]
            for label in labels}


def leg_figure(title, home, series):
    """Figure of ``series`` {label: (t s (n,), leg lengths m (n, 6))} about ``home`` (6,) m."""
    fig = Figure(figsize=(10, 8), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(3, 2, sharex=True).ravel()
    styles = _styles(list(series))
    for i, ax in enumerate(axes):
        for label, (t, lengths) in series.items():
            ax.plot(t, 1e3 * (lengths[:, i] - home[i]), label=label, **styles[label])
        ax.set_title(f"leg {i + 1}", fontsize=10)
        ax.set_ylabel("l - l_home (mm)")
        ax.grid(True, alpha=0.3)
    for ax in axes[-2:]:
        ax.set_xlabel("t (s)")
    axes[0].legend(fontsize=8, loc="best")
    fig.suptitle(title)
    return fig


def save_png(fig, path, dpi=120):
    """Write the figure to ``path`` as PNG, atomically."""
    with atomic_open(path, "wb") as f:
        fig.savefig(f, format="png", dpi=dpi)


def plot_legs(path, title, home, series):
    """Save the six-panel figure of ``series`` (see ``leg_figure``) as a PNG at ``path``."""
    save_png(leg_figure(title, home, series), path)
