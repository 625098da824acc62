"""Compiled right-hand side and fixed-step RK4 loops of the whole machine (derivation §8).

State y (STATE_SIZE = 30), in named slices: the pose X, its rate XD, the motor currents
CURRENT, then the leg lengths and rates got by integrating ldd = J Xdd + Jdot Xd
(LENGTH_INTEGRATED, RATE_INTEGRATED), as the paper's Figure 9 does.  Input: the six motor
voltages.  The electrical option (actuators.ELECTRICAL) "dynamic" keeps the current as a state
(L di/dt = V - R i - K_b w_m); "static" neglects the inductance (i = (V - K_b w_m)/R: the
current slots of y then stay put, and records hold the current of that formula).

A step k, in every integrator (``run``, ``run_custom``, and ``Machine``'s solve_ivp path):
the controller sets the voltage from input row k at t = k dt, held over the step (zero-order
hold); the state is evaluated and, if k is a multiple of record_every, recorded; then it is
integrated over [k dt, (k + 1) dt], unless k is the last input row + 1.
"""
import math
from typing import NamedTuple

import numpy as np

from .actuators import DYNAMIC, Actuator
from .compiled_cache import njit
from .controllers import LEG_LOOP, OPEN_LOOP
from .mechanics import ModelData, Workspace, cholesky_solve, machine_terms, new_workspace

X, XD, CURRENT = slice(0, 6), slice(6, 12), slice(12, 18)
LENGTH_INTEGRATED, RATE_INTEGRATED = slice(18, 24), slice(24, 30)
STATE_SIZE = 30
LENGTH_FROM_POSE = slice(30, 36)
"""A record row is the state (its current slots holding the current), then l from X."""
RECORD_SIZE = 36


class MachineData(NamedTuple):
    """What the machine's compiled code needs besides the state."""
    model: ModelData
    electrical: int       # index in actuators.ELECTRICAL
    actuator: Actuator


class MachineWorkspace(NamedTuple):
    terms: Workspace      # the model's terms at the evaluated state
    ld: np.ndarray        # (6,) leg rates J Xd
    current: np.ndarray   # (6,) motor currents


@njit()
def new_machine_workspace():
    return MachineWorkspace(new_workspace(), np.empty(6), np.empty(6))


@njit()
def static_current(act, voltage, ld, current):
    """i = (V - K_b w_m) / R with w_m = (2 pi n / p) ldot: the inductance neglected."""
    for i in range(6):
        current[i] = (voltage[i] - act.K_b * act.motor_speed_per_leg_speed * ld[i]) / act.R


@njit()
def machine_derivative(machine, y, voltage, ws, dy):
    """dy = f(y, V), the SPD task-space form of derivation §8:
    (M + J^T (M_a/K_a) J) Xdd = J^T (K_t i/K_a - (M_a/K_a) Jdot Xd - (N_a/K_a) J Xd) - V_m Xd - G.
    Also leaves l (from X), ldot and the current in ws.  False if the matrix is not SPD."""
    _, electrical, act = machine
    terms, ld, current = ws
    _, _, J, jdot_xd, M, c, G = terms
    machine_terms(machine.model, y[X], y[XD], terms)
    mass = act.M_a / act.K_a
    damping = act.N_a / act.K_a
    back_emf_per_rate = act.K_b * act.motor_speed_per_leg_speed
    xd, current_state, current_rate = y[XD], y[CURRENT], dy[CURRENT]
    for i in range(6):
        s = 0.0
        for k in range(6):
            s += J[i, k] * xd[k]
        ld[i] = s
    if electrical == DYNAMIC:
        for i in range(6):
            current[i] = current_state[i]
            current_rate[i] = (voltage[i] - act.R * current_state[i] - back_emf_per_rate * ld[i]) / act.L
    else:
        static_current(act, voltage, ld, current)
        current_rate[:] = 0.0
    xdd = dy[XD]
    for k in range(6):
        s = -c[k] - G[k]
        for i in range(6):
            s += J[i, k] * (act.K_t * current[i] / act.K_a - mass * jdot_xd[i] - damping * ld[i])
        xdd[k] = s
        for j in range(k, 6):
            s = 0.0
            for i in range(6):
                s += J[i, k] * J[i, j]
            M[k, j] += mass * s
            M[j, k] = M[k, j]
    ok = cholesky_solve(M, xdd)
    dy[X] = xd
    dy[LENGTH_INTEGRATED] = y[RATE_INTEGRATED]
    rate_of_rate = dy[RATE_INTEGRATED]
    for i in range(6):
        s = jdot_xd[i]
        for k in range(6):
            s += J[i, k] * xdd[k]
        rate_of_rate[i] = s
    return ok


