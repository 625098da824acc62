"""Where numba caches the compiled kernels: a folder per module, keyed by the code it depends on.

numba's own cache notices when a function's file changes, not when a function it calls in
another file does.  So the compiled functions of each module of this package (and of
generated/) cache into ``cache_folder(module)``, a folder named after the hash of that module
and of every module of the package it imports, directly or not (``module_key``): an edited
module means new folders for it and for what imports it, and stale machine code is never
loaded, while the rest of the cache stays valid.  The folders are under
``$STEWART_SIM_CACHE_DIR``, else ``$NUMBA_CACHE_DIR``, else the user's cache folder
(``$XDG_CACHE_HOME`` or ``~/.cache``); when none is writable (a read-only install and home)
they fall back to a private temporary folder, with a warning.  ``make clean-cache`` removes
them.  Whenever numba compiles a function of this package (one not found in the cache: new
code, an emptied cache, or a path not run before), one line on stderr says so, once per
process.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import inspect
import os
import re
import stat
import sys
import tempfile
import warnings
from collections.abc import Callable, Iterator
from functools import cache
from pathlib import Path
from typing import Any

import numba
from numba.core import event, types
from numba.core.registry import CPUDispatcher
from numba.extending import overload

from .. import generated

__all__ = [
    "cache_root",
    "module_key",
    "module_dependencies",
    "cache_folder",
    "caching_here",
    "njit",
    "INTERNAL_OPTIONS",
    "NO_REFERENCE_COUNTING",
    "holds_arrays",
    "chosen_when_compiled",
    "is_none",
    "field_is_none",
    "COMPILE_NOTICE",
]

_PACKAGE = Path(__file__).resolve().parent.parent
_NAME = __name__.split(".")[0]
_GENERATED = Path(generated.__file__).resolve().parent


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


def _module_file(name: str) -> Path | None:
    """The file of a module of this package (or of its generated/), None if there is none."""
    parts = name.split(".")
    if parts[0] != _NAME:
        return None
    root, rest = (_GENERATED, parts[2:]) if parts[1:2] == ["generated"] else (_PACKAGE, parts[1:])
    base = root.joinpath(*rest)
    for path in (base.with_suffix(".py"), base / "__init__.py"):
        if path.is_file():
            return path
    return None


_FROM_IMPORT = re.compile(
    r"^[ \t]*from[ \t]+(\.*)([\w.]*)[ \t]+import[ \t]+(\([^)]*\)|[^\n]*)", re.M
)
_IMPORT = re.compile(r"^[ \t]*import[ \t]+([\w., \t]+)", re.M)


@cache
def _imported(name: str) -> frozenset[str]:
    """The modules of this package that module ``name`` imports, anywhere in it (its import
    statements, read from the source: a line in a docstring that reads as one counts too,
    which can only add a dependency)."""
    path = _module_file(name)
    if path is None:
        return frozenset()
    text = path.read_text(encoding="utf-8")
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()
    for line in _IMPORT.findall(text):
        found.update(part.split()[0] for part in line.split(",") if part.strip())
    for dots, module, names in _FROM_IMPORT.findall(text):
        if dots:  # relative: one dot is this package, two its parent, ...
            parts = package.split(".")[: len(package.split(".")) - len(dots) + 1]
            origin = ".".join(parts + ([module] if module else []))
        else:
            origin = module
        imported = [
            part.split("#")[0].split()[0]
            for part in names.strip("()").replace("\n", ",").split(",")
            if part.split("#")[0].strip()
        ]
        submodules = {f"{origin}.{n}" for n in imported if _module_file(f"{origin}.{n}")}
        found.update(submodules)
        if len(submodules) < len(imported):  # a name of the package (its __init__)
            found.add(origin)
    return frozenset(n for n in found if _module_file(n) is not None)


@cache
def module_dependencies(name: str) -> tuple[str, ...]:
    """Module ``name`` and every module of this package it imports, directly or not, sorted.

    Parameters
    ----------
    name : str
        A module of this package (``stewart_sim.model.mechanics``).

    Returns
    -------
    tuple of str
    """
    seen, todo = set(), [name]
    while todo:
        current = todo.pop()
        if current in seen or _module_file(current) is None:
            continue
        seen.add(current)
        todo.extend(_imported(current) - seen)
    return tuple(sorted(seen))


@cache
def module_key(name: str) -> str:
    """Hash of a module and of every module of this package it depends on.

    Parameters
    ----------
    name : str
        A module of this package.

    Returns
    -------
    str
        The first 16 hexadecimal digits of the SHA-256 of the name and bytes of each module of
        ``module_dependencies(name)``.
    """
    digest = hashlib.sha256()
    for dependency in module_dependencies(name):
        path = _module_file(dependency)
        assert path is not None
        digest.update(dependency.encode() + b"\0" + path.read_bytes())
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
    "about half a minute on 2 cores for a path run for the first time; later runs load them)"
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
                COMPILE_NOTICE.format(function=name, folder=cache_root()),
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
def cache_folder(module: str) -> Path:
    """The cache folder of a module's compiled code; a private temporary one (with a warning)
    if none is writable.

    Parameters
    ----------
    module : str
        A module of this package (its compiled functions' ``__module__``).

    Returns
    -------
    pathlib.Path
        ``cache_root() / module_key(module)``, created; else that key's folder in the user's
        private temporary cache folder; else a new folder made by ``tempfile.mkdtemp``.

    Warns
    -----
    UserWarning
        When ``cache_root()`` is not writable and a temporary folder is used (once).
    """
    key = module_key(module)
    folder = cache_root() / key
    if _writable(folder):
        return folder
    fallback = _private_temporary_folder() / key
    if not _writable(fallback):
        fallback = Path(tempfile.mkdtemp(prefix="stewart-sim-cache-"))
    _warn_not_writable(folder.parent, fallback.parent)
    return fallback


@cache
def _warn_not_writable(folder: Path, fallback: Path) -> None:
    warnings.warn(
        f"numba cache: {folder} is not writable; compiling into {fallback} "
        "(set STEWART_SIM_CACHE_DIR to a writable folder to keep the cache)",
        stacklevel=4,
    )


@contextlib.contextmanager
def caching_here(module: str) -> Iterator[None]:
    """A context in which numba functions decorated cache into ``cache_folder(module)``.

    Sets ``numba.config.CACHE_DIR`` for the block and restores it after.

    Parameters
    ----------
    module : str
        The module whose compiled functions are decorated (or compiled) in the block.

    Yields
    ------
    None
    """
    previous = numba.config.CACHE_DIR
    numba.config.CACHE_DIR = str(cache_folder(module))
    try:
        yield
    finally:
        numba.config.CACHE_DIR = previous


INTERNAL_OPTIONS = {"error_model": "numpy", "no_cfunc_wrapper": True, "no_cpython_wrapper": True}
"""numba's options of a function called from compiled code only (also those of an ``overload``'s
implementation): numpy's error model (a division by zero is inf or nan, as in numpy), no C or
Python wrapper (``njit``)."""


class _CompiledOnly(CPUDispatcher):
    """A dispatcher compiled without numba's Python wrapper (``njit``'s default): calling it from
    Python raises, instead of jumping into code that has no entry for Python's arguments."""

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        function = self.py_func
        raise TypeError(
            f"{function.__module__}.{function.__qualname__} is compiled to be called from "
            "compiled code only; decorate it with njit(entry=True) to call it from Python"
        )


