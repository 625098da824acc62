"""Platform trajectories X(t) with exact derivatives: pose, rate, acceleration and jerk.

Every trajectory is a frozen dataclass with::

    evaluate(t, order=2) -> (X, Xd, Xdd, Xddd)[:order + 1]   # each (n, 6): m, rad and their rates
    poses(t)             -> X (n, 6)
    duration             -> the time (s) after which it is at rest, None if it never is

X = [Px, Py, Pz, alpha, beta, gamma] (m, rad), Xd its time derivative (Euler-angle rates), and so
on.  The derivatives are exact: analytic (sums of sines, the minimum-jerk quintic) or of the
piecewise polynomial (the quintic splines of waypoints and samples), not differences.
The trajectories::

    SumOfSines        offset + sums of A sin/cos(k w t), the paper's [67]-[69]; periodic
    MinimumJerk       rest-to-rest quintic from one pose to another
    Waypoints         a rest-to-rest quintic spline through given poses
    PoseSamples       the same spline through sampled poses (a CSV of t and X)
    LegLengthSamples  the same spline through sampled leg lengths (not poses: evaluate_lengths)

Reading them from files is ``stewart_sim.io.readers``' job, and from TOML tables the app's.
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import ArrayLike
from scipy.interpolate import make_interp_spline, make_smoothing_spline

from ..core.checks import MIN_STEP_S, count, positive_step, real_array, real_number, rows, vector
from ..core.errors import ArgumentError

__all__ = [
    "COORDINATES",
    "MAX_ORDER",
    "Trajectory",
    "Term",
    "mm_or_deg_scale",
    "SumOfSines",
    "MinimumJerk",
    "RestToRestSpline",
    "Waypoints",
    "PoseSamples",
    "LegLengthSamples",
    "sample_times",
    "derivative_order",
    "increasing_times",
    "spline_times",
    "MAX_RATE",
    "MAX_HARMONIC",
    "MAX_SPLINE_TIME_S",
    "MIN_RELATIVE_SPACING",
    "finite_seconds",
    "nonempty_string",
]

COORDINATES = ("x", "y", "z", "alpha", "beta", "gamma")
"""Pose coordinates by name, in the order of X."""
MAX_ORDER = 3
"""The highest derivative a trajectory gives, the jerk."""
MAX_RATE = math.pi / MIN_STEP_S
"""The fastest term a ``SumOfSines`` may have (rad/s): the Nyquist rate pi/dt of the shortest
step a run may take (``checks.MIN_STEP_S``, 1 ns), 3.1e9 rad/s; no run could sample a faster
one (its samples would alias to a slower wave)."""
MAX_HARMONIC = 2**53
"""The largest harmonic of a ``Term``: the integers a float holds exactly."""
MAX_SPLINE_TIME_S = 1e12
"""The largest time (s) of a spline's times (31,700 years): beyond ~1e150 s the spline's
collocation matrix underflows (singular); any run ends long before this."""
MIN_RELATIVE_SPACING = 1e-9
"""The smallest spacing of a spline's times, as a fraction of their span and of their largest
size: closer times lose the waypoints' digits (the spline misses them by eps / this)."""

if TYPE_CHECKING:
    from scipy.interpolate import BSpline


def sample_times(name: str, t: ArrayLike) -> np.ndarray:
    """``t`` as a 1-D float array of finite times.

    Parameters
    ----------
    name : str
        The argument's name, for the error.
    t : array_like, shape (n,)
        Times, s (any order; n may be 0).

    Returns
    -------
    numpy.ndarray, shape (n,)

    Raises
    ------
    ArgumentError
        Naming ``name``: not real numbers, not 1-D, or not finite.
    """
    arr = real_array(name, t)
    if arr.ndim != 1:
        raise ArgumentError(
            name, f"{name} must be a 1-D array of times in s, got shape {arr.shape}"
        )
    if not np.isfinite(arr).all():
        raise ArgumentError(name, f"{name} must be finite")
    return arr


def derivative_order(order: int) -> int:
    """``order`` as an integer 0..3 (pose, rate, acceleration, jerk).

    Parameters
    ----------
    order : int
        The highest derivative asked for.

    Returns
    -------
    int

    Raises
    ------
    ArgumentError
        Naming ``order``: not an integer, or not in 0..``MAX_ORDER``.
    """
    order = count(order, "order")
    if order > MAX_ORDER:
        raise ArgumentError("order", f"order must be 0 (pose) to {MAX_ORDER} (jerk), got {order}")
    return order


