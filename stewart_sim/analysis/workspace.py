"""Workspaces and conditioning maps of the platform, on the exact model.

A pose is *reachable* (``reachable``) when every leg length is within its home length
+-``Params.leg_travel`` (home: ``model.leg_lengths(params.home_pose)``), every passive joint is
within ``Params.joint_angle_limit`` (the angle between the leg, from base to platform, and the
normal of its base joint, +z of the base, and between the leg and the platform's normal,
R e_z; pi: no limit), and the platform centre is above the base joints (Pz > max base z).

- ``constant_orientation``: the positions of the platform centre reachable at a fixed
  orientation.  Along a vertical line each constraint holds on a union of z-intervals whose
  ends are roots of quadratics (a leg's shell ``l_min <= |P - c_i| <= l_max`` about
  c_i = B_i - R GT_i, and each joint's cone about c_i), so the reachable length of every
  column is exact; the volume (m^3) is the midpoint rule over (x, y), its error estimated by
  halving the grid.
- ``orientation``: the Euler angles (alpha, beta, gamma) reachable at a fixed position, by
  sampling a grid with ``model.leg_lengths``; the volume is in rad^3 of the Euler-angle set.
- ``conditioning_map``: ``Model.conditioning`` over a plane of poses, unreachable ones masked.

Each result gives ``tables()`` (its points or grid) and ``summary()`` (volume, error, method,
limits, speed), which ``io.results`` writes; its figure is ``viz.figures``'.  SI units and
radians throughout.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike

from ..core.checks import count, real_array, real_number, vector
from ..core.errors import ArgumentError, NonFiniteError
from ..model import mechanics
from ..model.geometry import passive_joint_angles, rotation_matrices
from ..model.model import GIMBAL_COS_LIMIT, Model
from ..model.params import Params

__all__ = [
    "ReachLimits",
    "limits",
    "joint_angles",
    "reachable",
    "ConstantOrientationWorkspace",
    "constant_orientation",
    "OrientationWorkspace",
    "orientation",
    "ConditioningMap",
    "conditioning_map",
    "PLANES",
    "Plane",
    "BETA_LIMIT",
    "MAX_GRID_BYTES",
    "max_resolution",
    "COORDINATES",
    "UNITS",
]

BETA_LIMIT = math.radians(89.0)
"""``|beta|`` at most this (rad) in the orientation workspace and the conditioning maps: the
model refuses poses within 0.57 deg of the gimbal lock (``model.GIMBAL_COS_LIMIT``)."""
SCAN_RESOLUTION = 49
"""Columns (or angles) per axis of the coarse scan that finds the bounds when none are given
(odd: the middle of the scanned box, zero orientation, is a scanned point).  A reachable region
that falls between the scan's points is missed: pass bounds for such cases."""
CHUNK = 1 << 16
"""Poses per batch of ``reachable`` (bounds the memory of the joint-angle arrays)."""
EXTREME_POINTS = 9
"""Columns per axis of each grid that refines the lowest and highest reachable z."""
EXTREME_SHRINK = 4.0
"""Each refining grid is this many times narrower than the last."""
EXTREME_MARGIN = 0.02
"""The default bounds' z-range is widened by this fraction of the reachable z-range."""
GRID_BLOCK = 1 << 18
"""Cells per block of the 3-D grids (their poses are built a block at a time: 12 MB)."""
MAX_GRID_BYTES = 2 * 1024**3
"""The most memory (bytes) a 3-D grid of ``constant_orientation`` or ``orientation`` may take:
its ``reachable`` mask (a byte a cell) and its reachable points (3 floats, 24 bytes, a cell at
most), which ``points`` and ``tables`` give.  Larger grids are refused before allocating."""
GRID_BYTES_PER_CELL = 1 + 3 * 8
"""Bytes a cell of a 3-D grid may take: the mask's byte and, if reachable, its point."""
PLANES = {
    "xy": (0, 1),
    "xz": (0, 2),
    "yz": (1, 2),
    "alpha-beta": (3, 4),
    "alpha-gamma": (3, 5),
    "beta-gamma": (4, 5),
}
"""The planes of ``conditioning_map``: name -> the two pose coordinates it varies."""
Plane = Literal["xy", "xz", "yz", "alpha-beta", "alpha-gamma", "beta-gamma"]
"""The names of ``PLANES``."""
SHIFTS = np.random.default_rng(20240601).uniform(-0.5, 0.5, (8, 2))
SHIFTS3 = np.random.default_rng(20240602).uniform(-0.5, 0.5, (8, 3))
"""The fixed random shifts (in cells) of the grids whose volumes are averaged."""
COORDINATES = ("x", "y", "z", "alpha", "beta", "gamma")
"""The names of the pose's six coordinates, in order."""
UNITS = ("m", "m", "m", "rad", "rad", "rad")
"""The units of the pose's six coordinates."""


# -- limits and reachability -------------------------------------------------------------
@dataclass(frozen=True)
class ReachLimits:
    """The limits that make a pose reachable (SI units).

    Parameters
    ----------
    leg_min : numpy.ndarray, shape (6,)
        The shortest leg lengths (m): home length - leg_travel.
    leg_max : numpy.ndarray, shape (6,)
        The longest leg lengths (m): home length + leg_travel.
    joint_angle : float
        The largest angle (rad) of a leg from either joint's normal (pi: no limit).
    floor : float
        The platform centre must be above this (m): the base joints' highest z.
    """

    leg_min: np.ndarray  # (6,) m, home length - leg_travel
    leg_max: np.ndarray  # (6,) m, home length + leg_travel
    joint_angle: float  # rad, largest angle of a leg from either joint's normal (pi: none)
    floor: float  # m, the platform centre must be above this (max base-joint z)

    @property
    def limits_joints(self) -> bool:
        """Whether the joint angles are limited (``joint_angle`` below pi)."""
        return self.joint_angle < math.pi

    def to_dict(self) -> dict[str, Any]:
        """The JSON-ready record: ``leg_min_m``, ``leg_max_m``, ``joint_angle_limit_rad`` and
        ``platform_centre_above_m``."""
        return {
            "leg_min_m": self.leg_min.tolist(),
            "leg_max_m": self.leg_max.tolist(),
            "joint_angle_limit_rad": self.joint_angle,
            "platform_centre_above_m": self.floor,
        }


