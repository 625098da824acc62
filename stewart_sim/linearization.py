"""Linearization of the model and of the machine about a state; trims, modes, frequency response.

``linearize_model``: the mechanical model M(X) Xdd + V_m(X, Xd) Xd + G(X) = J^T F with the
state s = [X, Xd] (12) and the six leg forces F as input: ds/dt = f(s, F), A = df/ds (12x12),
B = df/dF (12x6).  ``linearize_machine``: the whole machine (derivation §7-8) with the six
motor voltages as input, the leg lengths l(X) and the motor currents as outputs.

Both are exact to rounding, not finite differences: the model's terms (l, J, Jdot Xd, M,
V_m Xd, G) are differentiated along each unit direction of the state by complex step through
the generated kernels (``mechanics.terms_derivative``, derivation §13), and the chain rule is
applied in compiled code, e.g. for the model
    dXdd = M^-1 (dJ^T F - d(V_m Xd) - dG - dM Xdd).

``static_hold``: the trim at rest at a pose (leg forces, currents, voltages).  ``modes``: the
eigenvalues of A as frequencies and damping ratios.  ``frequency_response``: C (jwI - A)^-1 B + D
at given frequencies, with Bode plots.  ``save``: every matrix, the modes and the response
as files of a run (files.RunFolder).  SI units and radians throughout.
"""
import csv
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .actuators import DYNAMIC, friction_force, friction_slope_at
from .checks import finite, finite_result, pose_text, real_array, vector
from .compiled_cache import njit
from .files import RunFolder, atomic_open, parameters_record, write_json
from .mechanics import (cholesky_solve, machine_terms, new_complex_workspace, new_workspace,
                        terms_derivative)
from .writers import SERIES_FIELDS

POSE_NAMES = SERIES_FIELDS["x"].columns
RATE_NAMES = SERIES_FIELDS["xd"].columns
CURRENT_NAMES = SERIES_FIELDS["current"].columns
VOLTAGE_NAMES = SERIES_FIELDS["voltage"].columns
LENGTH_NAMES = tuple(f"l{i}_m" for i in range(1, 7))
"""Names of the states, inputs and outputs, with their units (as the columns of a run's CSV)."""
FORCE_NAMES = tuple(f"force{i}_N" for i in range(1, 7))
ZERO_EIGENVALUE = 1e-9
"""Eigenvalues with |lambda| at most this times the largest |lambda| of A (and at least the
smallest normal number) are reported as integrator modes (``Mode.kind`` "integrator")."""
DEFAULT_FREQUENCIES_HZ = np.logspace(-1, 4, 251)
"""0.1 Hz to 10 kHz, 50 points a decade: below the slowest mechanical pole (~13 Hz) to above
the electrical one (~4.3 kHz).  Read-only."""
DEFAULT_FREQUENCIES_HZ.setflags(write=False)


# -- compiled: the chain rule on the exact directional derivatives ---------------------------
@njit()
def _unit_direction(n, dx, dxd):
    """(dx, dxd) = the n-th unit vector of the 12 states [X, Xd]."""
    for k in range(6):
        dx[k] = 0.0
        dxd[k] = 0.0
    if n < 6:
        dx[n] = 1.0
    else:
        dxd[n - 6] = 1.0


@njit()
def _solve_into(matrix, work, rhs, out, row, column):
    """out[row:row + 6, column] = matrix^-1 rhs (matrix SPD, 6x6; ``work`` and ``rhs`` are overwritten)."""
    for a in range(6):
        for b in range(6):
            work[a, b] = matrix[a, b]
    ok = cholesky_solve(work, rhs)
    for a in range(6):
        out[row + a, column] = rhs[a]
    return ok


