"""Stewart platform dynamics: compiled kernels from the symbolic derivation (derive/).

    from stewart_sim import Model, Machine, Params
    m = Model(jacobian="A", angular_velocity="exact", legs="lumped", params=Params.paper())
    mach = Machine(m, electrical="dynamic")    # with the motors and ball screws

The names below are imported on first use, so ``import stewart_sim`` (and the derivation,
``python -m stewart_sim.derive``) loads neither numba nor the kernels.
"""
from importlib import import_module
from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("stewart-sim")
except PackageNotFoundError:          # running from a source tree that is not installed
    __version__ = "0+unknown"

_EXPORTS = {
    "Model": "model", "Params": "params", "Machine": "machine", "SimulationResult": "machine",
    "LegLoop": "controllers", "CONTROLLERS": "controllers", "LEG_MODELS": "legs",
    "ELECTRICAL": "actuators", "JACOBIAN_VARIANTS": "generated_code",
    "ANGULAR_VELOCITY_MAPS": "generated_code", "StaleGeneratedCode": "generated_code",
}
__all__ = ["__version__", *_EXPORTS]


def __getattr__(name):
    if name in _EXPORTS:
        value = getattr(import_module(f".{_EXPORTS[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'stewart_sim' has no attribute {name!r}")


def __dir__():
    return sorted(__all__)
