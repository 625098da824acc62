"""Where numba caches the compiled kernels: a folder keyed by the code it was compiled from.

numba's own cache notices when a function's file changes, not when a function it calls in
another file does.  So every compiled function of this package (and of generated/) caches into
``cache_folder()``, a folder named after the hash of the generated manifest and of the
runtime's compiled modules: new generated code or an edited compiled module means a new folder,
and stale machine code is never loaded.  The folder is under ``$STEWART_SIM_CACHE_DIR``, else
``$NUMBA_CACHE_DIR``, else the user's cache folder (``$XDG_CACHE_HOME`` or ``~/.cache``); when
none is writable (a read-only install and home) it falls back to a private temporary folder,
with a warning.  ``make clean-cache`` removes it.  Whenever numba compiles a function of this
package (one not found in the cache: new code, an emptied cache, or a path not run before), one
line on stderr says so, once per process.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import stat
import sys
import tempfile
import warnings
from collections.abc import Callable, Iterator
from functools import cache
from pathlib import Path
from typing import Any

import numba
from numba.core import event

from .. import generated

__all__ = ["cache_root", "code_key", "cache_folder", "caching_here", "njit", "COMPILE_NOTICE"]

_PACKAGE = Path(__file__).resolve().parent.parent


def cache_root() -> Path:
    """The folder that holds the keyed cache folders.

    Returns
    -------
    pathlib.Path
        ``stewart-sim`` under ``$STEWART_SIM_CACHE_DIR``, else ``$NUMBA_CACHE_DIR``, else
        ``$XDG_CACHE_HOME`` or ``~/.cache`` (not created here).
    """
    for variable in ("STEWART_SIM_CACHE_DIR", "NUMBA_CACHE_DIR"):
        if os.environ.get(variable):
            return Path(os.environ[variable]) / "stewart-sim"
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "stewart-sim"


def compiled_sources() -> list[Path]:
    """The runtime's modules that hold compiled code (``@njit(``), and this one, sorted."""
    found = []
    for path in sorted(_PACKAGE.rglob("*.py")):
        if path.parts[-2] in ("derive", "generated") and path.parent.parent == _PACKAGE:
            continue
        text = path.read_bytes()
        if b"@njit(" in text or path == Path(__file__).resolve():
            found.append(path)
    return found


def code_key() -> str:
    """Hash of the generated manifest and of every runtime module that holds compiled code.

    Returns
    -------
    str
        The first 16 hexadecimal digits of the SHA-256 of generated/manifest.py and of each
        module of ``compiled_sources()`` (its path in the package and its bytes).
    """
    digest = hashlib.sha256((Path(generated.__file__).parent / "manifest.py").read_bytes())
    for path in compiled_sources():
        digest.update(path.relative_to(_PACKAGE).as_posix().encode() + path.read_bytes())
    return digest.hexdigest()[:16]


def _writable(folder: Path) -> bool:
    """Whether ``folder`` can be created (if missing) and a file written in it."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder):
            pass
        return True
    except OSError:
        return False


COMPILE_NOTICE = (
    "stewart-sim: compiling the kernels of {function} and what it calls into {folder} (up to "
    "about a minute on 2 cores for a path run for the first time; later runs load them)"
)
"""What a process prints on stderr when numba first compiles one of this package's functions
(once per process)."""


class _CompileNotice(event.Listener):
    """Prints ``COMPILE_NOTICE`` when numba starts compiling a function of this package: numba
    signals "numba:compile" only for what its cache did not hold."""

    def __init__(self) -> None:
        self.noticed = False

    def on_start(self, ev: event.Event) -> None:
        """At the start of a compile: the notice, the first time it is of this package's."""
        if self.noticed:
            return
        dispatcher = ev.data.get("dispatcher") if isinstance(ev.data, dict) else None
        function = getattr(dispatcher, "py_func", None)
        module = getattr(function, "__module__", None) or ""
        if module.split(".")[0] == __name__.split(".")[0]:
            self.noticed = True
            name = f"{module}.{getattr(function, '__qualname__', '?')}"
            print(
                COMPILE_NOTICE.format(function=name, folder=cache_folder()),
                file=sys.stderr,
                flush=True,
            )

    def on_end(self, ev: event.Event) -> None:
        """Nothing at the end of a compile."""


event.register("numba:compile", _CompileNotice())


def _private_temporary_folder() -> Path:
    """This user's own cache folder in the system's temporary folder: created with mode 0700, and
    used only if it is a real folder (not a link) owned by this user that nobody else can write
    (numba's cache index is a pickle: a folder another user can write could run their code);
    else a new one made by ``tempfile.mkdtemp`` (0700, unpredictable)."""
    uid = os.getuid() if hasattr(os, "getuid") else None
    folder = Path(tempfile.gettempdir()) / f"stewart-sim-cache-{uid if uid is not None else 'user'}"
    try:
        folder.mkdir(mode=0o700, exist_ok=True)
        info = os.lstat(folder)
        private = (
            stat.S_ISDIR(info.st_mode)
            and not stat.S_ISLNK(info.st_mode)
            and (uid is None or info.st_uid == uid)
            and not info.st_mode & (stat.S_IWGRP | stat.S_IWOTH)
        )
    except OSError:
        private = False
    return folder if private else Path(tempfile.mkdtemp(prefix="stewart-sim-cache-"))


@cache
def cache_folder() -> Path:
    """The cache folder of this code; a private temporary one (with a warning) if none is writable.

    Computed once per process.

    Returns
    -------
    pathlib.Path
        ``cache_root() / code_key()``, created; else this key's folder in the user's private
        temporary cache folder; else a new folder made by ``tempfile.mkdtemp``.

    Warns
    -----
    UserWarning
        When ``cache_root() / code_key()`` is not writable and a temporary folder is used.
    """
    folder = cache_root() / code_key()
    if _writable(folder):
        return folder
    fallback = _private_temporary_folder() / code_key()
    if not _writable(fallback):
        fallback = Path(tempfile.mkdtemp(prefix="stewart-sim-cache-"))
    warnings.warn(
        f"numba cache: {folder} is not writable; compiling into {fallback} "
        "(set STEWART_SIM_CACHE_DIR to a writable folder to keep the cache)",
        stacklevel=2,
    )
    return fallback


@contextlib.contextmanager
def caching_here() -> Iterator[None]:
    """A context in which numba functions decorated cache into ``cache_folder()``.

    Sets ``numba.config.CACHE_DIR`` for the block and restores it after.

    Yields
    ------
    None
    """
    previous = numba.config.CACHE_DIR
    numba.config.CACHE_DIR = str(cache_folder())
    try:
        yield
    finally:
        numba.config.CACHE_DIR = previous


def njit(**options: Any) -> Callable[[Callable[..., Any]], Any]:
    """``numba.njit(cache=True, error_model="numpy", **options)``, caching into ``cache_folder()``.

    Parameters
    ----------
    **options
        numba.njit's options; they override ``cache`` and ``error_model`` (e.g.
        ``cache=False`` for a function that takes another function, ``nogil=True``).

    Returns
    -------
    Callable
        The decorator: it compiles its function inside ``caching_here()`` and returns numba's
        dispatcher.
    """
    options = {"cache": True, "error_model": "numpy", **options}

    def decorate(function: Callable[..., Any]) -> Any:
        with caching_here():
            return numba.njit(**options)(function)

    return decorate
