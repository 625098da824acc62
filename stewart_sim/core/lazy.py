"""A package's public names imported on first use, so that importing the package (or one light
module of it) does not import its heavy modules (numba, scipy, the compiled kernels)."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from importlib import import_module
from typing import Any

__all__ = ["lazy_exports"]


def lazy_exports(
    namespace: dict[str, Any], exports: Mapping[str, str]
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """The module ``__getattr__`` and ``__dir__`` of a package whose names are imported lazily.

    Parameters
    ----------
    namespace : dict
        The package's ``globals()``.
    exports : mapping of str to str
        Public name -> the module (relative to the package, without the dot) that defines it.

    Returns
    -------
    (callable, callable)
        ``__getattr__(name)``: the name imported from its module on first use and then kept in
        the package's namespace (an AttributeError naming the package for any other name);
        ``__dir__()``: the public names, sorted.
    """
    package = namespace["__name__"]

    def __getattr__(name: str) -> Any:
        """The public name ``name``, imported on first use (then kept in the package)."""
        if name not in exports:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(import_module(f".{exports[name]}", package), name)
        namespace[name] = value
        return value

    def __dir__() -> list[str]:
        """The public names, sorted."""
        return sorted(exports)

    return __getattr__, __dir__
