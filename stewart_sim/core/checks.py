"""Checks of the inputs of public functions: each names the argument it refuses
(``ArgumentError.argument``)."""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ArgumentError, NonFiniteError

__all__ = [
    "finite",
    "real_array",
    "real_number",
    "vector",
    "rows",
    "pose_text",
    "finite_result",
    "MIN_STEP_S",
    "positive_step",
    "count",
    "choice",
    "file_path",
    "positive_number",
    "nonnegative_number",
]


def finite(arr: np.ndarray) -> bool:
    """Whether every entry of an array is finite (fast for the small arrays of single calls).

    Parameters
    ----------
    arr : numpy.ndarray
        Any shape; up to 36 entries are tested one by one in Python, more by numpy.

    Returns
    -------
    bool
        True if no entry is NaN or infinite.
    """
    if arr.size <= 36:
        return all(map(math.isfinite, arr.ravel().tolist()))
    return bool(np.isfinite(arr).all())


def real_array(name: str, value: Any) -> np.ndarray:
    """``value`` as a contiguous float array, refusing what is not real numbers.

    Strings, booleans, complex numbers and objects are refused here (numpy would otherwise
    convert them or reject them late).

    Parameters
    ----------
    name : str
        The argument's name, for the error.
    value : array_like
        Integers or floats, any shape (a 0-d value stays 0-d).

    Returns
    -------
    numpy.ndarray
        A float array of the same shape, C-contiguous; a copy if ``value`` was a read-only float
        array (numba compiles, and caches, read-only arrays apart: 17 s for nothing).

    Raises
    ------
    ArgumentError
        Naming ``name``: a string, a ragged list, or values that are not integers or floats.
    """
    if isinstance(value, (str, bytes)):
        raise ArgumentError(name, f"{name} must be real numbers, got the string {value!r}")
    try:
        arr = np.asarray(value)
    except (ValueError, TypeError, OverflowError) as e:  # ragged lists and the like
        raise ArgumentError(name, f"{name} must be an array of real numbers: {e}") from None
    if arr.dtype.kind not in "iuf":
        raise ArgumentError(name, f"{name} must be real numbers, got {arr.dtype} values")
    if arr.ndim and arr.dtype == float and arr.flags.c_contiguous and not arr.flags.writeable:
        return arr.copy()  # numba compiles (and caches) read-only arrays apart: 17 s for nothing
    with np.errstate(over="ignore"):
        return np.ascontiguousarray(arr, dtype=float) if arr.ndim else arr.astype(float)


def real_number(name: str, value: Any) -> float:
    """``value`` as a float: a real number (not a bool or string) that a float can hold.

    Parameters
    ----------
    name : str
        The argument's name, for the error.
    value : int or float
        A Python or numpy integer or float (not necessarily finite).

    Returns
    -------
    float

    Raises
    ------
    ArgumentError
        Naming ``name``: a bool, a string or another type, or an integer too large for a float.
    """
    if isinstance(value, (bool, np.bool_)) or not isinstance(
        value, (int, float, np.integer, np.floating)
    ):
        raise ArgumentError(name, f"{name} must be a number, got {value!r}")
    try:
        return float(value)
    except OverflowError:
        raise ArgumentError(name, f"{name} = {_short(value)} is too large for a float") from None


def _short(value: Any) -> str:
    """``repr(value)``, shortened past 40 characters (for huge integers in messages)."""
    text = repr(value)
    return text if len(text) <= 40 else f"{text[:20]}...({len(text)} digits)"


def positive_number(name: str, value: Any, unit: str = "") -> float:
    """``value`` as a finite float > 0.

    Parameters
    ----------
    name : str
        The argument's name, for the error.
    value : int or float
        The number.
    unit : str, optional
        Its unit, for the error message.

    Returns
    -------
    float

    Raises
    ------
    ArgumentError
        Naming ``name``: not a real number, not finite, or not positive.
    """
    v = real_number(name, value)
    if not (math.isfinite(v) and v > 0):
        raise ArgumentError(
            name,
            f"{name} must be a positive finite number{' of ' + unit if unit else ''}, "
            f"got {value!r}",
        )
    return v


def nonnegative_number(name: str, value: Any, unit: str = "") -> float:
    """``value`` as a finite float >= 0.

    Parameters
    ----------
    name : str
        The argument's name, for the error.
    value : int or float
        The number.
    unit : str, optional
        Its unit, for the error message.

    Returns
    -------
    float

    Raises
    ------
    ArgumentError
        Naming ``name``: not a real number, not finite, or negative.
    """
    v = real_number(name, value)
    if not (math.isfinite(v) and v >= 0):
        raise ArgumentError(
            name, f"{name} must be a finite number >= 0{' ' + unit if unit else ''}, got {value!r}"
        )
    return v


def vector(name: str, value: Any, n: int = 6) -> np.ndarray:
    """``value`` as a contiguous float array of shape (n,), finite.

    Parameters
    ----------
    name : str
        The argument's name, for the error.
    value : array_like, shape (n,)
        Real numbers.
    n : int, optional
        The length required (default 6).

    Returns
    -------
    numpy.ndarray, shape (n,)

    Raises
    ------
    ArgumentError
        Naming ``name``: not real numbers (``real_array``), another shape, or not finite.
    """
    arr = real_array(name, value)
    if arr.shape != (n,):
        raise ArgumentError(name, f"{name} must have shape ({n},), got {arr.shape}")
    if not finite(arr):
        raise ArgumentError(name, f"{name} must be finite, got {arr}")
    return arr