def increasing_times(name: str, t: ArrayLike) -> np.ndarray:
    """``t`` as at least two finite times, strictly increasing.

    Parameters
    ----------
    name : str
        The argument's name, for the error.
    t : array_like, shape (n,)
        Times, s, n >= 2.

    Returns
    -------
    numpy.ndarray, shape (n,)

    Raises
    ------
    ArgumentError
        Naming ``name``: not 1-D finite times (``sample_times``), fewer than two, or not
        strictly increasing (the message gives the first pair out of order).
    """
    arr = sample_times(name, t)
    if arr.size < 2:
        raise ArgumentError(name, f"{name} needs at least 2 times, got {arr.size}")
    steps = np.diff(arr)
    if np.any(steps <= 0):
        k = int(np.argmax(steps <= 0))
        raise ArgumentError(
            name,
            f"{name} must be strictly increasing: {name}[{k + 1}] = {arr[k + 1]:g} s "
            f"after {name}[{k}] = {arr[k]:g} s",
        )
    return arr


def spline_times(name: str, t: ArrayLike) -> np.ndarray:
    """``t`` as the times of a quintic spline: ``increasing_times``, within what a spline of
    floats resolves.

    Parameters
    ----------
    name : str
        The argument's name, for the error.
    t : array_like, shape (n,)
        Times, s, n >= 2.

    Returns
    -------
    numpy.ndarray, shape (n,)

    Raises
    ------
    ArgumentError
        Naming ``name``: as ``increasing_times``; a time beyond +-``MAX_SPLINE_TIME_S``; or two
        times closer than ``checks.MIN_STEP_S`` (1 ns) or than ``MIN_RELATIVE_SPACING`` of the
        span and of the largest time (the message names the pair and the limit).
    """
    arr = increasing_times(name, t)
    largest = float(np.abs(arr).max())
    if largest > MAX_SPLINE_TIME_S:
        k = int(np.argmax(np.abs(arr)))
        raise ArgumentError(
            name,
            f"{name}[{k}] = {float(arr[k])!r} s is beyond +-{MAX_SPLINE_TIME_S:g} s "
            "(MAX_SPLINE_TIME_S): a spline's collocation matrix of such times is singular or "
            "loses their digits; shift the times to start near 0",
        )
    steps = np.diff(arr)
    k = int(np.argmin(steps))
    span = float(arr[-1] - arr[0])
    scale = max(span, largest)
    pair = (
        f"{name}[{k}] = {float(arr[k])!r} s and {name}[{k + 1}] = {float(arr[k + 1])!r} s are "
        f"{steps[k]:.3g} s apart"
    )
    if steps[k] < MIN_STEP_S:
        raise ArgumentError(
            name,
            f"{pair}, less than {MIN_STEP_S:g} s (checks.MIN_STEP_S, the shortest step of a "
            "run): the spline's derivatives would overflow",
        )
    if steps[k] < MIN_RELATIVE_SPACING * scale:
        raise ArgumentError(
            name,
            f"{pair}, {steps[k] / scale:.3g} of the times' span and size ({scale:g} s); the "
            f"spline needs at least {MIN_RELATIVE_SPACING:g} of it (MIN_RELATIVE_SPACING): "
            "closer times lose the waypoints' digits",
        )
    return arr


def finite_seconds(name: str, value: float) -> float:
    """``value`` as a finite number of seconds.

    Parameters
    ----------
    name : str
        The argument's name, for the error.
    value : float
        A time, s (any sign).

    Returns
    -------
    float

    Raises
    ------
    ArgumentError
        Naming ``name``: not a real number, or not finite.
    """
    value = real_number(name, value)
    if not math.isfinite(value):
        raise ArgumentError(name, f"{name} must be a finite number of seconds, got {value!r}")
    return value


def nonempty_string(name: str, value: str) -> str:
    """``value``, refused unless a non-empty string.

    Parameters
    ----------
    name : str
        The argument's name, for the error.
    value : str
        The string.

    Returns
    -------
    str
        ``value``.

    Raises
    ------
    ArgumentError
        Naming ``name``: not a string, or empty.
    """
    if not isinstance(value, str) or not value:
        raise ArgumentError(name, f"{name} must be a non-empty string, got {value!r}")
    return value


def _frozen_array(arr: ArrayLike) -> np.ndarray:
    """A read-only float copy of ``arr``."""
    arr = np.array(arr, dtype=float)
    arr.flags.writeable = False
    return arr


