"""The generated kernels, checked before any of them can run, and the model vocabulary.

Importing this module verifies generated/ against its manifest (the SHA-256 of every file)
and the manifest against the derive/ sources (their derivation hash): a hand-edited number, a
missing or extra file, or generated code older than derive/ raises ``StaleGeneratedCode``,
which says to run ``make derive``.  Only then are the kernel modules imported, inside
``core.compiled.caching_here`` so that numba never loads machine code of other sources.
A comment-only edit of derive/ does not block (see derive/fingerprint.py).  No sympy here.

A form's kernels are compiled on demand: ``form_kernels(index, needs)`` compiles each kernel
of ``needs`` once per process (numba caches it on disk) as a C callback, and returns the
form's ``dispatch.Kernels``, whose other fields are the generated not-compiled stand-ins (NaN
outputs).  Compiled code takes that record and calls its fields; all forms' records have one
numba type, so the code that calls the kernels is compiled once for every form, and it does
not re-compile the kernels' own code (a call through a function pointer).
"""

from __future__ import annotations

import atexit
import subprocess
import sys
import threading
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any, Literal

import numba
import numba.core.sigutils
from numba.core.ccallback import CFunc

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
    "form_kernels",
    "compile_while",
    "prefetch",
    "loaded",
    "compile_into_cache",
    "KERNEL_FIELDS",
    "TERMS",
    "MACHINE_TERMS",
    "COMPLEX_TERMS",
    "JACOBIAN",
    "JACOBIAN_DOT",
    "CORIOLIS_MATRIX",
    "FIX",
    "Jacobian",
    "AngularVelocity",
]

Jacobian = Literal["A", "B"]
"""The names of the Jacobian variants (the keys of ``JACOBIAN_VARIANTS``)."""
AngularVelocity = Literal["exact", "paper"]
"""The names of the angular-velocity maps (the keys of ``ANGULAR_VELOCITY_MAPS``)."""

FIX = "run `make derive` (or `stewart-sim derive`); never edit generated/ by hand"
"""What to do about stale generated code (the end of every ``StaleGeneratedCode`` message)."""


def verify(
    folder: Path | str, files: dict[str, str], derived_from: str, expected_hash: str
) -> None:
    """Check generated code against its manifest and the manifest against derive/.

    Parameters
    ----------
    folder : str or pathlib.Path
        The folder of the generated modules (its ``*.py`` files other than manifest.py).
    files : dict of str to str
        {file name: SHA-256 of its content} (``manifest.FILES``).
    derived_from : str
        The derivation hash the manifest records (``manifest.DERIVATION_HASH``).
    expected_hash : str
        The derivation hash of the current derive/ sources.

    Raises
    ------
    StaleGeneratedCode
        Unless ``folder`` holds exactly ``files``, each with its hash, and ``derived_from`` is
        ``expected_hash``; the message lists every problem and says to run ``make derive``.
    """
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

with caching_here(f"{generated.__name__}.kinematics"):
    from ..generated import dispatch, kinematics  # noqa: E402  (only after the check)

FORMS: tuple[tuple[str, str], ...] = dispatch.FORMS
"""The model forms (jacobian, angular_velocity) in the order of the generated dispatch."""
KERNEL_FIELDS: tuple[str, ...] = dispatch.Kernels._fields
"""The fields of ``dispatch.Kernels``: each kernel, and the complex variants."""
TERMS = ("platform_terms", "leg_terms")
"""The kernels of the mechanical model's M, V_m Xd, G, J (``mechanics.mechanical_terms``)."""
MACHINE_TERMS = ("platform_terms", "leg_machine_terms")
"""Those and Jdot Xd, for the actuators (``mechanics.machine_terms``)."""
COMPLEX_TERMS = MACHINE_TERMS + ("platform_terms_complex", "leg_machine_terms_complex")
"""Those, real and complex, for the complex-step derivatives (``derivatives.terms_derivative``)."""
JACOBIAN = ("leg_jacobian",)
"""The kernel of the leg lengths and J alone (``mechanics.jacobian_into``)."""
JACOBIAN_DOT = ("leg_jacobian_dot",)
"""The kernel of Jdot (``mechanics.jacobian_dot_into``)."""
CORIOLIS_MATRIX = ("platform_coriolis_matrix", "leg_coriolis_matrix")
"""The kernels of V_m (``mechanics.coriolis_matrix_into``)."""
JACOBIAN_VARIANTS: dict[str, dict] = dispatch.JACOBIAN_VARIANTS
"""The Jacobian variants by name ("A", "B"), each {"doc", "uses_angular_velocity_map"}."""
ANGULAR_VELOCITY_MAPS: dict[str, str] = dispatch.ANGULAR_VELOCITY_MAPS
"""The angular-velocity maps by name ("exact", "paper"), and what each is."""
POSE_COORDINATES: tuple[str, ...] = kinematics.POSE_COORDINATES
"""The names of the pose vector q that the generated kernels read (position, then the sine and
cosine of each Euler angle)."""
PLATFORM_PARAMETERS: tuple[str, ...] = kinematics.PLATFORM_PARAMETERS
"""The names of the platform parameters the generated kernels take (``Params.platform_vector``)."""
LEG_PARAMETERS: tuple[str, ...] = kinematics.LEG_PARAMETERS
"""The names of the leg moments the generated kernels take (``Params.leg_vector``)."""


