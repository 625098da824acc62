"""What a run returns, ``SimulationResult``: a light module of its own (numpy only), so that
whatever reads or draws results (a figure worker, an unpickled result) does not import the
compiled loop."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["SimulationResult"]


@dataclass
class SimulationResult:
    """The records of a run: one row per record (every record_every steps, and always the final
    state).

    Parameters
    ----------
    t : numpy.ndarray, shape (n,)
        The times, s.
    x : numpy.ndarray, shape (n, 6)
        The poses, m and rad.
    xd : numpy.ndarray, shape (n, 6)
        Their rates, m/s and rad/s.
    current : numpy.ndarray, shape (n, 6)
        The motor currents, A.
    voltage : numpy.ndarray, shape (n, 6)
        The motor voltages, V.
    leg_lengths : numpy.ndarray, shape (n, 6)
        The leg lengths from X by inverse kinematics, m.
    leg_lengths_integrated : numpy.ndarray, shape (n, 6)
        The same integrated from ldd = J Xdd + Jdot Xd (what the encoders measure), m; with
        compliant legs the actuators' outputs q (the screws' travel, derivation §16).
    reference : numpy.ndarray, shape (n, 6), optional
        The reference leg lengths of a tracking run, m (None for open loop).
    travel_rate : numpy.ndarray, shape (n, 6), optional
        With compliant legs, the rates of the actuators' outputs, m/s (None for rigid legs).
    events : dict, optional
        What happened on the way: ``"end_stop"`` {leg: {"first_t_s", "steps"}},
        ``"voltage_saturated"``, ``"supply_limited"``, ``"current_limited"`` {leg: fraction of
        the steps}, ``"joint_angle"`` {leg: {"first_t_s", "steps", "max_deg"}} for a passive
        joint past ``Params.joint_angle_limit`` at a step (the largest angle over the run),
        ``"clearance"`` {leg: {"first_t_s", "steps", "min_mm"}} for a leg closer than twice
        ``Params.leg_radius`` to another, and for a tracked trajectory
        ``"reference_clipped"`` {leg: fraction of the steps} (legs numbered 1-6).
    """

    t: np.ndarray
    x: np.ndarray
    xd: np.ndarray
    current: np.ndarray
    voltage: np.ndarray
    leg_lengths: np.ndarray
    leg_lengths_integrated: np.ndarray
    reference: np.ndarray | None = field(default=None)
    events: dict[str, Any] = field(default_factory=dict)
    travel_rate: np.ndarray | None = field(default=None)

    def arrays(self) -> dict[str, np.ndarray]:
        """The record arrays by field name.

        Returns
        -------
        dict of str to numpy.ndarray
            Every field but ``events`` (and ``reference`` where it is None).
        """
        return {k: v for k, v in vars(self).items() if v is not None and k != "events"}
