"""python -m stewart_sim.derive [--out DIR] [--check]: write generated/, or compare it with a
fresh derivation (a unified diff of what differs)."""

import argparse
import difflib
import os
import sys
import time
from pathlib import Path

from .fingerprint import SYMPY_VERSION

GENERATED = Path(__file__).resolve().parent.parent / "generated"
DIFF_LINES = 40
"""Lines of unified diff printed per differing file by --check."""


def write(files, out):
    """Write every file into ``out``; remove generated files that the derivation no longer makes."""
    out.mkdir(parents=True, exist_ok=True)
    for stale in out.glob("*.py"):
        if stale.name not in files:
            stale.unlink()
    for name, text in files.items():
        (out / name).write_text(text, encoding="utf-8")


def compare(files, target):
    """Names of the files that differ between a fresh derivation and ``target``."""
    differ = [
        n
        for n, text in files.items()
        if not (target / n).is_file() or (target / n).read_text(encoding="utf-8") != text
    ]
    extra = sorted(p.name for p in target.glob("*.py") if p.name not in files)
    return differ + extra


def unified_diff(files, target, name, limit=DIFF_LINES):
    """The first ``limit`` lines of the diff from ``target``/name to the fresh file."""
    path = target / name
    old = path.read_text(encoding="utf-8").splitlines(keepends=True) if path.is_file() else []
    new = files.get(name, "").splitlines(keepends=True)
    lines = list(
        difflib.unified_diff(old, new, f"{path} (checked in)", f"{name} (fresh derivation)")
    )
    more = len(lines) - limit
    return "".join(lines[:limit]) + (f"... ({more} more diff lines)\n" if more > 0 else "")


def _writable(folder):
    """True if ``folder`` is, or can be made as, a writable folder (checked before deriving)."""
    existing = next((p for p in (folder, *folder.parents) if p.exists()), None)
    return existing is not None and existing.is_dir() and os.access(existing, os.W_OK | os.X_OK)


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m stewart_sim.derive", description=__doc__)
    parser.add_argument(
        "--out", type=Path, default=GENERATED, help="folder to write (default generated/)"
    )
    parser.add_argument(
        "--check",
        action="store_true",
        help="derive into memory and compare byte for byte with --out",
    )
    args = parser.parse_args(argv)
    try:
        import sympy
    except ImportError:
        print(
            "derive: sympy is not installed; the derivation needs it: "
            "pip install 'stewart-sim[derive]'",
            file=sys.stderr,
        )
        return 2
    if sympy.__version__ != SYMPY_VERSION:
        print(
            f"derive: sympy {sympy.__version__} is installed, the derivation is pinned to "
            f"{SYMPY_VERSION}: pip install 'stewart-sim[derive]'",
            file=sys.stderr,
        )
        return 2
    if args.check and not args.out.is_dir():
        print(f"derive: --out {args.out} is not a folder", file=sys.stderr)
        return 2
    if not args.check and not _writable(args.out):
        print(f"derive: --out {args.out} is not a writable folder", file=sys.stderr)
        return 2
    from .modules import derive_all

    start = time.perf_counter()
    files, counts = derive_all()
    elapsed = time.perf_counter() - start
    if args.check:
        differ = compare(files, args.out)
        if differ:
            for name in differ:
                sys.stderr.write(unified_diff(files, args.out, name))
            print(
                f"generated code differs from a fresh derivation: {', '.join(differ)}\n"
                "fix: run `make derive` (python -m stewart_sim.derive) and commit generated/; "
                "never edit generated/ by hand",
                file=sys.stderr,
            )
            return 1
        print(f"{args.out} matches a fresh derivation ({len(files)} files, {elapsed:.1f} s)")
        return 0
    try:
        write(files, args.out)
    except OSError as e:
        print(f"derive: cannot write {args.out}: {e.strerror or e}", file=sys.stderr)
        return 2
    for module, ops in counts.items():
        print(f"{module}: " + ", ".join(f"{k} {n}" for k, n in ops.items()))
    print(f"derived {len(files)} files into {args.out} in {elapsed:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
