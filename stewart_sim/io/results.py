"""Writing an analysis' result: one writer for every result that gives ``tables()`` ({suffix:
(header, rows)}) and ``summary()`` (a JSON-ready dict) and has ``params``.

``write_result(result, folder, stem)`` writes ``<stem><suffix>.csv`` for each table and
``<stem>.json``: the parameters record (every Params field with its unit, the code's version)
with the summary and the caller's settings.  A new analysis needs no new writer: its result
gives the two methods.
"""

from __future__ import annotations

import csv
from typing import Any, Protocol

from ..core.errors import ArgumentError
from .files import RunFolder, atomic_open, parameters_record, write_json

__all__ = ["Result", "write_table", "write_result"]


class Result(Protocol):
    """What ``write_result`` writes."""

    params: Any

    def tables(self) -> dict[str, tuple[tuple[str, ...], Any]]: ...
    def summary(self) -> dict[str, Any]: ...


def write_table(path: Any, header: tuple[str, ...], rows: Any) -> None:
    """A CSV with one header row, atomically."""
    with atomic_open(path, "w") as f:
        writer = csv.writer(f, lineterminator="\n")
        writer.writerow(header)
        writer.writerows(rows)


def write_result(result: Result, folder: RunFolder, stem: str, **settings: Any) -> list[str]:
    """Write ``result``'s tables and summary into ``folder`` (a RunFolder, committed by its
    caller) as ``<stem><suffix>.csv`` and ``<stem>.json`` (with ``settings``); the names written."""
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