@njit()
def model_linearization(model, x, xd, forces, A, B):
    """A (12x12) and B (12x6) of the mechanical model at (x, xd) under leg forces F (N), into A
    and B.  False if M is not positive definite."""
    cws, value, slope = new_complex_workspace(), new_workspace(), new_workspace()
    _, _, J, _, M, c, G = value
    _, _, dJ, _, dM, dc, dG = slope
    dx, dxd, xdd, rhs, work = np.zeros(6), np.zeros(6), np.empty(6), np.empty(6), np.empty((6, 6))
    machine_terms(model, x, xd, value)
    for k in range(6):
        s = -c[k] - G[k]
        for i in range(6):
            s += J[i, k] * forces[i]
        rhs[k] = s
    ok = _solve_into(M, work, rhs, A, 6, 0)        # Xdd, parked in A's first column for now
    for k in range(6):
        xdd[k] = A[6 + k, 0]
    A[:, :] = 0.0
    B[:, :] = 0.0
    for k in range(6):
        A[k, 6 + k] = 1.0
    for n in range(12):
        _unit_direction(n, dx, dxd)
        terms_derivative(model, x, xd, dx, dxd, cws, value, slope)
        for k in range(6):
            s = -dc[k] - dG[k]
            for i in range(6):
                s += dJ[i, k] * forces[i] - dM[k, i] * xdd[i]
            rhs[k] = s
        ok &= _solve_into(M, work, rhs, A, 6, n)
    for m in range(6):
        for k in range(6):
            rhs[k] = J[m, k]
        ok &= _solve_into(M, work, rhs, B, 6, m)
    return ok