class Trajectory:
    """Base of the pose trajectories.

    ``evaluate`` checks its arguments and calls ``_evaluate``; subclasses give ``name``,
    ``duration`` (the time in s after which they are at rest, None if never) and
    ``_evaluate(t, order)`` (t checked, 1-D; order 0..3).
    """

    name: str

    if TYPE_CHECKING:

        @property
        def duration(self) -> float | None:
            """The time (s) after which it is at rest, None if never (given by subclasses)."""

    def evaluate(self, t: ArrayLike, order: int = 2) -> tuple[np.ndarray, ...]:
        """The pose and its derivatives up to ``order`` at the given times.

        Parameters
        ----------
        t : array_like, shape (n,)
            Times, s (finite, any order).
        order : int, optional
            The highest derivative, 0 (pose) to 3 (jerk); default 2.

        Returns
        -------
        tuple of numpy.ndarray
            (X, Xd, Xdd, Xddd)[:order + 1], each of shape (n, 6): pose (m, rad), rate (m/s,
            rad/s), acceleration (m/s^2, rad/s^2), jerk (m/s^3, rad/s^3).

        Raises
        ------
        ArgumentError
            Naming ``t`` or ``order``.
        """
        return self._evaluate(sample_times("t", t), derivative_order(order))

    def poses(self, t: ArrayLike) -> np.ndarray:
        """The poses X(t).

        Parameters
        ----------
        t : array_like, shape (n,)
            Times, s.

        Returns
        -------
        numpy.ndarray, shape (n, 6)
            The poses, m and rad.

        Raises
        ------
        ArgumentError
            Naming ``t``.
        """
        return self.evaluate(t, 0)[0]

    def check_step(self, dt: float, name: str = "dt") -> float:
        """``dt`` as the step of a run that samples this trajectory (``SumOfSines`` also
        refuses a step beyond the Nyquist rate of its fastest term).

        Parameters
        ----------
        dt : float
            The step, s.
        name : str, optional
            The argument's name, for the error (default ``"dt"``).

        Returns
        -------
        float
            ``dt``.

        Raises
        ------
        ArgumentError
            Naming ``name``: not a step (``checks.positive_step``).
        """
        return positive_step(dt, name)

    @property
    def end_time(self) -> float | None:
        """The time (s) after which it is at rest, None if never, which is ``duration`` (but
        t0 + duration for ``MinimumJerk``, whose ``duration`` is the length of its motion)."""
        return self.duration

    def _evaluate(self, t: np.ndarray, order: int) -> tuple[np.ndarray, ...]:
        """(X, Xd, ...)[:order + 1] at the checked times t (given by subclasses)."""
        raise NotImplementedError


# -- sums of sines (the paper's experiments) ------------------------------------------------
_SIN_DERIVATIVES = ((1, "sin"), (1, "cos"), (-1, "sin"), (-1, "cos"))
"""(sign, f) with d^m/du^m sin u = sign * f(u), m = 0..3; those of cos u start one further on."""


@dataclasses.dataclass(frozen=True)
class Term:
    """amplitude f(harmonic w t) added to one pose coordinate, in SI units (m and rad).

    The paper gives its amplitudes in mm and degrees: ``Term.in_mm_deg`` takes them so.

    Parameters
    ----------
    coordinate : {"x", "y", "z", "alpha", "beta", "gamma"}
        The pose coordinate (``COORDINATES``).
    amplitude : float
        In m for x, y, z and in rad for alpha, beta, gamma.
    function : {"sin", "cos"}
        f, the sine or the cosine.
    harmonic : int
        The multiple of the trajectory's w, 1 to ``MAX_HARMONIC``.

    Raises
    ------
    ArgumentError
        Naming the field (``"Term.coordinate"``, ...): an unknown coordinate or function, an
        amplitude that is not a finite number, or a harmonic that is not an integer from 1 to
        ``MAX_HARMONIC``.
    """

    coordinate: Literal["x", "y", "z", "alpha", "beta", "gamma"]
    amplitude: float
    function: Literal["sin", "cos"]
    harmonic: int  # >= 1

    def __post_init__(self) -> None:
        if self.coordinate not in COORDINATES:
            raise ArgumentError(
                "Term.coordinate",
                f"Term.coordinate {self.coordinate!r} is not one of {', '.join(COORDINATES)}",
            )
        if self.function not in ("sin", "cos"):
            raise ArgumentError(
                "Term.function", f"Term.function must be 'sin' or 'cos', got {self.function!r}"
            )
        amplitude = real_number("Term.amplitude", self.amplitude)
        if not math.isfinite(amplitude):
            raise ArgumentError(
                "Term.amplitude", f"Term.amplitude must be finite, got {self.amplitude!r}"
            )
        harmonic = count(self.harmonic, "Term.harmonic", minimum=1)
        if harmonic > MAX_HARMONIC:
            raise ArgumentError(
                "Term.harmonic",
                f"Term.harmonic = {harmonic if harmonic < 10**30 else 'over 1e30'} is more than "
                f"{MAX_HARMONIC} (2^53, MAX_HARMONIC): a float cannot hold it exactly, and "
                f"harmonic * omega would pass {MAX_RATE:.3g} rad/s (MAX_RATE) for any omega "
                "above 3.5e-7 rad/s",
            )

    @classmethod
    def in_mm_deg(
        cls,
        coordinate: Literal["x", "y", "z", "alpha", "beta", "gamma"],
        amplitude_mm_or_deg: float,
        function: Literal["sin", "cos"] = "sin",
        harmonic: int = 1,
    ) -> Term:
        """The term whose amplitude is given in mm (x, y, z) or degrees (alpha, beta, gamma),
        the paper's units.

        Parameters
        ----------
        coordinate, function, harmonic
            As in ``Term``.
        amplitude_mm_or_deg : float
            mm for x, y, z; degrees for alpha, beta, gamma.

        Returns
        -------
        Term
            Its amplitude in m or rad (1e-3 m/mm, pi/180 rad/deg).

        Raises
        ------
        ArgumentError
            As ``Term``.
        """
        if coordinate not in COORDINATES:
            return cls(coordinate, amplitude_mm_or_deg, function, harmonic)  # Term's error
        value = real_number("Term.amplitude", amplitude_mm_or_deg)
        return cls(coordinate, mm_or_deg_scale(coordinate) * value, function, harmonic)


