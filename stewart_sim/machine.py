"""The whole machine: platform, legs, ball screws and DC motors driven by voltages (derivation §7-8)."""
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np

from . import machine_core as core
from .actuators import ELECTRICAL, RK4_STABILITY_LIMIT, Actuator, electrical_index
from .checks import count, finite_result, pose_text, positive_step, real_number, rows, vector
from . import control_laws, references
from .controllers import (CONTROLLERS, LEG_LOOP, OPEN_LOOP, LegLoop, PythonController, UserController, controller_index,
                          controller_of, sample_steps)
from .generated_code import choice
from .model import GIMBAL_COS_LIMIT, SINGULARITY_LIMIT, Model

CHUNK_STEPS = 20000
"""Steps per compiled call: inputs are evaluated, the progress bar and Ctrl-C act between chunks."""
END_STOPS = ("spring", "error")
"""What a leg's end stop does: push back (a stiff spring and damper, Params.end_stop_*), or
stop the run with an error naming the leg and the time."""
MAX_STEPS = 10**9
"""Runs of more steps are refused (a step takes about 10 us: 10^9 steps are about 3 hours)."""
MAX_RECORD_BYTES = 2 * 1024**3
"""Runs whose records would take more memory than this are refused before allocating."""
OVERRUN_M = 0.005
"""A leg this far past its end stop means the stop cannot hold the load: the run stops."""
REASONS = {
    core.NOT_FINITE: "the state is not finite or the mass matrix is not positive definite",
    core.NOT_SPD: "the task-space mass matrix is not positive definite",
    core.GIMBAL: "the pose reached the gimbal lock of the Euler angles",
    core.SINGULAR: "the pose reached a singularity (scaled Jacobian's condition number above the limit)",
    core.END_STOP: "a leg reached its end stop",
    core.CONTROL_FK: "the controller's forward kinematics of the encoder or reference lengths did not converge",
    core.CONTROL_SINGULAR: "the controller met a singular Jacobian",
}
CONTROL_FAILURES = (core.CONTROL_FK, core.CONTROL_SINGULAR)
BUILTIN_LOOPS = (OPEN_LOOP, LEG_LOOP)
"""Controllers that ``machine_core.run`` runs; the model-based ones go through ``run_model_based``."""
"""Reasons to stop found by the controller, before the step is recorded."""
INTEGRATORS = ("RK4", "RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA")
"""RK4: the compiled fixed-step loop; the others: scipy's solve_ivp, one call per step."""
MIN_RTOL = 1e-13
"""Tighter relative tolerances than this are below double precision: solve_ivp would grind."""
MIN_ATOL = 1e-15
"""Smaller absolute tolerances than this ask for more than double precision of a state near 0."""
MAX_EVALUATIONS_PER_STEP = 100000
"""solve_ivp is stopped when one step of dt takes more evaluations than this (a stiff or
diverging run that would grind for hours)."""


class SimulationError(FloatingPointError):
    """A run that stopped: the message names the time, the pose and why; ``result`` holds the
    records up to there."""

    def __init__(self, message, result):
        super().__init__(message)
        self.result = result


@dataclass
class SimulationResult:
    """One row per record (every record_every steps, and always the final state): t (s), x (m,
    rad), xd, current (A), voltage (V), leg lengths (m) from X by inverse kinematics, and the same
    integrated from ldd = J Xdd + Jdot Xd.  ``events``: what happened on the way (end stops,
    voltage saturation; see ``Machine.events``)."""
    t: np.ndarray
    x: np.ndarray
    xd: np.ndarray
    current: np.ndarray
    voltage: np.ndarray
    leg_lengths: np.ndarray
    leg_lengths_integrated: np.ndarray
    reference: np.ndarray | None = field(default=None)
    events: dict = field(default_factory=dict)

    def arrays(self) -> dict:
        return {k: v for k, v in vars(self).items() if v is not None and k != "events"}


