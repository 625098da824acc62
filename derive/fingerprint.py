"""Fingerprints of the derivation and of the generated files (standard library only).

The runtime imports this module without sympy to refuse stale or edited generated code:

- ``derivation_hash()``: the derive/ sources and the pinned sympy version.  It hashes the
  sources' Python tokens, leaving out comments and blank lines, so a comment-only edit of
  derive/ does not make generated/ stale (it cannot change what is derived); any other edit,
  docstrings included (they flow into the generated docstrings), does.
- ``content_hash(data)``: the SHA-256 of one generated file's bytes, listed for every file in
  the generated manifest, so a hand edit of generated/ is caught before any kernel runs.
"""
import hashlib
import io
import tokenize
from pathlib import Path

SYMPY_VERSION = "1.14.0"
"""The sympy release the derivation is pinned to; its CSE output changes between versions."""

_HERE = Path(__file__).resolve().parent
_IGNORED_TOKENS = {tokenize.COMMENT, tokenize.NL, tokenize.ENCODING}


def source_tokens(text: str) -> bytes:
    """The Python tokens of ``text`` without comments and blank lines, one per line."""
    tokens = tokenize.generate_tokens(io.StringIO(text).readline)
    return "\n".join(f"{t.type} {t.string}" for t in tokens if t.type not in _IGNORED_TOKENS).encode()


def derivation_hash() -> str:
    """SHA-256 (first 16 hex digits) of the derive/ sources' tokens and the sympy version."""
    digest = hashlib.sha256(SYMPY_VERSION.encode())
    for path in sorted(_HERE.glob("*.py")):
        digest.update(path.name.encode())
        digest.update(source_tokens(path.read_text(encoding="utf-8")))
    return digest.hexdigest()[:16]


def content_hash(data: bytes) -> str:
    """SHA-256 of a generated file's bytes (line endings normalised to LF)."""
    return hashlib.sha256(data.replace(b"\r\n", b"\n")).hexdigest()