def mm_or_deg_scale(coordinate: str) -> float:
    """SI units per mm (x, y, z) or per degree (alpha, beta, gamma): 1e-3 or pi/180."""
    return 1e-3 if COORDINATES.index(coordinate) < 3 else math.pi / 180.0


@dataclasses.dataclass(frozen=True)
class SumOfSines(Trajectory):
    """X(t) = offset + w(t) times the sum over the terms of amplitude f(harmonic omega t): the
    paper's [67]-[69] (w = 1).

    Periodic: never at rest (``duration`` None).  With ``fade_in`` T > 0 the terms fade in
    from rest, w(t) = s(t/T) the minimum-jerk quintic 10 u^3 - 15 u^4 + 6 u^5 over [0, T]
    (0 before, 1 after), so that the motion starts at the offset at rest with no jump of
    rate or acceleration; the derivatives follow by Leibniz's rule.

    Parameters
    ----------
    name : str
        Its name (non-empty).
    terms : tuple of Term
        The terms, their amplitudes in m and rad (``Term``); stored as a tuple.
    omega : float, optional
        w, rad/s (> 0; default pi).
    offset : array_like, shape (6,), optional
        The pose the terms are added to, SI (m, rad); default zeros.  Stored as a tuple of
        floats.
    fade_in : float, optional
        T, s: the terms fade in over [0, T] (default 0: from the start, as the paper's).

    Raises
    ------
    ArgumentError
        Naming the field (``"SumOfSines.omega"``, ...): an empty name, a term that is not a
        Term, an omega that is not a positive finite number, an offset that is not 6 finite
        numbers, a fade_in that is negative, not finite or shorter than ``MIN_STEP_S``, a term
        faster than ``MAX_RATE`` (harmonic * omega, rad/s), or amplitudes whose value or
        derivatives up to the jerk (amplitude (harmonic omega)^m) overflow a float.

    Warns
    -----
    UserWarning
        When ``evaluate`` is given three or more evenly spaced times (a run's steps) at or
        beyond the Nyquist rate of the fastest term (``check_step`` refuses such a step).
    """

    name: str
    terms: tuple[Term, ...]
    omega: float = math.pi
    offset: ArrayLike = (0.0,) * 6
    fade_in: float = 0.0

    def __post_init__(self) -> None:
        nonempty_string("SumOfSines.name", self.name)
        fade = real_number("SumOfSines.fade_in", self.fade_in)
        if not (fade == 0.0 or (math.isfinite(fade) and fade >= MIN_STEP_S)):
            raise ArgumentError(
                "SumOfSines.fade_in",
                f"SumOfSines.fade_in must be 0 or a finite time of at least {MIN_STEP_S:g} s, "
                f"got {self.fade_in!r}",
            )
        object.__setattr__(self, "fade_in", float(fade))
        terms = tuple(self.terms)
        for k, term in enumerate(terms):
            if not isinstance(term, Term):
                raise ArgumentError(
                    f"SumOfSines.terms[{k}]", f"SumOfSines.terms[{k}] must be a Term, got {term!r}"
                )
        omega = real_number("SumOfSines.omega", self.omega)
        if not (math.isfinite(omega) and omega > 0):
            raise ArgumentError(
                "SumOfSines.omega",
                f"SumOfSines.omega must be a positive number of rad/s, got {self.omega!r}",
            )
        offset = vector("SumOfSines.offset", self.offset)
        for k, term in enumerate(terms):
            rate = term.harmonic * omega
            if rate > MAX_RATE:
                field = "SumOfSines.omega" if omega > MAX_RATE else f"SumOfSines.terms[{k}]"
                raise ArgumentError(
                    field,
                    f"{field}: term {k} ({term.coordinate}, harmonic {term.harmonic}) at "
                    f"harmonic * omega = {rate:.3g} rad/s is faster than {MAX_RATE:.3g} rad/s "
                    f"(MAX_RATE, the Nyquist rate pi/dt of the shortest step a run takes, "
                    f"{MIN_STEP_S:g} s): every run would sample it aliased",
                )
        for m in range(MAX_ORDER + 1):  # each derivative's largest size, per coordinate
            for c, name in enumerate(COORDINATES):
                parts = [
                    (abs(term.amplitude) * (term.harmonic * omega) ** m, k)
                    for k, term in enumerate(terms)
                    if term.coordinate == name
                ]
                if not math.isfinite(sum(v for v, _ in parts) + (abs(offset[c]) if m == 0 else 0)):
                    k = max(parts)[1] if parts else 0
                    what = ("value", "rate", "acceleration", "jerk")[m]
                    raise ArgumentError(
                        f"SumOfSines.terms[{k}]",
                        f"SumOfSines.terms[{k}]: amplitude {terms[k].amplitude:g} of {name} "
                        f"at {terms[k].harmonic * omega:.3g} rad/s overflows a float in the "
                        f"{what} of {name} (amplitude * (harmonic * omega)^{m} must be finite for "
                        f"every derivative up to the jerk)",
                    )
        object.__setattr__(self, "terms", terms)
        object.__setattr__(self, "omega", omega)
        object.__setattr__(self, "offset", tuple(offset.tolist()))

    @property
    def duration(self) -> None:
        """None (periodic, never at rest)."""
        return None

    @property
    def max_rate(self) -> float:
        """The fastest term's harmonic * omega, rad/s (0 without terms)."""
        return max((term.harmonic * self.omega for term in self.terms), default=0.0)

    def check_step(self, dt: float, name: str = "dt") -> float:
        """``dt``, refused if it samples the fastest term at or beyond its Nyquist rate.

        Parameters
        ----------
        dt : float
            The step of the run that samples the trajectory, s.
        name : str, optional
            The argument's name, for the error (default ``"dt"``).

        Returns
        -------
        float
            ``dt``.

        Raises
        ------
        ArgumentError
            Naming ``name``: not a step (``checks.positive_step``), or one with ``max_rate`` dt
            >= pi (fewer than two samples a period of the fastest term: it would alias).
        """
        dt = positive_step(dt, name)
        problem = self._aliasing(dt)
        if problem:
            raise ArgumentError(name, f"{name} = {dt:g} s {problem}")
        return dt

    def _aliasing(self, dt: float) -> str:
        """Why steps of ``dt`` s alias the fastest term, or "" if they do not."""
        rate = self.max_rate
        if rate * dt < math.pi:
            return ""
        k = max(range(len(self.terms)), key=lambda j: self.terms[j].harmonic)
        term = self.terms[k]
        return (
            f"samples {self.name!r}'s term {k} ({term.coordinate}, harmonic {term.harmonic}, "
            f"{rate:.4g} rad/s) at fewer than two points a period: beyond its Nyquist rate, "
            f"the reference aliases; the step must be below pi / {rate:.4g} = "
            f"{math.pi / rate:.4g} s"
        )

    def _evaluate(self, t: np.ndarray, order: int) -> tuple[np.ndarray, ...]:
        """The sums of the terms' derivatives, analytic (a run's step is checked against the
        fastest term by ``check_step``, which ``Machine.track`` calls)."""
        out = [np.tile(np.asarray(self.offset, dtype=float), (len(t), 1))]
        out += [np.zeros((len(t), 6)) for _ in range(order)]
        for term in self.terms:
            k = COORDINATES.index(term.coordinate)
            rate = term.harmonic * self.omega  # rad/s of this term
            shift = 0 if term.function == "sin" else 1
            derivatives = [_SIN_DERIVATIVES[(m + shift) % 4] for m in range(order + 1)]
            waves = {f: getattr(np, f)(rate * t) for f in {f for _, f in derivatives}}
            amplitude = term.amplitude  # m or rad
            for m, (sign, f) in enumerate(derivatives):
                out[m][:, k] += (amplitude if m == 0 else sign * amplitude * rate**m) * waves[f]
        if self.fade_in > 0.0:
            out = self._faded(t, out)
        return tuple(out)

    def _faded(self, t: np.ndarray, out: list[np.ndarray]) -> list[np.ndarray]:
        """offset + w F and its derivatives, (w F)^(m) = sum_j C(m, j) w^(j) F^(m - j), from
        ``out`` = [offset + F, F', F'', ...]."""
        offset = np.asarray(self.offset, dtype=float)
        terms = [out[0] - offset, *out[1:]]
        u = t / self.fade_in
        fading = (u >= 0.0) & (u <= 1.0)
        powers = np.clip(u, 0.0, 1.0)[:, None] ** np.arange(6)
        weight = [
            powers @ _QUINTIC[j] / self.fade_in**j
            if j == 0
            else np.where(fading, powers @ _QUINTIC[j] / self.fade_in**j, 0.0)
            for j in range(len(out))
        ]
        faded = [
            sum(math.comb(m, j) * weight[j][:, None] * terms[m - j] for j in range(m + 1))
            for m in range(len(out))
        ]
        faded[0] = faded[0] + offset
        return faded


