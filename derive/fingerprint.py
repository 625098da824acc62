"""Hash of the derivation's inputs, shared by the emitter and the runtime (stdlib only).

The inputs are the source files of this package and the pinned sympy version: if any of
them changes, the generated code is stale and must be re-derived with ``make derive``.
"""
import hashlib
from pathlib import Path

SYMPY_VERSION = "1.14.0"
"""The sympy release the derivation is pinned to; its CSE output changes between versions."""

_HERE = Path(__file__).resolve().parent


def derivation_hash() -> str:
    """SHA-256 (first 16 hex digits) of the derive/ sources and the sympy version."""
    digest = hashlib.sha256(SYMPY_VERSION.encode())
    for path in sorted(_HERE.glob("*.py")):
        digest.update(path.name.encode())
        digest.update(path.read_bytes().replace(b"\r\n", b"\n"))
    return digest.hexdigest()[:16]
