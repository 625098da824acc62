"""Fingerprints of the derivation and of the generated files (standard library only).

The runtime imports this module without sympy to refuse stale or edited generated code:

- ``derivation_hash()``: the derive/ sources and the pinned sympy version.  It hashes the
  sources without their comments, trailing spaces and blank lines, so a comment-only edit of
  derive/ does not make generated/ stale (it cannot change what is derived); any other edit,
  docstrings included (they flow into the generated docstrings), does.  Comments are found by
  Python's tokenizer and cut out of the text, which keeps the hash the same on every Python
  version (the token streams themselves differ: 3.12 splits f-strings into several tokens).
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


def source_without_comments(text: str) -> bytes:
    """``text`` without its comments, trailing spaces and blank lines."""
    lines = text.splitlines()
    for token in tokenize.generate_tokens(io.StringIO(text).readline):
        if token.type == tokenize.COMMENT:
            row, col = token.start
            lines[row - 1] = lines[row - 1][:col]
    return "\n".join(line.rstrip() for line in lines if line.strip()).encode()


def derivation_hash() -> str:
    """SHA-256 (first 16 hex digits) of the derive/ sources without comments, and the sympy
    version."""
    digest = hashlib.sha256(SYMPY_VERSION.encode())
    for path in sorted(_HERE.glob("*.py")):
        digest.update(path.name.encode())
        digest.update(source_without_comments(path.read_text(encoding="utf-8")))
    return digest.hexdigest()[:16]


def content_hash(data: bytes) -> str:
    """SHA-256 of a generated file's bytes (line endings normalised to LF)."""
    return hashlib.sha256(data.replace(b"\r\n", b"\n")).hexdigest()