# -- minimum jerk ------------------------------------------------------------------------
_QUINTIC = np.array(
    [
        [0.0, 0.0, 0.0, 10.0, -15.0, 6.0],
        [0.0, 0.0, 30.0, -60.0, 30.0, 0.0],
        [0.0, 60.0, -180.0, 120.0, 0.0, 0.0],
        [60.0, -360.0, 360.0, 0.0, 0.0, 0.0],
    ]
)
"""s(u) = 10 u^3 - 15 u^4 + 6 u^5 and its first three derivatives, coefficients of u^0..u^5."""


@dataclasses.dataclass(frozen=True)
class MinimumJerk(Trajectory):
    """The rest-to-rest minimum-jerk motion from one pose to another.

    X = start + (end - start) s((t - t0) / duration), s(u) = 10 u^3 - 15 u^4 + 6 u^5, zero
    rate and acceleration at both ends; held at start before t0 and at end after t0 +
    duration.

    Here ``duration`` is the length of the motion; it is at rest after ``end_time`` =
    t0 + duration.  The jerk steps from 0 to 60 (end - start) / duration^3 at t0 and at the end
    (a quintic cannot also start with zero jerk).

    Parameters
    ----------
    start : array_like, shape (6,)
        The pose before and at t0, m and rad; stored as a tuple of floats.
    end : array_like, shape (6,)
        The pose at and after t0 + duration, m and rad; stored as a tuple of floats.
    duration : float
        The length of the motion, s (at least ``checks.MIN_STEP_S``).
    t0 : float, optional
        When it starts, s (default 0).
    name : str, optional
        Its name (non-empty).

    Raises
    ------
    ArgumentError
        Naming the field (``"MinimumJerk.start"``, ...).
    """

    start: ArrayLike
    end: ArrayLike
    duration: float
    t0: float = 0.0
    name: str = "minimum-jerk"

    def __post_init__(self) -> None:
        nonempty_string("MinimumJerk.name", self.name)
        object.__setattr__(self, "start", tuple(vector("MinimumJerk.start", self.start).tolist()))
        object.__setattr__(self, "end", tuple(vector("MinimumJerk.end", self.end).tolist()))
        object.__setattr__(self, "duration", positive_step(self.duration, "MinimumJerk.duration"))
        object.__setattr__(self, "t0", finite_seconds("MinimumJerk.t0", self.t0))

    @property
    def end_time(self) -> float:
        """The time (s) after which it is at end, at rest, t0 + duration."""
        return self.t0 + self.duration

    def _evaluate(self, t: np.ndarray, order: int) -> tuple[np.ndarray, ...]:
        """The quintic and its derivatives (zero outside the motion), analytic."""
        start, end = np.asarray(self.start), np.asarray(self.end)
        u = (t - self.t0) / self.duration
        moving = (u >= 0.0) & (u <= 1.0)
        uc = np.clip(u, 0.0, 1.0)
        powers = uc[:, None] ** np.arange(6)
        out = []
        for m in range(order + 1):
            s = powers @ _QUINTIC[m] / self.duration**m
            if m:
                s = np.where(moving, s, 0.0)
            out.append((start if m == 0 else 0.0) + s[:, None] * (end - start))
        return tuple(out)


