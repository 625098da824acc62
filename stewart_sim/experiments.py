"""The paper's three experiments (MODEL 9, [67]-[70]): trajectories, references, runs, cost.

Translations are in mm added to the home pose, angles in degrees, time in seconds; the
frequency w is a parameter, default pi rad/s (the reading of MODEL 9: the printed w = 1
lost a pi).  Every run starts at rest at home and lasts 2 s.
"""
import math
from dataclasses import dataclass

import numpy as np

from .machine import Machine
from .model import Model

COORDINATES = ("x", "y", "z", "alpha", "beta", "gamma")
DEFAULT_OMEGA = math.pi
DURATION_S = 2.0


@dataclass(frozen=True)
class Term:
    """amplitude * f(harmonic * w t) added to one pose coordinate (mm or degrees)."""
    coordinate: str
    amplitude: float
    function: str     # "sin" or "cos"
    harmonic: int


@dataclass(frozen=True)
class Trajectory:
    name: str
    terms: tuple

    def poses(self, t, omega, home):
        """(len(t), 6) platform poses X(t) in m and rad."""
        x = np.tile(np.asarray(home, dtype=float), (len(t), 1))
        for term in self.terms:
            k = COORDINATES.index(term.coordinate)
            wave = np.sin if term.function == "sin" else np.cos
            scale = 1e-3 if k < 3 else math.pi / 180.0
            x[:, k] += scale * term.amplitude * wave(term.harmonic * omega * t)
        return x


EXPERIMENTS = {
    1: Trajectory("1-EXP(z)", (Term("z", 10.0, "sin", 1),)),                                    # [67]
    2: Trajectory("2-EXP(x,y,z,a,b,g)", (                                                       # [68]
        Term("x", 5.0, "sin", 1), Term("y", 5.0, "cos", 1), Term("z", 1.0, "sin", 1),
        Term("alpha", 10.0, "cos", 2), Term("beta", 10.0, "sin", 2), Term("gamma", 10.0, "cos", 2))),
    3: Trajectory("3-EXP(x,y,z,a,b,g)", (                                                       # [69]
        Term("x", 10.0, "sin", 2), Term("y", 10.0, "cos", 3), Term("z", 3.0, "sin", 1),
        Term("alpha", 5.0, "cos", 4), Term("beta", 5.0, "sin", 5), Term("gamma", 5.0, "cos", 3))),
}

SIMULATIONS = {
    "Sim-A": ("A", "paper"),     # the paper's two models use its angular-velocity map [19]
    "Sim-B": ("B", "paper"),
    "exact": ("A", "exact"),     # with the exact map, variants A and B are one model
}


def reference_lengths(model, trajectory, t, omega):
    """Leg lengths of the trajectory by inverse kinematics [6], saturated to +-stroke about
    the home lengths (Figure 10)."""
    p = model.params
    home = model.leg_lengths(p.home_pose)
    lengths = model.leg_lengths(trajectory.poses(t, omega, p.home_pose))
    return np.clip(lengths, home - p.stroke, home + p.stroke)


def cost(a, b):
    """E = 1/N sum_k sum_i |e_i(k)| [70], e the difference of two leg-length series, in mm."""
    a, b = np.asarray(a), np.asarray(b)
    if a.shape != b.shape:
        raise ValueError(f"leg-length series differ in shape: {a.shape} and {b.shape}")
    return float(np.mean(np.sum(np.abs(a - b), axis=1)) * 1e3)


@dataclass
class ExperimentRun:
    number: int
    omega: float
    t: np.ndarray
    reference: np.ndarray
    results: dict        # simulation name -> SimulationResult


def run_experiment(number, omega=DEFAULT_OMEGA, dt=1e-5, electrical="dynamic", record_every=None,
                   params=None, legs="lumped", leg_loop=None, simulations=SIMULATIONS, progress=None):
    """Run one experiment for each simulation; records every ~1 ms by default."""
    if number not in EXPERIMENTS:
        raise ValueError(f"unknown experiment {number!r}; allowed: {', '.join(map(str, EXPERIMENTS))}")
    if not (np.isfinite(omega) and omega > 0):
        raise ValueError(f"omega must be a positive number of rad/s, got {omega!r}")
    n_steps = int(round(DURATION_S / dt))
    if record_every is None:
        record_every = max(1, int(round(1e-3 / dt)))
    t_steps = np.arange(n_steps) * dt
    results = {}
    reference = None
    for name, (jacobian, angular_velocity) in simulations.items():
        model = Model(jacobian, angular_velocity, legs, params)
        if reference is None:
            reference = reference_lengths(model, EXPERIMENTS[number], t_steps, omega)
        machine = Machine(model, electrical=electrical, leg_loop=leg_loop)
        results[name] = machine.track(reference, dt, record_every=record_every, progress=progress)
    first = next(iter(results.values()))
    return ExperimentRun(number, omega, first.t, first.reference, results)


def cost_table(runs, lengths="leg_lengths_integrated", measured=None):
    """Rows (experiment, comparison, E in mm) for each run: Sim-A and Sim-B against the
    reference and each other (and against measured lengths, {experiment: (t, lengths m)})."""
    rows = []
    for run in runs:
        a, b = getattr(run.results["Sim-A"], lengths), getattr(run.results["Sim-B"], lengths)
        rows += [(run.number, "Sim-A vs reference", cost(a, run.reference)),
                 (run.number, "Sim-B vs reference", cost(b, run.reference)),
                 (run.number, "Sim-A vs Sim-B", cost(a, b))]
        if measured and run.number in measured:
            t_m, l_m = measured[run.number]
            on_grid = np.column_stack([np.interp(run.t, t_m, l_m[:, i]) for i in range(6)])
            inside = (run.t >= t_m[0]) & (run.t <= t_m[-1])
            rows += [(run.number, "Sim-A vs measured", cost(a[inside], on_grid[inside])),
                     (run.number, "Sim-B vs measured", cost(b[inside], on_grid[inside]))]
    return rows
