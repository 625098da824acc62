"""Writing files: atomically, a run's files together (``RunFolder``), with a record of the
parameters and of the code that ran.

Every file is written into a temporary file in the target's folder, then moved over the
target with ``os.replace``, so a failure leaves no partial file.
"""
import dataclasses
import json
import os
import shutil
import signal
import subprocess
import tempfile
import threading
import time
import uuid
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from .checks import ArgumentError


@contextmanager
def atomic_open(path, mode="w"):
    """Open a temporary file beside ``path`` for writing ("w" text or "wb" binary); on a clean
    exit it replaces ``path``, on an exception it is removed and ``path`` is left untouched."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, mode, **({} if "b" in mode else {"newline": "", "encoding": "utf-8"})) as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o666 & ~_umask())      # mkstemp makes 0600 files: give the usual mode
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


# -- parameters -------------------------------------------------------------------------
def _plain(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, Path):
        return str(value)
    return value


def code_version() -> dict:
    """The package version and, in a git checkout, the commit (with "-dirty" if it has changes)."""
    from . import __version__
    record = {"stewart_sim": __version__}
    root = Path(__file__).resolve().parent.parent
    try:
        commit = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True,
                                timeout=10)
        if commit.returncode == 0:
            dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
                                   capture_output=True, text=True, timeout=10).stdout.strip()
            record["git_commit"] = commit.stdout.strip() + ("-dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        pass
    return record


def parameters_record(params, **settings) -> dict:
    """{"version": code_version(), "params": {field: {"value", "unit", "doc"}} of every Params
    field, **settings}, JSON-ready."""
    fields = {f.name: {"value": _plain(getattr(params, f.name)), "unit": f.metadata["unit"],
                       "doc": f.metadata["doc"]} for f in dataclasses.fields(params)}
    return {"version": code_version(), "params": fields, **_plain(settings)}


def write_json(path, record):
    with atomic_open(path, "w") as f:
        json.dump(record, f, indent=2, allow_nan=True)
        f.write("\n")


class RunFolder:
    """The files of one run appear in ``out`` together, or not at all.

    Writers write into a staging folder ``out/.staging-<run id>``.  ``commit()`` moves them into
    ``out`` under a lock, with Ctrl-C held off, removes the files of the previous run that this
    one does not write again (as listed in ``out/stewart-sim-run.json``, the manifest of the run
    in place, which it then replaces), and removes the staging folder.  ``abandon(reason)``
    leaves the older set untouched and keeps what was computed in ``out/partial-<run id>``
    with a PARTIAL.txt that says why.  As a context manager it commits on success and
    abandons on an exception (re-raised)."""

    MANIFEST = "stewart-sim-run.json"

    def __init__(self, out):
        self.out = Path(out)
        if self.out.exists() and not self.out.is_dir():
            raise ArgumentError("out", f"{self.out} is a file, not a folder")
        try:
            self.out.mkdir(parents=True, exist_ok=True)
            self.run_id = f"{time.strftime('%Y%m%dT%H%M%S')}-{os.getpid()}-{uuid.uuid4().hex[:6]}"
            self.staging = Path(tempfile.mkdtemp(prefix=f".staging-{self.run_id}-", dir=self.out))
        except OSError as e:
            raise ArgumentError("out", f"cannot write into {self.out}: {e.strerror or e}") from None
        self.names = []

    def path(self, name) -> Path:
        """Where to write the run's file ``name`` (in the staging folder)."""
        if name not in self.names:
            self.names.append(name)
        return self.staging / name

    def final(self, name) -> Path:
        """Where ``name`` will be once committed."""
        return self.out / name

    def commit(self) -> list:
        """Move the run's files into place together; returns their final paths."""
        with _lock(self.out / ".stewart-sim.lock"), _signals_held():
            previous = self._manifest()
            for stale in previous.get("files", []):
                if stale not in self.names and (self.out / stale).is_file():
                    (self.out / stale).unlink()
            for name in self.names:
                if (self.staging / name).exists():
                    os.replace(self.staging / name, self.out / name)
            with atomic_open(self.out / self.MANIFEST) as f:
                json.dump({"run_id": self.run_id, "files": self.names}, f, indent=2)
                f.write("\n")
            shutil.rmtree(self.staging, ignore_errors=True)
        return [self.out / name for name in self.names]

    def abandon(self, reason) -> Path:
        """Keep what was written under ``out/partial-<run id>`` with the reason; the run in
        place is left as it was."""
        partial = self.out / f"partial-{self.run_id}"
        try:
            os.replace(self.staging, partial)
            (partial / "PARTIAL.txt").write_text(
                f"run {self.run_id} did not complete: {reason}\nThese files are what it computed before "
                f"that; the files in {self.out} are those of the last complete run.\n", encoding="utf-8")
        except OSError:
            shutil.rmtree(self.staging, ignore_errors=True)
            return None
        return partial

    def _manifest(self):
        try:
            return json.loads((self.out / self.MANIFEST).read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return {}

    def __enter__(self):
        return self

    def __exit__(self, kind, error, traceback):
        if kind is None:
            self.commit()
        else:
            self.partial = self.abandon(f"{kind.__name__}: {error}" if str(error) else kind.__name__)
        return False


@contextmanager
def _lock(path):
    """An exclusive lock on ``path`` (fcntl; no lock where fcntl is missing)."""
    try:
        import fcntl
    except ImportError:                      # not POSIX
        yield
        return
    with open(path, "a") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


@contextmanager
def _signals_held():
    """Hold SIGINT and SIGTERM off (in the main thread) until the block ends, then deliver them."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    received = []
    previous = {s: signal.signal(s, lambda number, frame: received.append(number))
                for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
        for number in received[:1]:
            signal.raise_signal(number)