# -- rest-to-rest quintic splines ---------------------------------------------------------
@dataclasses.dataclass(frozen=True, eq=False)
class RestToRestSpline:
    """The interpolating quintic spline that starts and ends at rest.

    A scipy B-spline (k = 5) through the values at the times, with zero first and second
    derivatives at both ends; C^4 inside, held at the end values outside
    [times[0], times[-1]] (there the jerk steps to 0).

    Parameters
    ----------
    times : numpy.ndarray, shape (n,)
        Strictly increasing times, s (not checked here: ``_spline_of`` checks them).
    values : numpy.ndarray, shape (n, m)
        The values at those times.
    """

    times: np.ndarray
    values: np.ndarray
    if TYPE_CHECKING:  # set in __post_init__; a property here, so that it is not a field

        @property
        def _spline(self) -> BSpline: ...

    def __post_init__(self) -> None:
        zero = np.zeros(self.values.shape[1])
        ends = [(1, zero), (2, zero)]
        object.__setattr__(
            self, "_spline", make_interp_spline(self.times, self.values, k=5, bc_type=(ends, ends))
        )

    def evaluate(self, t: np.ndarray, order: int) -> tuple[np.ndarray, ...]:
        """The spline and its derivatives up to ``order`` at the given times.

        Parameters
        ----------
        t : numpy.ndarray, shape (k,)
            Times, s, already checked (``sample_times``).
        order : int
            The highest derivative, 0 to 3, already checked.

        Returns
        -------
        tuple of numpy.ndarray
            (value, d/dt, d2/dt2, d3/dt3)[:order + 1], each of shape (k, m); the derivatives
            are zero outside [times[0], times[-1]].
        """
        t0, t1 = self.times[0], self.times[-1]
        inside = ((t >= t0) & (t <= t1))[:, None]
        tc = np.clip(t, t0, t1)
        return tuple(
            self._spline(tc, nu=m) if m == 0 else np.where(inside, self._spline(tc, nu=m), 0.0)
            for m in range(order + 1)
        )


