"""Writing files: atomically, with a record of the parameters and of the code that ran.

Every file is written into a temporary file in the target's folder, then moved over the
target with ``os.replace``, so a failure leaves no partial file.
"""
import dataclasses
import json
import os
import subprocess
import tempfile
from contextlib import contextmanager
from pathlib import Path

import numpy as np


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
