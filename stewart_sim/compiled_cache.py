"""Where numba caches the compiled kernels: a folder keyed by the code it was compiled from.

numba's own cache notices when a function's file changes, not when a function it calls in
another file does.  So every compiled function of this package (and of generated/) caches into
``cache_folder()``, a folder named after the hash of the generated manifest and of the
runtime's compiled modules: new generated code or an edited compiled module means a new folder,
and stale machine code is never loaded.  The folder is under ``$STEWART_SIM_CACHE_DIR``, else
``$NUMBA_CACHE_DIR``, else the user's cache folder (``$XDG_CACHE_HOME`` or ``~/.cache``); when
none is writable (a read-only install and home) it falls back to a temporary folder, with a
warning.  ``make clean-cache`` removes it.
"""
import contextlib
import hashlib
import os
import tempfile
import warnings
from functools import lru_cache
from pathlib import Path

import numba

_HERE = Path(__file__).resolve().parent


def cache_root() -> Path:
    """The folder that holds the keyed cache folders."""
    for variable in ("STEWART_SIM_CACHE_DIR", "NUMBA_CACHE_DIR"):
        if os.environ.get(variable):
            return Path(os.environ[variable]) / "stewart-sim"
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "stewart-sim"


def code_key() -> str:
    """Hash of the generated manifest and of every runtime module that holds compiled code."""
    from . import generated
    digest = hashlib.sha256((Path(generated.__file__).parent / "manifest.py").read_bytes())
    for path in sorted(_HERE.glob("*.py")):
        text = path.read_bytes()
        if b"@njit(" in text or path.name == "compiled_cache.py":
            digest.update(path.name.encode() + text)
    return digest.hexdigest()[:16]


def _writable(folder):
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder):
            pass
        return True
    except OSError:
        return False


@lru_cache(maxsize=None)
def cache_folder() -> Path:
    """The cache folder of this code; a temporary one (with a warning) if none is writable."""
    folder = cache_root() / code_key()
    if _writable(folder):
        return folder
    fallback = Path(tempfile.gettempdir()) / f"stewart-sim-cache-{os.getuid() if hasattr(os, 'getuid') else 0}" \
        / code_key()
    if not _writable(fallback):
        fallback = Path(tempfile.mkdtemp(prefix="stewart-sim-cache-"))
    warnings.warn(f"numba cache: {folder} is not writable; compiling into {fallback} "
                  "(set STEWART_SIM_CACHE_DIR to a writable folder to keep the cache)", stacklevel=2)
    return fallback


@contextlib.contextmanager
def caching_here():
    """numba functions decorated inside this block cache into ``cache_folder()``."""
    previous = numba.config.CACHE_DIR
    numba.config.CACHE_DIR = str(cache_folder())
    try:
        yield
    finally:
        numba.config.CACHE_DIR = previous


def njit(**options):
    """``numba.njit(cache=True, error_model="numpy", **options)``, caching into ``cache_folder()``."""
    options = {"cache": True, "error_model": "numpy", **options}

    def decorate(function):
        with caching_here():
            return numba.njit(**options)(function)
    return decorate