class _SplineTrajectory(Trajectory):
    """A pose trajectory given by a ``RestToRestSpline`` in ``self._spline``."""

    if TYPE_CHECKING:
        _spline: RestToRestSpline  # set by _spline_of

    @property
    def duration(self) -> float:
        """The time (s) after which it is at rest, the last time."""
        return float(self._spline.times[-1])

    def _evaluate(self, t: np.ndarray, order: int) -> tuple[np.ndarray, ...]:
        """The spline's values and derivatives."""
        return self._spline.evaluate(t, order)


def _spline_of(
    trajectory: Any, what: str, times: ArrayLike, values: ArrayLike, positive: bool = False
) -> None:
    """Check and freeze (times, values) of ``trajectory`` and give it its spline."""
    cls = type(trajectory).__name__
    nonempty_string(f"{cls}.name", trajectory.name)
    times = spline_times(f"{cls}.times", times)
    values = rows(f"{cls}.{what}", values)
    if len(values) != len(times):
        raise ArgumentError(
            f"{cls}.{what}",
            f"{cls}.{what} has {len(values)} rows, {cls}.times has {len(times)} times",
        )
    if positive and np.any(values <= 0):
        raise ArgumentError(
            f"{cls}.{what}",
            f"{cls}.{what} must be positive (leg lengths in m), got a minimum of {values.min():g}",
        )
    times, values = _frozen_array(times), _frozen_array(values)
    try:
        spline = RestToRestSpline(times, values)
        finite = bool(np.isfinite(spline._spline.c).all())
    except (ValueError, np.linalg.LinAlgError) as e:  # not expected within spline_times' limits
        raise ArgumentError(
            f"{cls}.times", f"{cls}.times: no quintic spline through these times ({e})"
        ) from None
    if not finite:
        raise ArgumentError(
            f"{cls}.{what}",
            f"{cls}.{what}: the spline through these values and times overflows (values of "
            f"up to {np.abs(values).max():g} over times {np.diff(times).min():g} s apart)",
        )
    object.__setattr__(trajectory, "times", times)
    object.__setattr__(trajectory, what, values)
    object.__setattr__(trajectory, "_spline", spline)


@dataclasses.dataclass(frozen=True, eq=False)
class Waypoints(_SplineTrajectory):
    """Poses joined by a quintic spline that starts and ends at rest, or rest to rest.

    The spline (``RestToRestSpline``) passes through every waypoint; held at the first and last
    waypoints outside [times[0], times[-1]].  With ``stop``, each segment is instead the
    minimum-jerk motion from one waypoint to the next (``MinimumJerk``): at rest at every
    waypoint, never beyond the segment's ends (no overshoot), its jerk stepping at the
    waypoints.

    Parameters
    ----------
    times : numpy.ndarray, shape (n,)
        Strictly increasing times, s, n >= 2; stored as a read-only float array.
    waypoints : numpy.ndarray, shape (n, 6)
        The poses at those times, m and rad; stored as a read-only float array.
    name : str, optional
        Its name (non-empty).
    stop : bool, optional
        Stop at every waypoint (rest-to-rest segments); default False (one spline through
        them).

    Raises
    ------
    ArgumentError
        Naming the field (``"Waypoints.times"``, ...): times not strictly increasing or fewer
        than two, waypoints not finite rows of 6, a number of rows other than of times, or a
        ``stop`` that is not a bool.
    """

    times: np.ndarray
    waypoints: np.ndarray
    name: str = "waypoints"
    stop: bool = False

    def __post_init__(self) -> None:
        _spline_of(self, "waypoints", self.times, self.waypoints)
        if not isinstance(self.stop, (bool, np.bool_)):
            raise ArgumentError(
                "Waypoints.stop", f"Waypoints.stop must be True or False, got {self.stop!r}"
            )

    def _evaluate(self, t: np.ndarray, order: int) -> tuple[np.ndarray, ...]:
        """The spline's, or with ``stop`` each segment's minimum-jerk quintic (analytic)."""
        if not self.stop:
            return super()._evaluate(t, order)
        times, points = self.times, self.waypoints
        k = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 2)
        span = times[k + 1] - times[k]
        u = np.clip((t - times[k]) / span, 0.0, 1.0)
        moving = (t >= times[0]) & (t <= times[-1])
        powers = u[:, None] ** np.arange(6)
        step = points[k + 1] - points[k]
        out = []
        for m in range(order + 1):
            s = powers @ _QUINTIC[m] / span**m
            if m:
                s = np.where(moving, s, 0.0)
            out.append((points[k] if m == 0 else 0.0) + s[:, None] * step)
        return tuple(out)


