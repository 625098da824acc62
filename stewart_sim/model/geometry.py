"""Geometry of the platform: joint layouts from radii and angles (derivation §2, [1], [2]),
the rotation R = Rz(gamma) Ry(beta) Rx(alpha) [3] and the exact angular-velocity map E
(derivation §1), evaluated with numpy (the compiled kernels have their own, generated)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = [
    "base_joint_angles_deg",
    "platform_joint_angles_deg",
    "joints_on_circle",
    "circular_layout",
    "rotation_matrices",
    "rotation",
    "angular_velocity_map",
]


def base_joint_angles_deg(separation_deg: float) -> np.ndarray:
    """B_i at 120 deg * floor((i-1)/2) -/+ theta_b/2 (minus for odd i), i = 1..6."""
    i = np.arange(6)
    return 120.0 * (i // 2) + np.where(i % 2 == 0, -1.0, 1.0) * separation_deg / 2


def platform_joint_angles_deg(separation_deg: float) -> np.ndarray:
    """T_i at 120 deg * floor((i-1)/2) + (-60 + theta_p/2 for odd i, 60 - theta_p/2 for even i)."""
    i = np.arange(6)
    return 120.0 * (i // 2) + np.where(
        i % 2 == 0, -60.0 + separation_deg / 2, 60.0 - separation_deg / 2
    )


def joints_on_circle(radius_m: float, angles_deg: np.ndarray) -> np.ndarray:
    """(6, 3) points at the given angles on a circle of the given radius in the z = 0 plane."""
    a = np.radians(angles_deg)
    return np.column_stack([radius_m * np.cos(a), radius_m * np.sin(a), np.zeros(6)])


def circular_layout(
    base_radius_m: float,
    platform_radius_m: float,
    base_separation_deg: float,
    platform_separation_deg: float,
) -> tuple[np.ndarray, np.ndarray]:
    """(base joints, platform joints), each (6, 3) in its own frame, of the usual circular layout:
    leg i joins B_i to T_i; the base joints pair up (B1, B2), (B3, B4), (B5, B6) about 0, 120 and
    240 deg, theta_b apart; the platform joints pair up (T2, T3), (T4, T5), (T6, T1) about 60, 180
    and 300 deg, theta_p apart; so legs 1 and 2 leave the base pair at 0 deg for the two platform
    pairs beside it."""
    return (
        joints_on_circle(base_radius_m, base_joint_angles_deg(base_separation_deg)),
        joints_on_circle(platform_radius_m, platform_joint_angles_deg(platform_separation_deg)),
    )


def rotation_matrices(angles: np.ndarray) -> np.ndarray:
    """R = Rz(gamma) Ry(beta) Rx(alpha) (n, 3, 3) of Euler angles (n, 3) rad [3]."""
    a, b, g = (angles[:, k] for k in range(3))
    ca, sa, cb, sb, cg, sg = np.cos(a), np.sin(a), np.cos(b), np.sin(b), np.cos(g), np.sin(g)
    return np.stack(
        [
            np.stack([cg * cb, cg * sb * sa - sg * ca, cg * sb * ca + sg * sa], axis=-1),
            np.stack([sg * cb, sg * sb * sa + cg * ca, sg * sb * ca - cg * sa], axis=-1),
            np.stack([-sb, cb * sa, cb * ca], axis=-1),
        ],
        axis=-2,
    )


def rotation(x: Any) -> np.ndarray:
    """R (3, 3) of one pose x = [P, alpha, beta, gamma] (m, rad)."""
    return rotation_matrices(np.asarray(x, dtype=float)[None, 3:6])[0]


def angular_velocity_map(x: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(E, dE/dbeta, dE/dgamma) at pose x: the platform's angular velocity in {B} is
    omega = E dTheta/dt, the exact map of R = Rz Ry Rx (derivation §1)."""
    b, g = float(x[4]), float(x[5])
    cb, sb, cg, sg = math.cos(b), math.sin(b), math.cos(g), math.sin(g)
    E = np.array([[cb * cg, -sg, 0], [cb * sg, cg, 0], [-sb, 0, 1]])
    dEb = np.array([[-sb * cg, 0, 0], [-sb * sg, 0, 0], [-cb, 0, 0]])
    dEg = np.array([[-cb * sg, -cg, 0], [cb * cg, -sg, 0], [0, 0, 0]])
    return E, dEb, dEg
