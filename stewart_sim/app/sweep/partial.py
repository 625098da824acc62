"""sweep.partial.csv: the rows of the runs that ended, appended and fsynced as they end, so
that an interrupted sweep resumes with the missing runs only; and the lock that lets one sweep
at a time write into a folder."""

from __future__ import annotations

import csv
import io
import json
import os
import threading
from collections.abc import Callable, Iterator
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
    if text == "":
        return None
    value = float(text)
    return int(value) if value.is_integer() and "." not in text and "e" not in text else value


def line(cells: Any) -> str:
    buffer = io.StringIO()
    csv.writer(buffer, lineterminator="\n").writerow(cells)
    return buffer.getvalue()


class PartialFile:
    """sweep.partial.csv: a "# stewart-sim sweep <digest> <runs>" line, the header, then a row
    per finished run in the order they end; rows of another digest are not read."""

    def __init__(self, out: Any, plan: SweepPlan):
        self.path = Path(out) / PARTIAL_NAME
        self.plan = plan
        self.header = columns(plan.names)
        self.lock = threading.Lock()
        self.on_row: Callable[[RunRow], None] | None = None
        self.file: Any = None
        self.discarded = False

    def read(self) -> dict:
        """{index: RunRow} of the rows already there for this definition."""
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
        done = {}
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
            if 0 <= index < n and status:
                done[index] = RunRow(index, status, metrics)
        return done

    def start(self, done):
        """Rewrite the file with the rows ``done`` (dropping a cut-off line), ready to append."""
        with atomic_open(self.path) as f:
            f.write(
                f"# stewart-sim sweep {self.plan.digest} {len(self.plan.values)} (a partial sweep: "
                f"{self.plan.path.name}; rows in the order the runs ended)\n"
            )
            f.write(line(self.header))
            for index in sorted(done):
                f.write(self.format(done[index]))
        self.file = open(self.path, "a", encoding="utf-8", newline="")

    def format(self, row) -> str:
        values = self.plan.values[row.index]
        return line(
            [
                str(row.index),
                *(cell(values[k]) for k in self.plan.names),
                row.status,
                *(cell(row.metrics[k]) for k in METRICS),
            ]
        )

    def append(self, row):
        line = self.format(row)
        with self.lock:
            self.file.write(line)
            self.file.flush()
            os.fsync(self.file.fileno())
            if self.on_row is not None:
                self.on_row(row)

    def close(self):
        if getattr(self, "file", None) is not None:
            self.file.close()
            self.file = None


@contextmanager
def exclusive(out: Any) -> Iterator[None]:
    """Only one sweep at a time writes into ``out`` (fcntl; no lock where it is missing)."""
    if fcntl is None:  # not POSIX: no lock
        yield
        return
    with open(Path(out) / ".stewart-sim-sweep.lock", "a") as f:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            raise ArgumentError("out", f"another sweep is writing into {out}") from None
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)