NO_REFERENCE_COUNTING = {"_nrt": False}
"""numba's options of a function that allocates nothing (``njit(allocates=False)``): compiled
without numba's reference counting of arrays (its runtime, NRT)."""


def holds_arrays(numba_type: Any) -> bool:
    """Whether values of a numba type hold arrays (or other reference-counted memory): an
    array, or a tuple, record or optional that holds one.

    Parameters
    ----------
    numba_type : numba.types.Type
        The type.

    Returns
    -------
    bool
    """
    if isinstance(numba_type, types.BaseTuple):  # type: ignore[attr-defined]
        return any(holds_arrays(member) for member in numba_type.types)
    if isinstance(numba_type, types.Optional):  # type: ignore[attr-defined]
        return holds_arrays(numba_type.type)
    return bool(getattr(numba_type, "reflected", False)) or isinstance(
        numba_type,
        (types.Buffer, types.MemInfoPointer, types.ListType, types.DictType),  # type: ignore[attr-defined]
    )


class _Borrowing(_CompiledOnly):
    """A dispatcher of ``njit(allocates=False)``: it refuses to compile (or load) a version that
    returns arrays, which its caller would count as references it does not hold."""

    def add_overload(self, cres: Any) -> None:
        returned = cres.signature.return_type
        if holds_arrays(returned):
            function = self.py_func
            raise TypeError(
                f"{function.__module__}.{function.__qualname__} is compiled with "
                f"njit(allocates=False) but returns {returned}, which holds arrays; such a "
                "function may only write into the arrays it is given"
            )
        super().add_overload(cres)


