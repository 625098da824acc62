"""A machine's ``Params`` as the [params] table of a run file (TOML), from Python.

``params_toml(params)`` writes every field, in SI units with its unit in a comment, so that a
run file holding it (``stewart-sim simulate``, ``app.config.load_config``) reads back the same
``Params`` to the bit: each number is written as the shortest decimal that reads back as the
same float (Python's ``repr``).  ``write_params_toml`` writes it into a file, atomically;
``read_params_toml`` reads such a file's [params] table back, every field required.
(TOML lives here, above the model: ``Params`` itself never imports files.)
"""

from __future__ import annotations

import dataclasses
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from ..core.checks import file_path
from ..core.errors import ArgumentError, ConfigError
from ..model.params import Params
from .files import atomic_open
from .readers import read_toml

__all__ = ["params_toml", "write_params_toml", "read_params_toml"]


def _number(value: float) -> str:
    """A float as TOML: the shortest decimal that reads back as it (inf and nan as TOML's)."""
    if math.isnan(value):
        return "nan"
    if math.isinf(value):
        return "inf" if value > 0 else "-inf"
    return repr(float(value))


def _value(value: Any) -> str:
    """A number or a (nested) array of numbers as TOML."""
    if np.ndim(value) == 0:
        return _number(float(value))
    return "[" + ", ".join(_value(v) for v in value) + "]"


def params_toml(params: Params) -> str:
    """The [params] table of every field of ``params``, one line each with its unit.

    Parameters
    ----------
    params : Params
        The machine.

    Returns
    -------
    str
        TOML text: a comment line, ``[params]``, then ``field = value  # unit: meaning``.

    Raises
    ------
    ArgumentError
        If ``params`` is not a Params.
    """
    if not isinstance(params, Params):
        raise ArgumentError("params", f"params must be a Params, got {type(params).__name__}")
    lines = [
        "# Every field of the machine's Params, SI units (stewart_sim.io.params_toml).",
        "[params]",
    ]
    for f in dataclasses.fields(Params):
        meaning = f"{f.metadata.get('unit', '')}: {f.metadata.get('doc', '')}".strip(": ")
        lines.append(f"{f.name} = {_value(getattr(params, f.name))}  # {meaning}")
    return "\n".join(lines) + "\n"


def write_params_toml(params: Params, path: str | os.PathLike[str]) -> Path:
    """Write ``params_toml(params)`` into ``path`` (atomically: the whole file or none).

    Parameters
    ----------
    params : Params
        The machine.
    path : str or os.PathLike
        The TOML file.

    Returns
    -------
    pathlib.Path
        The path written.

    Raises
    ------
    ArgumentError
        If ``params`` is not a Params, or ``path`` is not a file path or cannot be written
        (naming ``path``).
    """
    text = params_toml(params)
    path = file_path(path)
    try:
        with atomic_open(path) as f:
            f.write(text)
    except OSError as e:
        raise ArgumentError("path", f"cannot write {path}: {e.strerror or e}") from None
    return path


def read_params_toml(path: str | os.PathLike[str]) -> Params:
    """The ``Params`` of a file's [params] table that gives every field (``write_params_toml``).

    Parameters
    ----------
    path : str or os.PathLike
        The TOML file.

    Returns
    -------
    Params
        Checked by ``Params``' own validation.

    Raises
    ------
    ArgumentError
        Naming ``path`` for a value that is not a file path, a file that cannot be read, is not
        TOML or has no [params] table,
        or a field missing or unknown; naming ``Params.<field>`` for a value Params refuses.
    """
    path = file_path(path)
    try:
        data = read_toml(path)
    except ConfigError as e:  # unreadable, or not TOML
        raise ArgumentError("path", str(e)) from None
    table = data.get("params")
    if not isinstance(table, dict):
        raise ArgumentError("path", f"{path} has no [params] table")
    names = [f.name for f in dataclasses.fields(Params)]
    missing = [n for n in names if n not in table]
    unknown = sorted(set(table) - set(names))
    if missing or unknown:
        raise ArgumentError(
            "path",
            f"{path}: the [params] table must give every field of Params and no other"
            + (f"; missing {', '.join(missing)}" if missing else "")
            + (f"; unknown {', '.join(unknown)}" if unknown else ""),
        )
    return Params(**{n: table[n] for n in names})
