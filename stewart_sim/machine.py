"""The whole machine: platform, legs, ball screws and DC motors driven by voltages (MODEL 7-8)."""
import sys
from dataclasses import dataclass, field

import numpy as np

from . import machine_core as core
from .actuators import Actuator
from .model import Model, _vector

ELECTRICAL = ("dynamic", "static")
CHUNK_STEPS = 20000


@dataclass(frozen=True)
class LegLoop:
    """Gains of the default per-leg position loop (MODEL 9; our choice, the paper gives none).

    V_i = clip(kp (l_ref_i - l_i) - kd ldot_i, +-voltage_limit), on the lengths the motor
    encoders measure.  With the paper's motor a volt drives a free leg at 2.7 mm/s, so
    kp = 40 V/mm closes the loop near 110 rad/s, seven times the experiments' highest
    frequency (5 pi rad/s); the 12 ms mechanical pole damps it, so no kd is needed.  The
    experiments' fastest legs need about 48 V (Exp. 2) and 60 V (Exp. 3): with a 60 V limit the
    loop saturates only while it catches the jump of the reference at t = 0 (Exp. 2 and 3,
    under 0.1 s) and for about 1 % of Exp. 3 after that.
    """
    kp: float = 40000.0           # V/m
    kd: float = 0.0               # V s/m
    voltage_limit: float = 60.0   # V

    def __post_init__(self):
        for name in ("kp", "kd", "voltage_limit"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0):
                raise ValueError(f"LegLoop.{name} must be a finite non-negative number, got {value!r}")
        if self.voltage_limit == 0:
            raise ValueError("LegLoop.voltage_limit must be positive")

    def vector(self):
        return np.array([self.kp, self.kd, self.voltage_limit])


@dataclass
class SimulationResult:
    """One row per record: t (s), x (m, rad), xd, current (A), voltage (V), leg lengths (m)
    from X by inverse kinematics, and the same integrated from ldd = J Xdd + Jdot Xd."""
    t: np.ndarray
    x: np.ndarray
    xd: np.ndarray
    current: np.ndarray
    voltage: np.ndarray
    leg_lengths: np.ndarray
    leg_lengths_integrated: np.ndarray
    reference: np.ndarray = field(default=None)

    def arrays(self):
        return {k: v for k, v in vars(self).items() if v is not None}


