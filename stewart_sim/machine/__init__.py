"""The machine: actuators, controllers and their compiled laws, references, the plant
(``Machine``), its compiled loops, and many runs at once.

The names below are imported on first use (``core.lazy``): importing a light module of this
package (``fields``, ``result``) does not import numba or the compiled loop."""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..core.lazy import lazy_exports

if TYPE_CHECKING:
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
    from .machine import Machine, RunOptions, Start
    from .result import SimulationResult

_EXPORTS = {
    "Machine": "machine",
    "SimulationResult": "result",
    "Start": "machine",
    "RunOptions": "machine",
    "simulate_many": "batch",
    "track_many": "batch",
    "CONTROLLERS": "controllers",
    "LegLoop": "controllers",
    "ComputedTorque": "controllers",
    "PassivityBased": "controllers",
    "FeedforwardPD": "controllers",
    "UserController": "controllers",
    "PythonController": "controllers",
}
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
__getattr__, __dir__ = lazy_exports(globals(), _EXPORTS)
