"""The controllers that set the motor voltages, by name (derivation §9, §14).

A controller runs at its samples (every step for the leg loop, every ``sample_period`` for the
model-based ones: a digital controller, its voltage held in between) and reads the input row
of that step: the voltages (open loop), the reference leg lengths (leg loop), or the reference
rows [l, ld, ldd] (REFERENCE_WIDTH) that the model-based laws turn into a task-space
reference by forward kinematics.  It senses the leg lengths and rates the motor encoders
measure (the integral of J Xd from the initial lengths), and the model-based ones the pose
those give by forward kinematics (or the true state, ``feedback="true"``).  Each clips its
voltages to its own ``voltage_limit``; the plant (``Machine``) holds no controller setting.

The built-in ones are listed in ``CONTROLLERS``: each entry names its gains' type, its law's
code (``core.codes.ControlLaw``, a fixed number) and the compiled loop that runs it.  A user's
own numba function, wrapped in a ``UserController`` with its gains (checked against the number
it declares, so that compiled code never reads past them), goes through an uncached loop; a
plain Python function (``PythonController``) through a slower loop that returns to Python at
each sample.  Adding a built-in controller means its law in ``laws``, its branch in
``loop.model_based_voltage``, its gains class and its entry here, and tests.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal, TypeVar

import numpy as np

from ..core.checks import real_array, real_number
from ..core.codes import ControlLaw
from ..core.errors import ArgumentError
from . import loop
from .laws import FEEDBACK, REFERENCE_WIDTH

__all__ = [
    "LegLoop",
    "ComputedTorque",
    "PassivityBased",
    "FeedforwardPD",
    "Controller",
    "CONTROLLERS",
    "UserController",
    "PythonController",
    "Gains",
    "Feedback",
    "sample_steps",
    "DEFAULT_VOLTAGE_LIMIT",
    "with_voltage_limit",
    "controller_of",
    "controller_by_name",
]

_C = TypeVar("_C")
Feedback = Literal["encoders", "true"]
"""What a model-based controller feeds back (``laws.FEEDBACK``)."""


DEFAULT_VOLTAGE_LIMIT = 60.0
"""V: the built-in controllers' voltage limit on a machine whose Params give no
``supply_voltage`` (ours, the one the paper's experiments use)."""


def _check_numbers(obj: Any, names: tuple[str, ...]) -> None:
    """Each named field of a gains dataclass a finite non-negative number (the voltage limit
    may be None: the machine's); errors name it."""
    cls = type(obj).__name__
    for name in names:
        value = getattr(obj, name)
        if name == "voltage_limit" and (value is None or value == math.inf):
            continue  # the machine's, or none (a current or force drive without limits)
        if not (math.isfinite(real_number(f"{cls}.{name}", value)) and value >= 0):
            raise ArgumentError(
                f"{cls}.{name}", f"{cls}.{name} must be a finite non-negative number, got {value!r}"
            )
    if obj.voltage_limit == 0:
        raise ArgumentError(f"{cls}.voltage_limit", f"{cls}.voltage_limit must be positive")


def _voltage_limit(obj: Any) -> float:
    """A gains dataclass's voltage limit, V: its own, or DEFAULT_VOLTAGE_LIMIT where it is None
    (``Machine.track`` gives it the machine's command limit before it reads the gains)."""
    return DEFAULT_VOLTAGE_LIMIT if obj.voltage_limit is None else obj.voltage_limit


def _unit_record(gains: Any) -> dict[str, Any]:
    """{field named with its unit (``UNIT_NAMES``): value} of a gains dataclass."""
    return {
        gains.UNIT_NAMES.get(f.name, f.name): getattr(gains, f.name)
        for f in dataclasses.fields(gains)
    }


def with_voltage_limit(controller: _C, voltage_limit: float) -> _C:
    """``controller`` with ``voltage_limit`` where its own is None (a built-in's gains given
    no limit take the machine's: ``Machine.command_limit``); anything else as it is.

    Parameters
    ----------
    controller : object
        A gains object, or any other controller argument.
    voltage_limit : float
        V.

    Returns
    -------
    object
    """
    if (
        dataclasses.is_dataclass(controller)
        and not isinstance(controller, type)
        and getattr(controller, "voltage_limit", 0) is None
    ):
        return dataclasses.replace(controller, voltage_limit=voltage_limit)
    return controller


def _check_sampling(obj: Any) -> None:
    """The sample_period (None, or a positive finite number of s) and feedback of a
    controller's dataclass; errors name the field."""
    cls = type(obj).__name__
    period = obj.sample_period
    if period is not None and not (
        math.isfinite(real_number(f"{cls}.sample_period", period)) and period > 0
    ):
        raise ArgumentError(
            f"{cls}.sample_period",
            f"{cls}.sample_period must be a positive number of s, got {period!r}",
        )
    if not isinstance(obj.feedback, str) or obj.feedback not in FEEDBACK:
        raise ArgumentError(
            f"{cls}.feedback",
            f"{cls}.feedback must be one of {', '.join(FEEDBACK)}, got {obj.feedback!r}",
        )


def sample_steps(period: float | None, dt: float) -> int:
    """The steps of dt per controller sample: period / dt, which must be a whole number.

    Parameters
    ----------
    period : float or None
        The controller's sample period, s; None: every step.
    dt : float
        The step, s.

    Returns
    -------
    int
        round(period / dt), at least 1 (1 for None).

    Raises
    ------
    ArgumentError
        Naming ``sample_period``, unless the period is a whole number >= 1 of steps (to 1e-9
        relative).
    """
    if period is None:
        return 1
    steps = round(period / dt)
    if steps < 1 or abs(steps * dt - period) > 1e-9 * period:
        raise ArgumentError(
            "sample_period",
            f"the controller's sample_period = {period:g} s must be a whole "
            f"number of steps of dt = {dt:g} s",
        )
    return steps


@dataclass(frozen=True)
class LegLoop:
    """Gains of the default per-leg position loop (derivation §9; our choice, the paper gives none).

    V_i = clip(kp (l_ref_i - l_i) - kd ldot_i, +-voltage_limit), on the lengths the motor
    encoders measure.  With the paper's motor a volt drives a free leg at 2.7 mm/s, so
    kp = 40 V/mm closes the loop near 110 rad/s, seven times the experiments' highest
    frequency (5 pi rad/s); the 12 ms mechanical pole damps it, so no kd is needed.  The
    experiments' fastest legs need about 48 V (Exp. 2) and 60 V (Exp. 3): with a 60 V limit the
    loop saturates only while it catches the jump of the reference at t = 0 (Exp. 2 and 3,
    under 0.1 s) and, in Exp. 3 after that, legs 1 and 2 for 7.6 % and 5.7 % of the time (the
    others never; measured at 10 us, reported per run in ``SimulationResult.events``).

    Parameters
    ----------
    kp : float, optional
        V/m (default 40000, i.e. 40 V/mm).
    kd : float, optional
        V s/m (default 0).
    voltage_limit : float, optional
        V, positive (inf: none); default None: the machine's (``Machine.command_limit``: its
        ``Params.supply_voltage``, or ``DEFAULT_VOLTAGE_LIMIT``; with a current or force drive
        its current or force limit, in A or N, and a limit in V is refused).

    Raises
    ------
    ArgumentError
        Naming the field, for a gain that is not a finite non-negative number or a voltage
        limit of 0.

    Notes
    -----
    It runs at every step (``sample_period`` None) on the encoder lengths (``feedback``
    "encoders"): class attributes, not fields.
    """

    UNIT_NAMES: ClassVar[dict[str, str]] = {
        "kp": "kp_V_per_m",
        "kd": "kd_V_s_per_m",
        "voltage_limit": "voltage_limit_V",
    }
    """Each gain's name with its unit (params.json, and the run file's keys)."""

    kp: float = 40000.0  # V/m
    kd: float = 0.0  # V s/m
    voltage_limit: float | None = None  # V; None: the machine's (Machine.command_limit)

    sample_period = None  # every step
    feedback = "encoders"

    def __post_init__(self) -> None:
        _check_numbers(self, ("kp", "kd", "voltage_limit"))

    def vector(self) -> np.ndarray:
        """The gains as the compiled loop reads them.

        Returns
        -------
        numpy.ndarray, shape (3,)
            [kp, kd, voltage_limit].
        """
        return np.array([self.kp, self.kd, _voltage_limit(self)], dtype=float)

    def to_dict(self) -> dict[str, Any]:
        """The gains with their units, for params.json.

        Returns
        -------
        dict of str to Any
            {name with its unit: value}.
        """
        return _unit_record(self)


@dataclass(frozen=True)
class ComputedTorque:
    """Computed torque in task space (derivation §14): F = J^-T (M (Xdd_ref + kd e_d + kp e) +
    V_m Xd + G), e = X_ref - X, at the sensed state, through the actuator model to voltages.

    kp = w^2 and kd = 2 w (critical damping) with w = 200 rad/s by default, the same gains for
    every coordinate (1/s^2, 1/s: the law is an acceleration, so metres and radians share them).
    Sampled every ``sample_period`` s (zero-order hold).

    Parameters
    ----------
    kp : float, optional
        1/s^2 (default 4e4).
    kd : float, optional
        1/s (default 400).
    sample_period : float, optional
        s (default 1e-3): a whole number of the run's steps.
    feedback : {"encoders", "true"}
        "encoders" (the pose by forward kinematics of the encoder lengths) or "true" (the
        simulation's state).
    voltage_limit : float, optional
        V, positive (inf: none); default None: the machine's (``Machine.command_limit``: its
        ``Params.supply_voltage``, or ``DEFAULT_VOLTAGE_LIMIT``; with a current or force drive
        its current or force limit, in A or N, and a limit in V is refused).

    Raises
    ------
    ArgumentError
        Naming the field, for a gain that is not a finite non-negative number, a voltage limit
        of 0, a sample period that is not a positive number, or an unknown feedback.
    """

    UNIT_NAMES: ClassVar[dict[str, str]] = {
        "kp": "kp_per_s2",
        "kd": "kd_per_s",
        "sample_period": "sample_period_s",
        "voltage_limit": "voltage_limit_V",
    }
    """Each gain's name with its unit (params.json, and the run file's keys)."""

    kp: float = 4e4  # 1/s^2
    kd: float = 400.0  # 1/s
    sample_period: float = 1e-3  # s
    feedback: Feedback = "encoders"
    voltage_limit: float | None = None  # V; None: the machine's (Machine.command_limit)

    def __post_init__(self) -> None:
        _check_numbers(self, ("kp", "kd", "voltage_limit"))
        _check_sampling(self)

    def vector(self) -> np.ndarray:
        """The gains as the compiled law reads them (``laws.computed_torque``).

        Returns
        -------
        numpy.ndarray, shape (4,)
            [kp, kd, voltage_limit, 1.0 for the true state else 0.0].
        """
        return np.array([self.kp, self.kd, _voltage_limit(self), float(self.feedback == "true")])

    def to_dict(self) -> dict[str, Any]:
        """The gains with their units, for params.json.

        Returns
        -------
        dict of str to Any
            {name with its unit: value}.
        """
        return _unit_record(self)


@dataclass(frozen=True)
class PassivityBased:
    """Slotine and Li's passivity-based law (derivation §14), which rests on the skew-symmetry
    of Mdot - 2 V_m: Xd_r = Xd_ref + lam e, s = Xd_r - Xd,
    F = J^-T (M Xdd_r + V_m Xd_r + G + kd M s).  Sampled and sensed like ComputedTorque.

    Parameters
    ----------
    lam : float, optional
        1/s (default 200).
    kd : float, optional
        1/s (default 200).
    sample_period : float, optional
        s (default 1e-3): a whole number of the run's steps.
    feedback : {"encoders", "true"}
        As in ``ComputedTorque``.
    voltage_limit : float, optional
        V, positive (inf: none); default None: the machine's (``Machine.command_limit``: its
        ``Params.supply_voltage``, or ``DEFAULT_VOLTAGE_LIMIT``; with a current or force drive
        its current or force limit, in A or N, and a limit in V is refused).

    Raises
    ------
    ArgumentError
        Naming the field, as for ``ComputedTorque``.
    """

    UNIT_NAMES: ClassVar[dict[str, str]] = {
        "lam": "lambda_per_s",
        "kd": "kd_per_s",
        "sample_period": "sample_period_s",
        "voltage_limit": "voltage_limit_V",
    }
    """Each gain's name with its unit (params.json, and the run file's keys)."""

    lam: float = 200.0  # 1/s
    kd: float = 200.0  # 1/s
    sample_period: float = 1e-3  # s
    feedback: Feedback = "encoders"
    voltage_limit: float | None = None  # V; None: the machine's (Machine.command_limit)

    def __post_init__(self) -> None:
        _check_numbers(self, ("lam", "kd", "voltage_limit"))
        _check_sampling(self)

    def vector(self) -> np.ndarray:
        """The gains as the compiled law reads them (``laws.passivity_based``).

        Returns
        -------
        numpy.ndarray, shape (4,)
            [lam, kd, voltage_limit, 1.0 for the true state else 0.0].
        """
        return np.array([self.lam, self.kd, _voltage_limit(self), float(self.feedback == "true")])

    def to_dict(self) -> dict[str, Any]:
        """The gains with their units, for params.json.

        Returns
        -------
        dict of str to Any
            {name with its unit: value}.
        """
        return _unit_record(self)


@dataclass(frozen=True)
class FeedforwardPD:
    """The voltages of the reference's inverse dynamics through the actuator model, plus a
    per-leg PD on the encoder lengths: V = V_ff + kp (l_ref - l) + kd (ld_ref - ld), clipped.

    Parameters
    ----------
    kp : float, optional
        V/m (default 40000).
    kd : float, optional
        V s/m (default 0).
    sample_period : float, optional
        s (default 1e-3): a whole number of the run's steps.
    voltage_limit : float, optional
        V, positive (inf: none); default None: the machine's (``Machine.command_limit``: its
        ``Params.supply_voltage``, or ``DEFAULT_VOLTAGE_LIMIT``; with a current or force drive
        its current or force limit, in A or N, and a limit in V is refused).

    Raises
    ------
    ArgumentError
        Naming the field, as for ``ComputedTorque``.

    Notes
    -----
    ``feedback`` is "encoders", a class attribute: the PD acts on the encoder lengths.
    """

    UNIT_NAMES: ClassVar[dict[str, str]] = {
        "kp": "kp_V_per_m",
        "kd": "kd_V_s_per_m",
        "sample_period": "sample_period_s",
        "voltage_limit": "voltage_limit_V",
    }
    """Each gain's name with its unit (params.json, and the run file's keys)."""

    kp: float = 40000.0  # V/m
    kd: float = 0.0  # V s/m
    sample_period: float = 1e-3  # s
    feedback = "encoders"
    voltage_limit: float | None = None  # V; None: the machine's (Machine.command_limit)

    def __post_init__(self) -> None:
        _check_numbers(self, ("kp", "kd", "voltage_limit"))
        _check_sampling(self)

    def vector(self) -> np.ndarray:
        """The gains as the compiled law reads them (``laws.feedforward_pd``).

        Returns
        -------
        numpy.ndarray, shape (3,)
            [kp, kd, voltage_limit].
        """
        return np.array([self.kp, self.kd, _voltage_limit(self)])

    def to_dict(self) -> dict[str, Any]:
        """The gains with their units, for params.json.

        Returns
        -------
        dict of str to Any
            {name with its unit: value}.
        """
        return _unit_record(self)


Gains = LegLoop | ComputedTorque | PassivityBased | FeedforwardPD
"""The gains objects of the built-in controllers."""


@dataclass(frozen=True)
class Controller:
    """A built-in controller's registry entry (``CONTROLLERS``).

    Parameters
    ----------
    name : str
        Its name, the key in ``CONTROLLERS``.
    doc : str
        What it does.
    input : str
        What its input rows are.
    gains : type or None
        The type of its gains (LegLoop, ...; None for the open loop).
    law : ControlLaw
        Its law's code.
    loop : callable
        The compiled loop that runs it (``loop.run`` or ``loop.run_model_based``).
    reference_width : int, optional
        The columns of its input rows: 6, or ``REFERENCE_WIDTH`` ([l, ld, ldd]).
    """

    name: str
    doc: str
    input: str
    gains: type[Gains] | None
    law: ControlLaw
    loop: Callable[..., Any] = field(repr=False)
    reference_width: int = 6  # columns of its input rows: 6, or REFERENCE_WIDTH ([l, ld, ldd])


_REFERENCE_ROWS = "reference leg lengths, rates and accelerations [l, ld, ldd] (m, m/s, m/s^2)"
CONTROLLERS: dict[str, Controller] = {
    "open-loop": Controller(
        "open-loop",
        "the input row is the six motor voltages",
        "voltages (V)",
        None,
        ControlLaw.OPEN_LOOP,
        loop.run,
    ),
    "leg-loop": Controller(
        "leg-loop",
        "per-leg position loop on the encoder lengths (LegLoop)",
        "reference leg lengths (m)",
        LegLoop,
        ControlLaw.LEG_LOOP,
        loop.run,
    ),
    "computed-torque": Controller(
        "computed-torque",
        "computed torque in task space (ComputedTorque)",
        _REFERENCE_ROWS,
        ComputedTorque,
        ControlLaw.COMPUTED_TORQUE,
        loop.run_model_based,
        REFERENCE_WIDTH,
    ),
    "passivity": Controller(
        "passivity",
        "Slotine-Li passivity-based control (PassivityBased)",
        _REFERENCE_ROWS,
        PassivityBased,
        ControlLaw.PASSIVITY_BASED,
        loop.run_model_based,
        REFERENCE_WIDTH,
    ),
    "feedforward-pd": Controller(
        "feedforward-pd",
        "inverse-dynamics feed-forward plus per-leg PD (FeedforwardPD)",
        _REFERENCE_ROWS,
        FeedforwardPD,
        ControlLaw.FEEDFORWARD_PD,
        loop.run_model_based,
        REFERENCE_WIDTH,
    ),
}
"""The built-in controllers by name."""


@dataclass(frozen=True)
class UserController:
    """A user's numba-compiled controller, its gains and what it reads, for ``Machine.track``::

        function(t, row, l, ld, x, xd, terms, gains, memory, voltage)

    is called at each sample (every ``sample_period`` s; None: every step) with the time (s),
    the input row (6 reference lengths, or REFERENCE_WIDTH columns [l, ld, ldd] for a
    trajectory), the encoder lengths and rates, the sensed pose and rate (``feedback``: forward
    kinematics of the encoders, or the true state), the model's terms there (a mechanics.Data:
    J, M, jdot_xd, c = V_m Xd, G, l), its ``n_gains`` gains, its own ``n_memory`` entries of
    memory that persist over the run (zero at the start), and the six voltages to write (held
    until the next sample).  It may read those entries and nothing else: ``gains`` must have
    exactly ``n_gains`` finite numbers.  ``voltage_limit`` (V) only counts the steps at or
    beyond it as saturated (the function clips its own voltages).

    Parameters
    ----------
    function : numba function
        A ``numba.njit`` function (it has ``py_func``); it goes through an uncached loop
        (``loop.run_custom``).
    n_gains : int
        How many gains it reads, >= 0.
    gains : array_like, shape (n_gains,), optional
        Its gains, finite (None or empty for none); stored as a read-only float array.
    n_memory : int, optional
        Its entries of memory, >= 0 (default 0).
    sample_period : float, optional
        s; None (the default): every step.
    feedback : {"encoders", "true"}
        What ``x`` and ``xd`` are.
    name : str, optional
        Its name, in messages and progress bars.
    voltage_limit : float, optional
        V (default inf: nothing counts as saturated).

    Raises
    ------
    ArgumentError
        Naming the field: a function that is not a numba function, counts that are not whole
        numbers >= 0, gains of another shape or not finite, a bad sample period or feedback.
    """

    function: Any
    n_gains: int
    gains: Any = ()
    n_memory: int = 0
    sample_period: float | None = None
    feedback: Feedback = "encoders"
    name: str = "user"
    voltage_limit: float = math.inf

    def __post_init__(self) -> None:
        if not hasattr(self.function, "py_func"):
            raise ArgumentError(
                "UserController.function",
                "UserController.function must be a numba.njit function "
                "(for a plain Python function use PythonController)",
            )
        for field_name in ("n_gains", "n_memory"):
            value = getattr(self, field_name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise ArgumentError(
                    f"UserController.{field_name}",
                    f"UserController.{field_name} must be a whole number >= 0, got {value!r}",
                )
        gains = real_array("UserController.gains", [] if self.gains is None else self.gains)
        if gains.shape != (self.n_gains,):
            raise ArgumentError(
                "UserController.gains",
                f"UserController.gains must have shape ({self.n_gains},) "
                f"for {self.name}, got {gains.shape}",
            )
        if not np.all(np.isfinite(gains)):
            raise ArgumentError(
                "UserController.gains", f"UserController.gains must be finite, got {gains}"
            )
        gains.setflags(write=False)
        object.__setattr__(self, "gains", gains)
        _check_sampling(self)


@dataclass(frozen=True)
class PythonController:
    """A plain Python controller, the slower path.

    ``function(t, row, l, ld, x, xd, terms, memory) -> six voltages``, called from Python at
    each sample (every ``sample_period`` s) with copies of the arrays (``terms`` a dict of J, M,
    jdot_xd, c, G, l) and its ``memory`` (``n_memory`` floats, persistent); between samples the
    compiled loop holds the voltages.  About 30 us of Python per sample: a 1 kHz controller
    costs 0.03 s per simulated second.

    Parameters
    ----------
    function : callable
        The controller; its result must be six finite voltages, V.
    n_memory : int, optional
        Its entries of memory, >= 0 (default 0).
    sample_period : float, optional
        s (default 1e-3; not None): a whole number of the run's steps.
    feedback : {"encoders", "true"}
        What ``x`` and ``xd`` are.
    name : str, optional
        Its name, in messages.
    voltage_limit : float, optional
        V: steps at or beyond it count as saturated (default inf).

    Raises
    ------
    ArgumentError
        Naming the field: a function that is not callable, a count that is not a whole
        number >= 0, a sample period that is not a positive number, or a bad feedback.
    """

    function: Callable[..., Any]
    n_memory: int = 0
    sample_period: float = 1e-3
    feedback: Feedback = "encoders"
    name: str = "python"
    voltage_limit: float = math.inf

    def __post_init__(self) -> None:
        if not callable(self.function):
            raise ArgumentError(
                "PythonController.function", "PythonController.function must be callable"
            )
        if (
            isinstance(self.n_memory, bool)
            or not isinstance(self.n_memory, int)
            or self.n_memory < 0
        ):
            raise ArgumentError(
                "PythonController.n_memory",
                f"PythonController.n_memory must be a whole number >= 0, got {self.n_memory!r}",
            )
        _check_sampling(self)
        if self.sample_period is None:
            raise ArgumentError(
                "PythonController.sample_period",
                "PythonController.sample_period must be a number of s",
            )


def controller_of(gains: Any) -> Controller:
    """The registry entry of a gains object.

    Parameters
    ----------
    gains : Gains
        A LegLoop, ComputedTorque, PassivityBased or FeedforwardPD (its exact type).

    Returns
    -------
    Controller

    Raises
    ------
    ArgumentError
        Naming ``controller``, for anything else.
    """
    for entry in CONTROLLERS.values():
        if entry.gains is not None and type(gains) is entry.gains:
            return entry
    raise ArgumentError("controller", f"not the gains of a built-in controller: {gains!r}")


def controller_by_name(name: str) -> Controller:
    """The registry entry of a built-in controller's name.

    Parameters
    ----------
    name : str
        A key of ``CONTROLLERS``.

    Returns
    -------
    Controller

    Raises
    ------
    ArgumentError
        Naming ``controller``, for an unknown name.
    """
    if not isinstance(name, str) or name not in CONTROLLERS:
        raise ArgumentError(
            "controller", f"unknown controller {name!r}; allowed: {', '.join(CONTROLLERS)}"
        )
    return CONTROLLERS[name]
