"""The whole machine: platform, legs, ball screws and DC motors driven by voltages (derivation §7-8)."""
import sys
from dataclasses import dataclass, field

import numpy as np

from . import machine_core as core
from .actuators import ELECTRICAL, Actuator, electrical_index
from .checks import count, positive_step, rows, vector
from .controllers import CONTROLLERS, LEG_LOOP, OPEN_LOOP, LegLoop
from .model import Model

CHUNK_STEPS = 20000
"""Steps per compiled call: the progress bar and Ctrl-C act between chunks."""
INTEGRATORS = ("RK4", "RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA")
"""RK4: the compiled fixed-step loop; the others: scipy's solve_ivp, one call per step."""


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
    reference: np.ndarray | None = field(default=None)

    def arrays(self) -> dict:
        return {k: v for k, v in vars(self).items() if v is not None}


class Machine:
    """Model + six motor/ball-screw actuators; inputs are the six motor voltages.

    ``electrical`` is one of ``actuators.ELECTRICAL``: "dynamic" keeps the motor current as a
    state (needs steps well under the ~104 us stability limit of the 37 us electrical pole);
    "static" neglects the inductance, i = (V - K_b w_m)/R, and allows steps of about a
    millisecond.  ``leg_loop``: the gains of the default controller of ``track``.
    """

    def __init__(self, model: Model | None = None, electrical: str = "dynamic", leg_loop: LegLoop | None = None):
        self.model = Model() if model is None else model
        if not isinstance(self.model, Model):
            raise ValueError(f"model must be a Model, got {type(self.model).__name__}")
        self.leg_loop = LegLoop() if leg_loop is None else leg_loop
        if not isinstance(self.leg_loop, LegLoop):
            raise ValueError(f"leg_loop must be a LegLoop, got {type(self.leg_loop).__name__}")
        self.electrical = electrical
        self.actuator = Actuator.from_params(self.model.params)
        self.data = core.MachineData(self.model.data, electrical_index(electrical), self.actuator)
        """The machine's constants as compiled code takes them (machine_core.MachineData)."""

    def __repr__(self):
        return f"Machine({self.model!r}, electrical={self.electrical!r})"

    @property
    def max_step(self) -> float:
        """Largest stable RK4 step (s) for the electrical option."""
        return self.actuator.max_step(self.electrical)

    def initial_state(self, x0=None, xd0=None, current0=None) -> np.ndarray:
        """The 30-entry state: X, Xd, currents, integrated leg lengths and rates."""
        model = self.model
        x0 = model.params.home_pose if x0 is None else model._pose(x0)
        xd0 = np.zeros(6) if xd0 is None else vector("xd0", xd0)
        current0 = np.zeros(6) if current0 is None else vector("current0", current0)
        y = np.empty(core.STATE_SIZE)
        y[core.X], y[core.XD], y[core.CURRENT] = x0, xd0, current0
        y[core.LENGTH_INTEGRATED] = model.leg_lengths(x0)
        y[core.RATE_INTEGRATED] = model.jacobian(x0) @ xd0
        return y

    def derivative(self, y, voltage) -> np.ndarray:
        """dy/dt of the 30-entry state under the six voltages."""
        y = vector("y", y, core.STATE_SIZE)
        dy, ok = core.derivative_at(self.data, y, vector("voltage", voltage))
        if not ok:
            raise FloatingPointError(f"the task-space mass matrix is not positive definite at x = {y[core.X]}")
        return dy

    def check_step(self, dt) -> float:
        """dt, or ValueError unless 0 < dt <= the RK4 stability limit of the electrical option."""
        dt = positive_step(dt)
        if dt > self.max_step:
            raise ValueError(
                f"dt = {dt:g} s is above the RK4 stability limit of {self.max_step:.3g} s for "
                f"electrical={self.electrical!r}"
                + (" (use a smaller step or electrical='static')" if self.electrical == "dynamic" else ""))
        return dt

    # -- runs -------------------------------------------------------------------------
    def simulate(self, voltages, dt, x0=None, xd0=None, current0=None, record_every=1, progress=None,
                 method="RK4", rtol=1e-10, atol=1e-12) -> SimulationResult:
        """Run under voltages (n_steps, 6) V, each row held over one step of dt seconds.

        ``method``: "RK4" (compiled fixed step) or one of solve_ivp's (``INTEGRATORS``), with
        the same steps and records: for checking the fixed-step results and stiff runs with few
        steps (a stiff method: Radau, BDF), to ``rtol``/``atol``.
        """
        voltages = rows("voltages", voltages)
        y = self.initial_state(x0, xd0, current0)
        return self._run(OPEN_LOOP, voltages, dt, y, record_every, np.zeros(0), progress, method, rtol, atol)

    def track(self, reference_lengths, dt, controller=None, record_every=1, x0=None, xd0=None,
              current0=None, gains=None, progress=None, method="RK4", rtol=1e-10, atol=1e-12) -> SimulationResult:
        """Follow reference leg lengths (n_steps, 6) m through a controller.

        ``controller`` is None or "leg-loop" for the default LegLoop, or a numba-compiled
        function ``controller(t, reference, l, ld, y, gains, voltage)`` (see
        ``stewart_sim.controllers``) with ``gains`` a float array of its own.  ``method`` as
        in ``simulate``.
        """
        reference = rows("reference_lengths", reference_lengths)
        if controller is None or controller == "leg-loop":
            controller, gains = LEG_LOOP, self.leg_loop.vector()
        elif isinstance(controller, str):
            raise ValueError(f"unknown controller {controller!r} for track; allowed: leg-loop "
                             f"(of {', '.join(CONTROLLERS)}) or a numba function")
        elif not hasattr(controller, "py_func"):
            raise ValueError("controller must be a numba.njit function (see stewart_sim.controllers)")
        gains = np.zeros(0) if gains is None else np.ascontiguousarray(gains, dtype=float)
        y = self.initial_state(x0, xd0, current0)
        result = self._run(controller, reference, dt, y, record_every, gains, progress, method, rtol, atol)
        result.reference = np.vstack([reference, reference[-1:]])[::record_every]
        return result

    def _run(self, controller, inputs, dt, y, record_every, gains, progress, method, rtol, atol):
        dt = self.check_step(dt) if method == "RK4" else positive_step(dt)
        record_every = count(record_every, "record_every", minimum=1)
        if method not in INTEGRATORS:
            raise ValueError(f"unknown method {method!r}; allowed: {', '.join(INTEGRATORS)}")
        n_steps = inputs.shape[0]
        n_records = n_steps // record_every + 1
        record = np.empty((n_records, core.RECORD_SIZE))
        volt_record = np.empty((n_records, 6))
        if method == "RK4":
            self._rk4(controller, inputs, dt, y, record_every, gains, progress, record, volt_record)
        else:
            self._solve_ivp(controller, inputs, dt, y, record_every, gains, method, rtol, atol, record,
                            volt_record)
        return SimulationResult(
            t=np.arange(n_records) * record_every * dt, x=record[:, core.X].copy(),
            xd=record[:, core.XD].copy(), current=record[:, core.CURRENT].copy(), voltage=volt_record,
            leg_lengths=record[:, core.LENGTH_FROM_POSE].copy(),
            leg_lengths_integrated=record[:, core.LENGTH_INTEGRATED].copy())

    def _rk4(self, controller, inputs, dt, y, record_every, gains, progress, record, volt_record):
        """The compiled loop, chunk by chunk."""
        n_steps = inputs.shape[0]
        runner = core.run_custom if hasattr(controller, "py_func") else core.run
        bar = _progress_bar(n_steps, progress)
        try:
            for step0 in range(0, n_steps + 1, CHUNK_STEPS):
                step1 = min(step0 + CHUNK_STEPS, n_steps + 1)
                failed = runner(self.data, controller, y, inputs, gains, dt, step0, step1, record_every, record,
                                volt_record)
                if failed >= 0:
                    raise _failure(failed, dt)
                if bar is not None:
                    bar.update(min(step1, n_steps) - step0)
        finally:
            if bar is not None:
                bar.close()

    def _solve_ivp(self, controller, inputs, dt, y, record_every, gains, method, rtol, atol, record,
                   volt_record):
        """The same steps as the compiled loop, each integrated by scipy's solve_ivp."""
        from scipy.integrate import solve_ivp

        n_steps = inputs.shape[0]
        ws = core.new_machine_workspace()
        k1 = np.empty(core.STATE_SIZE)
        voltage = np.zeros(6)
        for step in range(n_steps + 1):
            row = core.input_row(inputs, step)
            if hasattr(controller, "py_func"):
                controller(step * dt, row, y[core.LENGTH_INTEGRATED], y[core.RATE_INTEGRATED], y, gains, voltage)
            else:
                core.controller_voltage(controller, step * dt, row, y, gains, voltage)
            if not core.evaluate_and_record(self.data, y, voltage, step, record_every, ws, k1, record,
                                            volt_record):
                raise _failure(step, dt)
            if step == n_steps:
                break
            held = voltage.copy()
            sol = solve_ivp(lambda t, z: self.derivative(z, held), (step * dt, (step + 1) * dt), y,
                            method=method, rtol=rtol, atol=atol)
            if not sol.success:
                raise FloatingPointError(f"solve_ivp failed at step {step}: {sol.message}")
            y[:] = sol.y[:, -1]


def _failure(step, dt):
    return FloatingPointError(
        f"the simulation failed at step {step} (t = {step * dt:.6g} s): the state is not finite or the "
        f"mass matrix is not positive definite")


def _progress_bar(n_steps, progress):
    """A tqdm bar for long runs on a terminal (progress=None decides by the terminal)."""
    if progress is None:
        progress = sys.stderr.isatty() and n_steps > 5 * CHUNK_STEPS
    if not progress:
        return None
    from tqdm import tqdm
    return tqdm(total=n_steps, unit="step", unit_scale=True, leave=False)


__all__ = ["Machine", "SimulationResult", "ELECTRICAL", "INTEGRATORS"]
