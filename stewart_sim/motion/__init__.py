"""Platform trajectories X(t) with exact derivatives (no files, no presets)."""

from .trajectories import (
    LegLengthSamples,
    MinimumJerk,
    PoseSamples,
    SumOfSines,
    Term,
    Trajectory,
    Waypoints,
)

__all__ = [
    "Trajectory",
    "Term",
    "SumOfSines",
    "MinimumJerk",
    "Waypoints",
    "PoseSamples",
    "LegLengthSamples",
]
