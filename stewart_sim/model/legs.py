"""The leg mass models: each is a set of point masses on the leg axis (derivation §11).

A point mass m sits at a + c l from the base joint B_i (l the leg's length).  The energies
need only five moments of them, which the generated kernels take at run time, so every leg
model uses the same generated code.  Adding a leg model means a function here that returns
its point masses, an entry in ``LEG_MODELS``, and tests.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple, Protocol

__all__ = ["PointMass", "LegParameters", "LEG_MODELS", "MOMENTS", "massless", "lumped", "two_mass"]


class LegParameters(Protocol):
    """What a leg model reads of the Params: the two parts' masses (kg) and lengths (m)."""

    lower_leg_mass: float
    upper_leg_mass: float
    lower_leg_length: float
    upper_leg_length: float


class PointMass(NamedTuple):
    mass: float  # kg
    a: float  # m, distance from B_i at zero leg length
    c: float  # 1, how much of the leg length adds to that distance


def massless(p: LegParameters) -> tuple[PointMass, ...]:
    """No mass: the legs only transmit force."""
    return ()


def lumped(p: LegParameters) -> tuple[PointMass, ...]:
    """The paper's leg [32]-[36]: one mass m1 + m2 at Ihat + (m2/M_l) l, Ihat = (m1 l1 - m2 l2)/(2 M_l) [33]."""
    total = p.lower_leg_mass + p.upper_leg_mass
    if total == 0:
        return ()
    ihat = (p.lower_leg_mass * p.lower_leg_length - p.upper_leg_mass * p.upper_leg_length) / (
        2 * total
    )
    return (PointMass(total, ihat, p.upper_leg_mass / total),)


def two_mass(p: LegParameters) -> tuple[PointMass, ...]:
    """The two parts apart: m1 at l1/2 from B_i, m2 at l - l2/2 (sliding with the platform)."""
    return (
        PointMass(p.lower_leg_mass, p.lower_leg_length / 2, 0.0),
        PointMass(p.upper_leg_mass, -p.upper_leg_length / 2, 1.0),
    )


LEG_MODELS: dict[str, Callable[[LegParameters], tuple[PointMass, ...]]] = {
    "massless": massless,
    "lumped": lumped,
    "two_mass": two_mass,
}
"""The leg models by name: a function of Params that returns the point masses."""


MOMENTS: dict[str, Callable[[tuple[PointMass, ...]], float]] = {
    "S0": lambda masses: sum(m.mass * m.a * m.a for m in masses),
    "S1": lambda masses: sum(m.mass * m.a * m.c for m in masses),
    "S2": lambda masses: sum(m.mass * m.c * m.c for m in masses),
    "Q0": lambda masses: sum(m.mass * m.a for m in masses),
    "Q1": lambda masses: sum(m.mass * m.c for m in masses),
}
"""Each moment that the generated kernels take (generated LEG_PARAMETERS), by its name."""