class Machine:
    """Model + six motor/ball-screw actuators; inputs are the six motor voltages.

    ``electrical`` is one of ``actuators.ELECTRICAL``: "dynamic" keeps the motor current as a
    state (needs steps well under the ~104 us stability limit of the 37 us electrical pole);
    "static" neglects the inductance, i = (V - K_b w_m)/R, and allows steps of about a
    millisecond.  ``leg_loop``: the gains of the default controller of ``track``.
    """

    def __init__(self, model: Model | None = None, electrical: str = "dynamic", leg_loop: LegLoop | None = None,
                 end_stops: str = "spring"):
        self.model = Model() if model is None else model
        if not isinstance(self.model, Model):
            raise ValueError(f"model must be a Model, got {type(self.model).__name__}")
        self.leg_loop = LegLoop() if leg_loop is None else leg_loop
        if not isinstance(self.leg_loop, LegLoop):
            raise ValueError(f"leg_loop must be a LegLoop, got {type(self.leg_loop).__name__}")
        electrical_index(electrical)
        choice("end_stops", end_stops, END_STOPS)
        self.electrical = electrical
        self.end_stops = end_stops
        p = self.model.params
        self.actuator = Actuator.from_params(p)
        if not self.actuator.reflected_mass > 0:
            raise ValueError("Params.motor_inertia and Params.screw_inertia are both 0: the actuator needs "
                             "inertia (the end stops and the static electrical model divide by it)")
        home = self.model.leg_lengths(p.home_pose)
        self.leg_limits = (home - p.leg_travel, home + p.leg_travel)
        """(min, max) leg lengths, m: the end stops."""
        if not (math.isfinite(self.max_step) and self.max_step > 0):
            raise ValueError("Params: the actuator's poles (inertia, damping, electrical constants) are out of the "
                             f"range of floats: no RK4 step is stable (max_step = {self.max_step!r})")
        if not self.leg_limits[0].min() > 0:
            raise ValueError(f"Params.leg_travel = {p.leg_travel:g} m is longer than a leg at home")
        limits = core.Limits(
            self.leg_limits[0], self.leg_limits[1], p.end_stop_stiffness, p.end_stop_damping,
            core.SPRING if end_stops == "spring" else core.ERROR, OVERRUN_M, self.model.angular_velocity == "paper",
            GIMBAL_COS_LIMIT, self.model.characteristic_length, SINGULARITY_LIMIT, self.leg_loop.voltage_limit)
        self.data = core.MachineData(self.model.data, electrical_index(electrical), self.actuator, limits,
                                     self.model.kinematic_data)
        """The machine's constants as compiled code takes them (machine_core.MachineData)."""

    def __repr__(self):
        return f"Machine({self.model!r}, electrical={self.electrical!r})"

    @property
    def max_step(self) -> float:
        """Largest stable RK4 step (s): the electrical option's fastest pole (with friction, its
        slope at rest (F_c + F_s)/v_eps as a damping on the reflected actuator mass included:
        ``Actuator.fastest_pole``), and an end stop's (its spring and damper on that mass)."""
        p, m = self.model.params, self.actuator.reflected_mass
        with np.errstate(all="ignore"):
            try:
                stop_pole = max(abs(r) for r in np.roots([m, p.end_stop_damping, p.end_stop_stiffness]))
                step = min(self.actuator.max_step(self.electrical), RK4_STABILITY_LIMIT / stop_pole)
            except (ZeroDivisionError, OverflowError, ValueError, np.linalg.LinAlgError):
                return math.nan
        return float(step)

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
        return finite_result("Machine.derivative", y[core.X], dy)

    def check_step(self, dt) -> float:
        """dt, or ValueError unless 0 < dt <= the RK4 stability limit of the electrical option."""
        dt = positive_step(dt)
        if dt > self.max_step:
            raise ValueError(
                f"dt = {dt:g} s is above the RK4 stability limit of {self.max_step:.3g} s for "
                f"electrical={self.electrical!r}" + self._step_hint())
        return dt

    def _step_hint(self):
        """What sets max_step, for check_step's message."""
        act = self.actuator
        if act.friction_pole != 0 and RK4_STABILITY_LIMIT / abs(act.friction_pole) <= 2 * self.max_step:
            p = self.model.params
            return (f" (the friction's slope at rest, (coulomb_friction + stribeck_friction)/"
                    f"friction_smoothing_velocity = {act.friction_slope:.3g} N s/m on the {act.reflected_mass:.3g} kg "
                    f"reflected mass, is a pole at {act.friction_pole:.3g} 1/s: use a smaller step or a larger "
                    f"Params.friction_smoothing_velocity than {p.friction_smoothing_velocity:g} m/s)")
        return " (use a smaller step or electrical='static')" if self.electrical == "dynamic" else ""
        return dt

    # -- runs -------------------------------------------------------------------------
    def linearize(self, x=None, xd=None, current=None, voltage=None):
        """The machine linearized about a state, voltages in, leg lengths and currents out
        (linearization.linearize_machine: exact, by complex step through the kernels)."""
        from .linearization import linearize_machine
        return linearize_machine(self, x, xd, current, voltage)

    def encoder_poses(self, result) -> np.ndarray:
        """The poses the encoders report: forward kinematics of ``result.leg_lengths_integrated``
        (from the first recorded pose), what a real controller knows of the platform."""
        if not isinstance(result, SimulationResult) or len(result.t) == 0:
            raise ValueError(f"result must be a SimulationResult with records, got {type(result).__name__}")
        return self.model.forward_kinematics(result.leg_lengths_integrated, x0=result.x[0])

    def simulate(self, voltages, dt, x0=None, xd0=None, current0=None, record_every=1, progress=None,
                 method="RK4", rtol=1e-10, atol=1e-12, n_steps=None, records_to=None) -> SimulationResult:
        """Run under motor voltages, each held over one step of dt seconds: an (n_steps, 6)
        array in V, or a function of the step times t (m,) returning (m, 6) volts, evaluated
        chunk by chunk (then give ``n_steps``), so that no (n_steps, 6) array is needed.

        ``method``: "RK4" (compiled fixed step) or one of solve_ivp's (``INTEGRATORS``), with
        the same steps and records: for checking the fixed-step results and stiff runs with few
        steps (a stiff method: Radau, BDF), to ``rtol``/``atol``.

        ``records_to``: a path prefix; the records then stream into ``<prefix>.records.npy``
        (the state rows) and ``<prefix>.voltages.npy`` as the run goes, and the result's arrays
        are views of those files, so a long run's records need not fit in memory.
        """
        inputs, n_steps = _inputs("voltages", voltages, n_steps, dt)
        y = self.initial_state(x0, xd0, current0)
        return self._run(_Control(OPEN_LOOP, None, np.zeros(0)), inputs, n_steps, dt, y, record_every, progress,
                         method, rtol, atol, records_to=records_to)

    def track(self, reference, dt, controller=None, record_every=1, x0=None, xd0=None,
              current0=None, gains=None, progress=None, method="RK4", rtol=1e-10, atol=1e-12,
              n_steps=None, records_to=None) -> SimulationResult:
        """Follow a reference through a controller.  ``reference``: a trajectory
        (stewart_sim.trajectories: poses, or leg lengths), saturated to the stroke
        (references.reference_rows; n_steps defaults to its end_time); or reference leg lengths as
        an (n_steps, 6) array in m, or a function of the step times (see ``simulate``), or rows
        [l, ld, ldd] (n_steps, 18) for the model-based controllers.

        ``controller``: None or "leg-loop" for the machine's LegLoop; a built-in's name
        ("computed-torque", "passivity", "feedforward-pd", with its default gains) or its gains
        object (LegLoop, ComputedTorque, PassivityBased, FeedforwardPD); a
        ``controllers.UserController`` (a numba function, given ``gains``); or a
        ``controllers.PythonController``.  ``method`` and ``records_to`` as in ``simulate``.
        """
        control = self._control(controller, gains)
        trajectory = reference if references.is_trajectory(reference) else None
        if trajectory is not None:
            end = getattr(trajectory, "end_time", None)
            if n_steps is None and end is not None:
                n_steps = max(1, int(round(end / positive_step(dt))))
            if n_steps is None:
                raise ValueError("n_steps must be given for a trajectory that does not end (end_time None)")
            width = control_laws.REFERENCE_WIDTH if control.code is None else control.width   # users get it all
            def reference(t):
                return references.reference_rows(self.model, trajectory, t, width)
        inputs, n_steps = _inputs("reference", reference, n_steps, dt, widths=(6, control_laws.REFERENCE_WIDTH))
        width = _rows_at(inputs, np.array([0]), dt).shape[1]
        if width < control.width:
            raise ValueError(f"the controller {control.name!r} needs reference rows [l, ld, ldd] "
                             f"({control.width} columns): give a trajectory (stewart_sim.trajectories), not "
                             "leg lengths alone")
        y = self.initial_state(x0, xd0, current0)
        result = self._run(control, inputs, n_steps, dt, y, record_every, progress, method, rtol, atol,
                           tracking=True, records_to=records_to)
        if trajectory is not None:
            result.events["reference_clipped"] = references.reference_clipping(self.model, trajectory, dt, n_steps)
        return result

    def _control(self, controller, gains):
        """The controller of ``track`` as a _Control."""
        if controller is None:
            controller = self.leg_loop
        elif isinstance(controller, str):
            if controller not in CONTROLLERS or controller == "open-loop":
                raise ValueError(f"unknown controller {controller!r} for track; allowed: "
                                 f"{', '.join(c for c in CONTROLLERS if c != 'open-loop')}, a gains object, a "
                                 "controllers.UserController or a controllers.PythonController")
            controller = self.leg_loop if controller == "leg-loop" else CONTROLLERS[controller].gains()
        if isinstance(controller, UserController):
            return _Control(None, controller.function, controller.check_gains(gains), controller.sample_period,
                            6, controller.name, controller.feedback, controller.n_memory)
        if isinstance(controller, PythonController):
            return _Control(None, controller, np.zeros(0), controller.sample_period, 6, controller.name,
                            controller.feedback, controller.n_memory)
        try:
            entry = controller_of(controller)
        except ValueError:
            raise ValueError("controller must be None, a built-in controller's name or gains object, a "
                             "controllers.UserController or a controllers.PythonController") from None
        if gains is not None:
            raise ValueError(f"gains are for a UserController; the gains of {entry.name!r} are its object's fields")
        return _Control(controller_index(entry.name), None, controller.vector(), controller.sample_period,
                        entry.reference_width, entry.name, controller.feedback, 0, controller.voltage_limit)

    def record_steps(self, n_steps, record_every):
        """The steps a run records: every record_every-th, and always the last."""
        n_steps = count(n_steps, "n_steps", minimum=1, maximum=MAX_STEPS)
        record_every = min(count(record_every, "record_every", minimum=1), n_steps)
        steps = np.arange(0, n_steps + 1, record_every)
        return steps if steps[-1] == n_steps else np.r_[steps, n_steps]

    def _run(self, control, inputs, n_steps, dt, y, record_every, progress, method, rtol, atol,
             tracking=False, records_to=None):
        """Integrate from y under ``control`` (a _Control) and record."""
        choice("method", method, INTEGRATORS)
        if method != "RK4":
            rtol, atol = real_number("rtol", rtol), real_number("atol", atol)
            if not (MIN_RTOL <= rtol <= 1.0 and MIN_ATOL <= atol < math.inf):
                raise ValueError(f"rtol must be in [{MIN_RTOL:g}, 1] and atol a finite number >= {MIN_ATOL:g}, "
                                 f"got rtol = {rtol!r}, atol = {atol!r}")
        dt = self.check_step(dt) if method == "RK4" else positive_step(dt)
        sample_every = sample_steps(control.sample_period, dt)
        record_every = min(count(record_every, "record_every", minimum=1), n_steps)
        steps = self.record_steps(n_steps, record_every)
        size = len(steps) * (core.RECORD_SIZE + 6) * 8
        if size > MAX_RECORD_BYTES and records_to is None:
            raise ValueError(f"{len(steps):.3g} records would take {size / 1024**3:.3g} GiB (limit "
                             f"{MAX_RECORD_BYTES / 1024**3:g} GiB): record less often (record_every), or "
                             "stream them to disk (records_to)")
        record, volt_record = _record_arrays(len(steps), records_to)
        events = np.zeros((3, 6), dtype=np.int64)
        events[core.FIRST_CONTACT] = -1
        integrate = self._solve_ivp if method != "RK4" else \
            self._rk4_python if isinstance(control.function, PythonController) else self._rk4
        data = self.data
        if control.voltage_limit is not None:
            data = data._replace(limits=data.limits._replace(voltage_limit=control.voltage_limit))
        memory = np.zeros(control_laws.USER_MEMORY + control.n_memory)
        memory[control_laws.SENSED_POSE] = memory[control_laws.REFERENCE_POSE] = y[core.X]
        run = _RunState(data, sample_every, memory, np.zeros(6))
        try:
            integrate(control, run, inputs, n_steps, dt, y, record_every, progress, record, volt_record, events,
                      method, rtol, atol)
        except _Stopped as stop:
            kept = steps <= stop.step if stop.recorded else steps < stop.step
            result = self._result(steps[kept], dt, record[kept], volt_record[kept], events, inputs, n_steps,
                                  tracking)
            raise SimulationError(
                f"the simulation stopped at step {stop.step} (t = {stop.step * dt:.6g} s): {stop.why}; "
                f"x = {pose_text(y[core.X])}", result) from None
        return self._result(steps, dt, record, volt_record, events, inputs, n_steps, tracking)

    def _result(self, steps, dt, record, volt_record, events, inputs, n_steps, tracking):
        keep = (lambda a: a) if isinstance(record, np.memmap) else np.copy     # views of streamed records
        result = SimulationResult(
            t=steps * dt, x=keep(record[:, core.X]), xd=keep(record[:, core.XD]),
            current=keep(record[:, core.CURRENT]), voltage=volt_record,
            leg_lengths=keep(record[:, core.LENGTH_FROM_POSE]),
            leg_lengths_integrated=keep(record[:, core.LENGTH_INTEGRATED]),
            events=self._events(events, steps, dt))
        if tracking:
            result.reference = _rows_at(inputs, np.minimum(steps, n_steps - 1), dt)[:, :6]    # the lengths
        return result

    def _events(self, events, steps, dt):
        """{"end_stop": {leg: {"first_t_s", "steps"}}, "voltage_saturated": {leg: fraction of the
        steps}} for the legs where it happened (legs numbered 1-6)."""
        n = int(steps[-1]) + 1 if len(steps) else 1
        return {
            "end_stop": {i + 1: {"first_t_s": float(events[core.FIRST_CONTACT, i] * dt),
                                 "steps": int(events[core.IN_CONTACT, i])}
                         for i in range(6) if events[core.IN_CONTACT, i] > 0},
            "voltage_saturated": {i + 1: float(events[core.SATURATED, i] / n)
                                  for i in range(6) if events[core.SATURATED, i] > 0},
        }

    def _rk4(self, control, run, inputs, n_steps, dt, y, record_every, progress, record, volt_record, events,
             method, rtol, atol):
        """The compiled loop, chunk by chunk: input rows evaluated per chunk."""
        bar = _progress_bar(n_steps, progress, f"{self!r}, {control.name}")
        try:
            for step0 in range(0, n_steps + 1, CHUNK_STEPS):
                chunk = np.arange(step0, min(step0 + CHUNK_STEPS, n_steps + 1))
                rows = _rows_at(inputs, np.minimum(chunk, n_steps - 1), dt)
                if control.function is None:
                    runner = core.run if control.code in BUILTIN_LOOPS else core.run_model_based
                    failed, reason = runner(run.data, control.code, y, rows, control.gains, dt, step0, n_steps,
                                            record_every, run.sample_every, run.memory, run.voltage, record,
                                            volt_record, events)
                else:
                    failed, reason = core.run_custom(run.data, control.function, y, rows, control.gains, dt, step0,
                                                     n_steps, record_every, run.sample_every, run.memory,
                                                     run.voltage, record, volt_record, events, control.true_state)
                if failed >= 0:
                    raise _Stopped(failed, self._why(reason, y), reason not in CONTROL_FAILURES)
                if bar is not None:
                    bar.update(min(chunk[-1] + 1, n_steps) - step0)
        finally:
            if bar is not None:
                bar.close()

    def _rk4_python(self, control, run, inputs, n_steps, dt, y, record_every, progress, record, volt_record,
                    events, method, rtol, atol):
        """The compiled loop between the samples of a Python controller, which Python calls at each."""
        cws = control_laws.new_control_workspace()
        for step0 in range(0, n_steps + 1, run.sample_every):
            steps = np.arange(step0, min(step0 + run.sample_every, n_steps + 1))
            self._python_voltage(control, run, step0, dt, _rows_at(inputs, np.array([min(step0, n_steps - 1)]), dt)[0],
                                 y, cws)
            failed, reason = core.run(run.data, OPEN_LOOP, y, np.tile(run.voltage, (len(steps), 1)), control.gains,
                                      dt, step0, n_steps, record_every, 1, run.memory, run.voltage, record,
                                      volt_record, events)
            if failed >= 0:
                raise _Stopped(failed, self._why(reason, y))

    def _python_voltage(self, control, run, step, dt, row, y, cws):
        """Call a PythonController at a sample: its voltages into run.voltage, checked."""
        reason = core.user_sample(run.data, y, control.true_state, run.memory, cws)
        if reason != core.OK:
            raise _Stopped(step, REASONS[reason], recorded=False)
        t = step * dt
        t_terms = cws.terms
        terms = {"J": t_terms.J.copy(), "M": t_terms.M.copy(), "jdot_xd": t_terms.jdot_xd.copy(),
                 "c": t_terms.c.copy(), "G": t_terms.G.copy(), "l": t_terms.l.copy()}
        mine = run.memory[control_laws.USER_MEMORY:]
        voltage = control.function.function(t, row.copy(), y[core.LENGTH_INTEGRATED].copy(),
                                            y[core.RATE_INTEGRATED].copy(), cws.x.copy(), cws.xd.copy(), terms, mine)
        run.voltage[:] = vector(f"the voltages of {control.name} at t = {t:g} s", voltage)

    def _why(self, reason, y):
        if reason == core.END_STOP:
            low, high = self.leg_limits
            length = y[core.LENGTH_INTEGRATED]
            legs = [i + 1 for i in range(6) if not low[i] <= length[i] <= high[i]]
            what = "stopped the run (end_stops='error')" if self.end_stops == "error" else \
                f"is {1e3 * OVERRUN_M:g} mm past it: the stop cannot hold the load"
            return f"leg {', '.join(map(str, legs))} reached its end stop and {what}"
        return REASONS[reason]

    def _solve_ivp(self, control, run, inputs, n_steps, dt, y, record_every, progress, record, volt_record,
                   events, method, rtol, atol):
        """The same steps as the compiled loop, each integrated by scipy's solve_ivp."""
        from scipy.integrate import solve_ivp

        ws = core.new_machine_workspace()
        cws = control_laws.new_control_workspace()
        k1 = np.empty(core.STATE_SIZE)
        voltage, data = run.voltage, run.data
        for step in range(n_steps + 1):
            if step % run.sample_every == 0:
                row = _rows_at(inputs, np.array([min(step, n_steps - 1)]), dt)[0]
                if isinstance(control.function, PythonController):
                    self._python_voltage(control, run, step, dt, row, y, cws)
                    reason = core.OK
                elif control.code in BUILTIN_LOOPS:
                    core.builtin_voltage(control.code, step * dt, row, y, control.gains, voltage)
                    reason = core.OK
                elif control.function is None:
                    reason = core.model_based_voltage(data, control.code, row, y, control.gains, run.memory, cws,
                                                      voltage)
                else:
                    reason = core.user_sample(data, y, control.true_state, run.memory, cws)
                    if reason == core.OK:
                        control.function(step * dt, row, y[core.LENGTH_INTEGRATED], y[core.RATE_INTEGRATED], cws.x,
                                         cws.xd, cws.terms, control.gains, run.memory[control_laws.USER_MEMORY:],
                                         voltage)
                if reason != core.OK:
                    raise _Stopped(step, REASONS[reason], recorded=False)
            if not core.evaluate_and_record(data, y, voltage, step, n_steps, record_every, ws, k1, record,
                                            volt_record):
                raise _Stopped(step, REASONS[core.NOT_SPD])
            reason = core.state_check(data, y, ws, step, events, voltage)
            if reason != core.OK:
                raise _Stopped(step, self._why(reason, y))
            if step == n_steps:
                break
            held = voltage.copy()
            evaluations = [0]

            def rate(t, z):
                evaluations[0] += 1
                if evaluations[0] > MAX_EVALUATIONS_PER_STEP:
                    raise _Stopped(step, f"solve_ivp took more than {MAX_EVALUATIONS_PER_STEP} evaluations in "
                                         f"one step of {dt:g} s (stiff or diverging: use RK4, a stiff method or "
                                         "looser tolerances)")
                return self.derivative(z, held)
            sol = solve_ivp(rate, (step * dt, (step + 1) * dt), y, method=method, rtol=rtol, atol=atol)
            if not sol.success:
                raise _Stopped(step, f"solve_ivp failed: {sol.message}")
            y[:] = sol.y[:, -1]


