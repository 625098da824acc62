"""The generated kernels, checked before any of them can run, and the model vocabulary.

Importing this module verifies generated/ against its manifest (the SHA-256 of every file)
and the manifest against the derive/ sources (their derivation hash): a hand-edited number, a
missing or extra file, or generated code older than derive/ raises ``StaleGeneratedCode``,
which says to run ``make derive``.  Only then are the kernel modules imported, inside
``compiled_cache.caching_here()`` so that numba never loads machine code of other sources.
A comment-only edit of derive/ does not block (see derive/fingerprint.py).  No sympy here.
"""
from pathlib import Path

from . import generated
from .compiled_cache import caching_here
from .derive.fingerprint import content_hash, derivation_hash
from .generated import manifest


class StaleGeneratedCode(RuntimeError):
    """The generated kernels differ from what the current derive/ sources produce."""


FIX = "run `make derive` (or `stewart-sim derive`); never edit generated/ by hand"


def verify(folder, files, derived_from, expected_hash):
    """Raise StaleGeneratedCode unless ``folder`` holds exactly ``files`` ({name: SHA-256})
    and ``derived_from`` (the manifest's derivation hash) is ``expected_hash``."""
    present = {p.name for p in Path(folder).glob("*.py")} - {"manifest.py"}
    edited = sorted(n for n in files if n in present
                    and content_hash((Path(folder) / n).read_bytes()) != files[n])
    problems = [f"{', '.join(edited)} edited since it was derived" if edited else "",
                f"{', '.join(sorted(set(files) - present))} missing" if set(files) - present else "",
                f"{', '.join(sorted(present - set(files)))} not derived" if present - set(files) else "",
                f"derived from other derive/ sources (hash {derived_from}, now {expected_hash})"
                if derived_from != expected_hash else ""]
    problems = [p for p in problems if p]
    if problems:
        raise StaleGeneratedCode(f"generated code in {folder} is not what derive/ produces: "
                                 f"{'; '.join(problems)}: {FIX}")


verify(Path(generated.__file__).parent, manifest.FILES, manifest.DERIVATION_HASH, derivation_hash())

with caching_here():
    from .generated import dispatch, kinematics  # noqa: E402  (only after the check)

FORMS = dispatch.FORMS
JACOBIAN_VARIANTS = dispatch.JACOBIAN_VARIANTS
ANGULAR_VELOCITY_MAPS = dispatch.ANGULAR_VELOCITY_MAPS
POSE_COORDINATES = kinematics.POSE_COORDINATES
PLATFORM_PARAMETERS = kinematics.PLATFORM_PARAMETERS
LEG_PARAMETERS = kinematics.LEG_PARAMETERS


def choice(name, value, allowed):
    """``value`` if it is one of ``allowed`` (a registry or sequence of names), else a
    ValueError that names the argument and lists the names."""
    if not isinstance(value, str) or value not in allowed:
        raise ValueError(f"unknown {name} {value!r}; allowed: {', '.join(allowed)}")
    return value


def form_index(jacobian, angular_velocity):
    """Index of a model form in the generated dispatch (compiled code only sees this)."""
    return FORMS.index((choice("jacobian", jacobian, JACOBIAN_VARIANTS),
                        choice("angular_velocity", angular_velocity, ANGULAR_VELOCITY_MAPS)))