@njit()
def machine_linearization(machine, x, xd, current, voltage, A, B, C, D, xdd, forces):
    """A, B, C, D of the machine (derivation §8, end stops not pressed) at (x, xd, current) under
    ``voltage``, into the given arrays (zeroed here); also Xdd and the leg forces F (N) there.

    States [X, Xd] and, with the dynamic electrical option, the six currents (A is 18x18, else
    12x12); inputs the six voltages; outputs the six leg lengths l(X) and the six currents.
    With the static option ``current`` is not read: i = (V - K_b w_m)/R.  The derivative of
        (M + m_a J^T J) Xdd = J^T u - V_m Xd - G,  u = k_f i - m_a Jdot Xd - n_a J Xd + F_f(J Xd)
    (m_a = M_a/K_a, n_a = N_a/K_a, k_f = K_t/K_a, F_f the legs' friction, actuators.friction_force)
    along a direction d is
        dXdd = Mt^-1 (dJ^T u + J^T du - d(V_m Xd) - dG - (dM + m_a (dJ^T J + J^T dJ)) Xdd),
    du = k_f di - m_a d(Jdot Xd) - n_a d(J Xd) + F_f'(J Xd) d(J Xd).
    False if the task-space mass matrix is not positive definite."""
    model, electrical, act = machine.model, machine.electrical, machine.actuator
    cws, value, slope = new_complex_workspace(), new_workspace(), new_workspace()
    _, _, J, jdot_xd, M, c, G = value
    _, dl, dJ, djdot_xd, dM, dc, dG = slope
    dx, dxd = np.zeros(6), np.zeros(6)
    ld, cur, u, dld, di, rhs = np.empty(6), np.empty(6), np.empty(6), np.empty(6), np.empty(6), np.empty(6)
    friction, friction_slope = act.F_c > 0.0 or act.F_s > 0.0, np.zeros(6)
    Mt, work = np.empty((6, 6)), np.empty((6, 6))
    dynamic = electrical == DYNAMIC
    mass, damping, force_per_current = act.M_a / act.K_a, act.N_a / act.K_a, act.K_t / act.K_a
    back_emf_per_rate = act.K_b * act.motor_speed_per_leg_speed
    R, L = act.R, act.L
    A[:, :] = 0.0
    B[:, :] = 0.0
    C[:, :] = 0.0
    D[:, :] = 0.0
    machine_terms(model, x, xd, value)
    for i in range(6):
        s = 0.0
        for k in range(6):
            s += J[i, k] * xd[k]
        ld[i] = s
    for i in range(6):
        cur[i] = current[i] if dynamic else (voltage[i] - back_emf_per_rate * ld[i]) / R
        u[i] = force_per_current * cur[i] - mass * jdot_xd[i] - damping * ld[i]
        if friction:
            u[i] += friction_force(act, ld[i])
            friction_slope[i] = friction_slope_at(act, ld[i])
    for k in range(6):
        for j in range(6):
            s = M[k, j]
            for i in range(6):
                s += mass * J[i, k] * J[i, j]
            Mt[k, j] = s
        s = -c[k] - G[k]
        for i in range(6):
            s += J[i, k] * u[i]
        rhs[k] = s
    ok = _solve_into(Mt, work, rhs, A, 6, 0)        # Xdd, parked in A's first column for now
    for k in range(6):
        xdd[k] = A[6 + k, 0]
        A[6 + k, 0] = 0.0
        A[k, 6 + k] = 1.0
    for i in range(6):
        s = u[i]
        for k in range(6):
            s -= mass * J[i, k] * xdd[k]
        forces[i] = s
    for n in range(12):
        _unit_direction(n, dx, dxd)
        terms_derivative(model, x, xd, dx, dxd, cws, value, slope)
        for i in range(6):
            s = 0.0
            for k in range(6):
                s += dJ[i, k] * xd[k] + J[i, k] * dxd[k]
            dld[i] = s
            di[i] = 0.0 if dynamic else -back_emf_per_rate * dld[i] / R
        for k in range(6):
            s = -dc[k] - dG[k]
            for i in range(6):
                du = force_per_current * di[i] - mass * djdot_xd[i] - damping * dld[i]
                if friction:
                    du += friction_slope[i] * dld[i]
                s += dJ[i, k] * u[i] + J[i, k] * du
            for j in range(6):
                dmt = dM[k, j]
                for i in range(6):
                    dmt += mass * (dJ[i, k] * J[i, j] + J[i, k] * dJ[i, j])
                s -= dmt * xdd[j]
            rhs[k] = s
        ok &= _solve_into(Mt, work, rhs, A, 6, n)
        for i in range(6):
            C[i, n] = dl[i]
            if dynamic:
                A[12 + i, n] = -back_emf_per_rate * dld[i] / L
            else:
                C[6 + i, n] = di[i]
    for m in range(6):
        scale = force_per_current if dynamic else force_per_current / R
        for k in range(6):
            rhs[k] = J[m, k] * scale
        if dynamic:                      # d/d i_m, then d/d V_m
            ok &= _solve_into(Mt, work, rhs, A, 6, 12 + m)
            A[12 + m, 12 + m] = -R / L
            B[12 + m, m] = 1.0 / L
            C[6 + m, 12 + m] = 1.0
        else:                            # d/d V_m through i = (V - K_b w_m)/R
            ok &= _solve_into(Mt, work, rhs, B, 6, m)
            D[6 + m, m] = 1.0 / R
    return ok


# -- records ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class OperatingPoint:
    """A state of the machine and its input: pose x (m, rad), rates xd (m/s, rad/s), motor
    currents (A), voltages (V), the leg forces F (N) the actuators exert there, and the
    acceleration xdd (m/s^2, rad/s^2) of that state (zero at a trim)."""
    x: np.ndarray
    xd: np.ndarray
    current: np.ndarray
    voltage: np.ndarray
    forces: np.ndarray
    xdd: np.ndarray

    def record(self) -> dict:
        return {name: getattr(self, name).tolist() for name in ("x", "xd", "current", "voltage", "forces", "xdd")}


