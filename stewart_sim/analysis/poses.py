"""Poses from measured leg lengths: forward kinematics along a record, with its residual."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..core.checks import real_array, rows
from ..core.errors import ArgumentError
from ..machine.fields import POSE_NAMES, TIME_COLUMN
from ..model.model import Model
from ..model.params import Params

__all__ = ["PosesFromLengths", "poses_from_lengths"]

METHOD = "Newton's method with the exact dl/dX, each row from the last"


@dataclass
class PosesFromLengths:
    """Poses (n, 6) m, rad at the times t (n,) s of the leg lengths (n, 6) m, with the largest
    leg-length residual |l(X) - lengths| (m) and the model's Params."""

    t: np.ndarray
    lengths: np.ndarray
    poses: np.ndarray
    residual_m: float
    params: Params

    def tables(self) -> dict[str, tuple[tuple[str, ...], Any]]:
        """{"": (header, rows)}: t_s and the pose columns."""
        return {
            "": (
                (TIME_COLUMN, *POSE_NAMES),
                [[f"{v:.12g}" for v in row] for row in np.column_stack([self.t, self.poses])],
            )
        }

    def summary(self) -> dict[str, Any]:
        return {"samples": len(self.t), "residual_m": self.residual_m, "method": METHOD}


def poses_from_lengths(model: Model, t: Any, lengths: Any, x0: Any = None) -> PosesFromLengths:
    """The poses of ``model`` with the leg lengths ``lengths`` (n, 6) m at times ``t`` (n,) s, by
    ``Model.forward_kinematics`` from ``x0`` (default home), each row from the last."""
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
