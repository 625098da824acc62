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
ANGLE_RAD = float(np.radians(10.0))
SPEED_M_S = 0.05
ANGULAR_SPEED_RAD_S = 0.5


def random_pose(
    rng: np.random.Generator,
    home: np.ndarray,
    translation: float = TRANSLATION_M,
    angle: float = ANGLE_RAD,
) -> np.ndarray:
    d = np.concatenate([rng.uniform(-translation, translation, 3), rng.uniform(-angle, angle, 3)])
    return np.asarray(home, dtype=float) + d


def random_rate(
    rng: np.random.Generator, speed: float = SPEED_M_S, angular_speed: float = ANGULAR_SPEED_RAD_S
) -> np.ndarray:
    return np.concatenate(
        [rng.uniform(-speed, speed, 3), rng.uniform(-angular_speed, angular_speed, 3)]
    )


def random_states(seed: int, home: np.ndarray, n: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """n (pose, rate) pairs from a fixed seed."""
    rng = np.random.default_rng(seed)
    return [(random_pose(rng, home), random_rate(rng)) for _ in range(n)]


def random_state_arrays(seed: int, home: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The same states as two (n, 6) arrays (poses, rates)."""
    xs, xds = zip(*random_states(seed, home, n), strict=True)
    return np.array(xs), np.array(xds)
