"""Compiled loops that call a kernel many times, to time it without Python's call overhead."""
import numba
import numpy as np

from generated import dispatch, kinematics
from stewart_sim import machine_core, mechanics


@numba.njit(cache=True)
def time_leg_terms(form, n, x, xd, b, gt, platform, leg):
    q, l, J = np.empty(9), np.empty(6), np.empty((6, 6))
    M, c, G = np.zeros((6, 6)), np.zeros(6), np.zeros(6)
    kinematics.pose_coordinates(x, q)
    for _ in range(n):
        dispatch.leg_terms(form, q, xd, b, gt, platform, leg, 0, l, J, M, c, G)
    return M[0, 0]


@numba.njit(cache=True)
def time_platform_terms(form, n, x, xd, platform):
    q, M, c, G = np.empty(9), np.empty((6, 6)), np.empty(6), np.empty(6)
    kinematics.pose_coordinates(x, q)
    for _ in range(n):
        dispatch.platform_terms(form, q, xd, platform, M, c, G)
    return M[0, 0]


@numba.njit(cache=True)
def time_coriolis_matrix(form, n, x, xd, b, gt, platform, leg):
    q, V = np.empty(9), np.empty((6, 6))
    kinematics.pose_coordinates(x, q)
    for _ in range(n):
        dispatch.platform_coriolis_matrix(form, q, xd, platform, V)
        for i in range(6):
            dispatch.leg_coriolis_matrix(form, q, xd, b, gt, leg, i, V)
    return V[0, 0]


@numba.njit(cache=True)
def time_forward_dynamics(form, n, x, xd, forces, b, gt, platform, leg):
    q, l, J = np.empty(9), np.empty(6), np.empty((6, 6))
    M, c, G, xdd = np.empty((6, 6)), np.empty(6), np.empty(6), np.empty(6)
    s = 0.0
    for _ in range(n):
        mechanics.forward_dynamics_into(form, x, xd, forces, b, gt, platform, leg, q, l, J, M, c, G, xdd)
        s += xdd[2]
    return s


@numba.njit(cache=True)
def time_machine_derivative(form, electrical, n, y, voltage, b, gt, platform, leg, act):
    ws = machine_core.new_workspace()
    dy = np.empty(y.shape[0])
    s = 0.0
    for _ in range(n):
        machine_core.machine_derivative(form, electrical, y, voltage, b, gt, platform, leg, act, ws, dy)
        s += dy[8]
    return s


@numba.njit(cache=True)
def time_mass_coriolis_gravity(form, n, x, xd, b, gt, platform, leg):
    """M, V_m (matrix) and G of platform and legs, n times."""
    q, l, J = np.empty(9), np.empty(6), np.empty((6, 6))
    M, c, G, V = np.empty((6, 6)), np.empty(6), np.empty(6), np.empty((6, 6))
    s = 0.0
    for _ in range(n):
        mechanics.mechanical_terms(form, x, xd, b, gt, platform, leg, q, l, J, M, c, G)
        mechanics.coriolis_matrix_into(form, x, xd, b, gt, platform, leg, q, V)
        s += M[0, 0] + V[0, 0] + G[2]
    return s


@numba.njit(cache=True)
def time_leg_fused_jdot(form, n, x, xd, b, gt, platform, leg):
    """One leg's J, M, c, G and Jdot Xd in one kernel (one CSE pass)."""
    q, l, J, jd = np.empty(9), np.empty(6), np.empty((6, 6)), np.empty(6)
    M, c, G = np.zeros((6, 6)), np.zeros(6), np.zeros(6)
    kinematics.pose_coordinates(x, q)
    for _ in range(n):
        dispatch.leg_machine_terms(form, q, xd, b, gt, platform, leg, 0, l, J, jd, M, c, G)
    return jd[0]


@numba.njit(cache=True)
def time_leg_split_jdot(form, n, x, xd, b, gt, platform, leg):
    """The same from two kernels: leg_terms, then the Jdot row times Xd."""
    q, l, J, Jd = np.empty(9), np.empty(6), np.empty((6, 6)), np.empty((6, 6))
    M, c, G = np.zeros((6, 6)), np.zeros(6), np.zeros(6)
    kinematics.pose_coordinates(x, q)
    s = 0.0
    for _ in range(n):
        dispatch.leg_terms(form, q, xd, b, gt, platform, leg, 0, l, J, M, c, G)
        dispatch.leg_jacobian_dot(form, q, xd, b, gt, 0, Jd)
        for k in range(6):
            s += Jd[0, k] * xd[k]
    return s