def njit(
    *, entry: bool = False, allocates: bool = True, **options: Any
) -> Callable[[Callable[..., Any]], Any]:
    """``numba.njit(cache=True, error_model="numpy", **options)``, caching into ``cache_folder``.

    numba gives each compiled function a C-callable wrapper and, unless told not to, a wrapper
    that unboxes Python's arguments; for functions that take the compiled records, each costs a
    good part of the function's own compile time, in every first run.  Here no function gets
    the C wrapper (no caller takes this package's functions as C callbacks), and only entry
    points (``entry=True``: the functions Python calls) get the Python wrapper; the others can
    be called from compiled code only (from Python they raise TypeError).

    numba counts the references to every array it takes out of a record or passes on: an atomic
    increment and decrement each time, which took most of a machine step (24 us of which 9 us
    were left without them).  The
    functions of the steps allocate nothing: they read and write the arrays their caller holds.
    ``allocates=False`` compiles such a function without the counting (numba's
    ``_nrt=False``): numba then refuses to compile an allocation in it, and this dispatcher
    refuses a version that returns arrays.  What it calls is compiled with its own options.

    Parameters
    ----------
    entry : bool
        The function is called from Python.
    allocates : bool
        False: the function allocates no array, returns none and keeps none beyond the call
        (not for an entry).
    **options
        numba.njit's options; they override ``cache`` and ``error_model`` (e.g.
        ``cache=False`` for a function that takes another function, ``nogil=True``).

    Returns
    -------
    Callable
        The decorator: it decorates its function inside ``caching_here(its module)`` and
        returns numba's dispatcher.

    Raises
    ------
    ValueError
        For ``allocates=False`` with ``entry=True`` (Python's arguments are counted references).
    """
    if entry and not allocates:
        raise ValueError("an entry (njit(entry=True)) is compiled with reference counting")
    options = {
        "cache": True,
        **INTERNAL_OPTIONS,
        **({} if allocates else NO_REFERENCE_COUNTING),
        "no_cpython_wrapper": not entry,
        **options,
    }

    def decorate(function: Callable[..., Any]) -> Any:
        with caching_here(function.__module__):
            dispatcher = numba.njit(**options)(function)
        if not allocates:
            dispatcher.__class__ = _Borrowing
        elif options["no_cpython_wrapper"]:
            dispatcher.__class__ = _CompiledOnly
        return dispatcher

    return decorate


def chosen_when_compiled(
    choose: Callable[..., Any], allocates: bool = True
) -> Callable[[Callable[..., Any]], Any]:
    """A function for compiled code whose code is chosen by its arguments' numba types, when its
    caller compiles: ``choose`` takes those types (one per argument, as the decorated function
    names them) and returns the compiled function (a dispatcher of ``njit``) whose code the
    call runs.  Options encoded in types (a record's field None or not) thus compile only the
    code of the option a run takes; each choice's code is compiled into its callers, not as a
    unit of its own.

    Parameters
    ----------
    choose : callable
        numba types -> the chosen compiled function, whose arguments are those of the decorated
        function.
    allocates : bool, optional
        False: every choice is an ``njit(allocates=False)`` function, and its code is compiled
        into the caller so, without reference counting.

    Returns
    -------
    Callable
        The decorator.  The decorated function documents the call (its body is not run); called
        from Python, it raises TypeError.

    Raises
    ------
    TypeError
        For a ``choose`` that is not callable; when a caller compiles, for a choice that is not
        a compiled function, or not one of ``njit(allocates=False)`` where ``allocates`` is
        False (naming the decorated function).
    """
    if not callable(choose):
        raise TypeError(f"choose must be a function of numba types, got {choose!r:.80}")

    def decorate(function: Callable[..., Any]) -> Any:
        @functools.wraps(function)
        def for_compiled_code(*args: Any, **kwargs: Any) -> Any:
            raise TypeError(
                f"{function.__module__}.{function.__qualname__} is for compiled code only"
            )

        def implementation(*argument_types: Any) -> Any:
            chosen = choose(*argument_types)
            if not isinstance(chosen, CPUDispatcher):
                raise TypeError(
                    f"{function.__qualname__}: the choice must be a compiled function, "
                    f"got {chosen!r:.80}"
                )
            if not allocates and not isinstance(chosen, _Borrowing):
                raise TypeError(
                    f"{function.__qualname__}: the choice must be compiled with "
                    f"njit(allocates=False), got {chosen.py_func.__qualname__}"
                )
            return chosen.py_func

        implementation.__signature__ = inspect.signature(function)  # type: ignore[attr-defined]
        jit_options = {**INTERNAL_OPTIONS, **({} if allocates else NO_REFERENCE_COUNTING)}
        overload(for_compiled_code, jit_options=jit_options)(implementation)
        return for_compiled_code

    return decorate


def is_none(numba_type: Any) -> bool:
    """Whether a numba type is that of None: for ``chosen_when_compiled``'s choices."""
    return isinstance(numba_type, types.NoneType)  # type: ignore[attr-defined]


def field_is_none(record: Any, field: str) -> bool:
    """Whether the numba type of a NamedTuple ``record`` has None as its ``field``: for
    ``chosen_when_compiled``'s choices."""
    return is_none(record.types[record.fields.index(field)])