def rows(name: str, value: Any, n: int = 6) -> np.ndarray:
    """``value`` as a contiguous float array of shape (n_rows >= 1, n), finite.

    Parameters
    ----------
    name : str
        The argument's name, for the error.
    value : array_like, shape (n_rows, n)
        Real numbers, at least one row.
    n : int, optional
        The columns required (default 6).

    Returns
    -------
    numpy.ndarray, shape (n_rows, n)

    Raises
    ------
    ArgumentError
        Naming ``name``: not real numbers (``real_array``), another shape, no rows, or not
        finite.
    """
    arr = real_array(name, value)
    if arr.ndim != 2 or arr.shape[1] != n or arr.shape[0] < 1:
        raise ArgumentError(name, f"{name} must have shape (n_steps, {n}), got {arr.shape}")
    if not finite(arr):
        raise ArgumentError(name, f"{name} must be finite")
    return arr


def pose_text(x: Any) -> str:
    """A pose (or any array) on one line, for messages.

    Parameters
    ----------
    x : array_like
        Any array; printed with 6 digits.

    Returns
    -------
    str
    """
    return np.array2string(np.asarray(x), precision=6, max_line_width=10**6)


def finite_result(what: str, x: Any, *values: Any) -> Any:
    """The values, if every one is finite: no public function returns NaN or inf.

    Parameters
    ----------
    what : str
        What the values are (``"jacobian"``), for the error message.
    x : array_like
        The pose they were computed at, for the error message.
    *values : array_like
        The results to check.

    Returns
    -------
    Any
        ``values[0]`` if one value was given, else the tuple ``values``.

    Raises
    ------
    NonFiniteError
        With ``argument`` ``"x"``, if any entry of any value is NaN or infinite.
    """
    for v in values:
        if not finite(np.asarray(v)):
            raise NonFiniteError(
                "x",
                f"{what} is not finite at x = {pose_text(np.asarray(x))}: a leg of zero "
                "length, a pose or rate far outside the workspace, or a singular configuration",
            )
    return values[0] if len(values) == 1 else values


MIN_STEP_S = 1e-9
"""Shorter steps than a nanosecond are refused (the machine's fastest pole is 37 us, and an
adaptive solver handed 5e-324 s grinds forever)."""


def positive_step(dt: Any, name: str = "dt") -> float:
    """``dt`` as a finite number of seconds, at least ``MIN_STEP_S``.

    Parameters
    ----------
    dt : float
        The step, s.
    name : str, optional
        The argument's name, for the error (default ``"dt"``).

    Returns
    -------
    float
        The step, s.

    Raises
    ------
    ArgumentError
        Naming ``name``: not a real number, not finite, or under ``MIN_STEP_S``.
    """
    value = real_number(name, dt)
    if not (math.isfinite(value) and value >= MIN_STEP_S):
        raise ArgumentError(
            name, f"{name} must be a number of seconds >= {MIN_STEP_S:g}, got {dt!r}"
        )
    return value


def count(value: Any, name: str, minimum: int = 0, maximum: int | None = None) -> int:
    """``value`` as a whole number >= ``minimum``, and at most ``maximum`` if given.

    Parameters
    ----------
    value : int
        A Python or numpy integer (not a float, bool or string).
    name : str
        The argument's name, for the error.
    minimum : int, optional
        The smallest value allowed (default 0).
    maximum : int, optional
        The largest value allowed (default: no limit).

    Returns
    -------
    int

    Raises
    ------
    ArgumentError
        Naming ``name``: not an integer, or out of [minimum, maximum].
    """
    if (
        isinstance(value, (bool, np.bool_))
        or not isinstance(value, (int, np.integer))
        or value < minimum
    ):
        raise ArgumentError(name, f"{name} must be an integer >= {minimum}, got {_short(value)}")
    if maximum is not None and value > maximum:
        raise ArgumentError(
            name, f"{name} = {value if value < 10**30 else 'over 1e30'} is more than {maximum:.0e}"
        )
    return int(value)


def choice(name: str, value: Any, allowed: Any) -> str:
    """``value``, if it is one of the names ``allowed``.

    Parameters
    ----------
    name : str
        The argument's name, for the error.
    value : str
        The name given.
    allowed : collection of str
        A registry (a dict keyed by name) or a sequence of names.

    Returns
    -------
    str
        ``value``.

    Raises
    ------
    ArgumentError
        Naming ``name`` and listing the allowed names, if ``value`` is not a string among them.
    """
    if not isinstance(value, str) or value not in allowed:
        raise ArgumentError(name, f"unknown {name} {value!r}; allowed: {', '.join(allowed)}")
    return value


def file_path(value: Any, name: str = "path") -> Path:
    """``value`` as a Path, if it is a str or os.PathLike naming something (not empty).

    Parameters
    ----------
    value : str or os.PathLike
        The path given.
    name : str, optional
        The argument's name, for the error (default "path").

    Returns
    -------
    pathlib.Path

    Raises
    ------
    ArgumentError
        Naming ``name``, for another type (a number, None, bytes) or an empty string.
    """
    if not isinstance(value, (str, os.PathLike)):
        raise ArgumentError(
            name, f"{name} must be a file path (str or os.PathLike), got {type(value).__name__}"
        )
    if os.fspath(value) == "":
        raise ArgumentError(name, f"{name} must name a file, got an empty string")
    return Path(value)