def form_index(jacobian: Jacobian, angular_velocity: AngularVelocity) -> int:
    """Index of a model form in the generated dispatch (``FORMS``).

    Parameters
    ----------
    jacobian : {"A", "B"}
        The Jacobian variant (``JACOBIAN_VARIANTS``).
    angular_velocity : {"exact", "paper"}
        The angular-velocity map (``ANGULAR_VELOCITY_MAPS``).

    Returns
    -------
    int
        The form's index in ``FORMS`` (and ``dispatch.SOURCES``).

    Raises
    ------
    ArgumentError
        Naming ``jacobian`` or ``angular_velocity``, for an unknown name.
    """
    return FORMS.index(
        (
            choice("jacobian", jacobian, JACOBIAN_VARIANTS),
            choice("angular_velocity", angular_velocity, ANGULAR_VELOCITY_MAPS),
        )
    )


_CALLBACKS: dict[tuple[str | None, str], Any] = {}
"""{(module, field): its C callback}: the kernels this process has compiled (or loaded); module
None for the not-compiled stand-ins."""


def _unloaded(module: str | None, field: str) -> Any:
    """numba's C callback object of ``field`` from the generated ``module`` (None: its
    not-compiled stand-in), with caching on, neither compiled nor loaded yet."""
    name = dispatch.KERNELS[field][0]
    function = (
        getattr(dispatch, f"not_compiled_{name}")
        if module is None
        else getattr(getattr(dispatch, module), name)
    )
    signature = numba.core.sigutils.normalize_signature(
        f"void({', '.join(dispatch.SIGNATURES[field])})"
    )
    callback = CFunc(function, signature, locals={}, options={"error_model": "numpy"})
    with caching_here(f"{generated.__name__}.{module or 'dispatch'}"):
        callback.enable_caching()
    return callback


def _callback(module: str | None, field: str) -> Any:
    """The C callback of ``field`` from the generated ``module`` (None: its not-compiled
    stand-in, which writes NaN), compiled or loaded from the cache once per process."""
    key = (module, field)
    if key not in _CALLBACKS:
        callback = _unloaded(module, field)
        callback.compile()  # numba.cfunc(..., cache=True): loads it if the cache holds it
        _CALLBACKS[key] = callback
    return _CALLBACKS[key]


def _in_cache(module: str, field: str) -> bool:
    """Whether numba's cache on disk holds the callback: its index lists the key (read without
    loading the code, which would wait for numba's compiler lock); True if that cannot be told
    (numba's internals moved), and then ``form_kernels`` compiles here if it must."""
    try:
        callback = _unloaded(module, field)
        cache = callback._cache
        key = cache._index_key(callback._sig, callback._targetdescr.target_context.codegen())
        return key in cache._cache_file._load_index()
    except Exception:
        return True


def compile_into_cache(keys: Iterable[str]) -> None:
    """Compile (or load) the callbacks ``module.field`` of ``keys`` into numba's cache: what
    the helper process of ``compile_while`` runs."""
    for key in keys:
        module, _, field = key.partition(".")
        _callback(module, field)


def _wanted(requests: Iterable[tuple[int, Iterable[str]]]) -> set[tuple[str, str]]:
    """The (module, field) keys of (form index, fields) requests."""
    return {
        (dispatch.SOURCES[FORMS[index]][dispatch.KERNELS[field][0]], field)
        for index, needs in requests
        for field in needs
    }


