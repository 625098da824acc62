"""Compiled right-hand side and fixed-step RK4 loops of the whole machine (MODEL 8).

State y (30): X (6), Xd (6), motor currents i (6), then the leg lengths and rates got by
integrating ldd = J Xdd + Jdot Xd (6 + 6), as the paper's Figure 9 does.  Input: the six
motor voltages.  ``electrical`` 0 keeps the current as a state (L di/dt = V - R i - K_b w_m);
1 neglects the inductance (i = (V - K_b w_m)/R, the current slots then hold that value).
"""
import math

import numba
import numpy as np

from .mechanics import NJIT, cholesky_solve, machine_terms

STATE_SIZE = 30
X, XD, CURRENT, L_INT, LD_INT = slice(0, 6), slice(6, 12), slice(12, 18), slice(18, 24), slice(24, 30)
RECORD_SIZE = 36
LENGTHS = slice(30, 36)
"""A record row is the state, its current slots holding the current, then l from X."""
DYNAMIC, STATIC = 0, 1
# Actuator vector layout (Actuator.vector): M_a, N_a, K_a, K_t, R, L, K_b, w_m per ldot.
M_A, N_A, K_A, K_T, RES, IND, K_B, W_PER_LD = range(8)


@numba.njit(**NJIT)
def new_workspace():
    """Arrays the right-hand side writes into: q, l, J, jdot_xd, M, c, G, ld, current."""
    return (np.empty(9), np.empty(6), np.empty((6, 6)), np.empty(6), np.empty((6, 6)),
            np.empty(6), np.empty(6), np.empty(6), np.empty(6))


@numba.njit(**NJIT)
def machine_derivative(form, electrical, y, voltage, b, gt, platform, leg, act, ws, dy):
    """dy = f(y, V), the SPD task-space form of MODEL 8:
    (M + J^T (M_a/K_a) J) Xdd = J^T (K_t i/K_a - (M_a/K_a) Jdot Xd - (N_a/K_a) J Xd) - V_m Xd - G.
    Also leaves l (from X), ldot and the current in ws.  False if the matrix is not SPD."""
    q, l, J, jdot_xd, M, c, G, ld, current = ws
    machine_terms(form, y[X], y[XD], b, gt, platform, leg, q, l, J, jdot_xd, M, c, G)
    mass = act[M_A] / act[K_A]
    damping = act[N_A] / act[K_A]
    for i in range(6):
        s = 0.0
        for k in range(6):
            s += J[i, k] * y[6 + k]
        ld[i] = s
        back_emf = act[K_B] * act[W_PER_LD] * s
        if electrical == DYNAMIC:
            current[i] = y[12 + i]
            dy[12 + i] = (voltage[i] - act[RES] * current[i] - back_emf) / act[IND]
        else:
            current[i] = (voltage[i] - back_emf) / act[RES]
            dy[12 + i] = 0.0
    xdd = dy[XD]
    for k in range(6):
        s = -c[k] - G[k]
        for i in range(6):
            s += J[i, k] * (act[K_T] * current[i] / act[K_A] - mass * jdot_xd[i] - damping * ld[i])
        xdd[k] = s
        for j in range(k, 6):
            s = 0.0
            for i in range(6):
                s += J[i, k] * J[i, j]
            M[k, j] += mass * s
            M[j, k] = M[k, j]
    ok = cholesky_solve(M, xdd)
    for i in range(6):
        dy[i] = y[6 + i]
        dy[18 + i] = y[24 + i]
        s = jdot_xd[i]
        for k in range(6):
            s += J[i, k] * xdd[k]
        dy[24 + i] = s
    return ok


@numba.njit(**NJIT)
def rk4_finish(form, electrical, y, voltage, dt, b, gt, platform, leg, act, ws, k1, k2, k3, k4, tmp):
    """Complete an RK4 step of y in place, given k1 = f(y); the voltage is held over the step.
    False on failure."""
    n = y.shape[0]
    for m in range(n):
        tmp[m] = y[m] + 0.5 * dt * k1[m]
    ok = machine_derivative(form, electrical, tmp, voltage, b, gt, platform, leg, act, ws, k2)
    for m in range(n):
        tmp[m] = y[m] + 0.5 * dt * k2[m]
    ok &= machine_derivative(form, electrical, tmp, voltage, b, gt, platform, leg, act, ws, k3)
    for m in range(n):
        tmp[m] = y[m] + dt * k3[m]
    ok &= machine_derivative(form, electrical, tmp, voltage, b, gt, platform, leg, act, ws, k4)
    finite = True
    for m in range(n):
        y[m] += dt / 6.0 * (k1[m] + 2.0 * k2[m] + 2.0 * k3[m] + k4[m])
        finite &= math.isfinite(y[m])
    return ok and finite


