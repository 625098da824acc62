"""Stewart platform dynamics: compiled kernels from the symbolic derivation (derive/).

    from stewart_sim import Model, Params
    m = Model(jacobian="A", angular_velocity="exact", legs="lumped", params=Params.paper())
"""
from .kernels import StaleGeneratedCode
from .model import Model
from .params import LEG_MODELS, Params

__all__ = ["Model", "Params", "LEG_MODELS", "StaleGeneratedCode"]
