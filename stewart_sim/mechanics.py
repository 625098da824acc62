"""Compiled evaluation of the mechanical model: sums the generated per-leg kernels.

Every function here is numba-compiled and allocation-free except ``rk4_mechanical``, which
allocates its workspace once before its loop.  ``form`` is the index of a model form.
"""
import math

import numba
import numpy as np

from generated import dispatch, kinematics

NJIT = dict(cache=True, error_model="numpy")


@numba.njit(**NJIT)
def mechanical_terms(form, x, xd, b, gt, platform, leg, q, l, J, M, c, G):
    """M, V_m Xd (c), G, J and l at (x, xd): platform plus the six legs."""
    kinematics.pose_coordinates(x, q)
    dispatch.platform_terms(form, q, xd, platform, M, c, G)
    for i in range(6):
        dispatch.leg_terms(form, q, xd, b, gt, platform, leg, i, l, J, M, c, G)


@numba.njit(**NJIT)
def machine_terms(form, x, xd, b, gt, platform, leg, q, l, J, jdot_xd, M, c, G):
    """mechanical_terms and Jdot Xd, for the actuators."""
    kinematics.pose_coordinates(x, q)
    dispatch.platform_terms(form, q, xd, platform, M, c, G)
    for i in range(6):
        dispatch.leg_machine_terms(form, q, xd, b, gt, platform, leg, i, l, J, jdot_xd, M, c, G)


@numba.njit(**NJIT)
def leg_lengths_along(xs, b, gt, out):
    """out[k] = the six leg lengths at pose xs[k] [6]."""
    q = np.empty(9)
    for k in range(xs.shape[0]):
        kinematics.pose_coordinates(xs[k], q)
        for i in range(6):
            kinematics.leg_length(q, b, gt, i, out[k])


@numba.njit(**NJIT)
def jacobian_into(form, x, b, gt, q, l, J):
    """l and J at x."""
    kinematics.pose_coordinates(x, q)
    for i in range(6):
        dispatch.leg_jacobian(form, q, b, gt, i, l, J)


@numba.njit(**NJIT)
def jacobian_dot_into(form, x, xd, b, gt, q, Jd):
    """dJ/dt along xd at x."""
    kinematics.pose_coordinates(x, q)
    for i in range(6):
        dispatch.leg_jacobian_dot(form, q, xd, b, gt, i, Jd)


@numba.njit(**NJIT)
def coriolis_matrix_into(form, x, xd, b, gt, platform, leg, q, V):
    """V_m (Christoffel form) of the platform and the six legs."""
    kinematics.pose_coordinates(x, q)
    dispatch.platform_coriolis_matrix(form, q, xd, platform, V)
    for i in range(6):
        dispatch.leg_coriolis_matrix(form, q, xd, b, gt, leg, i, V)


@numba.njit(**NJIT)
def potential_energy(x, b, gt, platform, leg, q, P):
    """Potential energy of the platform and the six legs into P[0]."""
    kinematics.pose_coordinates(x, q)
    kinematics.platform_potential_energy(q, platform, P)
    for i in range(6):
        kinematics.leg_potential_energy(q, b, gt, platform, leg, i, P)
    return P[0]


@numba.njit(**NJIT)
def cholesky_solve(A, y):
    """Solve A z = y for symmetric positive definite A (6x6); A and y are overwritten
    (A by its Cholesky factor, y by z).  Returns False if A is not positive definite."""
    n = A.shape[0]
    for j in range(n):
        s = A[j, j]
        for k in range(j):
            s -= A[j, k] * A[j, k]
        if not s > 0.0:
            return False
        d = math.sqrt(s)
        A[j, j] = d
        for i in range(j + 1, n):
            s = A[i, j]
            for k in range(j):
                s -= A[i, k] * A[j, k]
            A[i, j] = s / d
    for i in range(n):
        s = y[i]
        for k in range(i):
            s -= A[i, k] * y[k]
        y[i] = s / A[i, i]
    for i in range(n - 1, -1, -1):
        s = y[i]
        for k in range(i + 1, n):
            s -= A[k, i] * y[k]
        y[i] = s / A[i, i]
    return True


@numba.njit(**NJIT)
def forward_dynamics_into(form, x, xd, forces, b, gt, platform, leg, q, l, J, M, c, G, xdd):
    """xdd solving M xdd + V_m xd + G = J^T F; False if M is not positive definite."""
    mechanical_terms(form, x, xd, b, gt, platform, leg, q, l, J, M, c, G)
    for k in range(6):
        s = -c[k] - G[k]
        for i in range(6):
            s += J[i, k] * forces[i]
        xdd[k] = s
    return cholesky_solve(M, xdd)


@numba.njit(**NJIT)
def _mechanical_derivative(form, y, forces, b, gt, platform, leg, q, l, J, M, c, G, dy):
    ok = forward_dynamics_into(form, y[:6], y[6:], forces, b, gt, platform, leg, q, l, J, M, c, G, dy[6:])
    dy[:6] = y[6:]
    return ok


@numba.njit(**NJIT)
def rk4_mechanical(form, x0, xd0, forces, dt, n_steps, b, gt, platform, leg, out):
    """Fixed-step RK4 of the platform and legs under constant leg forces.

    Writes out[k] = [x, xd] after k steps (out has n_steps + 1 rows).  Returns -1, or the
    step at which the state became non-finite or M stopped being positive definite.
    """
    q = np.empty(9)
    l = np.empty(6)
    J = np.empty((6, 6))
    M = np.empty((6, 6))
    c = np.empty(6)
    G = np.empty(6)
    y = np.empty(12)
    tmp = np.empty(12)
    k1 = np.empty(12)
    k2 = np.empty(12)
    k3 = np.empty(12)
    k4 = np.empty(12)
    y[:6] = x0
    y[6:] = xd0
    out[0] = y
    for step in range(n_steps):
        ok = _mechanical_derivative(form, y, forces, b, gt, platform, leg, q, l, J, M, c, G, k1)
        for n in range(12):
            tmp[n] = y[n] + 0.5 * dt * k1[n]
        ok &= _mechanical_derivative(form, tmp, forces, b, gt, platform, leg, q, l, J, M, c, G, k2)
        for n in range(12):
            tmp[n] = y[n] + 0.5 * dt * k2[n]
        ok &= _mechanical_derivative(form, tmp, forces, b, gt, platform, leg, q, l, J, M, c, G, k3)
        for n in range(12):
            tmp[n] = y[n] + dt * k3[n]
        ok &= _mechanical_derivative(form, tmp, forces, b, gt, platform, leg, q, l, J, M, c, G, k4)
        finite = True
        for n in range(12):
            y[n] += dt / 6.0 * (k1[n] + 2.0 * k2[n] + 2.0 * k3[n] + k4[n])
            finite &= math.isfinite(y[n])
        out[step + 1] = y
        if not (ok and finite):
            return step
    return -1
