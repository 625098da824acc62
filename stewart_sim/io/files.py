"""Writing files: atomically, a run's files together (``RunFolder``), with a record of the
parameters and of the code that ran.

Every file is written into a temporary file in the target's folder, then moved over the
target with ``os.replace``, so a failure leaves no partial file.
"""

from __future__ import annotations

import dataclasses
import json
import os
import shutil
import signal
import stat
import subprocess
import tempfile
import threading
import time
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import IO, Any, Literal

try:
    import fcntl
except ImportError:  # not POSIX: folders are not locked
    fcntl = None  # type: ignore[assignment]

import numpy as np

from ..core.errors import ArgumentError, Terminated

__all__ = [
    "atomic_open",
    "code_version",
    "parameters_record",
    "write_json",
    "json_ready",
    "RunFolder",
]


@contextmanager
def atomic_open(path: str | os.PathLike[str], mode: Literal["w", "wb"] = "w") -> Iterator[IO[Any]]:
    """Open a temporary file beside ``path`` for writing; it replaces ``path`` on a clean exit.

    Parameters
    ----------
    path : str or os.PathLike
        The file to write (its folders are made).
    mode : {"w", "wb"}, optional
        "w" text (UTF-8, newlines as written) or "wb" binary.

    Yields
    ------
    IO
        The temporary file.  On a clean exit it is flushed, synced, given the usual mode (0666
        less the umask) and moved over ``path``; on an exception it is removed and ``path`` is
        left untouched.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    text: dict[str, Any] = {} if "b" in mode else {"newline": "", "encoding": "utf-8"}
    try:
        with os.fdopen(fd, mode, **text) as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600 files: give the usual mode
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _umask() -> int:
    """The process's umask (read by setting it and setting it back)."""
    mask = os.umask(0)
    os.umask(mask)
    return mask


# -- parameters -------------------------------------------------------------------------
def json_ready(value: Any) -> Any:
    """``value`` as plain JSON data.

    Parameters
    ----------
    value : object
        Any value.

    Returns
    -------
    object
        Arrays and numpy scalars as lists and numbers, dataclasses and dicts as objects (keys as
        text), tuples as lists, paths as text, and non-finite floats as None (JSON has no NaN or
        infinity); anything else as it is.
    """
    if isinstance(value, np.ndarray):
        return json_ready(value.tolist())
    if isinstance(value, np.generic):
        return json_ready(value.item())
    if isinstance(value, float) and not np.isfinite(value):
        return None
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: json_ready(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, dict):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_ready(v) for v in value]
    if isinstance(value, Path):
        return str(value)
    return value