class _Control(NamedTuple):
    """A run's controller: a built-in's index (code) or a user's function, its gains, how often
    it runs (s; None: every step), the reference columns it reads, and what it senses."""
    code: int | None
    function: object
    gains: np.ndarray
    sample_period: float | None = None
    width: int = 6
    name: str = "open-loop"
    feedback: str = "encoders"
    n_memory: int = 0
    voltage_limit: float | None = None

    @property
    def true_state(self):
        return self.feedback == "true"


class _RunState(NamedTuple):
    """What persists over a run's chunks: the machine's data (with the controller's voltage
    limit), steps per sample, the controller's memory and its held voltages."""
    data: core.MachineData
    sample_every: int
    memory: np.ndarray
    voltage: np.ndarray


def _record_arrays(n_records, records_to):
    """(state records, voltage records): in memory, or memory-mapped .npy files at records_to."""
    if records_to is None:
        return np.empty((n_records, core.RECORD_SIZE)), np.empty((n_records, 6))
    prefix = Path(records_to)
    try:
        prefix.parent.mkdir(parents=True, exist_ok=True)
        return (np.lib.format.open_memmap(prefix.with_name(prefix.name + ".records.npy"), mode="w+",
                                          shape=(n_records, core.RECORD_SIZE)),
                np.lib.format.open_memmap(prefix.with_name(prefix.name + ".voltages.npy"), mode="w+",
                                          shape=(n_records, 6)))
    except OSError as e:
        raise ValueError(f"records_to: cannot write {prefix}: {e.strerror or e}") from None