@dataclass(frozen=True)
class LinearSystem:
    """ds/dt = A s + B u, y = C s + D u about ``operating_point`` (deviations from it): states,
    inputs and outputs in the order of their names (which carry the units)."""
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    state_names: tuple
    input_names: tuple
    output_names: tuple
    operating_point: OperatingPoint
    description: dict = field(default_factory=dict)
    """What was linearized (model, electrical option), for the records."""
    params: object = None
    """The Params of the machine, for the records (files.parameters_record)."""

    def __post_init__(self):
        n = len(self.state_names)
        shapes = {"A": (n, n), "B": (n, len(self.input_names)), "C": (len(self.output_names), n),
                  "D": (len(self.output_names), len(self.input_names))}
        for key, shape in shapes.items():
            matrix = real_array(f"LinearSystem.{key}", getattr(self, key))
            if matrix.shape != shape:
                raise ValueError(f"LinearSystem.{key} must have shape {shape} (from the names), got {matrix.shape}")
            if not finite(matrix):
                raise ValueError(f"LinearSystem.{key} must be finite")
            object.__setattr__(self, key, matrix)
        if not isinstance(self.operating_point, OperatingPoint):
            raise ValueError("LinearSystem.operating_point must be an OperatingPoint")


@dataclass(frozen=True)
class Mode:
    """One eigenvalue of A: ``frequency_hz`` = |lambda|/2 pi, ``damping_ratio`` = -Re(lambda)/|lambda|
    (1 for a stable real pole, -1 for an unstable one), ``shape`` the eigenvector (complex, over
    the states, scaled so that its largest entry is 1).  ``kind``: "oscillatory" (a complex pair,
    reported once, with Im(lambda) > 0), "real", or "integrator" (|lambda| below ZERO_EIGENVALUE
    of the largest: frequency 0, damping ratio 0, the computed eigenvalue kept)."""
    frequency_hz: float
    damping_ratio: float
    eigenvalue: complex
    shape: np.ndarray
    kind: str

    def record(self, state_names) -> dict:
        return {"frequency_hz": self.frequency_hz, "damping_ratio": self.damping_ratio,
                "eigenvalue": [self.eigenvalue.real, self.eigenvalue.imag], "kind": self.kind,
                "shape": {name: [v.real, v.imag] for name, v in zip(state_names, self.shape.tolist())}}


@dataclass(frozen=True)
class FrequencyResponse:
    """response[f, o, i]: complex gain from input i to output o at frequencies_hz[f] (output
    units per input unit, e.g. m/V)."""
    frequencies_hz: np.ndarray
    response: np.ndarray
    input_names: tuple
    output_names: tuple

    @property
    def magnitude_db(self) -> np.ndarray:
        """20 log10 |response| (dB of the output unit per input unit); -inf where it is 0."""
        with np.errstate(divide="ignore"):
            return 20.0 * np.log10(np.abs(self.response))

    @property
    def phase_deg(self) -> np.ndarray:
        """Phase in degrees, unwrapped along the frequencies."""
        return np.degrees(np.unwrap(np.angle(self.response), axis=0))

    def pairs(self) -> list:
        """The (output, input) index pairs a figure shows: the diagonal (output k from input k)
        and the off-diagonal pair of the largest gain at the lowest frequency."""
        n = min(len(self.input_names), len(self.output_names))
        pairs = [(k, k) for k in range(n)]
        gain = np.abs(self.response[0]).copy()
        for k in range(n):
            gain[k, k] = -1.0
        if gain.max() > 0:
            pairs.append(tuple(int(v) for v in np.unravel_index(np.argmax(gain), gain.shape)))
        return pairs

    def figure(self, path=None, title="frequency response"):
        """Bode plots (magnitude in dB, phase in degrees, against Hz on a log axis) of ``pairs()``;
        saved as a PNG at ``path`` if given.  Returns the matplotlib Figure."""
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        from .plots import save_png
        fig = Figure(figsize=(9, 7), layout="constrained")
        FigureCanvasAgg(fig)
        magnitude_ax, phase_ax = fig.subplots(2, 1, sharex=True)
        magnitude, phase = self.magnitude_db, self.phase_deg
        for o, i in self.pairs():
            label = f"{self.output_names[o]} / {self.input_names[i]}"
            style = dict(linewidth=1.2) if o == i else dict(linewidth=1.6, linestyle="--", color="black")
            magnitude_ax.semilogx(self.frequencies_hz, magnitude[:, o, i], label=label, **style)
            phase_ax.semilogx(self.frequencies_hz, phase[:, o, i], **style)
        units = _unit_of(self.output_names[0]) + "/" + _unit_of(self.input_names[0])
        magnitude_ax.set_ylabel(f"magnitude (dB of {units})")
        phase_ax.set_ylabel("phase (deg)")
        phase_ax.set_xlabel("frequency (Hz)")
        for ax in (magnitude_ax, phase_ax):
            ax.grid(True, which="both", alpha=0.3)
        magnitude_ax.legend(fontsize=8, loc="best")
        fig.suptitle(title)
        if path is not None:
            save_png(fig, path)
        return fig