@numba.njit(**NJIT)
def leg_loop_voltage(t, reference, l, ld, y, gains, voltage):
    """The default per-leg position loop (MODEL 9): V = clip(Kp (l_ref - l) - Kd ldot, +-V_max).

    Every controller has this signature: time (s), the input row (here the reference leg
    lengths, m), the leg lengths l and rates ld that the motor encoders measure (the
    integral of J Xd from the initial lengths), the state y, the gains array, and the six
    voltages to write."""
    kp, kd, v_max = gains[0], gains[1], gains[2]
    for i in range(6):
        v = kp * (reference[i] - l[i]) - kd * ld[i]
        voltage[i] = min(max(v, -v_max), v_max)


OPEN_LOOP, LEG_LOOP = 0, 1
"""Built-in controllers of ``run``: the input row is the voltage, or the reference of the leg loop."""


@numba.njit(**NJIT)
def _record_and_step(form, electrical, y, voltage, dt, step, n_steps, record_every,
                     b, gt, platform, leg, act, ws, stages, record, volt_record):
    """Evaluate f at step k's state, record it (every record_every steps), then finish the
    RK4 step unless k = n_steps."""
    k1, k2, k3, k4, tmp = stages
    ok = machine_derivative(form, electrical, y, voltage, b, gt, platform, leg, act, ws, k1)
    if step % record_every == 0:
        r = step // record_every
        record[r, :STATE_SIZE] = y
        record[r, CURRENT] = ws[8]
        record[r, LENGTHS] = ws[1]
        volt_record[r] = voltage
    if step == n_steps:
        return ok
    return ok and rk4_finish(form, electrical, y, voltage, dt, b, gt, platform, leg, act, ws,
                             k1, k2, k3, k4, tmp)


@numba.njit(**NJIT)
def _stages(n):
    return np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)


@numba.njit(**NJIT)
def run(form, electrical, controller, y, inputs, gains, dt, step0, step1, record_every,
        b, gt, platform, leg, act, record, volt_record):
    """Advance y in place through steps step0 .. step1 - 1 (the caller goes chunk by chunk).

    Step k sets the voltage from inputs[k], by ``controller`` (OPEN_LOOP or LEG_LOOP), held
    over the step (zero-order hold, like a digital controller); records the state (if k is
    a multiple of record_every) into row k // record_every of record, with its current and
    voltage; then integrates over [k dt, (k + 1) dt] unless k = len(inputs) (so the final
    chunk ends at len(inputs) + 1).  Returns -1, or the step that failed.
    """
    ws = new_workspace()
    stages = _stages(y.shape[0])
    voltage = np.zeros(6)
    n_steps = inputs.shape[0]
    for step in range(step0, step1):
        row = inputs[min(step, n_steps - 1)]
        if controller == OPEN_LOOP:
            voltage[:] = row
        else:
            leg_loop_voltage(step * dt, row, y[L_INT], y[LD_INT], y, gains, voltage)
        if not _record_and_step(form, electrical, y, voltage, dt, step, n_steps, record_every,
                                b, gt, platform, leg, act, ws, stages, record, volt_record):
            return step
    return -1


@numba.njit(error_model="numpy")
def run_custom(form, electrical, controller, y, inputs, gains, dt, step0, step1, record_every,
               b, gt, platform, leg, act, record, volt_record):
    """``run`` with a user's compiled controller(t, reference, l, ld, y, gains, voltage).

    Not cached: numba cannot cache a function that takes another as an argument."""
    ws = new_workspace()
    stages = _stages(y.shape[0])
    voltage = np.zeros(6)
    n_steps = inputs.shape[0]
    for step in range(step0, step1):
        controller(step * dt, inputs[min(step, n_steps - 1)], y[L_INT], y[LD_INT], y, gains, voltage)
        if not _record_and_step(form, electrical, y, voltage, dt, step, n_steps, record_every,
                                b, gt, platform, leg, act, ws, stages, record, volt_record):
            return step
    return -1