class _Stopped(Exception):
    """A run stopped at ``step``: ``recorded`` if that step's state was recorded before (not so
    when its controller could not act)."""

    def __init__(self, step, why, recorded=True):
        super().__init__(why)
        self.step, self.why, self.recorded = step, why, recorded


def _inputs(name, value, n_steps, dt, widths=(6,)):
    """(array (n_steps, width) or function of t, n_steps), checked; width one of ``widths``."""
    if callable(value):
        n_steps = count(n_steps, "n_steps", minimum=1, maximum=MAX_STEPS)
        _rows_at(value, np.array([0, n_steps - 1]), positive_step(dt), widths)   # its output is checked
        return value, n_steps
    value = _checked_rows(name, value, widths)
    if n_steps is not None and count(n_steps, "n_steps", minimum=1) != len(value):
        raise ValueError(f"n_steps = {n_steps} but {name} has {len(value)} rows")
    return value, len(value)


def _checked_rows(name, value, widths):
    """``value`` as finite rows of one of the widths (checks.rows)."""
    width = np.shape(value)[-1] if np.ndim(value) == 2 and np.shape(value)[-1] in widths else widths[0]
    return rows(name, value, width)


def _rows_at(inputs, steps, dt, widths=(6, control_laws.REFERENCE_WIDTH)):
    """The input rows of the given steps: rows of the array, or the function at t = step dt."""
    if callable(inputs):
        out = _checked_rows("the input function's value", inputs(steps * dt), widths)
        if len(out) != len(steps):
            raise ValueError(f"the input function returned {len(out)} rows for {len(steps)} times")
        return out
    return inputs[steps]


