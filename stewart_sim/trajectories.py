"""Platform trajectories X(t) given as data."""
import math
from dataclasses import dataclass

import numpy as np

COORDINATES = ("x", "y", "z", "alpha", "beta", "gamma")
"""Pose coordinates by name, in the order of X."""


@dataclass(frozen=True)
class Term:
    """amplitude * f(harmonic * w t) added to one pose coordinate (mm or degrees)."""
    coordinate: str
    amplitude: float
    function: str     # "sin" or "cos"
    harmonic: int

    def __post_init__(self):
        if self.coordinate not in COORDINATES:
            raise ValueError(f"Term.coordinate {self.coordinate!r} is not one of {', '.join(COORDINATES)}")
        if self.function not in ("sin", "cos"):
            raise ValueError(f"Term.function must be 'sin' or 'cos', got {self.function!r}")


@dataclass(frozen=True)
class SumOfSines:
    """A pose about home plus sums of sines and cosines of multiples of w t (the paper's [67]-[69])."""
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