def limits(model: Model) -> ReachLimits:
    """The limits of ``model``'s params that make a pose reachable.

    Parameters
    ----------
    model : Model
        The model.

    Returns
    -------
    ReachLimits
        Leg lengths home +- leg_travel (m), ``joint_angle_limit`` (rad), the base joints'
        highest z (m).

    Raises
    ------
    ArgumentError
        If ``model`` is not a Model.
    """
    _check_model(model)
    p = model.params
    home = model.leg_lengths(p.home_pose)
    return ReachLimits(
        home - p.leg_travel,
        home + p.leg_travel,
        p.joint_angle_limit,
        float(p.base_joints[:, 2].max()),
    )


def joint_angles(model: Model, poses: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """The angles of the legs at their base and platform joints.

    Parameters
    ----------
    model : Model
        The model.
    poses : array_like, shape (n, 6)
        The poses (m, rad).

    Returns
    -------
    base, platform : numpy.ndarray, shape (n, 6)
        The angle (rad) of each leg (B_i to the platform joint) from +z of the base, and from
        the platform's normal R e_z.

    Raises
    ------
    ArgumentError
        If ``model`` is not a Model or ``poses`` is not a finite (n, 6) array.
    """
    _check_model(model)
    p = model.params
    return passive_joint_angles(p.base_joints, p.platform_joints, _poses(poses))


def reachable(model: Model, poses: ArrayLike, limits_: ReachLimits | None = None) -> np.ndarray:
    """Which poses are reachable (see the module docstring).

    Parameters
    ----------
    model : Model
        The model.
    poses : array_like, shape (n, 6)
        The poses (m, rad).
    limits_ : ReachLimits, optional
        The limits; default ``limits(model)``.

    Returns
    -------
    numpy.ndarray of bool, shape (n,)
        True where the pose is reachable.  Poses at or below the floor, or within 0.57 deg of
        the gimbal lock (``|cos beta|`` below ``model.GIMBAL_COS_LIMIT``; with the paper's
        angular-velocity map, also ``|cos alpha|``), are not (the model refuses them).

    Raises
    ------
    ArgumentError
        If ``model`` is not a Model or ``poses`` is not a finite (n, 6) array.
    """
    _check_model(model)
    poses = _poses(poses)
    lim = limits(model) if limits_ is None else limits_
    ok = (poses[:, 2] > lim.floor) & (np.abs(np.cos(poses[:, 4])) >= GIMBAL_COS_LIMIT)
    if model.angular_velocity == "paper":
        ok &= np.abs(np.cos(poses[:, 3])) >= GIMBAL_COS_LIMIT
    index = np.flatnonzero(ok)
    for start in range(0, len(index), CHUNK):
        k = index[start : start + CHUNK]
        x = poses[k]
        lengths = np.empty((len(k), 6))
        mechanics.leg_lengths_along(model.compiled_with(), x, lengths)
        good = np.asarray(((lengths >= lim.leg_min) & (lengths <= lim.leg_max)).all(axis=1))
        if lim.limits_joints and good.any():
            base, platform = joint_angles(model, x[good])
            good[good] = ((base <= lim.joint_angle) & (platform <= lim.joint_angle)).all(axis=1)
        ok[k] = good
    return ok


# -- constant orientation -----------------------------------------------------------------
@dataclass(frozen=True)
class ConstantOrientationWorkspace:
    """Positions of the platform centre reachable at ``orientation`` (``constant_orientation``).

    Parameters
    ----------
    orientation : numpy.ndarray, shape (3,)
        The fixed orientation (alpha, beta, gamma), rad.
    volume, volume_error : float
        The reachable volume and its error estimate, m^3.
    method : str
        How the volume and its error were computed, in words.
    bounds : numpy.ndarray, shape (3, 2)
        The box the volume is taken in, [[x_min, x_max], [y_min, y_max], [z_min, z_max]] m.
    resolution : int
        n, the cells per axis of the grid of ``reachable``.
    x, y, z : numpy.ndarray, shape (n,)
        The centres of the grid's cells, m.
    reachable : numpy.ndarray of bool, shape (n, n, n)
        Which centres are reachable, indexed [x, y, z].
    column_length : numpy.ndarray, shape (n, n)
        The exact reachable length (m) of each column (x_i, y_j) of the grid.
    limits : ReachLimits
        The limits that make a pose reachable.
    columns_per_second : float
        The speed of the column lengths (columns/s).
    seconds : float
        The time the whole computation took (s).
    params : Params
        The Params of the model.
    """

    orientation: np.ndarray
    volume: float
    volume_error: float
    method: str
    bounds: np.ndarray
    resolution: int
    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    reachable: np.ndarray
    column_length: np.ndarray
    limits: ReachLimits
    columns_per_second: float
    seconds: float
    params: Params
    _problem: _Columns

    @property
    def points(self) -> np.ndarray:
        """The reachable points of the grid, shape (m, 3), m."""
        i, j, k = np.nonzero(self.reachable)
        return np.column_stack([self.x[i], self.y[j], self.z[k]])

    def intervals(self, x: float, y: float) -> np.ndarray:
        """The reachable z-intervals of the vertical line through (x, y), exact to rounding.

        Parameters
        ----------
        x, y : float
            The line's position, m.

        Returns
        -------
        numpy.ndarray, shape (k, 2)
            The intervals [z_low, z_high] (m), within ``bounds``, lowest first.

        Raises
        ------
        ArgumentError
            If x or y is not a finite number.
        """
        x, y = real_number("x", x), real_number("y", y)
        if not (math.isfinite(x) and math.isfinite(y)):
            raise ArgumentError("x", f"x and y must be finite, got {x}, {y}")
        return self._problem.intervals(np.array([x]), np.array([y]))[0]

    def summary(self) -> dict[str, Any]:
        """The JSON-ready record: volume, error, method, bounds, resolution, limits, speed and the
        number of reachable points."""
        return {
            "kind": "constant_orientation",
            "orientation_rad": self.orientation.tolist(),
            "volume_m3": self.volume,
            "volume_error_m3": self.volume_error,
            "method": self.method,
            "bounds_m": self.bounds.tolist(),
            "resolution": self.resolution,
            "limits": self.limits.to_dict(),
            "columns_per_second": self.columns_per_second,
            "seconds": self.seconds,
            "reachable_points": int(self.reachable.sum()),
        }

    def tables(self) -> dict[str, tuple[tuple[str, ...], Any]]:
        """The table of the result, as ``io.results`` writes it.

        Returns
        -------
        dict
            ``{"": (header, rows)}``: the reachable points (x_m, y_m, z_m), the rows an array
            (m, 3) (not a list of lists, which would take six times its memory).
        """
        return {"": (("x_m", "y_m", "z_m"), self.points)}


def constant_orientation(
    model: Model,
    orientation: ArrayLike = (0.0, 0.0, 0.0),
    resolution: int = 80,
    bounds: ArrayLike | None = None,
) -> ConstantOrientationWorkspace:
    """The positions of the platform centre reachable at a fixed orientation.

    Parameters
    ----------
    model : Model
        The model.
    orientation : array_like, shape (3,), optional
        (alpha, beta, gamma), rad; ``|beta|`` at most BETA_LIMIT.  Default zero.
    resolution : int, optional
        Cells per axis, at least 2 (default 80), and at most what ``MAX_GRID_BYTES`` allows
        (``max_resolution``, 441): the grid's resolution**3 cells are held in memory.
    bounds : array_like, shape (3, 2), optional
        The box, [[x_min, x_max], [y_min, y_max], [z_min, z_max]] m; by default a box found by
        a coarse scan (SCAN_RESOLUTION columns per axis) that holds every reachable column, its
        z-range widened to hold every reachable interval of the columns the volume counts.

    Returns
    -------
    ConstantOrientationWorkspace
        The volume, its error, and the grid of ``reachable`` points (``resolution`` cells per
        axis).

    Raises
    ------
    ArgumentError
        For bad arguments (a resolution whose grid would take more than ``MAX_GRID_BYTES``,
        naming the memory it would need), or where no position is reachable at
        ``orientation``.

    Notes
    -----
    The volume is the midpoint rule over a 2 ``resolution`` x 2 ``resolution`` grid of exact
    column lengths, averaged over fixed random shifts of that grid (SHIFTS, each an unbiased
    estimate); its error is the larger of 3 standard errors of that mean and its change from
    the unshifted ``resolution`` x ``resolution`` grid (halving).
    """
    t0 = time.perf_counter()
    _check_model(model)
    orientation = _angles("orientation", orientation)
    resolution = _grid_resolution(resolution, "positions")
    lim = limits(model)
    if bounds is not None:
        box = _bounds(bounds, "m")
        problem = _Columns(model, orientation, lim, (box[2, 0], box[2, 1]))
    else:
        problem = _Columns(model, orientation, lim, (0.0, 0.0))
        balls = problem.box()
        if balls is None:
            raise ArgumentError(
                "orientation",
                f"orientation {orientation.tolist()} rad: no position is reachable (the leg "
                "length limits' balls do not meet above the base)",
            )
        problem.z_range = (balls[2, 0], balls[2, 1])
        scanned = _scanned_box(problem, balls)
        if scanned is None:
            raise ArgumentError(
                "orientation",
                f"orientation {orientation.tolist()} rad: no position is reachable "
                f"(a {SCAN_RESOLUTION} x {SCAN_RESOLUTION} scan found no reachable column)",
            )
        box = scanned
    xs, ys = _centres(box[0], resolution), _centres(box[1], resolution)
    column_length = _column_lengths(problem, xs, ys)
    coarse = column_length.sum() * (xs[1] - xs[0]) * (ys[1] - ys[0])
    shifted = np.array([_shifted_volume(problem, box, 2 * resolution, shift) for shift in SHIFTS])
    volume = shifted.mean()
    standard_error = shifted.std(ddof=1) / math.sqrt(len(shifted))
    n_columns = resolution**2 + len(SHIFTS) * (2 * resolution + 2) ** 2
    seconds_columns = time.perf_counter() - t0
    if bounds is None and problem.reached[0][0] <= problem.reached[1][0]:
        # the scan's z-range, from 49 x 49 columns, can miss the lowest or highest reachable
        # points between its columns (where the boundary is steep, at the footprint's edge):
        # widen it to the extremes of every column the volume counts, refined about them
        low, high = problem.extremes(box, (xs[1] - xs[0], ys[1] - ys[0]))
        margin = EXTREME_MARGIN * (high - low)
        box[2] = [
            max(problem.z_range[0], min(box[2, 0], low - margin)),
            min(problem.z_range[1], max(box[2, 1], high + margin)),
        ]
    problem.z_range = (box[2, 0], box[2, 1])  # ``intervals`` within the bounds
    zs = _centres(box[2], resolution)
    mask = _grid_mask(model, (xs, ys, zs), 0, orientation, lim)
    method = (
        "exact reachable length of each vertical line (its ends are the roots of the quadratics "
        "of the "
        "leg-length shells and joint-angle cones; each piece between them tested at its middle "
        "with "
        f"model.leg_lengths), integrated over (x, y) by the midpoint rule on {2 * resolution} x "
        f"{2 * resolution} columns, averaged over {len(SHIFTS)} fixed random shifts of that grid "
        "(each an "
        "unbiased estimate); error: the larger of 3 standard errors of that mean and its change "
        "from "
        f"the unshifted {resolution} x {resolution} grid (halving)"
    )
    error = max(3 * standard_error, abs(volume - coarse))
    return ConstantOrientationWorkspace(
        orientation,
        float(volume),
        float(error),
        method,
        box,
        resolution,
        xs,
        ys,
        zs,
        mask,
        column_length,
        lim,
        n_columns / seconds_columns,
        time.perf_counter() - t0,
        model.params,
        problem,
    )


def _column_lengths(problem: _Columns, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The exact reachable lengths (len(x), len(y)) m of the columns on the grid x by y."""
    X, Y = np.meshgrid(x, y, indexing="ij")
    return problem.lengths(X.ravel(), Y.ravel()).reshape(len(x), len(y))


def _shifted_volume(problem: _Columns, box: np.ndarray, n: int, shift: np.ndarray) -> float:
    """The midpoint rule over (x, y) of the column lengths with the n x n grid of ``box``
    moved by ``shift`` (2,) cells, points outside the box counting zero: an unbiased estimate
    of the volume when the shift is uniform in [-1/2, 1/2)^2."""
    axes = []
    for axis in (0, 1):
        lo, hi = box[axis]
        h = (hi - lo) / n
        c = lo + (np.arange(-1, n + 1) + 0.5 + shift[axis]) * h
        axes.append((c[(c >= lo) & (c < hi)], h))
    (x, hx), (y, hy) = axes
    return float(_column_lengths(problem, x, y).sum() * hx * hy)


def _scanned_box(problem: _Columns, box: np.ndarray) -> np.ndarray | None:
    """The part of ``box`` (3, 2) that holds the reachable columns of a coarse scan, widened by
    two scan cells in x and y (clipped to ``box``), and the z-range of their intervals widened
    by 2 %; None if the scan finds none."""
    n = SCAN_RESOLUTION
    x, y = _centres(box[0], n), _centres(box[1], n)
    X, Y = np.meshgrid(x, y, indexing="ij")
    ends, inside = problem._segments(X.ravel(), Y.ravel())
    hit = inside.any(axis=1)
    if not hit.any():
        return None
    out = box.copy()
    for axis, centres in ((0, X.ravel()), (1, Y.ravel())):
        cell = (box[axis, 1] - box[axis, 0]) / n
        out[axis] = [
            max(box[axis, 0], centres[hit].min() - 2 * cell),
            min(box[axis, 1], centres[hit].max() + 2 * cell),
        ]
    low = np.where(inside, ends[:, :-1], np.inf).min()
    high = np.where(inside, ends[:, 1:], -np.inf).max()
    margin = 0.02 * (high - low)
    out[2] = [max(box[2, 0], low - margin), min(box[2, 1], high + margin)]
    return out


class _Columns:
    """The exact reachable length of vertical lines at one orientation."""

    def __init__(
        self,
        model: Model,
        orientation: np.ndarray,
        lim: ReachLimits,
        z_range: tuple[float, float],
    ) -> None:
        self.model, self.orientation, self.lim = model, orientation, lim
        p = model.params
        R = rotation_matrices(orientation[None])[0]
        self.centres = p.base_joints - p.platform_joints @ R.T  # c_i = B_i - R GT_i, (6, 3)
        self.normal = R[:, 2]  # platform normal R e_z
        self.z_range = z_range
        # the lowest and highest reachable z of the columns of ``lengths``, and their (x, y)
        self.reached = [(math.inf, 0.0, 0.0), (-math.inf, 0.0, 0.0)]

    def box(self) -> np.ndarray | None:
        """The box (3, 2) m of the intersection of the six balls ``|P - c_i| <= l_max``, z above
        the floor; None if empty."""
        c, r = self.centres, self.lim.leg_max
        lo, hi = (c - r[:, None]).max(axis=0), (c + r[:, None]).min(axis=0)
        lo[2] = max(lo[2], self.lim.floor)
        return np.column_stack([lo, hi]) if np.all(lo < hi) else None

    def _segments(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """For columns (x, y) (n,) m: the sorted ends of their pieces (n, K) m, and which pieces
        are reachable (n, K - 1).  The ends are every root of every constraint along the line,
        so each constraint holds on a whole piece or nowhere in it: its middle decides."""
        c, lim = self.centres, self.lim
        dx, dy = x[:, None] - c[:, 0], y[:, None] - c[:, 1]  # (n, 6)
        rho2 = dx * dx + dy * dy
        cz = c[:, 2]
        z0, z1 = self.z_range
        with np.errstate(invalid="ignore"):
            outer = np.sqrt(lim.leg_max**2 - rho2)  # NaN where the line misses a ball
            inner = np.sqrt(np.maximum(lim.leg_min**2 - rho2, 0.0))
            lo = np.maximum((cz - outer).max(axis=1), max(z0, lim.floor))  # NaN if a ball is missed
            hi = np.minimum((cz + outer).min(axis=1), z1)
        live = lo < hi
        lo, hi = np.where(live, lo, z0), np.where(live, hi, z0)
        roots = [cz - inner, cz + inner, cz - outer, cz + outer]
        if lim.limits_joints:
            k = math.cos(lim.joint_angle)
            for m in (
                np.array([0.0, 0.0, 1.0]),
                self.normal,
            ):  # the base and platform joints' cones
                a = dx * m[0] + dy * m[1]
                roots += [
                    cz + t
                    for t in _quadratic_roots(m[2] ** 2 - k * k, a * m[2], a * a - k * k * rho2)
                ]
        ends = np.concatenate([lo[:, None], hi[:, None]] + roots, axis=1)
        ends = np.sort(
            np.clip(np.where(np.isnan(ends), lo[:, None], ends), lo[:, None], hi[:, None]), axis=1
        )
        inside = np.zeros((len(x), ends.shape[1] - 1), dtype=bool)
        i, j = np.nonzero((ends[:, 1:] > ends[:, :-1]) & live[:, None])
        if len(i):
            poses = np.empty((len(i), 6))
            poses[:, 0], poses[:, 1] = x[i], y[i]
            poses[:, 2] = 0.5 * (ends[i, j] + ends[i, j + 1])
            poses[:, 3:] = self.orientation
            inside[i, j] = reachable(self.model, poses, self.lim)
        return ends, inside

    def lengths(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """The reachable length (n,) m of each column (x, y) (n,) m; ``reached`` is widened to
        the lowest and highest reachable z of these columns."""
        out = np.empty(len(x))
        step = max(1, CHUNK // 64)
        for s in range(0, len(x), step):
            xs, ys = x[s : s + step], y[s : s + step]
            ends, inside = self._segments(xs, ys)
            out[s : s + step] = (np.diff(ends, axis=1) * inside).sum(axis=1)
            self._reach(xs, ys, ends, inside)
        return out

    def _reach(self, x: np.ndarray, y: np.ndarray, ends: np.ndarray, inside: np.ndarray) -> None:
        """Widen ``reached`` to the reachable pieces (``_segments``' ends, inside) of the
        columns (x, y)."""
        if not inside.any():
            return
        lows = np.where(inside, ends[:, :-1], np.inf).min(axis=1)
        highs = np.where(inside, ends[:, 1:], -np.inf).max(axis=1)
        i, j = int(np.argmin(lows)), int(np.argmax(highs))
        if lows[i] < self.reached[0][0]:
            self.reached[0] = (float(lows[i]), float(x[i]), float(y[i]))
        if highs[j] > self.reached[1][0]:
            self.reached[1] = (float(highs[j]), float(x[j]), float(y[j]))

    def extremes(self, box: np.ndarray, cell: tuple[float, float]) -> tuple[float, float]:
        """The lowest and highest reachable z (m) of the columns in the (x, y) of ``box``:
        those of ``reached`` (the columns of ``lengths``), refined by grids of columns about
        them, each EXTREME_POINTS across and EXTREME_SHRINK times narrower than the last,
        from two cells (``cell``, m) on each side to a millionth of a cell."""
        (x_lo, x_hi), (y_lo, y_hi) = box[0], box[1]
        offsets = np.linspace(-2.0, 2.0, EXTREME_POINTS)
        for which in (0, 1):
            scale = 1.0
            while scale > 1e-6:
                _, x0, y0 = self.reached[which]
                X, Y = np.meshgrid(
                    np.clip(x0 + scale * cell[0] * offsets, x_lo, x_hi),
                    np.clip(y0 + scale * cell[1] * offsets, y_lo, y_hi),
                    indexing="ij",
                )
                self._reach(X.ravel(), Y.ravel(), *self._segments(X.ravel(), Y.ravel()))
                scale /= EXTREME_SHRINK
        return self.reached[0][0], self.reached[1][0]

    def intervals(self, x: np.ndarray, y: np.ndarray) -> list[np.ndarray]:
        """The reachable z-intervals of each column: a list of (k, 2) arrays, m."""
        ends, inside = self._segments(x, y)
        result = []
        for e, ok in zip(ends, inside, strict=True):
            runs: list[list[float]] = []
            for j in np.flatnonzero(ok):
                if runs and runs[-1][1] == e[j]:
                    runs[-1][1] = e[j + 1]
                else:
                    runs.append([e[j], e[j + 1]])
            result.append(np.array(runs).reshape(-1, 2))
        return result


def _quadratic_roots(
    A: np.ndarray | float, B: np.ndarray, C: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The real roots (two arrays, NaN where none) of A t^2 + 2 B t + C = 0, stable also for
    A = 0 (one root)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        disc = B * B - A * C
        q = -(B + np.copysign(np.sqrt(disc), B))
        r1, r2 = q / A, C / q
    r1 = np.where(np.isfinite(r1), r1, np.nan)
    r2 = np.where(np.isfinite(r2), r2, np.nan)
    return r1, r2


# -- orientation --------------------------------------------------------------------------
@dataclass(frozen=True)
class OrientationWorkspace:
    """Orientations (alpha, beta, gamma) reachable with the platform centre at ``position``.

    Parameters
    ----------
    position : numpy.ndarray, shape (3,)
        The platform centre, m.
    volume, volume_error : float
        The reachable volume and its error estimate, rad^3 of the Euler-angle set.
    method : str
        How the volume and its error were computed, in words.
    bounds : numpy.ndarray, shape (3, 2)
        The box the volume is taken in, rad.
    resolution : int
        n, the cells per axis of the grid.
    alpha, beta, gamma : numpy.ndarray, shape (n,)
        The centres of the grid's cells, rad.
    reachable : numpy.ndarray of bool, shape (n, n, n)
        Which centres are reachable, indexed [alpha, beta, gamma].
    limits : ReachLimits
        The limits that make a pose reachable.
    poses_per_second : float
        The speed of the grids' poses (poses/s).
    seconds : float
        The time the whole computation took (s).
    params : Params
        The Params of the model.
    """

    position: np.ndarray
    volume: float
    volume_error: float
    method: str
    bounds: np.ndarray
    resolution: int
    alpha: np.ndarray
    beta: np.ndarray
    gamma: np.ndarray
    reachable: np.ndarray
    limits: ReachLimits
    poses_per_second: float
    seconds: float
    params: Params

    @property
    def points(self) -> np.ndarray:
        """The reachable orientations of the grid, shape (m, 3), rad."""
        i, j, k = np.nonzero(self.reachable)
        return np.column_stack([self.alpha[i], self.beta[j], self.gamma[k]])

    def summary(self) -> dict[str, Any]:
        """The JSON-ready record: volume, error, method, bounds, resolution, limits, speed and the
        number of reachable points."""
        return {
            "kind": "orientation",
            "position_m": self.position.tolist(),
            "volume_rad3": self.volume,
            "volume_error_rad3": self.volume_error,
            "method": self.method,
            "bounds_rad": self.bounds.tolist(),
            "resolution": self.resolution,
            "limits": self.limits.to_dict(),
            "poses_per_second": self.poses_per_second,
            "seconds": self.seconds,
            "reachable_points": int(self.reachable.sum()),
        }

    def tables(self) -> dict[str, tuple[tuple[str, ...], Any]]:
        """The table of the result, as ``io.results`` writes it.

        Returns
        -------
        dict
            ``{"": (header, rows)}``: the reachable orientations (alpha_rad, beta_rad,
            gamma_rad), the rows an array (m, 3).
        """
        return {"": (("alpha_rad", "beta_rad", "gamma_rad"), self.points)}


ORIENTATION_SCAN_BOX = np.array(
    [[-math.pi, math.pi], [-BETA_LIMIT, BETA_LIMIT], [-math.pi, math.pi]]
)
"""Where ``orientation`` looks for reachable orientations when no bounds are given (rad)."""


def orientation(
    model: Model,
    position: ArrayLike | None = None,
    resolution: int = 40,
    bounds: ArrayLike | None = None,
) -> OrientationWorkspace:
    """The orientations (alpha, beta, gamma) reachable at a fixed position.

    Parameters
    ----------
    model : Model
        The model.
    position : array_like, shape (3,), optional
        The platform centre, m; default home.
    resolution : int, optional
        Cells per axis, 2 to 400 (default 40; the grid's memory, at most ``MAX_GRID_BYTES``,
        allows 441).
    bounds : array_like, shape (3, 2), optional
        The box, rad, ``|beta| <= 89 deg`` (BETA_LIMIT); by default the part of
        ``ORIENTATION_SCAN_BOX`` that a coarse scan (SCAN_RESOLUTION per axis) finds reachable,
        widened by two scan cells.

    Returns
    -------
    OrientationWorkspace
        The volume (rad^3), its error, and the unshifted grid of ``reachable`` orientations.

    Raises
    ------
    ArgumentError
        For bad arguments, a position not above the base joints, or where no orientation is
        reachable.

    Notes
    -----
    The volume counts the reachable centres of a grid of ``resolution**3`` cells times the cell's
    volume, averaged over fixed random shifts of the grid (SHIFTS3, each an unbiased estimate);
    its error is the larger of 3 standard errors of that mean and its change from the unshifted
    grid.
    """
    t0 = time.perf_counter()
    _check_model(model)
    position = (
        model.params.home_pose[:3].copy() if position is None else vector("position", position, 3)
    )
    resolution = _grid_resolution(resolution, "orientations", maximum=400)
    lim = limits(model)
    if not position[2] > lim.floor:
        raise ArgumentError(
            "position",
            f"position: the platform centre (z = {position[2]:g} m) must be above the base joints "
            f"(z = {lim.floor:g} m)",
        )
    if bounds is None:
        box = ORIENTATION_SCAN_BOX
        centres = [_centres(box[k], SCAN_RESOLUTION) for k in range(3)]
        hit = _reachable_grid(model, position, centres, lim)
        if not hit.any():
            raise ArgumentError(
                "position",
                f"position {position.tolist()} m: no orientation is reachable (a "
                f"{SCAN_RESOLUTION}^3 scan of {box.tolist()} rad found none)",
            )
        box = box.copy()
        for k in range(3):
            cell = (box[k, 1] - box[k, 0]) / SCAN_RESOLUTION
            used = centres[k][hit.any(axis=tuple(a for a in range(3) if a != k))]
            box[k] = [max(box[k, 0], used.min() - 2 * cell), min(box[k, 1], used.max() + 2 * cell)]
    else:
        box = _bounds(bounds, "rad")
        if np.abs(box[1]).max() > BETA_LIMIT:
            raise ArgumentError(
                "bounds",
                f"bounds: beta must stay within +-{BETA_LIMIT:.4g} rad (89 deg) of 0, away from "
                "the "
                f"gimbal lock, got {box[1].tolist()}",
            )
    t1 = time.perf_counter()
    axes = [_centres(box[k], resolution) for k in range(3)]
    mask = _reachable_grid(model, position, axes, lim)
    cell = np.prod((box[:, 1] - box[:, 0]) / resolution)
    counts = []
    for shift in SHIFTS3:
        h = (box[:, 1] - box[:, 0]) / resolution
        grid = [
            box[k, 0] + (np.arange(-1, resolution + 1) + 0.5 + shift[k]) * h[k] for k in range(3)
        ]
        grid = [g[(g >= box[k, 0]) & (g < box[k, 1])] for k, g in enumerate(grid)]
        counts.append(_reachable_grid(model, position, grid, lim).sum() * cell)
    shifted = np.array(counts)
    volume = shifted.mean()
    standard_error = shifted.std(ddof=1) / math.sqrt(len(shifted))
    poses = resolution**3 * (1 + len(SHIFTS3))
    method = (
        f"the reachable centres of a {resolution}^3 grid of the box (reachable: model.leg_lengths "
        "and the "
        f"joint angles at each pose) times the cell's volume, averaged over {len(SHIFTS3)} fixed "
        "random "
        "shifts of the grid (each an unbiased estimate); error: the larger of 3 standard errors "
        "of that "
        f"mean and its change from the unshifted grid"
    )
    error = max(3 * standard_error, abs(volume - mask.sum() * cell))
    return OrientationWorkspace(
        position,
        float(volume),
        float(error),
        method,
        box,
        resolution,
        axes[0],
        axes[1],
        axes[2],
        mask,
        lim,
        poses / (time.perf_counter() - t1),
        time.perf_counter() - t0,
        model.params,
    )


def _reachable_grid(
    model: Model, position: np.ndarray, axes: Sequence[np.ndarray], lim: ReachLimits
) -> np.ndarray:
    """``reachable`` at every orientation of the grid axes[0] x axes[1] x axes[2] rad, at
    ``position``."""
    return _grid_mask(model, axes, 3, position, lim)


def _grid_mask(
    model: Model, axes: Sequence[np.ndarray], first: int, fixed: np.ndarray, lim: ReachLimits
) -> np.ndarray:
    """``reachable`` on the grid axes[0] x axes[1] x axes[2] of the pose coordinates
    ``first``..``first + 2`` (0: the position, 3: the orientation), the other three ``fixed``;
    the poses are built GRID_BLOCK cells at a time, so that the memory is the mask's."""
    shape = tuple(len(a) for a in axes)
    mask = np.empty(int(np.prod(shape)), dtype=bool)
    other = slice(3, 6) if first == 0 else slice(0, 3)
    for start in range(0, mask.size, GRID_BLOCK):
        cells = np.arange(start, min(start + GRID_BLOCK, mask.size))
        poses = np.empty((len(cells), 6))
        for k, index in enumerate(np.unravel_index(cells, shape)):
            poses[:, first + k] = axes[k][index]
        poses[:, other] = fixed
        mask[cells] = reachable(model, poses, lim)
    return mask.reshape(shape)


def _grid_resolution(resolution: Any, what: str, maximum: int | None = None) -> int:
    """``resolution`` as cells per axis of a 3-D grid of ``what``: at least 2, at most
    ``maximum`` if given (the orientation workspace: its time), and refused when its grid
    would take more than MAX_GRID_BYTES."""
    n = count(resolution, "resolution", minimum=2)
    shown = n if n < 10**30 else "over 1e30"
    need = n**3 * GRID_BYTES_PER_CELL
    if need > MAX_GRID_BYTES:
        size = f"{need / 1024**3:.3g} GiB" if need < 1024**5 else "over 1 PiB"
        cells = f"{n}^3 = {float(n) ** 3:.3g}" if n < 10**30 else "over 1e90"
        most = max_resolution() if maximum is None else min(maximum, max_resolution())
        raise ArgumentError(
            "resolution",
            f"resolution = {shown} cells per axis: the grid of {what} ({cells} cells) would "
            f"need {size} of memory (a byte a cell for the reachable mask and 24 bytes a "
            f"reachable point), more than the {MAX_GRID_BYTES / 1024**3:g} GiB allowed "
            f"(MAX_GRID_BYTES): at most resolution {most}",
        )
    if maximum is not None and n > maximum:
        raise ArgumentError(
            "resolution",
            f"resolution = {shown} cells per axis of the grid of {what} is more than "
            f"{maximum}: the volume tests {1 + len(SHIFTS3)} grids of resolution^3 poses "
            f"({(1 + len(SHIFTS3)) * float(n) ** 3:.3g} here)",
        )
    return n


def max_resolution() -> int:
    """The largest resolution of a 3-D grid that ``MAX_GRID_BYTES`` allows.

    Returns
    -------
    int
        The largest n with n**3 GRID_BYTES_PER_CELL <= MAX_GRID_BYTES (441).
    """
    n = int(round((MAX_GRID_BYTES / GRID_BYTES_PER_CELL) ** (1 / 3)))
    while n**3 * GRID_BYTES_PER_CELL > MAX_GRID_BYTES:
        n -= 1
    while (n + 1) ** 3 * GRID_BYTES_PER_CELL <= MAX_GRID_BYTES:
        n += 1
    return n


# -- helpers --------------------------------------------------------------------------------
def _check_model(model: Any) -> None:
    """ArgumentError unless ``model`` is a Model."""
    if not isinstance(model, Model):
        raise ArgumentError(
            "model", f"model must be a stewart_sim.Model, got {type(model).__name__}"
        )


def _poses(poses: ArrayLike) -> np.ndarray:
    """``poses`` as a float array (n, 6), checked to be finite."""
    x = real_array("poses", poses)
    if x.ndim != 2 or x.shape[1] != 6:
        raise ArgumentError("poses", f"poses must have shape (n, 6), got {x.shape}")
    if not np.isfinite(x).all():
        raise ArgumentError("poses", "poses must be finite")
    return x


def _angles(name: str, value: ArrayLike) -> np.ndarray:
    """``value`` as three Euler angles (3,) rad, ``|beta|`` at most BETA_LIMIT."""
    angles = vector(name, value, 3)
    if abs(angles[1]) > BETA_LIMIT:
        raise ArgumentError(
            name,
            f"{name}: |beta| = {abs(angles[1]):.4g} rad is more than {BETA_LIMIT:.4g} rad (89 "
            "deg), "
            "too near the gimbal lock of the Euler angles",
        )
    return angles


def _bounds(bounds: ArrayLike, unit: str, name: str = "bounds") -> np.ndarray:
    """``bounds`` as a finite (3, 2) array of [min, max] rows with min < max (``unit``)."""
    box = real_array(name, bounds)
    if box.shape != (3, 2):
        raise ArgumentError(
            name,
            f"{name} must have shape (3, 2) ([[min, max]] per coordinate, {unit}), got {box.shape}",
        )
    if not np.isfinite(box).all():
        raise ArgumentError(name, f"{name} must be finite")
    if not np.all(box[:, 0] < box[:, 1]):
        raise ArgumentError(
            name, f"{name}: each row must be [min, max] with min < max ({unit}), got {box.tolist()}"
        )
    return box


def _centres(interval: Sequence[float] | np.ndarray, n: int) -> np.ndarray:
    """The centres of n equal cells of [lo, hi]."""
    lo, hi = interval
    return lo + (np.arange(n) + 0.5) * ((hi - lo) / n)


# -- conditioning map -----------------------------------------------------------------------
@dataclass(frozen=True)
class ConditioningMap:
    """``Model.conditioning`` over a plane of poses (``conditioning_map``).

    Parameters
    ----------
    plane : str
        The plane, a key of ``PLANES``.
    center : numpy.ndarray, shape (6,)
        The pose at the middle of the map (m, rad).
    extent : numpy.ndarray, shape (2,)
        The half-widths of the map along its two coordinates (m or rad).
    resolution : int
        n, the points per axis.
    axes : tuple of (int, int)
        The indices of the plane's two pose coordinates (``PLANES[plane]``).
    u, v : numpy.ndarray, shape (n,)
        The plane's two coordinates (m or rad, ``axes`` names them).
    reachable : numpy.ndarray of bool, shape (n, n)
        Which poses are reachable, indexed [u, v].
    condition : numpy.ndarray, shape (n, n)
        Indexed [u, v]: the scaled condition number where ``reachable``, NaN (the mask) where
        not; inf where the scaled Jacobian is singular to working precision.
    limits : ReachLimits
        The limits that make a pose reachable.
    poses_per_second : float
        The speed of the map (poses/s).
    seconds : float
        The time the map took (s).
    params : Params
        The Params of the model.
    """

    plane: str
    center: np.ndarray
    extent: np.ndarray
    resolution: int
    axes: tuple[int, int]
    u: np.ndarray
    v: np.ndarray
    reachable: np.ndarray
    condition: np.ndarray
    limits: ReachLimits
    poses_per_second: float
    seconds: float
    params: Params

    def poses(self) -> np.ndarray:
        """The poses of the grid, shape (n, n, 6) indexed [u, v] (m, rad)."""
        return _plane_poses(self.center, self.axes, self.u, self.v)

    def summary(self) -> dict[str, Any]:
        """The JSON-ready record: plane, centre, extent, resolution, limits, the number of
        reachable poses, the least and largest finite condition number (None where there is
        none) and speed."""
        values = self.condition[self.reachable & np.isfinite(self.condition)]
        return {
            "kind": "conditioning_map",
            "plane": self.plane,
            "center": self.center.tolist(),
            "extent": self.extent.tolist(),
            "resolution": self.resolution,
            "limits": self.limits.to_dict(),
            "reachable_poses": int(self.reachable.sum()),
            "condition_min": float(values.min()) if values.size else None,
            "condition_max": float(values.max()) if values.size else None,
            "poses_per_second": self.poses_per_second,
            "seconds": self.seconds,
        }

    def tables(self) -> dict[str, tuple[tuple[str, ...], Any]]:
        """The table of the result, as ``io.results`` writes it.

        Returns
        -------
        dict
            ``{"": (header, rows)}``: the plane's two coordinates, reachability (1.0 or 0.0) and
            condition number of every pose of the grid.
        """
        U, V = np.meshgrid(self.u, self.v, indexing="ij")
        names = [f"{COORDINATES[k]}_{UNITS[k]}" for k in self.axes]
        return {
            "": (
                (*names, "reachable", "condition"),
                np.column_stack(
                    [
                        U.ravel(),
                        V.ravel(),
                        self.reachable.ravel().astype(float),
                        self.condition.ravel(),
                    ]
                ).tolist(),
            )
        }


def conditioning_map(
    model: Model,
    plane: Plane = "xy",
    center: ArrayLike | None = None,
    extent: ArrayLike | None = None,
    resolution: int = 101,
) -> ConditioningMap:
    """``Model.conditioning`` on a ``resolution`` x ``resolution`` grid of poses in a plane.

    Parameters
    ----------
    model : Model
        The model.
    plane : {"xy", "xz", "yz", "alpha-beta", "alpha-gamma", "beta-gamma"}, optional
        The two coordinates varied (a key of ``PLANES``); default "xy".
    center : array_like, shape (6,), optional
        The pose at the middle (m, rad); default home.
    extent : float or array_like, shape (2,), optional
        The two coordinates are varied by +-``extent`` (m for positions, rad for angles);
        default 2 leg_travel for a position, 0.5 rad for an angle.
    resolution : int, optional
        Points per axis, 2 to 2000 (default 101).

    Returns
    -------
    ConditioningMap
        The map; unreachable poses are masked (NaN, ``reachable`` False).

    Raises
    ------
    ArgumentError
        For bad arguments, or a map whose ``|beta|`` would exceed BETA_LIMIT.
    """
    t0 = time.perf_counter()
    _check_model(model)
    if not isinstance(plane, str) or plane not in PLANES:
        raise ArgumentError("plane", f"plane must be one of {', '.join(PLANES)}, got {plane!r}")
    axes = PLANES[plane]
    center = model.params.home_pose.copy() if center is None else vector("center", center, 6)
    if extent is None:
        extent = [2 * model.params.leg_travel if k < 3 else 0.5 for k in axes]
    given = real_array("extent", extent)
    half: np.ndarray | None = (
        np.broadcast_to(given, (2,)).copy() if given.shape in ((), (1,), (2,)) else None
    )
    if half is None or not (np.isfinite(half).all() and (half > 0).all()):
        raise ArgumentError(
            "extent", "extent must be a positive number or two positive numbers (m or rad)"
        )
    resolution = count(resolution, "resolution", minimum=2, maximum=2000)
    for axis, e in zip(axes, half, strict=True):
        if axis == 4 and abs(center[4]) + e > BETA_LIMIT:
            raise ArgumentError(
                "extent",
                f"extent: beta would reach {abs(center[4]) + e:.4g} rad, beyond {BETA_LIMIT:.4g} "
                "rad "
                "(89 deg), too near the gimbal lock",
            )
    if abs(center[4]) > BETA_LIMIT:
        raise ArgumentError(
            "center", f"center: |beta| must be at most {BETA_LIMIT:.4g} rad (89 deg)"
        )
    lim = limits(model)
    u = np.linspace(center[axes[0]] - half[0], center[axes[0]] + half[0], resolution)
    v = np.linspace(center[axes[1]] - half[1], center[axes[1]] + half[1], resolution)
    poses = _plane_poses(center, axes, u, v).reshape(-1, 6)
    ok = reachable(model, poses, lim)
    condition = np.full(len(poses), np.nan)
    for k in np.flatnonzero(ok):
        try:
            condition[k] = model.conditioning(poses[k])
        except NonFiniteError:  # exactly singular: documented as inf
            condition[k] = math.inf
    seconds = time.perf_counter() - t0
    shape = (resolution, resolution)
    return ConditioningMap(
        plane,
        center,
        half,
        resolution,
        axes,
        u,
        v,
        ok.reshape(shape),
        condition.reshape(shape),
        lim,
        len(poses) / seconds,
        seconds,
        model.params,
    )


def _plane_poses(
    center: np.ndarray, axes: tuple[int, int], u: np.ndarray, v: np.ndarray
) -> np.ndarray:
    """The poses (len(u), len(v), 6): ``center`` with coordinates ``axes`` set to u by v."""
    poses = np.empty((len(u), len(v), 6))
    poses[:] = center
    poses[..., axes[0]], poses[..., axes[1]] = np.meshgrid(u, v, indexing="ij")
    return poses