def _progress_bar(n_steps, progress, label=None):
    """A progress bar over a run's steps (tqdm.auto: a widget in a notebook, text on a terminal).

    ``progress``: None shows one for runs of more than 5 chunks on a terminal or in a notebook;
    True always shows one; a string always shows one, labelled with it (else ``label`` labels
    it: the machine and the controller); False none.  When stderr is neither a terminal nor a
    notebook (a log file, a pipe), a requested bar is a line per chunk."""
    if isinstance(progress, str):
        label, progress = progress, True
    interactive = _in_notebook() or _isatty(sys.stderr)
    if progress is None:
        progress = interactive and n_steps > 5 * CHUNK_STEPS
    if not progress:
        return None
    if not interactive:
        return _ProgressLines(n_steps, label)
    import warnings
    from tqdm import TqdmWarning
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TqdmWarning)      # no ipywidgets: tqdm.auto falls back to text
        from tqdm.auto import tqdm
    return tqdm(total=n_steps, unit="step", unit_scale=True, leave=False, desc=label)


def _isatty(stream):
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):        # no isatty, or a closed stream
        return False


def _in_notebook():
    """Whether this runs in a Jupyter kernel (where stderr is no terminal but shows a bar)."""
    ipython = sys.modules.get("IPython")
    try:
        return ipython is not None and "IPKernelApp" in ipython.get_ipython().config
    except Exception:                           # no running IPython (get_ipython() is None)
        return False


class _ProgressLines:
    """A progress "bar" for output that is not a terminal: one line per update on stderr."""

    def __init__(self, total, label):
        self.total, self.done, self.label = total, 0, label or "simulation"
        self.start = time.perf_counter()

    def update(self, n):
        if n <= 0:
            return
        self.done += n
        print(f"{self.label}: {self.done}/{self.total} steps ({100 * self.done / self.total:.0f} %), "
              f"{time.perf_counter() - self.start:.1f} s", file=sys.stderr, flush=True)

    def close(self):
        pass


__all__ = ["Machine", "SimulationResult", "SimulationError", "ELECTRICAL", "INTEGRATORS", "END_STOPS"]