@dataclass(frozen=True)
class LinearizationResults:
    """A linear system with its modes and frequency response, as ``save`` writes them."""
    system: LinearSystem
    modes: list
    response: FrequencyResponse


def _unit_of(name):
    return name.split("_", 1)[1] if "_" in name else "1"


# -- public functions ------------------------------------------------------------------------
def _check_model(model):
    from .model import Model
    if not isinstance(model, Model):
        raise ValueError(f"model must be a Model, got {type(model).__name__}")
    return model


def _check_machine(machine):
    from .machine import Machine
    if not isinstance(machine, Machine):
        raise ValueError(f"machine must be a Machine, got {type(machine).__name__}")
    return machine


def linearize_model(model, x, xd, forces) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of the mechanical model M Xdd + V_m Xd + G = J^T F at the state s = [x, xd]
    (m, rad; m/s, rad/s) under the leg forces F (N): ds/dt = f(s, F), A = df/ds (12x12, 1/s
    and 1/s^2 by entry), B = df/dF (12x6, (m/s^2 or rad/s^2)/N) = [0; M^-1 J^T].  Exact to
    rounding (complex-step derivatives of the terms, chain rule)."""
    model = _check_model(model)
    x = model._pose(x)
    xd, forces = vector("xd", xd), vector("forces", forces)
    model._terms(x, xd)                       # legs in reach, terms finite, else an error naming x
    A, B = np.empty((12, 12)), np.empty((12, 6))
    if not model_linearization(model.data, x, xd, forces, A, B):
        raise ValueError(f"the mass matrix is not positive definite at x = {pose_text(x)}")
    return finite_result("linearize_model", x, A, B)


def _check_in_stops(machine, x):
    """ValueError naming the leg unless every leg length l(x) is strictly inside its end stops."""
    low, high = machine.leg_limits
    l = machine.model.leg_lengths(x)
    for i in range(6):
        if not low[i] < l[i] < high[i]:
            raise ValueError(f"x = {pose_text(x)}: leg {i + 1} (l = {l[i]:.6g} m) is not inside its end stops "
                             f"[{low[i]:.6g}, {high[i]:.6g}] m: the linearization assumes the stops are not pressed")
    return l


def static_hold(machine, x=None) -> OperatingPoint:
    """The trim at rest at pose x (default home): leg forces F = J^-T G (N), currents
    i = (K_a/K_t) F (A), voltages V = R i (V); xd = xdd = 0.  The legs must be inside their end
    stops and the pose away from singularities (Model.inverse_dynamics refuses them)."""
    machine = _check_machine(machine)
    model = machine.model
    x = model.params.home_pose if x is None else model._pose(x)
    _check_in_stops(machine, x)
    act = machine.actuator
    forces = model.inverse_dynamics(x, np.zeros(6), np.zeros(6))
    current = act.K_a / act.K_t * forces
    return OperatingPoint(x=x.copy(), xd=np.zeros(6), current=current, voltage=act.R * current, forces=forces,
                          xdd=np.zeros(6))


def linearize_machine(machine, x=None, xd=None, current=None, voltage=None) -> LinearSystem:
    """The machine (platform, legs, ball screws, DC motors; derivation §8) linearized about a
    state, with the six motor voltages (V) as inputs.

    States: X (m, rad), Xd (m/s, rad/s) and, with ``machine.electrical == "dynamic"``, the six
    motor currents (A); with "static" the current is not a state (i = (V - K_b w_m)/R) and
    ``current`` must not be given.  Outputs: the six leg lengths l(X) (m; the physical lengths,
    their derivative dl/dX exact from the kernels, which is not J for jacobian "B") and the six
    currents (A; with "static" through a D term 1/R).  The integrated leg lengths and rates of
    the machine's 30-entry state (the paper's Figure 9, which the leg loop reads) are left out:
    with the end stops not pressed nothing else depends on them, so A is exact for the states
    kept.  The legs must be inside their end stops (refused, naming the leg, if not).

    Defaults: x home, xd 0, voltage the static hold at x (``static_hold``), current (dynamic)
    the one at which di/dt = 0: i = (V - K_b w_m)/R.  Deviations from the operating point: the
    matrices act on s - s0, u - u0 and give y - y0."""
    machine = _check_machine(machine)
    model = machine.model
    x = model.params.home_pose if x is None else model._pose(x)
    xd = np.zeros(6) if xd is None else vector("xd", xd)
    _check_in_stops(machine, x)
    dynamic = machine.electrical == "dynamic"
    if current is not None and not dynamic:
        raise ValueError("current: with electrical='static' the current is not a state (i = (V - K_b w_m)/R); "
                         "give the voltage only")
    voltage = static_hold(machine, x).voltage if voltage is None else vector("voltage", voltage)
    J = model._terms(x, xd)[0]                # reach and finite terms, else an error naming x
    act = machine.actuator
    if current is None:
        current = (voltage - act.K_b * act.motor_speed_per_leg_speed * (J @ xd)) / act.R
    else:
        current = vector("current", current)
    n = 18 if dynamic else 12
    A, B, C, D = np.empty((n, n)), np.empty((n, 6)), np.empty((12, n)), np.empty((12, 6))
    xdd, forces = np.empty(6), np.empty(6)
    if not machine_linearization(machine.data, x, xd, current, voltage, A, B, C, D, xdd, forces):
        raise ValueError(f"the task-space mass matrix is not positive definite at x = {pose_text(x)}")
    finite_result("linearize_machine", x, A, B, C, D, xdd, forces)
    states = POSE_NAMES + RATE_NAMES + (CURRENT_NAMES if dynamic else ())
    point = OperatingPoint(x=x.copy(), xd=xd.copy(), current=current.copy(), voltage=voltage.copy(), forces=forces,
                           xdd=xdd)
    return LinearSystem(A, B, C, D, states, VOLTAGE_NAMES, LENGTH_NAMES + CURRENT_NAMES, point,
                        description={"model": f"jacobian {model.jacobian_variant}, map {model.angular_velocity}, "
                                              f"legs {model.legs}", "electrical": machine.electrical},
                        params=model.params)


def _check_system(system):
    if not isinstance(system, LinearSystem):
        raise ValueError(f"system must be a LinearSystem, got {type(system).__name__}")
    return system


def modes(system) -> list:
    """The modes of ``system`` (a LinearSystem) from the eigenvalues of A, slowest first (see
    ``Mode``): a complex pair is one mode, frequency |lambda|/2 pi (the undamped natural
    frequency) and damping ratio -Re(lambda)/|lambda|; a real pole has damping 1 (stable) or -1
    (unstable) and frequency |lambda|/2 pi; an eigenvalue within ZERO_EIGENVALUE of zero (relative
    to the largest) is an integrator or rigid-body mode: kind "integrator", frequency 0,
    damping ratio 0."""
    system = _check_system(system)
    values, vectors = np.linalg.eig(system.A)
    zero = max(ZERO_EIGENVALUE * np.abs(values).max(), np.finfo(float).tiny)
    out = []
    for k in np.argsort(np.abs(values), kind="stable"):
        lam = complex(values[k])
        if lam.imag < 0 and abs(lam.imag) > zero:
            continue                         # the conjugate of a pair: reported once
        shape = vectors[:, k] / vectors[np.argmax(np.abs(vectors[:, k])), k]
        size = abs(lam)
        if size <= zero:
            out.append(Mode(0.0, 0.0, lam, shape, "integrator"))
        else:
            kind = "oscillatory" if abs(lam.imag) > zero else "real"
            out.append(Mode(size / (2 * math.pi), -lam.real / size, lam, shape, kind))
    return out


def _select(names, chosen, what):
    """Indices of ``chosen`` (names or indices) among ``names``."""
    if chosen is None:
        return list(range(len(names)))
    if isinstance(chosen, (str, int, np.integer)):
        chosen = [chosen]
    out = []
    for c in chosen:
        if isinstance(c, str) and c in names:
            out.append(names.index(c))
        elif isinstance(c, (int, np.integer)) and not isinstance(c, bool) and 0 <= c < len(names):
            out.append(int(c))
        else:
            raise ValueError(f"{what}: {c!r} is not one of {', '.join(names)} (or an index below {len(names)})")
    if not out:
        raise ValueError(f"{what} must name at least one of {', '.join(names)}")
    return out


def _check_frequencies(frequencies_hz) -> np.ndarray:
    """``frequencies_hz`` as a 1-D float array of positive finite frequencies (Hz), checked."""
    f = real_array("frequencies_hz", frequencies_hz)
    if f.ndim != 1 or f.size < 1:
        raise ValueError(f"frequencies_hz must be a 1-D array of at least one frequency, got shape {f.shape}")
    if not (finite(f) and f.min() > 0):
        raise ValueError("frequencies_hz must be positive and finite (Hz)")
    return f


def frequency_response(system, frequencies_hz=DEFAULT_FREQUENCIES_HZ, inputs=None,
                       outputs=LENGTH_NAMES) -> FrequencyResponse:
    """C (jwI - A)^-1 B + D at w = 2 pi f for each of ``frequencies_hz`` (Hz), from the chosen
    ``inputs`` to the chosen ``outputs`` (names or indices of the system's; default every
    voltage to every leg length, m/V).  Solved directly at each frequency (no transfer-function
    polynomials, which lose the stiff system's accuracy)."""
    system = _check_system(system)
    f = _check_frequencies(frequencies_hz)
    cols = _select(system.input_names, inputs, "inputs")
    rows_ = _select(system.output_names, outputs, "outputs")
    A, B, C, D = system.A, system.B[:, cols], system.C[rows_], system.D[np.ix_(rows_, cols)]
    n = A.shape[0]
    pencil = (2j * math.pi * f)[:, None, None] * np.eye(n) - A
    try:
        solved = np.linalg.solve(pencil, np.broadcast_to(B, (len(f),) + B.shape))
    except np.linalg.LinAlgError:
        raise ValueError("frequencies_hz: jwI - A is singular at one of them (a pole on the imaginary axis)") \
            from None
    response = C @ solved + D
    if not np.isfinite(response).all():
        raise FloatingPointError("the frequency response is not finite (a pole on the imaginary axis)")
    return FrequencyResponse(f, response, tuple(system.input_names[c] for c in cols),
                             tuple(system.output_names[r] for r in rows_))


def analyse(system, frequencies_hz=DEFAULT_FREQUENCIES_HZ) -> LinearizationResults:
    """``system`` with its modes and its frequency response (every voltage to every leg length)."""
    return LinearizationResults(_check_system(system), modes(system), frequency_response(system, frequencies_hz))


# -- files -----------------------------------------------------------------------------------
def _write_matrix(path, matrix, row_names, column_names):
    with atomic_open(path, "w") as f:
        writer = csv.writer(f, lineterminator="\n")
        writer.writerow(("", *column_names))
        for name, row in zip(row_names, matrix):
            writer.writerow((name, *(repr(float(v)) for v in row)))


def _write_modes(path, found, state_names):
    with atomic_open(path, "w") as f:
        writer = csv.writer(f, lineterminator="\n")
        writer.writerow(("frequency_hz", "damping_ratio", "eigenvalue_real_1_s", "eigenvalue_imag_1_s", "kind",
                         *(f"shape_abs_{s}" for s in state_names)))
        for m in found:
            writer.writerow((repr(m.frequency_hz), repr(m.damping_ratio), repr(m.eigenvalue.real),
                             repr(m.eigenvalue.imag), m.kind, *(f"{abs(v):.6g}" for v in m.shape)))


def _write_bode(path, response):
    magnitude, phase = response.magnitude_db, response.phase_deg
    header, columns = ["frequency_hz"], [response.frequencies_hz]
    for o, out in enumerate(response.output_names):
        for i, inp in enumerate(response.input_names):
            header += [f"{out}/{inp}_dB", f"{out}/{inp}_deg"]
            columns += [magnitude[:, o, i], phase[:, o, i]]
    with atomic_open(path, "w") as f:
        np.savetxt(f, np.column_stack(columns), delimiter=",", fmt="%.10g", header=",".join(header), comments="")


def save(system_or_results, folder, stem) -> list:
    """Write a linearization into ``folder`` (a files.RunFolder, whose caller commits it; or a
    path, for which a RunFolder is made and committed here): ``<stem>_A.csv``, ``_B.csv``,
    ``_C.csv``, ``_D.csv`` (names of the columns as header, of the rows in the first column),
    ``<stem>_modes.csv``, ``<stem>_bode.csv`` (dB and degrees of every output/input pair),
    ``<stem>.json`` (operating point, names, modes, parameters) and ``<stem>.png`` (Bode plots).
    A LinearSystem is analysed first (``analyse``, the default frequencies).  Returns the names
    written."""
    if not isinstance(stem, str) or not stem or Path(stem).name != stem:
        raise ValueError(f"stem must be a file name without folders, got {stem!r}")
    results = system_or_results
    if isinstance(results, LinearSystem):
        results = analyse(results)
    if not isinstance(results, LinearizationResults):
        raise ValueError("system_or_results must be a LinearSystem or LinearizationResults, got "
                         f"{type(results).__name__}")
    if not isinstance(folder, RunFolder):
        with RunFolder(folder) as run:
            return save(results, run, stem)
    system, found, response = results.system, results.modes, results.response
    names = {"A": (system.state_names, system.state_names), "B": (system.state_names, system.input_names),
             "C": (system.output_names, system.state_names), "D": (system.output_names, system.input_names)}
    written = []
    for key, (row_names, column_names) in names.items():
        written.append(f"{stem}_{key}.csv")
        _write_matrix(folder.path(written[-1]), getattr(system, key), row_names, column_names)
    written += [f"{stem}_modes.csv", f"{stem}_bode.csv", f"{stem}.json", f"{stem}.png"]
    _write_modes(folder.path(written[-4]), found, system.state_names)
    _write_bode(folder.path(written[-3]), response)
    record = {"description": system.description, "operating_point": system.operating_point.record(),
              "state_names": list(system.state_names), "input_names": list(system.input_names),
              "output_names": list(system.output_names),
              "modes": [m.record(system.state_names) for m in found]}
    if system.params is not None:
        record = {**parameters_record(system.params), **record}
    write_json(folder.path(written[-2]), record)
    title = ", ".join(str(v) for v in system.description.values())
    response.figure(folder.path(written[-1]), title=f"frequency response: {title}" if title else "frequency response")
    return written


__all__ = ["linearize_model", "linearize_machine", "static_hold", "modes", "frequency_response", "analyse", "save",
           "LinearSystem", "OperatingPoint", "Mode", "FrequencyResponse", "LinearizationResults"]