def prefetch(requests: Iterable[tuple[int, Iterable[str]]]) -> None:
    """Start compiling, in a helper process, the kernels of ``requests`` that this process has
    not loaded and numba's cache does not hold; return at once.

    ``form_kernels`` waits for a kernel being compiled so, then loads it from the cache.  A
    machine prefetches its plant's kernels when it is built, so that they compile on the other
    core while this process compiles the loops.  Nothing is lost if the helper cannot start or
    fails: ``form_kernels`` compiles what the cache still lacks here.

    Parameters
    ----------
    requests : iterable of (int, iterable of str)
        (form index, fields of ``dispatch.Kernels``) pairs.
    """
    with _IN_FLIGHT_LOCK:
        missing = sorted(
            key
            for key in _wanted(requests)
            if key not in _CALLBACKS and key not in _IN_FLIGHT and not _in_cache(*key)
        )
        if not missing:
            return
        try:
            helper = subprocess.Popen(
                [sys.executable, "-c", _HELPER, *(f"{m}.{f}" for m, f in missing)],
                stdin=subprocess.DEVNULL,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
        except OSError:
            return
        _IN_FLIGHT.update(dict.fromkeys(missing, helper))


def _wait_for(keys: Iterable[tuple[str, str]]) -> None:
    """Wait for the helpers compiling any of ``keys`` (``prefetch``)."""
    with _IN_FLIGHT_LOCK:
        helpers = {_IN_FLIGHT[key] for key in keys if key in _IN_FLIGHT}
    for helper in helpers:
        helper.wait()
    with _IN_FLIGHT_LOCK:
        for key in [k for k, h in _IN_FLIGHT.items() if h.poll() is not None]:
            del _IN_FLIGHT[key]


@atexit.register
def _stop_helpers() -> None:
    """At exit, stop the helpers still compiling (numba writes a cache entry whole or not)."""
    with _IN_FLIGHT_LOCK:
        for helper in set(_IN_FLIGHT.values()):
            helper.kill()
            helper.wait()
        _IN_FLIGHT.clear()


def compile_while(
    requests: Iterable[tuple[int, Iterable[str]]], work: Callable[[list[Any]], None]
) -> None:
    """``prefetch(requests)``, then ``work`` here with the forms' stand-in records (the same
    numba type as the compiled ones): a caller compiles itself for that type meanwhile, on the
    other core; then wait for the kernels.

    Parameters
    ----------
    requests : iterable of (int, iterable of str)
        (form index, fields of ``dispatch.Kernels``) pairs.
    work : callable
        Called with the list of the forms' stand-in records (``form_kernels(index, ())``).
    """
    requests = [(index, tuple(needs)) for index, needs in requests]
    prefetch(requests)
    work([form_kernels(index, ()) for index, _ in requests])
    _wait_for(_wanted(requests))


_IN_FLIGHT: dict[tuple[str, str], subprocess.Popen] = {}
"""{(module, field): the helper process compiling it}: threads share helpers."""
_IN_FLIGHT_LOCK = threading.Lock()
_HELPER = (
    "import sys; from stewart_sim.model import kernels; kernels.compile_into_cache(sys.argv[1:])"
)
"""The helper process of ``compile_while``."""


def loaded(index: int, needs: Iterable[str]) -> bool:
    """Whether this process has compiled or loaded every kernel of ``needs`` of a form."""
    return all(key in _CALLBACKS for key in _wanted([(index, needs)]))


def form_kernels(index: int, needs: Iterable[str] = ()) -> Any:
    """A form's kernels as compiled code takes them, with those of ``needs`` compiled.

    Parameters
    ----------
    index : int
        The form's index in ``FORMS`` (``form_index``).
    needs : iterable of str
        Fields of ``dispatch.Kernels`` to compile (``TERMS``, ``MACHINE_TERMS``, ...); any
        kernel compiled before in this process is in the record too.

    Returns
    -------
    dispatch.Kernels
        Each field the form's C callback, or its not-compiled stand-in (NaN outputs).

    Raises
    ------
    ArgumentError
        Naming ``needs``, for a field that ``dispatch.Kernels`` does not have.
    """
    sources = dispatch.SOURCES[FORMS[index]]
    needs = tuple(needs)
    for field in needs:
        choice("needs", field, KERNEL_FIELDS)
    _wait_for(_wanted([(index, needs)]))
    for field in needs:
        _callback(sources[dispatch.KERNELS[field][0]], field)
    return dispatch.Kernels(
        *(
            _CALLBACKS.get((sources[dispatch.KERNELS[field][0]], field)) or _callback(None, field)
            for field in KERNEL_FIELDS
        )
    )
