"""Writing an analysis' result: one writer for every result that gives ``tables()`` ({suffix:
(header, rows)}) and ``summary()`` (a JSON-ready dict) and has ``params``.

``write_result(result, folder, stem)`` writes ``<stem><suffix>.csv`` for each table and
``<stem>.json``: the parameters record (every Params field with its unit, the code's version)
with the summary and the caller's settings.  A new analysis needs no new writer: its result
gives the two methods.
"""

from __future__ import annotations

import csv
import os
from collections.abc import Iterable
from typing import Any, Protocol

from ..core.errors import ArgumentError
from .files import RunFolder, atomic_open, parameters_record, write_json

__all__ = ["Result", "write_table", "write_result"]


class Result(Protocol):
    """What ``write_result`` writes: a result with ``tables()``, ``summary()`` and ``params``."""

    @property
    def params(self) -> Any:
        """The Params of the result, for the record (None where there are none)."""
        ...

    def tables(self) -> dict[str, tuple[tuple[str, ...], Any]]:
        """{suffix: (header, rows)}: each table, written as ``<stem><suffix>.csv``."""
        ...

    def summary(self) -> dict[str, Any]:
        """The JSON-ready record, written in ``<stem>.json``."""
        ...


def write_table(
    path: str | os.PathLike[str], header: tuple[str, ...], rows: Iterable[Iterable[Any]]
) -> None:
    """Write a CSV with one header row, atomically.

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    header : tuple of str
        The header row.
    rows : iterable of iterables
        The rows, as ``csv.writer`` writes them.
    """
    with atomic_open(path, "w") as f:
        writer = csv.writer(f, lineterminator="\n")
        writer.writerow(header)
        writer.writerows(rows)


def write_result(result: Result, folder: RunFolder, stem: str, **settings: Any) -> list[str]:
    """Write ``result``'s tables and summary into ``folder``.

    Parameters
    ----------
    result : Result
        The result: ``tables()``, ``summary()`` and ``params``.
    folder : RunFolder
        The run's folder (committed by the caller).
    stem : str
        A plain file name, without folders, not starting with ".".
    **settings
        The caller's settings, recorded in the JSON before the summary.

    Returns
    -------
    list of str
        The names written: ``<stem><suffix>.csv`` for each table, then ``<stem>.json`` (the
        parameters record with the settings and the summary).

    Raises
    ------
    ArgumentError
        If ``folder`` is not a RunFolder, ``stem`` is not a plain name, or ``result`` has no
        ``tables()`` and ``summary()``.
    """
    if not isinstance(folder, RunFolder):
        raise ArgumentError(
            "folder", f"folder must be an io.files.RunFolder, got {type(folder).__name__}"
        )
    if (
        not isinstance(stem, str)
        or not stem
        or any(c in stem for c in "/\\")
        or stem.startswith(".")
    ):
        raise ArgumentError(
            "stem", f"stem must be a plain file name without a folder, got {stem!r}"
        )
    for method in ("tables", "summary"):
        if not callable(getattr(result, method, None)):
            raise ArgumentError(
                "result", f"result must have tables() and summary(), got {type(result).__name__}"
            )
    written = []
    for suffix, (header, rows) in result.tables().items():
        name = f"{stem}{suffix}.csv"
        write_table(folder.path(name), header, rows)
        written.append(name)
    name = f"{stem}.json"
    write_json(folder.path(name), parameters_record(result.params, **settings, **result.summary()))
    written.append(name)
    return written
