"""The generated kernels, checked before any of them can run, and the model vocabulary.

Importing this module verifies generated/ against its manifest (the SHA-256 of every file)
and the manifest against the derive/ sources (their derivation hash): a hand-edited number, a
missing or extra file, or generated code older than derive/ raises ``StaleGeneratedCode``,
which says to run ``make derive``.  Only then are the kernel modules imported, inside
``core.compiled.caching_here()`` so that numba never loads machine code of other sources.
A comment-only edit of derive/ does not block (see derive/fingerprint.py).  No sympy here.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from .. import generated
from ..core.checks import choice
from ..core.compiled import caching_here
from ..core.errors import StaleGeneratedCode
from ..derive.fingerprint import content_hash, derivation_hash
from ..generated import manifest

__all__ = [
    "verify",
    "dispatch",
    "kinematics",
    "FORMS",
    "JACOBIAN_VARIANTS",
    "ANGULAR_VELOCITY_MAPS",
    "POSE_COORDINATES",
    "PLATFORM_PARAMETERS",
    "LEG_PARAMETERS",
    "form_index",
    "form_token",
    "FORM_TOKENS",
    "FIX",
]

FIX = "run `make derive` (or `stewart-sim derive`); never edit generated/ by hand"


def verify(
    folder: Path | str, files: dict[str, str], derived_from: str, expected_hash: str
) -> None:
    """Raise StaleGeneratedCode unless ``folder`` holds exactly ``files`` ({name: SHA-256})
    and ``derived_from`` (the manifest's derivation hash) is ``expected_hash``."""
    present = {p.name for p in Path(folder).glob("*.py")} - {"manifest.py"}
    edited = sorted(
        n
        for n in files
        if n in present and content_hash((Path(folder) / n).read_bytes()) != files[n]
    )
    problems = [
        f"{', '.join(edited)} edited since it was derived" if edited else "",
        f"{', '.join(sorted(set(files) - present))} missing" if set(files) - present else "",
        f"{', '.join(sorted(present - set(files)))} not derived" if present - set(files) else "",
        f"derived from other derive/ sources (hash {derived_from}, now {expected_hash})"
        if derived_from != expected_hash
        else "",
    ]
    problems = [p for p in problems if p]
    if problems:
        raise StaleGeneratedCode(
            f"generated code in {folder} is not what derive/ produces: {'; '.join(problems)}: {FIX}"
        )


verify(Path(generated.__file__).parent, manifest.FILES, manifest.DERIVATION_HASH, derivation_hash())

with caching_here():
    from ..generated import dispatch, kinematics  # noqa: E402  (only after the check)

FORMS: tuple[tuple[str, str], ...] = dispatch.FORMS
FORM_TOKENS = dispatch.FORM_TOKENS
"""The token of each form (an empty NamedTuple of the form's own class): what compiled code takes,
so that it is compiled, and cached, once per form with that form's kernels only."""
JACOBIAN_VARIANTS: dict[str, dict] = dispatch.JACOBIAN_VARIANTS
ANGULAR_VELOCITY_MAPS: dict[str, str] = dispatch.ANGULAR_VELOCITY_MAPS
POSE_COORDINATES: tuple[str, ...] = kinematics.POSE_COORDINATES
PLATFORM_PARAMETERS: tuple[str, ...] = kinematics.PLATFORM_PARAMETERS
LEG_PARAMETERS: tuple[str, ...] = kinematics.LEG_PARAMETERS


def form_index(jacobian: str, angular_velocity: str) -> int:
    """Index of a model form in the generated dispatch (compiled code only sees this)."""
    return FORMS.index(
        (
            choice("jacobian", jacobian, JACOBIAN_VARIANTS),
            choice("angular_velocity", angular_velocity, ANGULAR_VELOCITY_MAPS),
        )
    )


def form_token(jacobian: str, angular_velocity: str) -> Any:
    """The token of a model form (``FORM_TOKENS``), as ``CompiledModel.form`` holds it."""
    return FORM_TOKENS[form_index(jacobian, angular_velocity)]