@dataclasses.dataclass(frozen=True, eq=False)
class PoseSamples(_SplineTrajectory):
    """Sampled poses (measured or planned), interpolated by the quintic spline of ``Waypoints``
    (at rest at both ends), or first smoothed.

    With ``smoothing``, each coordinate is first replaced at the sample times by scipy's cubic
    smoothing spline (``make_smoothing_spline``: the least squares of the samples plus lam times
    the integral of the squared second derivative), so that the kinks and the noise of a
    recorded file do not become spikes of acceleration and force; the quintic spline then goes
    through the smoothed values.

    Parameters
    ----------
    times : numpy.ndarray, shape (n,)
        Strictly increasing times, s, n >= 2; stored as a read-only float array.
    samples : numpy.ndarray, shape (n, 6)
        The poses at those times, m and rad; stored as a read-only float array (as given).
    name : str, optional
        Its name (non-empty).
    smoothing : float or "auto", optional
        lam, s^3 (the larger, the smoother); "auto" chooses it by generalized cross-validation
        for each coordinate; 0 (the default): the samples exactly.  Needs five samples or more.

    Raises
    ------
    ArgumentError
        Naming the field, as for ``Waypoints``; a smoothing that is not "auto" or a finite
        number >= 0, or one with fewer than five samples.
    """

    times: np.ndarray
    samples: np.ndarray
    name: str = "pose samples"
    smoothing: float | Literal["auto"] = 0.0

    def __post_init__(self) -> None:
        _spline_of(self, "samples", self.times, self.samples)
        lam: float | None = None  # "auto": generalized cross-validation
        if self.smoothing != "auto":
            lam = real_number("PoseSamples.smoothing", self.smoothing)
            if not (math.isfinite(lam) and lam >= 0):
                raise ArgumentError(
                    "PoseSamples.smoothing",
                    f"PoseSamples.smoothing must be 'auto' or a finite number >= 0, got "
                    f"{self.smoothing!r}",
                )
            if lam == 0:
                return
        if len(self.times) < 5:
            raise ArgumentError(
                "PoseSamples.smoothing",
                f"PoseSamples.smoothing needs five samples or more, got {len(self.times)}",
            )
        smoothed = np.column_stack(
            [
                make_smoothing_spline(self.times, self.samples[:, k], lam=lam)(self.times)
                for k in range(self.samples.shape[1])
            ]
        )
        object.__setattr__(self, "_spline", RestToRestSpline(self.times, _frozen_array(smoothed)))


@dataclasses.dataclass(frozen=True, eq=False)
class LegLengthSamples:
    """Sampled absolute leg lengths, interpolated by the quintic spline of ``Waypoints``.

    Not a pose trajectory: a reference for the legs themselves (``evaluate_lengths``).

    Parameters
    ----------
    times : numpy.ndarray, shape (n,)
        Strictly increasing times, s, n >= 2; stored as a read-only float array.
    lengths : numpy.ndarray, shape (n, 6)
        The six leg lengths at those times, m (positive); stored as a read-only float array.
    name : str, optional
        Its name (non-empty).

    Raises
    ------
    ArgumentError
        Naming the field, as for ``Waypoints``, or lengths that are not positive.
    """

    times: np.ndarray
    lengths: np.ndarray
    name: str = "leg-length samples"
    if TYPE_CHECKING:  # set by _spline_of; a property here, so that it is not a field

        @property
        def _spline(self) -> RestToRestSpline: ...

    def __post_init__(self) -> None:
        _spline_of(self, "lengths", self.times, self.lengths, positive=True)

    @property
    def duration(self) -> float:
        """The time (s) after which the legs are at rest, the last time."""
        return float(self.times[-1])

    @property
    def end_time(self) -> float:
        """The same as ``duration``, as for the pose trajectories."""
        return self.duration

    check_step = Trajectory.check_step  # a step of a run that samples the lengths

    def evaluate_lengths(self, t: ArrayLike, order: int = 2) -> tuple[np.ndarray, ...]:
        """The leg lengths and their derivatives up to ``order`` at the given times.

        Parameters
        ----------
        t : array_like, shape (n,)
            Times, s (finite, any order).
        order : int, optional
            The highest derivative, 0 to 3; default 2.

        Returns
        -------
        tuple of numpy.ndarray
            (l, ld, ldd, lddd)[:order + 1], each of shape (n, 6): m, m/s, m/s^2, m/s^3.

        Raises
        ------
        ArgumentError
            Naming ``t`` or ``order``.
        """
        return self._spline.evaluate(sample_times("t", t), derivative_order(order))
