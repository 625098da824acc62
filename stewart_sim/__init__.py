"""Stewart platform dynamics: compiled kernels from the symbolic derivation (derive/).

    from stewart_sim import Model, Params
    m = Model(jacobian="A", angular_velocity="exact", legs="lumped", params=Params.paper())
    mach = Machine(m, electrical="dynamic")    # with the motors and ball screws
"""
from .kernels import StaleGeneratedCode
from .machine import LegLoop, Machine
from .model import Model
from .params import LEG_MODELS, Params

__all__ = ["Model", "Params", "Machine", "LegLoop", "LEG_MODELS", "StaleGeneratedCode"]
