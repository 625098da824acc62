"""sweep.partial.csv: the rows of the runs that ended, appended and fsynced as they end, so
that an interrupted sweep resumes with the missing runs only; and the lock that lets one sweep
at a time write into a folder."""

from __future__ import annotations

import csv
import io
import json
import math
import os
import threading
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

try:
    import fcntl
except ImportError:  # not POSIX: folders are not locked
    fcntl = None  # type: ignore[assignment]

from ...analysis.metrics import METRICS
from ...core.errors import ArgumentError
from ...io.files import atomic_open
from .plan import PARTIAL_NAME, SweepPlan, columns
from .runs import RunRow

__all__ = ["cell", "line", "PartialFile", "exclusive"]


def cell(value: Any) -> str:
    """A value as a CSV cell.

    Parameters
    ----------
    value : object
        A swept value or a metric.

    Returns
    -------
    str
        "" for None, true/false for booleans, the repr of a float (exact), the text of an int
        or a string, else JSON.
    """
    if value is None:
        return ""
    if type(value) is bool:
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (int, str)):
        return str(value)
    return json.dumps(value, default=str)


def _parse_metric(text: str) -> Any:
    """A metric's cell back: None, an int (written as one) or a float."""
    if text == "":
        return None
    value = float(text)
    return int(value) if value.is_integer() and "." not in text and "e" not in text else value


def line(cells: Iterable[Any]) -> str:
    """One CSV line.

    Parameters
    ----------
    cells : iterable
        The cells.

    Returns
    -------
    str
        The line, as ``csv.writer`` writes it, ending in "\\n".
    """
    buffer = io.StringIO()
    csv.writer(buffer, lineterminator="\n").writerow(cells)
    return buffer.getvalue()


class PartialFile:
    """sweep.partial.csv: the rows of the runs that ended.

    A "# stewart-sim sweep <digest> <runs>" line, the header, then a row per finished run in
    the order they end; rows of another digest are not read.

    Parameters
    ----------
    out : str or os.PathLike
        The sweep's folder.
    plan : SweepPlan
        The sweep.
    """

    def __init__(self, out: str | os.PathLike[str], plan: SweepPlan) -> None:
        self.path = Path(out) / PARTIAL_NAME
        self.plan = plan
        self.header = columns(plan.names)
        self.lock = threading.Lock()
        self.on_row: Callable[[RunRow], None] | None = None
        self.file: Any = None
        self.discarded = False
        self.refused: list[tuple[int, str]] = []  # (run index, why) of the rows not reused

    def read(self) -> dict[int, RunRow]:
        """The rows already there for this definition.

        Returns
        -------
        dict of int to RunRow
            {index: row}; empty (and ``discarded`` set) where the file is of another
            definition or unreadable.  Cut-off or malformed lines are skipped; a row whose
            swept values are not the definition's, or whose metric is not a finite number
            (nan or inf: an edited file), is not reused (its run is computed again) and is
            listed in ``refused`` with the reason.
        """
        try:
            lines = self.path.read_text(encoding="utf-8").splitlines(keepends=True)
        except FileNotFoundError:
            return {}
        except (OSError, UnicodeDecodeError):
            self.discarded = True
            return {}
        if len(lines) < 2 or lines[0].split()[3:5] != [
            self.plan.digest,
            str(len(self.plan.values)),
        ]:
            self.discarded = True
            return {}
        done: dict[int, RunRow] = {}
        names, n = self.plan.names, len(self.plan.values)
        for line in lines[2:]:
            if not line.endswith("\n"):  # cut off by the interruption
                continue
            try:
                cells = next(csv.reader([line]))
                if len(cells) != len(self.header):
                    continue
                index = int(cells[0])
                status = cells[1 + len(names)]
                metrics = {
                    k: _parse_metric(c)
                    for k, c in zip(METRICS, cells[2 + len(names) :], strict=True)
                }
            except (ValueError, StopIteration):
                continue
            if not (0 <= index < n and status):
                continue
            values = self.plan.values[index]
            if cells[1 : 1 + len(names)] != [cell(values[k]) for k in names]:
                self.refused.append((index, "its swept values are not the definition's"))
                continue
            bad = next(
                (k for k, v in metrics.items() if v is not None and not math.isfinite(v)), None
            )
            if bad is not None:
                self.refused.append(
                    (index, f"{bad} = {metrics[bad]!r} is not a finite number (an edited file?)")
                )
                continue
            done[index] = RunRow(index, status, metrics)
        return done

    def start(self, done: dict[int, RunRow]) -> None:
        """Rewrite the file with the rows ``done`` (dropping a cut-off line), ready to append.

        Parameters
        ----------
        done : dict of int to RunRow
            The rows to keep (``read``).
        """
        with atomic_open(self.path) as f:
            f.write(
                f"# stewart-sim sweep {self.plan.digest} {len(self.plan.values)} (a partial sweep: "
                f"{self.plan.path.name}; rows in the order the runs ended)\n"
            )
            f.write(line(self.header))
            for index in sorted(done):
                f.write(self.format(done[index]))
        self.file = open(self.path, "a", encoding="utf-8", newline="")

    def format(self, row: RunRow) -> str:
        """The CSV line of a run's row.

        Parameters
        ----------
        row : RunRow
            The row.

        Returns
        -------
        str
            run, its swept values, status, the METRICS.
        """
        values = self.plan.values[row.index]
        return line(
            [
                str(row.index),
                *(cell(values[k]) for k in self.plan.names),
                row.status,
                *(cell(row.metrics[k]) for k in METRICS),
            ]
        )

    def append(self, row: RunRow) -> None:
        """Append a finished run's row (fsynced; thread-safe), then tell ``on_row``.

        Parameters
        ----------
        row : RunRow
            The row.
        """
        line = self.format(row)
        with self.lock:
            self.file.write(line)
            self.file.flush()
            os.fsync(self.file.fileno())
            if self.on_row is not None:
                self.on_row(row)

    def close(self) -> None:
        """Close the file (if open)."""
        if getattr(self, "file", None) is not None:
            self.file.close()
            self.file = None


@contextmanager
def exclusive(out: str | os.PathLike[str]) -> Iterator[None]:
    """Only one sweep at a time writes into ``out`` (fcntl; no lock where it is missing).

    Parameters
    ----------
    out : str or os.PathLike
        The sweep's folder (its .stewart-sim-sweep.lock is the lock).

    Yields
    ------
    None
        While the folder is locked.

    Raises
    ------
    ArgumentError
        Naming "out" if another sweep holds the lock, or the folder is not writable.
    """
    if fcntl is None:  # not POSIX: no lock
        yield
        return
    try:
        lock = open(Path(out) / ".stewart-sim-sweep.lock", "a")
    except OSError as e:
        raise ArgumentError("out", f"cannot write into {out}: {e.strerror or e}") from None
    with lock as f:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            raise ArgumentError("out", f"another sweep is writing into {out}") from None
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)
