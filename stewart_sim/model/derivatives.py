"""Exact derivatives of the model's terms by complex step through the generated kernels
(derivation §13), and the model's linearization built on them.

``terms_derivative`` evaluates the generated kernels once with complex inputs, x + i h dx:
f(z + i h v) = f(z) + i h f'(z) v + O(h^2) and no difference is taken, so the derivative is
exact to rounding.  ``model_linearization`` applies the chain rule in compiled code::

    dXdd = M^-1 (dJ^T F - d(V_m Xd) - dG - dM Xdd).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..core.compiled import njit
from .callbacks import kernels_of
from .kernels import kinematics
from .mechanics import (
    POSE_SIZE,
    Data,
    add_com_terms,
    add_flexure_gravity,
    cholesky_solve,
    machine_terms,
    new_data,
)

__all__ = [
    "COMPLEX_STEP",
    "ComplexData",
    "new_complex_data",
    "terms_derivative",
    "complex_pose",
    "flexure_stiffness_at",
    "unit_direction",
    "solve_into",
    "model_linearization",
]

COMPLEX_STEP = 1e-30
"""h of the complex step, f(z + i h v) = f(z) + i h f'(z) v + O(h^2), and no difference is
taken, so the derivative is exact to rounding for any h this small."""


class ComplexData(NamedTuple):
    """The complex arrays of ``terms_derivative``: the terms, and the perturbed rate.

    Parameters
    ----------
    terms : Data
        The terms at the complex state (complex128 arrays).
    xd : numpy.ndarray of complex128, shape (6,)
        The rate xd + i h dxd.
    """

    terms: Data
    xd: np.ndarray


@njit()
def new_complex_data():
    """A new ``ComplexData`` of uninitialized complex128 arrays.

    Returns
    -------
    ComplexData
    """
    c = np.complex128
    return ComplexData(
        Data(
            np.empty(POSE_SIZE, c),
            np.empty(6, c),
            np.empty((6, 6), c),
            np.empty(6, c),
            np.empty((6, 6), c),
            np.empty(6, c),
            np.empty(6, c),
            np.empty(0, c),  # the complex terms are computed leg by leg
        ),
        np.empty(6, c),
    )


@njit()
def terms_derivative(model, x, xd, dx, dxd, complex_data, value, slope):
    """The machine's terms at (x, xd), and their derivative along a direction.

    The derivative is d/ds of l, J, Jdot Xd, M, V_m Xd and G at (x + s dx, xd + s dxd),
    s = 0.  The generated kernels are evaluated once with complex inputs (x + i h dx, h =
    ``COMPLEX_STEP``), so the derivative is analytic, not a difference; ``value`` comes from
    the real kernels (complex square roots and divisions round differently).

    Parameters
    ----------
    model : CompiledModel
        The model's constants (``Model.compiled``).
    x : numpy.ndarray, shape (6,)
        The pose, m and rad.
    xd : numpy.ndarray, shape (6,)
        Its rate, m/s and rad/s.
    dx : numpy.ndarray, shape (6,)
        The direction's pose part.
    dxd : numpy.ndarray, shape (6,)
        The direction's rate part.
    complex_data : ComplexData
        Scratch (``new_complex_data``).
    value : Data
        Written: the terms (``mechanics.machine_terms``) at (x, xd).
    slope : Data
        Written: their derivatives along (dx, dxd); ``slope.q`` holds dq.
    """
    addresses, b, gt, platform, leg, flexures, com = model
    form = kernels_of(addresses)
    (q, l, J, jdot_xd, M, c, G, _), xdc = complex_data
    machine_terms(model, x, xd, value)
    complex_pose(value.q, dx, slope.q, q)
    for k in range(6):
        xdc[k] = complex(xd[k], COMPLEX_STEP * dxd[k])
    form.platform_terms_complex(q, xdc, platform, M, c, G)
    add_com_terms(com, q, xdc, platform, M, c, G)
    for i in range(6):
        form.leg_machine_terms_complex(q, xdc, b, gt, platform, leg, i, l, J, jdot_xd, M, c, G)
    add_flexure_gravity(flexures, q, b, gt, G)
    _slope(l, slope.l)
    _slope(jdot_xd, slope.jdot_xd)
    _slope(c, slope.c)
    _slope(G, slope.G)
    for i in range(6):
        _slope(J[i], slope.J[i])
        _slope(M[i], slope.M[i])


@njit()
def complex_pose(qr, dx, dq, q):
    """q = qr + i h dq, the pose coordinates at x + i h dx (h = ``COMPLEX_STEP``), with dq the
    derivative of the coordinates qr along dx (written).

    Parameters
    ----------
    qr : numpy.ndarray, shape (POSE_SIZE,)
        The real coordinates at x (``kinematics.pose_coordinates``).
    dx : numpy.ndarray, shape (6,)
        The direction.
    dq : numpy.ndarray, shape (POSE_SIZE,)
        Written: dq/dx along dx.
    q : numpy.ndarray of complex128, shape (POSE_SIZE,)
        Written: the complex coordinates.
    """
    for k in range(3):
        dq[k] = dx[k]
        s, co, da = qr[3 + 2 * k], qr[4 + 2 * k], dx[3 + k]
        dq[3 + 2 * k] = co * da
        dq[4 + 2 * k] = -s * da
    for k in range(POSE_SIZE):
        q[k] = complex(qr[k], COMPLEX_STEP * dq[k])


@njit(entry=True)
def flexure_stiffness_at(model, x):
    """dG_F/dX at x, the flexures' stiffness (derivation §18), by complex step: column k is
    the derivative of their elastic forces along x_k; zero for ideal joints.

    Parameters
    ----------
    model : CompiledModel
        The model's constants (``Model.compiled``).
    x : numpy.ndarray, shape (6,)
        The pose, m and rad.

    Returns
    -------
    numpy.ndarray, shape (6, 6)
        N/m, N/rad and N m/rad by block (symmetric: the gradient of V_F).
    """
    K = np.zeros((6, 6))
    qr, dq, dx = np.empty(POSE_SIZE), np.empty(POSE_SIZE), np.zeros(6)
    q, G = np.empty(POSE_SIZE, np.complex128), np.empty(6, np.complex128)
    kinematics.pose_coordinates(x, qr)
    for k in range(6):
        dx[:] = 0.0
        dx[k] = 1.0
        complex_pose(qr, dx, dq, q)
        G[:] = 0.0
        add_flexure_gravity(model.flexures, q, model.base_joints, model.platform_joints, G)
        for j in range(6):
            K[j, k] = G[j].imag / COMPLEX_STEP
    return K


@njit()
def _slope(z, slope):
    """slope = Im(z) / COMPLEX_STEP, entry by entry (z 1-D)."""
    for k in range(z.shape[0]):
        slope[k] = z[k].imag / COMPLEX_STEP


@njit()
def unit_direction(n, dx, dxd):
    """(dx, dxd) = the n-th unit vector of the 12 states [X, Xd].

    Parameters
    ----------
    n : int
        The state, 0 to 11 (0-5 the pose, 6-11 the rate).
    dx : numpy.ndarray, shape (6,)
        Written: the pose part.
    dxd : numpy.ndarray, shape (6,)
        Written: the rate part.
    """
    for k in range(6):
        dx[k] = 0.0
        dxd[k] = 0.0
    if n < 6:
        dx[n] = 1.0
    else:
        dxd[n - 6] = 1.0


@njit()
def solve_into(matrix, work, rhs, out, row, column):
    """``out[row:row + 6, column]`` = matrix^-1 rhs, by Cholesky factorization.

    Parameters
    ----------
    matrix : numpy.ndarray, shape (6, 6)
        Symmetric positive definite; not written.
    work : numpy.ndarray, shape (6, 6)
        Scratch: overwritten by the factor.
    rhs : numpy.ndarray, shape (6,)
        The right-hand side; overwritten by the solution.
    out : numpy.ndarray, 2-D
        Written: six entries of one column.
    row : int
        The first row written.
    column : int
        The column written.

    Returns
    -------
    bool
        False if ``matrix`` is not positive definite.
    """
    for a in range(6):
        for b in range(6):
            work[a, b] = matrix[a, b]
    ok = cholesky_solve(work, rhs)
    for a in range(6):
        out[row + a, column] = rhs[a]
    return ok


@njit(entry=True)
def model_linearization(model, x, xd, forces, A, B):
    """The linearization of the mechanical model d[X, Xd]/dt = f(X, Xd, F) at (x, xd, F).

    Parameters
    ----------
    model : CompiledModel
        The model's constants (``Model.compiled``).
    x : numpy.ndarray, shape (6,)
        The pose, m and rad.
    xd : numpy.ndarray, shape (6,)
        Its rate, m/s and rad/s.
    forces : numpy.ndarray, shape (6,)
        F, the leg forces, N.
    A : numpy.ndarray, shape (12, 12)
        Written: df/d[X, Xd].
    B : numpy.ndarray, shape (12, 6)
        Written: df/dF = [0; M^-1 J^T].

    Returns
    -------
    bool
        False if M is not positive definite.
    """
    complex_data, value, slope = new_complex_data(), new_data(), new_data()
    _, _, J, _, M, c, G, _ = value
    _, _, dJ, _, dM, dc, dG, _ = slope
    dx, dxd, xdd, rhs, work = np.zeros(6), np.zeros(6), np.empty(6), np.empty(6), np.empty((6, 6))
    machine_terms(model, x, xd, value)
    for k in range(6):
        s = -c[k] - G[k]
        for i in range(6):
            s += J[i, k] * forces[i]
        rhs[k] = s
    ok = solve_into(M, work, rhs, A, 6, 0)  # Xdd, parked in A's first column for now
    for k in range(6):
        xdd[k] = A[6 + k, 0]
    A[:, :] = 0.0
    B[:, :] = 0.0
    for k in range(6):
        A[k, 6 + k] = 1.0
    for n in range(12):
        unit_direction(n, dx, dxd)
        terms_derivative(model, x, xd, dx, dxd, complex_data, value, slope)
        for k in range(6):
            s = -dc[k] - dG[k]
            for i in range(6):
                s += dJ[i, k] * forces[i] - dM[k, i] * xdd[i]
            rhs[k] = s
        ok &= solve_into(M, work, rhs, A, 6, n)
    for m in range(6):
        for k in range(6):
            rhs[k] = J[m, k]
        ok &= solve_into(M, work, rhs, B, 6, m)
    return ok