@njit()
def derivative_at(machine, y, voltage):
    """(dy, ok) of machine_derivative, for calls from Python."""
    dy = np.empty(y.shape[0])
    ok = machine_derivative(machine, y, voltage, new_machine_workspace(), dy)
    return dy, ok


@njit()
def rk4_finish(machine, y, voltage, dt, ws, stages):
    """Complete an RK4 step of y in place, given k1 = f(y) in stages[0]; the voltage is held
    over the step.  False on failure."""
    k1, k2, k3, k4, tmp = stages
    n = y.shape[0]
    for m in range(n):
        tmp[m] = y[m] + 0.5 * dt * k1[m]
    ok = machine_derivative(machine, tmp, voltage, ws, k2)
    for m in range(n):
        tmp[m] = y[m] + 0.5 * dt * k2[m]
    ok &= machine_derivative(machine, tmp, voltage, ws, k3)
    for m in range(n):
        tmp[m] = y[m] + dt * k3[m]
    ok &= machine_derivative(machine, tmp, voltage, ws, k4)
    finite = True
    for m in range(n):
        y[m] += dt / 6.0 * (k1[m] + 2.0 * k2[m] + 2.0 * k3[m] + k4[m])
        finite &= math.isfinite(y[m])
    return ok and finite


@njit()
def leg_loop_voltage(t, reference, l, ld, y, gains, voltage):
    """The default per-leg position loop (derivation §9): V = clip(Kp (l_ref - l) - Kd ldot, +-V_max),
    gains = [kp, kd, voltage_limit] (controllers.LegLoop)."""
    kp, kd, v_max = gains[0], gains[1], gains[2]
    for i in range(6):
        v = kp * (reference[i] - l[i]) - kd * ld[i]
        voltage[i] = min(max(v, -v_max), v_max)


@njit()
def controller_voltage(controller, t, row, y, gains, voltage):
    """The voltage of a built-in controller (its index in controllers.CONTROLLERS)."""
    if controller == OPEN_LOOP:
        voltage[:] = row
    elif controller == LEG_LOOP:
        leg_loop_voltage(t, row, y[LENGTH_INTEGRATED], y[RATE_INTEGRATED], y, gains, voltage)


@njit()
def input_row(inputs, step):
    """The input row of step k: the last row is held for the final evaluation."""
    return inputs[min(step, inputs.shape[0] - 1)]


@njit()
def evaluate_and_record(machine, y, voltage, step, record_every, ws, k1, record, volt_record):
    """k1 = f(y) at step k; record the state (if k is a multiple of record_every) into row
    k // record_every, with its current, its leg lengths from X and its voltage."""
    ok = machine_derivative(machine, y, voltage, ws, k1)
    if step % record_every == 0:
        r = step // record_every
        record[r, :STATE_SIZE] = y
        record[r, CURRENT] = ws.current
        record[r, LENGTH_FROM_POSE] = ws.terms.l
        volt_record[r] = voltage
    return ok


@njit()
def new_stages(n):
    """RK4's k1..k4 and its intermediate state."""
    return np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)


@njit()
def run(machine, controller, y, inputs, gains, dt, step0, step1, record_every, record, volt_record):
    """Advance y in place through steps step0 .. step1 - 1 (the caller goes chunk by chunk),
    with a built-in controller (see the module's docstring for a step).  The last chunk ends at
    len(inputs) + 1.  Returns -1, or the step that failed."""
    ws = new_machine_workspace()
    stages = new_stages(y.shape[0])
    voltage = np.zeros(6)
    n_steps = inputs.shape[0]
    for step in range(step0, step1):
        controller_voltage(controller, step * dt, input_row(inputs, step), y, gains, voltage)
        ok = evaluate_and_record(machine, y, voltage, step, record_every, ws, stages[0], record, volt_record)
        if ok and step < n_steps:
            ok = rk4_finish(machine, y, voltage, dt, ws, stages)
        if not ok:
            return step
    return -1


@njit(cache=False)
def run_custom(machine, controller, y, inputs, gains, dt, step0, step1, record_every, record, volt_record):
    """``run`` with a user's compiled controller(t, row, l, ld, y, gains, voltage).

    Not cached: numba cannot cache a function that takes another as an argument."""
    ws = new_machine_workspace()
    stages = new_stages(y.shape[0])
    voltage = np.zeros(6)
    n_steps = inputs.shape[0]
    for step in range(step0, step1):
        controller(step * dt, input_row(inputs, step), y[LENGTH_INTEGRATED], y[RATE_INTEGRATED], y, gains,
                   voltage)
        ok = evaluate_and_record(machine, y, voltage, step, record_every, ws, stages[0], record, volt_record)
        if ok and step < n_steps:
            ok = rk4_finish(machine, y, voltage, dt, ws, stages)
        if not ok:
            return step
    return -1
