"""Checks of the inputs of public functions: each names the argument it refuses."""
import math

import numpy as np


class ArgumentError(ValueError):
    """A bad argument of a run, found before it starts; ``argument`` names it."""

    def __init__(self, argument, message):
        super().__init__(message)
        self.argument = argument


def finite(arr) -> bool:
    """All entries finite (fast for the small arrays of single calls)."""
    if arr.size <= 36:
        return all(map(math.isfinite, arr.ravel().tolist()))
    return bool(np.isfinite(arr).all())


def real_array(name, value) -> np.ndarray:
    """``value`` as a contiguous float array, refusing what is not real numbers: strings,
    booleans, complex numbers, objects (which numpy would otherwise convert or reject late)."""
    if isinstance(value, (str, bytes)):
        raise ValueError(f"{name} must be real numbers, got the string {value!r}")
    try:
        arr = np.asarray(value)
    except (ValueError, TypeError, OverflowError) as e:          # ragged lists and the like
        raise ValueError(f"{name} must be an array of real numbers: {e}") from None
    if arr.dtype.kind not in "iuf":
        raise ValueError(f"{name} must be real numbers, got {arr.dtype} values")
    if arr.ndim and arr.dtype == float and arr.flags.c_contiguous and not arr.flags.writeable:
        return arr.copy()         # numba compiles (and caches) read-only arrays apart: 17 s for nothing
    return np.ascontiguousarray(arr, dtype=float) if arr.ndim else arr.astype(float)


def real_number(name, value) -> float:
    """``value`` as a float: a real number (not a bool or string) that a float can hold."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name} must be a number, got {value!r}")
    try:
        return float(value)
    except OverflowError:
        raise ValueError(f"{name} = {value!r} is too large for a float") from None


def vector(name, value, n=6) -> np.ndarray:
    """``value`` as a contiguous float array of shape (n,), finite."""
    arr = real_array(name, value)
    if arr.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},), got {arr.shape}")
    if not finite(arr):
        raise ValueError(f"{name} must be finite, got {arr}")
    return arr


def rows(name, value, n=6) -> np.ndarray:
    """``value`` as a contiguous float array of shape (n_rows >= 1, n), finite."""
    arr = real_array(name, value)
    if arr.ndim != 2 or arr.shape[1] != n or arr.shape[0] < 1:
        raise ValueError(f"{name} must have shape (n_steps, {n}), got {arr.shape}")
    if not finite(arr):
        raise ValueError(f"{name} must be finite")
    return arr


def pose_text(x) -> str:
    """A pose (or any array) on one line, for messages."""
    return np.array2string(np.asarray(x), precision=6, max_line_width=10**6)


def finite_result(what, x, *values):
    """FloatingPointError unless every value is finite: no public function returns NaN or inf."""
    for v in values:
        if not finite(np.asarray(v)):
            raise FloatingPointError(
                f"{what} is not finite at x = {pose_text(np.asarray(x))}: a leg of zero "
                "length, a pose or rate far outside the workspace, or a singular configuration")
    return values[0] if len(values) == 1 else values


MIN_STEP_S = 1e-9
"""Shorter steps than a nanosecond are refused: the machine's fastest pole is 37 us, and an
adaptive solver handed 5e-324 s grinds forever."""


def positive_step(dt, name="dt") -> float:
    """``dt`` as a finite number of seconds, at least MIN_STEP_S."""
    value = real_number(name, dt)
    if not (math.isfinite(value) and value >= MIN_STEP_S):
        raise ValueError(f"{name} must be a number of seconds >= {MIN_STEP_S:g}, got {dt!r}")
    return value


def count(value, name, minimum=0, maximum=None) -> int:
    """``value`` as a whole number >= minimum (an integer, not a float, bool or string), and at
    most ``maximum`` if given."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    if maximum is not None and value > maximum:
        raise ValueError(f"{name} = {value if value < 10**30 else 'over 1e30'} is more than {maximum:.0e}: "
                         f"at about 10 us a step, {maximum:.0e} steps are about {maximum * 1e-5 / 3600:.3g} hours")
    return int(value)
