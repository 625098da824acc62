"""Poses from measured leg lengths: forward kinematics along a record, with its residual."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..core.checks import real_array, rows
from ..core.errors import ArgumentError
from ..machine.fields import POSE_NAMES, TIME_COLUMN
from ..model.model import Model
from ..model.params import Params

__all__ = ["PosesFromLengths", "poses_from_lengths"]

METHOD = (
    "each row from the last: the pose connected to it along the leg lengths' path, by Newton's "
    "method with the exact dl/dX where the Kantorovich theorem shows it stays on that path, "
    "else by following the path in steps (Model.forward_kinematics)"
)
"""How the poses are found, for the records."""


@dataclass
class PosesFromLengths:
    """Poses at the times of measured leg lengths (``poses_from_lengths``).

    Parameters
    ----------
    t : numpy.ndarray, shape (n,)
        The times, s.
    lengths : numpy.ndarray, shape (n, 6)
        The leg lengths, m.
    poses : numpy.ndarray, shape (n, 6)
        The poses, m and rad.
    residual_m : float
        The largest leg-length residual ``|l(X) - lengths|``, m.
    params : Params
        The model's Params.
    followed_rows : int
        The rows whose pose was found by following the path of the lengths in steps (Newton's
        method alone was not shown to stay in the assembly mode of the row before).
    newton_jumps : int
        Of those, the rows where Newton's method alone had reached another assembly mode (not
        returned: the poses are the ones connected to the row before).
    """

    t: np.ndarray
    lengths: np.ndarray
    poses: np.ndarray
    residual_m: float
    params: Params
    followed_rows: int = 0
    newton_jumps: int = 0

    def tables(self) -> dict[str, tuple[tuple[str, ...], Any]]:
        """The table of the result, as ``io.results`` writes it.

        Returns
        -------
        dict
            ``{"": (header, rows)}``: t_s and the pose columns.
        """
        return {
            "": (
                (TIME_COLUMN, *POSE_NAMES),
                [[f"{v:.12g}" for v in row] for row in np.column_stack([self.t, self.poses])],
            )
        }

    def summary(self) -> dict[str, Any]:
        """The JSON-ready record: the number of samples, the residual (m), the method, and how
        many rows were found by following the path (and in how many Newton alone had jumped)."""
        return {
            "samples": len(self.t),
            "residual_m": self.residual_m,
            "method": METHOD,
            "followed_rows": self.followed_rows,
            "newton_jumps": self.newton_jumps,
        }


def poses_from_lengths(
    model: Model, t: ArrayLike, lengths: ArrayLike, x0: ArrayLike | None = None
) -> PosesFromLengths:
    """The poses of ``model`` with the given leg lengths, by ``Model.forward_kinematics``.

    Parameters
    ----------
    model : Model
        The model.
    t : array_like, shape (n,)
        The times, s.
    lengths : array_like, shape (n, 6)
        The leg lengths, m.
    x0 : array_like, shape (6,), optional
        The pose the first row starts from (default home); each row starts from the last.

    Returns
    -------
    PosesFromLengths
        The poses (each row's the one connected to the row before: never another assembly
        mode), the largest leg-length residual, and how many rows needed the path followed.

    Raises
    ------
    ArgumentError
        For bad arguments, or lengths with no pose connected to the row before (out of reach,
        or a path through a singularity: ``Model.forward_kinematics``).
    """
    if not isinstance(model, Model):
        raise ArgumentError("model", f"model must be a Model, got {type(model).__name__}")
    lengths = rows("lengths", lengths)
    t = real_array("t", t)
    if t.shape != (len(lengths),):
        raise ArgumentError(
            "t", f"t must have shape ({len(lengths)},) like the lengths' rows, got {t.shape}"
        )
    report = model.forward_kinematics_report(lengths, x0)
    residual = float(np.abs(model.leg_lengths(report.poses) - lengths).max())
    return PosesFromLengths(
        t,
        lengths,
        report.poses,
        residual,
        model.params,
        int(report.followed.sum()),
        int(report.newton_jumped.sum()),
    )
