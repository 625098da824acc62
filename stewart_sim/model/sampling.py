"""Random states about a pose, seeded: for tests, benchmarks and Monte Carlo studies.

Poses within +-translation (m) and +-angle (rad) of ``home`` in each coordinate, rates within
+-speed (m/s) and +-angular_speed (rad/s), uniform; each state draws its pose, then its rate.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "TRANSLATION_M",
    "ANGLE_RAD",
    "SPEED_M_S",
    "ANGULAR_SPEED_RAD_S",
    "random_pose",
    "random_rate",
    "random_states",
    "random_state_arrays",
]

TRANSLATION_M = 0.020
"""Default half-range of each position coordinate about home, m."""
ANGLE_RAD = float(np.radians(10.0))
"""Default half-range of each Euler angle about home, rad (10 deg)."""
SPEED_M_S = 0.05
"""Default half-range of each translational rate, m/s."""
ANGULAR_SPEED_RAD_S = 0.5
"""Default half-range of each Euler-angle rate, rad/s."""


def random_pose(
    rng: np.random.Generator,
    home: np.ndarray,
    translation: float = TRANSLATION_M,
    angle: float = ANGLE_RAD,
) -> np.ndarray:
    """A pose drawn uniformly about ``home``.

    Parameters
    ----------
    rng : numpy.random.Generator
        The generator (draws 3 translations, then 3 angles).
    home : numpy.ndarray, shape (6,)
        The pose about which to draw, m and rad.
    translation : float, optional
        Half-range of each position coordinate, m.
    angle : float, optional
        Half-range of each Euler angle, rad.

    Returns
    -------
    numpy.ndarray, shape (6,)
        The pose, m and rad.
    """
    d = np.concatenate([rng.uniform(-translation, translation, 3), rng.uniform(-angle, angle, 3)])
    return np.asarray(home, dtype=float) + d


def random_rate(
    rng: np.random.Generator, speed: float = SPEED_M_S, angular_speed: float = ANGULAR_SPEED_RAD_S
) -> np.ndarray:
    """A rate drawn uniformly about rest.

    Parameters
    ----------
    rng : numpy.random.Generator
        The generator (draws 3 translational rates, then 3 angular ones).
    speed : float, optional
        Half-range of each translational rate, m/s.
    angular_speed : float, optional
        Half-range of each Euler-angle rate, rad/s.

    Returns
    -------
    numpy.ndarray, shape (6,)
        The rate, m/s and rad/s.
    """
    return np.concatenate(
        [rng.uniform(-speed, speed, 3), rng.uniform(-angular_speed, angular_speed, 3)]
    )


def random_states(seed: int, home: np.ndarray, n: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """States drawn from a fixed seed, with the default ranges.

    Parameters
    ----------
    seed : int
        The seed of ``numpy.random.default_rng``.
    home : numpy.ndarray, shape (6,)
        The pose about which to draw, m and rad.
    n : int
        How many states.

    Returns
    -------
    list of tuple of numpy.ndarray
        n (pose, rate) pairs, each of shape (6,): m and rad, m/s and rad/s.
    """
    rng = np.random.default_rng(seed)
    return [(random_pose(rng, home), random_rate(rng)) for _ in range(n)]


def random_state_arrays(seed: int, home: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The states of ``random_states`` as two arrays.

    Parameters
    ----------
    seed : int
        The seed of ``numpy.random.default_rng``.
    home : numpy.ndarray, shape (6,)
        The pose about which to draw, m and rad.
    n : int
        How many states (at least 1).

    Returns
    -------
    poses : numpy.ndarray, shape (n, 6)
        m and rad.
    rates : numpy.ndarray, shape (n, 6)
        m/s and rad/s.
    """
    xs, xds = zip(*random_states(seed, home, n), strict=True)
    return np.array(xs), np.array(xds)
