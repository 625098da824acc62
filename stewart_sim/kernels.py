"""Access to the generated kernels, refused when they are stale (no sympy here)."""
import importlib

from derive.fingerprint import derivation_hash
from generated import dispatch, kinematics

FORMS = dispatch.FORMS
JACOBIANS = tuple(sorted({j for j, _ in FORMS}))
ANGULAR_VELOCITY_MAPS = tuple(sorted({w for _, w in FORMS}))


class StaleGeneratedCode(RuntimeError):
    """The generated kernels were not derived from the current derive/ sources."""


def generated_modules():
    return [kinematics] + [importlib.import_module(f"generated.{m}") for m in dispatch.MODULES]


def verify(modules, expected):
    """Raise StaleGeneratedCode unless every module carries the expected derivation hash."""
    stale = [m.__name__ for m in modules if getattr(m, "DERIVATION_HASH", None) != expected]
    if stale:
        raise StaleGeneratedCode(
            f"generated code is stale ({', '.join(stale)} not derived from the current derive/ "
            f"sources, hash {expected}): run `make derive`")


def form_index(jacobian, angular_velocity):
    """Index of a model form in the generated dispatch, or ValueError listing the options."""
    if jacobian not in JACOBIANS:
        raise ValueError(f"unknown jacobian {jacobian!r}; allowed: {', '.join(JACOBIANS)}")
    if angular_velocity not in ANGULAR_VELOCITY_MAPS:
        raise ValueError(f"unknown angular_velocity {angular_velocity!r}; "
                         f"allowed: {', '.join(ANGULAR_VELOCITY_MAPS)}")
    return FORMS.index((jacobian, angular_velocity))


_verified = False


def ensure_current():
    """Check the generated modules' hashes once per process."""
    global _verified
    if not _verified:
        verify(generated_modules(), derivation_hash())
        _verified = True
