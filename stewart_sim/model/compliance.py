"""The platform on compliant legs: its stiffness in the model's coordinates and its natural
modes with the actuators held still (derivation §15).

Each leg i is a spring of stiffness k_i (N/m) along it, between the actuator's output, held
still, and the platform joint.  The leg forces F (N, positive extending the legs) act on the
platform as the generalized forces Q = J^T F, with J the model's Jacobian (l_dot = J Xd).
A displacement dX of the pose X = [P, alpha, beta, gamma] stretches leg i by J_i dX, so the
springs change F by -k_i J_i dX, and the forces already carried turn with the legs::

    dQ = -K dX,   K = J^T diag(k) J + K_F,   K_F = -sum_i F_i dJ_i^T/dX,

the legs' elastic stiffness and the geometric stiffness of the forces F (zero unloaded).
Column j of dJ_i/dX is row i of Jdot along Xd = e_j (``Model.jacobian_dot``), so K_F is exact.

The modes linearize M(X) Xdd + V_m Xd + G = J^T F about a static pose held by the forces F*
(J^T F* = G): M dXdd + K_total dX = 0 with K_total = J^T diag(k) J - M A_XX, A_XX the position
block of the rigid model's exact linearization under constant forces F* (``Model.linearize``),
which holds the geometric stiffness of F* and the gravity's, dG/dX.  The frequencies are the
square roots of the generalized eigenvalues of (K_total, M), over 2 pi.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from ..core.checks import real_array, vector
from ..core.errors import ArgumentError, NonFiniteError

__all__ = ["Modes", "leg_stiffness_vector", "stiffness", "modes", "ASYMMETRY_LIMIT"]

ASYMMETRY_LIMIT = 1e-8
"""Largest ``max|K - K^T| / max|K|`` of a stiffness whose modes are computed: the stiffness
of a conservative system is symmetric."""


def leg_stiffness_vector(leg_stiffness: ArrayLike) -> np.ndarray:
    """Each leg's stiffness, N/m, from one number or six.

    Raises
    ------
    ArgumentError
        Naming ``leg_stiffness``: not one or six finite numbers > 0.
    """
    k = real_array("leg_stiffness", leg_stiffness)
    if k.ndim == 0:
        k = np.full(6, float(k))
    if k.shape != (6,):
        raise ArgumentError(
            "leg_stiffness", f"leg_stiffness must be one number or six (N/m), got shape {k.shape}"
        )
    if not (np.all(np.isfinite(k)) and np.all(k > 0)):
        raise ArgumentError(
            "leg_stiffness",
            f"leg_stiffness must be finite and > 0 N/m for every leg (a rigid leg has no "
            f"finite stiffness), got {k}",
        )
    return k


def stiffness(model: Any, x: ArrayLike, leg_stiffness: ArrayLike, forces: Any = None) -> np.ndarray:
    """The 6x6 stiffness K = J^T diag(k) J + K_flex + K_F in the model's coordinates (see the
    module; K_flex the flexures', ``Model.flexure_stiffness``, zero for ideal joints).

    Parameters
    ----------
    model : Model
        The model (its Jacobian variant gives J).
    x : array_like, shape (6,)
        The pose, m and rad.
    leg_stiffness : float or array_like, shape (6,)
        k_i, N/m.
    forces : array_like, shape (6,), optional
        The leg forces F carried at x, N (default none: the elastic stiffness alone).

    Returns
    -------
    numpy.ndarray, shape (6, 6)
        K: N/m, N/rad and N m/rad by block; dQ = -K dX.

    Raises
    ------
    ArgumentError
        For a bad pose, stiffness or forces, naming it.
    """
    x = model.check_pose(x)
    k = leg_stiffness_vector(leg_stiffness)
    J = model.jacobian(x)
    K = J.T @ (k[:, None] * J) + model.flexure_stiffness(x)
    if forces is not None:
        F = vector("forces", forces)
        for j in range(6):
            along = np.zeros(6)
            along[j] = 1.0
            K[:, j] -= model.jacobian_dot(x, along).T @ F  # -sum_i F_i dJ_i/dX_j
    return K


@dataclass(frozen=True)
class Modes:
    """The natural modes of the platform on compliant legs, actuators held still.

    Parameters
    ----------
    frequencies : numpy.ndarray, shape (6,)
        Hz, ascending.
    shapes : numpy.ndarray, shape (6, 6)
        Column n is mode n's shape dX (m and rad), M-orthonormal (shapes^T M shapes = I).
    stiffness : numpy.ndarray, shape (6, 6)
        K_total, the elastic, geometric and gravity stiffness about the held pose.
    mass_matrix : numpy.ndarray, shape (6, 6)
        M at the pose.
    forces : numpy.ndarray, shape (6,)
        F*, the leg forces that hold the pose against gravity, N.
    """

    frequencies: np.ndarray
    shapes: np.ndarray
    stiffness: np.ndarray
    mass_matrix: np.ndarray
    forces: np.ndarray


def modes(model: Any, x: ArrayLike, leg_stiffness: ArrayLike) -> Modes:
    """The natural frequencies and mode shapes about the pose x held still (see the module).

    Parameters
    ----------
    model : Model
        The model.
    x : array_like, shape (6,)
        The pose, m and rad.
    leg_stiffness : float or array_like, shape (6,)
        k_i, N/m.

    Returns
    -------
    Modes

    Raises
    ------
    ArgumentError
        For a bad pose or stiffness, naming it; or, naming ``x``, where the stiffness is not
        symmetric to ``ASYMMETRY_LIMIT`` (a form whose G is not the gradient of a potential
        can give one) or not positive definite (the platform would buckle on these legs
        under its own load).
    """
    x = model.check_pose(x)
    k = leg_stiffness_vector(leg_stiffness)
    rest = np.zeros(6)
    F = model.inverse_dynamics(x, rest, rest)
    A, _ = model.linearize(x, rest, F)
    J, M = model.jacobian(x), model.mass_matrix(x)
    K = J.T @ (k[:, None] * J) - M @ A[6:, :6]
    asymmetry = float(np.abs(K - K.T).max() / np.abs(K).max())
    if not asymmetry <= ASYMMETRY_LIMIT:
        raise ArgumentError(
            "x",
            f"the stiffness about x is not symmetric (|K - K^T| / |K| = {asymmetry:.2g}, limit "
            f"{ASYMMETRY_LIMIT:g}): the model's form is not conservative there; use the exact "
            "angular-velocity map",
        )
    K = 0.5 * (K + K.T)
    eigenvalues, shapes = scipy.linalg.eigh(K, M)
    if not eigenvalues[0] > 0:
        raise ArgumentError(
            "x",
            f"the platform is not stable on these legs at x: the stiffness about it has the "
            f"eigenvalue {eigenvalues[0]:.4g} (1/s^2) relative to M",
        )
    frequencies = np.sqrt(eigenvalues) / (2.0 * math.pi)
    if not np.all(np.isfinite(frequencies)):
        raise NonFiniteError("x", f"the modes at x are not finite: {frequencies}")
    return Modes(frequencies, shapes, K, M, F)