def code_version() -> dict[str, str]:
    """The package version and, in a git checkout, the commit.

    Returns
    -------
    dict of str to str
        ``stewart_sim``: the version ("0+unknown" in a source tree that is not installed); in a
        git checkout, ``git_commit``: the commit, with "-dirty" if tracked files have changes.
    """
    try:
        record = {"stewart_sim": version("stewart-sim")}
    except PackageNotFoundError:  # a source tree that is not installed
        record = {"stewart_sim": "0+unknown"}
    root = Path(__file__).resolve().parent.parent.parent
    try:
        commit = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            timeout=10,
        )
        if commit.returncode == 0:
            dirty = subprocess.run(
                ["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
                capture_output=True,
                text=True,
                timeout=10,
            ).stdout.strip()
            record["git_commit"] = commit.stdout.strip() + ("-dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        pass
    return record


def parameters_record(params: Any, **settings: Any) -> dict[str, Any]:
    """The record of the parameters and of the code that ran, JSON-ready.

    Parameters
    ----------
    params : Params
        The parameters (any dataclass whose fields have "unit" and "doc" metadata).
    **settings
        Further entries of the record.

    Returns
    -------
    dict
        ``{"version": code_version(), "params": {field: {"value", "unit", "doc"}}`` of every
        field, then the settings.
    """
    fields = {
        f.name: {
            "value": json_ready(getattr(params, f.name)),
            "unit": f.metadata["unit"],
            "doc": f.metadata["doc"],
        }
        for f in dataclasses.fields(params)
    }
    return {"version": code_version(), "params": fields, **json_ready(settings)}


def write_json(path: str | os.PathLike[str], record: Any) -> None:
    """Write ``record`` as JSON (indented), atomically.

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    record : object
        Anything ``json_ready`` makes JSON: non-finite numbers become null (JSON has none),
        never the non-standard NaN or Infinity.
    """
    with atomic_open(path, "w") as f:
        json.dump(json_ready(record), f, indent=2, allow_nan=False)
        f.write("\n")


class RunFolder:
    """The files of one run appear in ``out`` together, or not at all.

    Writers write into a staging folder ``out/.staging-<run id>``, made as the folder is entered
    (or first written into), never before.  ``commit()`` moves them into
    ``out`` under a lock, with Ctrl-C held off, removes the files of the previous run that this
    one does not write again (as listed in ``out/stewart-sim-run.json``, the manifest of the run
    in place, which it then replaces), and removes the staging folder.  ``abandon(reason)``
    leaves the older set untouched and keeps what was computed in ``out/partial-<run id>``
    with a PARTIAL.txt that says why.  As a context manager it commits on success and
    abandons on an exception (re-raised); while it is open, a SIGTERM raises ``Terminated``
    (a KeyboardInterrupt) in the main thread, so that the run is abandoned as on Ctrl-C.

    Parameters
    ----------
    out : str or os.PathLike
        The run's folder (made if missing).

    Raises
    ------
    ArgumentError
        If ``out`` is a file or cannot be written into.
    """

    MANIFEST = "stewart-sim-run.json"
    """The manifest of the run in place: its id, its files and their size and modification time."""

    def __init__(self, out: str | os.PathLike[str]) -> None:
        self.out = Path(out)
        if self.out.exists() and not self.out.is_dir():
            raise ArgumentError("out", f"{self.out} is a file, not a folder")
        self.run_id = f"{time.strftime('%Y%m%dT%H%M%S')}-{os.getpid()}-{uuid.uuid4().hex[:6]}"
        try:
            self.out.mkdir(parents=True, exist_ok=True)
            with tempfile.TemporaryFile(dir=self.out):  # can we write there? (leaves no name)
                pass
        except OSError as e:
            raise ArgumentError("out", f"cannot write into {self.out}: {e.strerror or e}") from None
        self._staging: Path | None = None
        self._sigterm: Any = None  # the SIGTERM handler in place before __enter__ (if replaced)
        self.names: list[str] = []
        self.partial: Path | None = None
        self.committed = False

    @property
    def staging(self) -> Path:
        """The staging folder ``out/.staging-<run id>-...``, made when first needed (by
        ``__enter__``, ``path`` or ``abandon``), so that no staging folder exists before the
        folder is entered and an interruption would leave it behind.

        Raises
        ------
        ArgumentError
            If it cannot be made.
        """
        if self._staging is None:
            try:
                self._staging = Path(
                    tempfile.mkdtemp(prefix=f".staging-{self.run_id}-", dir=self.out)
                )
            except OSError as e:
                raise ArgumentError(
                    "out", f"cannot write into {self.out}: {e.strerror or e}"
                ) from None
        return self._staging

    def path(self, name: str) -> Path:
        """Where to write the run's file ``name``, in the staging folder.

        Parameters
        ----------
        name : str
            A plain file name, without folders.

        Returns
        -------
        pathlib.Path
            The path in the staging folder; the name is added to the run's files.

        Raises
        ------
        ArgumentError
            If ``name`` is not a plain file name.
        """
        if not _plain_name(name):
            raise ArgumentError(
                "name", f"a run's file must be a plain file name without folders, got {name!r}"
            )
        if name not in self.names:
            self.names.append(name)
        return self.staging / name

    def final(self, name: str) -> Path:
        """Where ``name`` will be once committed.

        Parameters
        ----------
        name : str
            A file name of the run.

        Returns
        -------
        pathlib.Path
            ``out / name``.
        """
        return self.out / name

    def commit(self) -> list[Path]:
        """Move the run's files into place together, under a lock, with Ctrl-C held off.

        A file of the previous run is removed only if the manifest lists it as a plain name in
        this folder and it is still the file that run wrote (its size and modification time as
        recorded).

        Returns
        -------
        list of pathlib.Path
            The final paths of the run's files.
        """
        with _lock(self.out / ".stewart-sim.lock"), _signals_held():
            for stale in self._stale_files():
                stale.unlink()
            stamps = {}
            for name in self.names:
                if (self.staging / name).exists():
                    os.replace(self.staging / name, self.out / name)
                    info = (self.out / name).stat()
                    stamps[name] = [info.st_size, info.st_mtime_ns]
            with atomic_open(self.out / self.MANIFEST) as f:
                json.dump(
                    {"run_id": self.run_id, "files": self.names, "stamps": stamps}, f, indent=2
                )
                f.write("\n")
            shutil.rmtree(self.staging, ignore_errors=True)
            self.committed = True  # before a held Ctrl-C is delivered, as the block ends
        return [self.out / name for name in self.names]

    def _stale_files(self) -> list[Path]:
        """The previous run's files that this one does not write again and that are still its
        own."""
        previous = self._manifest()
        files, stamps = previous.get("files"), previous.get("stamps")
        if not isinstance(files, list) or not isinstance(stamps, dict):
            return []
        stale: list[Path] = []
        for name in files:
            if not (isinstance(name, str) and _plain_name(name)) or name in self.names:
                continue
            path = self.out / name
            try:
                info = os.lstat(path)
            except OSError:
                continue
            if stat.S_ISREG(info.st_mode) and stamps.get(name) == [info.st_size, info.st_mtime_ns]:
                stale.append(path)
        return stale

    def abandon(self, reason: str) -> Path | None:
        """Keep what was written under ``out/partial-<run id>`` with the reason.

        The run in place is left as it was.

        Parameters
        ----------
        reason : str
            Why the run did not complete (written to PARTIAL.txt).

        Returns
        -------
        pathlib.Path or None
            The partial folder, or None if it could not be made (the staging folder is then
            removed).
        """
        partial = self.out / f"partial-{self.run_id}"
        try:
            os.replace(self.staging, partial)
            (partial / "PARTIAL.txt").write_text(
                f"run {self.run_id} did not complete: {reason}\nThese files are what it computed "
                "before "
                f"that; the files in {self.out} are those of the last complete run.\n",
                encoding="utf-8",
            )
        except (OSError, ArgumentError):
            if self._staging is not None:
                shutil.rmtree(self._staging, ignore_errors=True)
            return None
        return partial

    def _manifest(self) -> dict[str, Any]:
        """The manifest of the run in place ({} where there is none or it is unreadable)."""
        try:
            manifest = json.loads((self.out / self.MANIFEST).read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return {}
        return manifest if isinstance(manifest, dict) else {}

    def __enter__(self) -> RunFolder:
        """The folder itself, its staging folder made.

        In the main thread, a SIGTERM (where its handler is the default, which would end the
        process and leave the staging folder behind) raises ``Terminated`` until the block
        ends, so that it is abandoned as a Ctrl-C is.  A Ctrl-C or SIGTERM while the staging
        folder is being made is held until it exists, then abandons it.
        """
        self._catch_sigterm()
        try:
            with _signals_held():
                self.staging  # noqa: B018  # made here, with signals held off
        except BaseException as e:
            if self._staging is not None:
                self.partial = self.abandon(_reason(type(e), e))
            self._release_sigterm()
            raise
        return self

    def __exit__(self, kind: Any, error: Any, traceback: Any) -> Literal[False]:
        """Commit on success (a failed commit is abandoned, then re-raised), abandon on an
        exception; the exception is never swallowed."""
        try:
            if kind is None:
                try:
                    self.commit()
                except BaseException as e:  # a failed commit keeps what was staged, partial
                    if not self.committed:
                        with _signals_held():
                            self.partial = self.abandon(
                                f"committing the files failed: {_reason(type(e), e)}"
                            )
                    raise
            else:
                with _signals_held():
                    self.partial = self.abandon(_reason(kind, error))
        finally:
            self._release_sigterm()
        return False

    def _catch_sigterm(self) -> None:
        """In the main thread, where SIGTERM has its default handler: make it raise
        ``Terminated`` (``_release_sigterm`` puts the default back)."""
        if (
            threading.current_thread() is threading.main_thread()
            and signal.getsignal(signal.SIGTERM) == signal.SIG_DFL
        ):
            self._sigterm = signal.signal(signal.SIGTERM, _raise_terminated)

    def _release_sigterm(self) -> None:
        """Put back the SIGTERM handler that ``_catch_sigterm`` replaced."""
        if self._sigterm is not None:
            signal.signal(signal.SIGTERM, self._sigterm)
            self._sigterm = None


def _raise_terminated(number: int, frame: Any) -> None:
    """The SIGTERM handler of an open RunFolder."""
    raise Terminated("SIGTERM: the process was asked to end")


def _reason(kind: type[BaseException], error: BaseException | None) -> str:
    """Why a run did not complete: the exception's type, and its message if it has one."""
    return f"{kind.__name__}: {error}" if error is not None and str(error) else kind.__name__


def _plain_name(name: str) -> bool:
    """A file name without folders: not empty, no separator, not "." or ".."."""
    return (
        bool(name)
        and name not in (".", "..")
        and "/" not in name
        and "\\" not in name
        and "\0" not in name
        and Path(name).name == name
    )


@contextmanager
def _lock(path: Path) -> Iterator[None]:
    """An exclusive lock on ``path`` (fcntl; no lock where fcntl is missing)."""
    if fcntl is None:  # not POSIX
        yield
        return
    with open(path, "a") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


@contextmanager
def _signals_held() -> Iterator[None]:
    """Hold SIGINT and SIGTERM off (in the main thread) until the block ends, then deliver them."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    received: list[int] = []
    previous = {
        s: signal.signal(s, lambda number, frame: received.append(number))
        for s in (signal.SIGINT, signal.SIGTERM)
    }
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
        for number in received[:1]:
            signal.raise_signal(number)
