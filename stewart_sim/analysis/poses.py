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

METHOD = "Newton's method with the exact dl/dX, each row from the last"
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
    """

    t: np.ndarray
    lengths: np.ndarray
    poses: np.ndarray
    residual_m: float
    params: Params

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
        """The JSON-ready record: the number of samples, the residual (m) and the method."""
        return {"samples": len(self.t), "residual_m": self.residual_m, "method": METHOD}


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
        The poses and the largest leg-length residual.

    Raises
    ------
    ArgumentError
        For bad arguments, or lengths out of reach (forward kinematics does not converge).
    """
    if not isinstance(model, Model):
        raise ArgumentError("model", f"model must be a Model, got {type(model).__name__}")
    lengths = rows("lengths", lengths)
    t = real_array("t", t)
    if t.shape != (len(lengths),):
        raise ArgumentError(
            "t", f"t must have shape ({len(lengths)},) like the lengths' rows, got {t.shape}"
        )
    poses = model.forward_kinematics(lengths, x0)
    residual = float(np.abs(model.leg_lengths(poses) - lengths).max())
    return PosesFromLengths(t, lengths, poses, residual, model.params)
