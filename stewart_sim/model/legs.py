"""The leg mass models: each is a set of point masses on the leg axis (derivation §11).

A point mass m sits at a + c l from the base joint B_i (l the leg's length).  The energies
need only five moments of them, which the generated kernels take at run time, so every leg
model uses the same generated code.  Adding a leg model means a function here that returns
its point masses, an entry in ``LEG_MODELS``, and tests.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Literal, NamedTuple, Protocol

__all__ = [
    "PointMass",
    "LegParameters",
    "LEG_MODELS",
    "MOMENTS",
    "massless",
    "lumped",
    "two_mass",
    "Legs",
]

Legs = Literal["massless", "lumped", "two_mass"]
"""The names of the leg models (the keys of ``LEG_MODELS``)."""


class LegParameters(Protocol):
    """What a leg model reads of the Params: the two parts' masses (kg) and lengths (m).

    Read-only members (properties here), so that the frozen ``Params`` satisfies it.
    """

    @property
    def lower_leg_mass(self) -> float:
        """m1, kg, the part fixed to the base joint."""
        ...

    @property
    def upper_leg_mass(self) -> float:
        """m2, kg, the part that slides with the platform joint."""
        ...

    @property
    def lower_leg_length(self) -> float:
        """l1, m."""
        ...

    @property
    def upper_leg_length(self) -> float:
        """l2, m."""
        ...


class PointMass(NamedTuple):
    """A point mass on a leg's axis, at a + c l from the base joint B_i (l the leg's length).

    Parameters
    ----------
    mass : float
        Its mass, kg.
    a : float
        Its distance from B_i at zero leg length, m.
    c : float
        How much of the leg length adds to that distance (1: it moves with the platform's
        joint, 0: fixed to the base joint), dimensionless.
    """

    mass: float  # kg
    a: float  # m, distance from B_i at zero leg length
    c: float  # 1, how much of the leg length adds to that distance


def massless(p: LegParameters) -> tuple[PointMass, ...]:
    """No mass: the legs only transmit force.

    Parameters
    ----------
    p : LegParameters
        Not read.

    Returns
    -------
    tuple of PointMass
        Empty.
    """
    return ()


def lumped(p: LegParameters) -> tuple[PointMass, ...]:
    """The paper's leg [32]-[36]: one mass M_l = m1 + m2 at Ihat + (m2/M_l) l from B_i.

    Ihat = (m1 l1 - m2 l2)/(2 M_l) [33].

    Parameters
    ----------
    p : LegParameters
        The parts' masses m1, m2 (kg) and lengths l1, l2 (m).

    Returns
    -------
    tuple of PointMass
        The one point mass (M_l kg, Ihat m, m2/M_l); empty if m1 + m2 = 0.
    """
    total = p.lower_leg_mass + p.upper_leg_mass
    if total == 0:
        return ()
    ihat = (p.lower_leg_mass * p.lower_leg_length - p.upper_leg_mass * p.upper_leg_length) / (
        2 * total
    )
    return (PointMass(total, ihat, p.upper_leg_mass / total),)


def two_mass(p: LegParameters) -> tuple[PointMass, ...]:
    """The two parts apart: m1 at l1/2 from B_i, m2 at l - l2/2 (sliding with the platform).

    Parameters
    ----------
    p : LegParameters
        The parts' masses m1, m2 (kg) and lengths l1, l2 (m).

    Returns
    -------
    tuple of PointMass
        (m1 kg at a = l1/2 m, c = 0), (m2 kg at a = -l2/2 m, c = 1).
    """
    return (
        PointMass(p.lower_leg_mass, p.lower_leg_length / 2, 0.0),
        PointMass(p.upper_leg_mass, -p.upper_leg_length / 2, 1.0),
    )


LEG_MODELS: dict[str, Callable[[LegParameters], tuple[PointMass, ...]]] = {
    "massless": massless,
    "lumped": lumped,
    "two_mass": two_mass,
}
"""The leg models by name, each a function of Params that returns the point masses."""


MOMENTS: dict[str, Callable[[tuple[PointMass, ...]], float]] = {
    "S0": lambda masses: sum(m.mass * m.a * m.a for m in masses),
    "S1": lambda masses: sum(m.mass * m.a * m.c for m in masses),
    "S2": lambda masses: sum(m.mass * m.c * m.c for m in masses),
    "Q0": lambda masses: sum(m.mass * m.a for m in masses),
    "Q1": lambda masses: sum(m.mass * m.c for m in masses),
}
"""Each moment that the generated kernels take (generated LEG_PARAMETERS), by its name."""
