"""Geometry of the platform: joint layouts from radii and angles (derivation §2, [1], [2]),
the rotation R = Rz(gamma) Ry(beta) Rx(alpha) [3] and the exact angular-velocity map E
(derivation §1), evaluated with numpy (the compiled kernels have their own, generated)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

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
    """The angles of the base joints: B_i at 120 deg floor((i-1)/2) -/+ theta_b/2 (minus for
    odd i), i = 1..6 [1].

    Parameters
    ----------
    separation_deg : float
        theta_b, the angle between the two joints of a pair, degrees.

    Returns
    -------
    numpy.ndarray, shape (6,)
        The angles of B1..B6, degrees.
    """
    i = np.arange(6)
    return 120.0 * (i // 2) + np.where(i % 2 == 0, -1.0, 1.0) * separation_deg / 2


def platform_joint_angles_deg(separation_deg: float) -> np.ndarray:
    """The angles of the platform joints: T_i at 120 deg floor((i-1)/2) + (-60 + theta_p/2 for
    odd i, 60 - theta_p/2 for even i) [2].

    Parameters
    ----------
    separation_deg : float
        theta_p, the angle between the two joints of a pair, degrees.

    Returns
    -------
    numpy.ndarray, shape (6,)
        The angles of T1..T6, degrees.
    """
    i = np.arange(6)
    return 120.0 * (i // 2) + np.where(
        i % 2 == 0, -60.0 + separation_deg / 2, 60.0 - separation_deg / 2
    )


def joints_on_circle(radius_m: float, angles_deg: np.ndarray) -> np.ndarray:
    """Points at the given angles on a circle about the origin in the z = 0 plane.

    Parameters
    ----------
    radius_m : float
        The circle's radius, m.
    angles_deg : numpy.ndarray, shape (6,)
        The angles from the x axis, degrees.

    Returns
    -------
    numpy.ndarray, shape (6, 3)
        The points, m.
    """
    a = np.radians(angles_deg)
    return np.column_stack([radius_m * np.cos(a), radius_m * np.sin(a), np.zeros(6)])


def circular_layout(
    base_radius_m: float,
    platform_radius_m: float,
    base_separation_deg: float,
    platform_separation_deg: float,
) -> tuple[np.ndarray, np.ndarray]:
    """The joints of the usual circular layout, each set in its own frame.

    Leg i joins B_i to T_i; the base joints pair up (B1, B2), (B3, B4), (B5, B6) about 0, 120
    and 240 deg, theta_b apart; the platform joints pair up (T2, T3), (T4, T5), (T6, T1) about
    60, 180 and 300 deg, theta_p apart; so legs 1 and 2 leave the base pair at 0 deg for the two
    platform pairs beside it.

    Parameters
    ----------
    base_radius_m : float
        The radius of the base joints' circle, m.
    platform_radius_m : float
        The radius of the platform joints' circle, m.
    base_separation_deg : float
        theta_b, degrees.
    platform_separation_deg : float
        theta_p, degrees.

    Returns
    -------
    base_joints : numpy.ndarray, shape (6, 3)
        B_i in {B}, m (z = 0).
    platform_joints : numpy.ndarray, shape (6, 3)
        GT_i in {T}, m (z = 0).
    """
    return (
        joints_on_circle(base_radius_m, base_joint_angles_deg(base_separation_deg)),
        joints_on_circle(platform_radius_m, platform_joint_angles_deg(platform_separation_deg)),
    )


def rotation_matrices(angles: np.ndarray) -> np.ndarray:
    """The rotations R = Rz(gamma) Ry(beta) Rx(alpha) of Euler angles [3].

    Parameters
    ----------
    angles : numpy.ndarray, shape (n, 3)
        Rows (alpha, beta, gamma), rad.

    Returns
    -------
    numpy.ndarray, shape (n, 3, 3)
        R of each row, which maps {T} to {B}: T_i = P + R GT_i.
    """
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


def passive_joint_angles(
    base_joints: np.ndarray, platform_joints: np.ndarray, poses: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The angles of the legs at their passive joints: each leg (B_i to T_i) from +z of the
    base, and from the platform's normal R e_z.

    Parameters
    ----------
    base_joints : numpy.ndarray, shape (6, 3)
        B_i in {B}, m.
    platform_joints : numpy.ndarray, shape (6, 3)
        GT_i in {T}, m.
    poses : numpy.ndarray, shape (n, 6)
        Finite poses, m and rad.

    Returns
    -------
    base, platform : numpy.ndarray, shape (n, 6)
        The angles, rad (NaN for a leg of zero length).
    """
    R = rotation_matrices(poses[:, 3:])
    legs = poses[:, None, :3] + platform_joints @ R.transpose(0, 2, 1) - base_joints  # (n, 6, 3)
    length = np.sqrt((legs * legs).sum(axis=-1))
    with np.errstate(invalid="ignore", divide="ignore"):
        base = np.arccos(np.clip(legs[..., 2] / length, -1.0, 1.0))
        platform = np.arccos(np.clip((legs @ R[:, :, 2:])[..., 0] / length, -1.0, 1.0))
    return base, platform


def rotation(x: ArrayLike) -> np.ndarray:
    """The rotation R = Rz(gamma) Ry(beta) Rx(alpha) of one pose [3].

    Parameters
    ----------
    x : array_like, shape (6,)
        The pose [P, alpha, beta, gamma], m and rad.

    Returns
    -------
    numpy.ndarray, shape (3, 3)
        R.
    """
    return rotation_matrices(np.asarray(x, dtype=float)[None, 3:6])[0]


def angular_velocity_map(
    x: np.ndarray | Sequence[float],
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The exact angular-velocity map E of R = Rz Ry Rx at a pose, and its derivatives.

    The platform's angular velocity in {B} is omega = E dTheta/dt (derivation §1); E depends
    on beta and gamma only.

    Parameters
    ----------
    x : array_like, shape (6,)
        The pose, m and rad.

    Returns
    -------
    E : numpy.ndarray, shape (3, 3)
        The map.
    dE_dbeta : numpy.ndarray, shape (3, 3)
        dE/dbeta, 1/rad.
    dE_dgamma : numpy.ndarray, shape (3, 3)
        dE/dgamma, 1/rad.
    """
    b, g = float(x[4]), float(x[5])
    cb, sb, cg, sg = math.cos(b), math.sin(b), math.cos(g), math.sin(g)
    E = np.array([[cb * cg, -sg, 0], [cb * sg, cg, 0], [-sb, 0, 1]])
    dEb = np.array([[-sb * cg, 0, 0], [-sb * sg, 0, 0], [-cb, 0, 0]])
    dEg = np.array([[-cb * sg, -cg, 0], [cb * cg, -sg, 0], [0, 0, 0]])
    return E, dEb, dEg
