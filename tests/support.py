"""Shared helpers for the tests: model forms, random states, finite differences.

Random poses lie within +-20 mm and +-10 deg of home; random velocities within
+-0.05 m/s and +-0.5 rad/s (uniform).  Every generator takes a seeded numpy Generator.
"""
import numpy as np

FORMS = (("A", "exact"), ("A", "paper"), ("B", "exact"), ("B", "paper"))
LEGS = ("massless", "lumped", "two_mass")
ALL_MODELS = tuple((j, w, l) for j, w in FORMS for l in LEGS)

TRANSLATION_RANGE_M = 0.020
ANGLE_RANGE_RAD = np.radians(10.0)
LINEAR_SPEED_M_S = 0.05
ANGULAR_SPEED_RAD_S = 0.5


def model_id(key):
    return "-".join(key)


def random_pose(rng, home):
    d = np.concatenate([rng.uniform(-TRANSLATION_RANGE_M, TRANSLATION_RANGE_M, 3),
                        rng.uniform(-ANGLE_RANGE_RAD, ANGLE_RANGE_RAD, 3)])
    return np.asarray(home, dtype=float) + d


def random_velocity(rng):
    return np.concatenate([rng.uniform(-LINEAR_SPEED_M_S, LINEAR_SPEED_M_S, 3),
                           rng.uniform(-ANGULAR_SPEED_RAD_S, ANGULAR_SPEED_RAD_S, 3)])


def random_states(seed, home, n):
    """n (pose, velocity) pairs from a fixed seed."""
    rng = np.random.default_rng(seed)
    return [(random_pose(rng, home), random_velocity(rng)) for _ in range(n)]


def central_difference(f, x, h):
    """Columns d f / d x_k by central differences of step h; f returns an array."""
    x = np.asarray(x, dtype=float)
    cols = []
    for k in range(x.size):
        e = np.zeros_like(x)
        e[k] = h
        cols.append((np.asarray(f(x + e)) - np.asarray(f(x - e))) / (2 * h))
    return np.stack(cols, axis=-1)


def directional_derivative(f, x, direction, h):
    """d/dt f(x + t direction) at t = 0 by a central difference of step h."""
    x = np.asarray(x, dtype=float)
    return (np.asarray(f(x + h * direction)) - np.asarray(f(x - h * direction))) / (2 * h)


def rel_err(a, b):
    """max |a - b| / max |b| (max |b| floored at the smallest normal number)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return np.max(np.abs(a - b)) / max(np.max(np.abs(b)), np.finfo(float).tiny)
