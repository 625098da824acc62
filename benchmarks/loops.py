"""Compiled loops that call a kernel many times, to time it without Python's call overhead.

Each loop cycles through arrays of states (rows of x, xd; q = pose_coordinates(x)): with one
constant state the compiler may hoist the kernel's arithmetic out of the loop and time only
its stores.  Every loop returns a sum of outputs so that nothing is dead code.  They cache
through ``stewart_sim.core.compiled``, so a change of the runtime recompiles them (numba's
own cache would keep machine code that inlined the old runtime).  ``m`` is a model's
``mechanics.CompiledModel`` (``Model.compiled``), ``machine`` a ``loop.CompiledMachine``
(``Machine.compiled``).
"""

import numpy as np

from stewart_sim.core.compiled import njit
from stewart_sim.machine import loop
from stewart_sim.model import mechanics
from stewart_sim.model.callbacks import kernels_of
from stewart_sim.model.kernels import kinematics


@njit(entry=True, cache=True, error_model="python")
def pose_rows(xs):
    """q = pose_coordinates(x) for each row of xs."""
    qs = np.empty((xs.shape[0], mechanics.POSE_SIZE))
    for k in range(xs.shape[0]):
        kinematics.pose_coordinates(xs[k], qs[k])
    return qs


@njit(entry=True, cache=True, error_model="python")
def time_leg_terms(m, n, qs, xds):
    addresses, b, gt, platform, leg, _, _ = m
    form = kernels_of(addresses)
    lengths, J = np.empty(6), np.empty((6, 6))
    M, c, G = np.zeros((6, 6)), np.zeros(6), np.zeros(6)
    for it in range(n):
        k = it % qs.shape[0]
        form.leg_terms(qs[k], xds[k], b, gt, platform, leg, 0, lengths, J, M, c, G)
    return M[0, 0] + c[0] + G[2]


@njit(entry=True, cache=True, error_model="python")
def time_six_leg_calls(m, n, qs, xds):
    """The six legs' machine terms by six calls of the per-leg kernel."""
    addresses, b, gt, platform, leg, _, _ = m
    form = kernels_of(addresses)
    lengths, J, jd = np.empty(6), np.empty((6, 6)), np.empty(6)
    M, c, G = np.zeros((6, 6)), np.zeros(6), np.zeros(6)
    for it in range(n):
        k = it % qs.shape[0]
        for i in range(6):
            form.leg_machine_terms(qs[k], xds[k], b, gt, platform, leg, i, lengths, J, jd, M, c, G)
    return M[0, 0] + c[0] + G[2] + jd[5]


@njit(entry=True, cache=True, error_model="python")
def time_legs_kernel(m, n, qs, xds):
    """The same by one call of the legs kernel (the six legs in vector lanes)."""
    addresses, b, gt, platform, leg, _, _ = m
    form = kernels_of(addresses)
    lengths, J, jd = np.empty(6), np.empty((6, 6)), np.empty(6)
    M, c, G = np.zeros((6, 6)), np.zeros(6), np.zeros(6)
    lanes = np.empty(mechanics.LANE_SCRATCH_SIZE)
    for it in range(n):
        k = it % qs.shape[0]
        form.legs_machine_terms(qs[k], xds[k], b, gt, platform, leg, lengths, J, jd, M, c, G, lanes)
    return M[0, 0] + c[0] + G[2] + jd[5]


@njit(entry=True, cache=True, error_model="python")
def time_platform_terms(m, n, qs, xds):
    form, platform = kernels_of(m.form), m.platform
    M, c, G = np.empty((6, 6)), np.empty(6), np.empty(6)
    s = 0.0
    for it in range(n):
        k = it % qs.shape[0]
        form.platform_terms(qs[k], xds[k], platform, M, c, G)
        s += M[3, 3] + c[3]
    return s


@njit(entry=True, cache=True, error_model="python")
def time_leg_fused_jdot(m, n, qs, xds):
    """One leg's J, M, c, G and Jdot Xd in one kernel (one CSE pass)."""
    addresses, b, gt, platform, leg, _, _ = m
    form = kernels_of(addresses)
    lengths, J, jd = np.empty(6), np.empty((6, 6)), np.empty(6)
    M, c, G = np.zeros((6, 6)), np.zeros(6), np.zeros(6)
    s = 0.0
    for it in range(n):
        k = it % qs.shape[0]
        form.leg_machine_terms(qs[k], xds[k], b, gt, platform, leg, 0, lengths, J, jd, M, c, G)
        s += jd[0]
    return s + M[0, 0]


@njit(entry=True, cache=True, error_model="python")
def time_leg_split_jdot(m, n, qs, xds):
    """The same from two kernels: leg_terms, then the Jdot row times Xd."""
    addresses, b, gt, platform, leg, _, _ = m
    form = kernels_of(addresses)
    lengths, J, Jd = np.empty(6), np.empty((6, 6)), np.empty((6, 6))
    M, c, G = np.zeros((6, 6)), np.zeros(6), np.zeros(6)
    s = 0.0
    for it in range(n):
        k = it % qs.shape[0]
        form.leg_terms(qs[k], xds[k], b, gt, platform, leg, 0, lengths, J, M, c, G)
        form.leg_jacobian_dot(qs[k], xds[k], b, gt, 0, Jd)
        for m in range(6):
            s += Jd[0, m] * xds[k, m]
    return s + M[0, 0]


@njit(entry=True, cache=True, error_model="python")
def time_coriolis_matrix(m, n, xs, xds):
    q, V = np.empty(mechanics.POSE_SIZE), np.empty((6, 6))
    s = 0.0
    for it in range(n):
        k = it % xs.shape[0]
        mechanics.coriolis_matrix_into(m, xs[k], xds[k], q, V)
        s += V[0, 3]
    return s


@njit(entry=True, cache=True, error_model="python")
def time_forward_dynamics(m, n, xs, xds, forces):
    data, xdd = mechanics.new_data(), np.empty(6)
    s = 0.0
    for it in range(n):
        k = it % xs.shape[0]
        mechanics.forward_dynamics_into(m, xs[k], xds[k], forces, data, xdd)
        s += xdd[2]
    return s


@njit(entry=True, cache=True, error_model="python")
def time_mass_coriolis_gravity(m, n, xs, xds):
    """M, V_m (matrix) and G of platform and legs, n times."""
    data, V = mechanics.new_data(), np.empty((6, 6))
    s = 0.0
    for it in range(n):
        k = it % xs.shape[0]
        mechanics.mechanical_terms(m, xs[k], xds[k], data)
        mechanics.coriolis_matrix_into(m, xs[k], xds[k], data.q, V)
        s += data.M[0, 0] + V[0, 0] + data.G[2]
    return s


@njit(entry=True, cache=True, error_model="python")
def time_machine_derivative(machine, n, ys, voltage):
    data = loop.new_machine_data()
    dy = np.empty(ys.shape[1])
    s = 0.0
    for it in range(n):
        loop.machine_derivative(machine, ys[it % ys.shape[0]], voltage, data, dy)
        s += dy[8]
    return s
