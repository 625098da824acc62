"""The machine: actuators, controllers and their compiled laws, references, the plant
(``Machine``), its compiled loops, and many runs at once."""

from .batch import simulate_many, track_many
from .controllers import (
    CONTROLLERS,
    ComputedTorque,
    FeedforwardPD,
    LegLoop,
    PassivityBased,
    PythonController,
    UserController,
)
from .machine import Machine, RunOptions, SimulationResult, Start

__all__ = [
    "Machine",
    "SimulationResult",
    "Start",
    "RunOptions",
    "simulate_many",
    "track_many",
    "CONTROLLERS",
    "LegLoop",
    "ComputedTorque",
    "PassivityBased",
    "FeedforwardPD",
    "UserController",
    "PythonController",
]