class Machine:
    """Model + six motor/ball-screw actuators; inputs are the six motor voltages.

    ``electrical="dynamic"`` keeps the motor current as a state (needs steps well under the
    ~104 us stability limit of the 37 us electrical pole); ``"static"`` neglects the
    inductance, i = (V - K_b w_m)/R, and allows steps of about a millisecond.
    """

    def __init__(self, model=None, electrical="dynamic", leg_loop=None):
        if electrical not in ELECTRICAL:
            raise ValueError(f"unknown electrical {electrical!r}; allowed: {', '.join(ELECTRICAL)}")
        self.model = Model() if model is None else model
        if not isinstance(self.model, Model):
            raise ValueError(f"model must be a Model, got {type(self.model).__name__}")
        self.electrical = electrical
        self.leg_loop = LegLoop() if leg_loop is None else leg_loop
        self.actuator = Actuator.from_params(self.model.params)
        self._act = self.actuator.vector()
        self._electrical = core.DYNAMIC if electrical == "dynamic" else core.STATIC

    def __repr__(self):
        return f"Machine({self.model!r}, electrical={self.electrical!r})"

    @property
    def max_step(self):
        """Largest stable RK4 step (s) for the electrical option."""
        return self.actuator.max_step(self.electrical)

    def initial_state(self, x0=None, xd0=None, current0=None):
        """The 30-entry state: X, Xd, currents, integrated leg lengths and rates."""
        model = self.model
        x0 = model.params.home_pose if x0 is None else model._pose(x0)
        xd0 = np.zeros(6) if xd0 is None else _vector("xd0", xd0)
        current0 = np.zeros(6) if current0 is None else _vector("current0", current0)
        y = np.empty(core.STATE_SIZE)
        y[core.X], y[core.XD], y[core.CURRENT] = x0, xd0, current0
        y[core.L_INT] = model.leg_lengths(x0)
        y[core.LD_INT] = model.jacobian(x0) @ xd0
        return y

    def derivative(self, y, voltage):
        """dy/dt of the 30-entry state under the six voltages (for scipy's solve_ivp)."""
        dy = np.empty(core.STATE_SIZE)
        ok = core.machine_derivative(self.model.form, self._electrical, np.asarray(y, dtype=float),
                                     _vector("voltage", voltage), *self._kernel_args(), core.new_workspace(), dy)
        if not ok:
            raise FloatingPointError(f"the task-space mass matrix is not positive definite at x = {y[:6]}")
        return dy

    def _kernel_args(self):
        _, b, gt, platform, leg = self.model.kernel_arguments
        return b, gt, platform, leg, self._act

    def check_step(self, dt):
        """ValueError unless 0 < dt <= the RK4 stability limit of the electrical option."""
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be a positive number of seconds, got {dt!r}")
        if dt > self.max_step:
            raise ValueError(
                f"dt = {dt:g} s is above the RK4 stability limit of {self.max_step:.3g} s for "
                f"electrical={self.electrical!r}"
                + (" (use a smaller step or electrical='static')" if self.electrical == "dynamic" else ""))

    def _run(self, controller, inputs, dt, y, record_every, gains, progress):
        self.check_step(dt)
        record_every = int(record_every)
        if record_every < 1:
            raise ValueError(f"record_every must be a positive integer, got {record_every}")
        n_steps = inputs.shape[0]
        n_records = n_steps // record_every + 1
        record = np.empty((n_records, core.RECORD_SIZE))
        volt_record = np.empty((n_records, 6))
        bar = _progress_bar(n_steps, progress)
        runner = core.run if isinstance(controller, int) else core.run_custom
        for step0 in range(0, n_steps + 1, CHUNK_STEPS):
            step1 = min(step0 + CHUNK_STEPS, n_steps + 1)
            failed = runner(self.model.form, self._electrical, controller, y, inputs, gains, float(dt),
                            step0, step1, record_every, *self._kernel_args(), record, volt_record)
            if failed >= 0:
                raise FloatingPointError(
                    f"the simulation failed at step {failed} (t = {failed * dt:.6g} s): the state is not "
                    f"finite or the mass matrix is not positive definite")
            if bar is not None:
                bar.update(min(step1, n_steps) - step0)
        if bar is not None:
            bar.close()
        return SimulationResult(
            t=np.arange(n_records) * record_every * dt, x=record[:, core.X].copy(),
            xd=record[:, core.XD].copy(), current=record[:, core.CURRENT].copy(), voltage=volt_record,
            leg_lengths=record[:, core.LENGTHS].copy(), leg_lengths_integrated=record[:, core.L_INT].copy())

    def simulate(self, voltages, dt, x0=None, xd0=None, current0=None, record_every=1, progress=None):
        """Run under voltages (n_steps, 6) V, each row held over one step of dt seconds."""
        voltages = _rows("voltages", voltages)
        y = self.initial_state(x0, xd0, current0)
        return self._run(core.OPEN_LOOP, voltages, dt, y, record_every, np.zeros(3), progress)

    def track(self, reference_lengths, dt, controller=None, record_every=1, x0=None, xd0=None,
              current0=None, gains=None, progress=None):
        """Follow reference leg lengths (n_steps, 6) m through a per-leg loop.

        ``controller`` is None for the default LegLoop, or a numba-compiled function
        ``controller(t, reference, l, ld, y, gains, voltage)`` (see
        ``machine_core.leg_loop_voltage``) with ``gains`` a float array of its own.
        """
        reference = _rows("reference_lengths", reference_lengths)
        if controller is None:
            controller, gains = core.LEG_LOOP, self.leg_loop.vector()
        elif not hasattr(controller, "py_func"):
            raise ValueError("controller must be a numba.njit function (see machine_core.leg_loop_voltage)")
        gains = np.zeros(0) if gains is None else np.ascontiguousarray(gains, dtype=float)
        y = self.initial_state(x0, xd0, current0)
        result = self._run(controller, reference, dt, y, record_every, gains, progress)
        result.reference = np.vstack([reference, reference[-1:]])[::int(record_every)]
        return result


    def solve(self, inputs, dt, tracking=False, method="Radau", rtol=1e-10, atol=1e-12, x0=None, xd0=None,
              current0=None, record_every=1):
        """The same run as ``simulate`` (or ``track``, with tracking=True) by scipy's solve_ivp.

        Each step's voltage is held over [k dt, (k + 1) dt] exactly as in the fixed-step loop,
        so solve_ivp integrates step by step: one call per step.  Meant for checking the
        fixed-step results and for stiff runs with few steps; ``method`` is any of
        solve_ivp's (a stiff one: Radau, BDF).
        """
        from scipy.integrate import solve_ivp

        inputs = _rows("inputs", inputs)
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be a positive number of seconds, got {dt!r}")
        y = self.initial_state(x0, xd0, current0)
        n_steps = inputs.shape[0]
        records = []
        voltage = np.empty(6)
        gains = self.leg_loop.vector()
        for step in range(n_steps + 1):
            row = inputs[min(step, n_steps - 1)]
            if tracking:
                core.leg_loop_voltage(step * dt, row, y[core.L_INT], y[core.LD_INT], y, gains, voltage)
            else:
                voltage[:] = row
            if self._electrical == core.STATIC:
                y[core.CURRENT] = self._static_current(y, voltage)
            if step % record_every == 0:
                records.append((y.copy(), voltage.copy()))
            if step == n_steps:
                break
            v = voltage.copy()
            sol = solve_ivp(lambda t, z: self.derivative(z, v), (step * dt, (step + 1) * dt), y,
                            method=method, rtol=rtol, atol=atol)
            if not sol.success:
                raise FloatingPointError(f"solve_ivp failed at step {step}: {sol.message}")
            y = sol.y[:, -1].copy()
        state = np.array([r for r, _ in records])
        return SimulationResult(
            t=np.arange(len(records)) * record_every * dt, x=state[:, core.X], xd=state[:, core.XD],
            current=state[:, core.CURRENT], voltage=np.array([v for _, v in records]),
            leg_lengths=np.array([self.model.leg_lengths(x) for x in state[:, core.X]]),
            leg_lengths_integrated=state[:, core.L_INT])

    def _static_current(self, y, voltage):
        a = self.actuator
        ld = self.model.jacobian(y[core.X]) @ y[core.XD]
        return (voltage - a.K_b * a.motor_speed_per_leg_speed * ld) / a.R


def _rows(name, value):
    arr = np.ascontiguousarray(value, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != 6 or arr.shape[0] < 1:
        raise ValueError(f"{name} must have shape (n_steps, 6), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    return arr


def _progress_bar(n_steps, progress):
    """A tqdm bar for long runs on a terminal (progress=None decides by the terminal)."""
    if progress is None:
        progress = sys.stderr.isatty() and n_steps > 5 * CHUNK_STEPS
    if not progress:
        return None
    from tqdm import tqdm
    return tqdm(total=n_steps, unit="step", unit_scale=True, leave=False)
