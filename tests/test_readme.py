"""Every ```python block of README.md and of the user guide (docs/guide.md) runs as written: in
order, each in a fresh namespace, in a temporary working directory (so the files a block writes
land there).  Each block's time is printed (pytest -s shows them)."""

import os
import re
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCUMENTS = (ROOT / "README.md", ROOT / "docs" / "guide.md")
BLOCK = re.compile(r"^([ \t]*)```python[ \t]*\n(.*?)^\1```[ \t]*$", re.S | re.M)


def python_blocks(text):
    """(line number of the block's first code line, its code) for each ```python block,
    dedented by the fence's indentation."""
    blocks = []
    for match in BLOCK.finditer(text):
        indent = match.group(1)
        lines = [
            line[len(indent) :] if line.startswith(indent) else line
            for line in match.group(2).splitlines()
        ]
        blocks.append((text.count("\n", 0, match.start(2)) + 1, "\n".join(lines) + "\n"))
    return blocks


BLOCKS = [
    (f"{path.relative_to(ROOT)}:{line}", code)
    for path in DOCUMENTS
    for line, code in python_blocks(path.read_text())
]


def test_documents_have_python_blocks():
    assert sum(name.startswith("README.md") for name, _ in BLOCKS) >= 1
    assert sum(name.startswith("docs") for name, _ in BLOCKS) >= 2


@pytest.mark.parametrize("where, code", BLOCKS, ids=[where for where, _ in BLOCKS])
def test_document_block_runs(where, code, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    namespace = {"__name__": "__readme__"}
    start = time.perf_counter()
    exec(compile(code, where, "exec"), namespace)
    print(
        f"{where}: {time.perf_counter() - start:.1f} s; files written: "
        f"{sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob('*') if p.is_file())[:10]}"
    )


def test_first_run_says_it_is_compiling(tmp_path):
    """The slow test of this file (a fresh numba cache: about 10 to 60 s).  "The first run
    compiles the kernels": with an empty cache folder a run says so once on stderr, naming the
    folder; the next run, which loads them, says nothing; a run of a path not compiled before
    says so again, although the folder holds other kernels."""
    import subprocess
    import sys

    env = dict(os.environ, STEWART_SIM_CACHE_DIR=str(tmp_path / "cache"))
    code = (
        "from stewart_sim import Model, presets; m = Model(params=presets.paper.params()); "
        "print(m.leg_lengths(m.params.home_pose)[0]); print(m.leg_lengths(m.params.home_pose + "
        "0.01)[0])"
    )

    def run():
        done = subprocess.run(
            [sys.executable, "-c", code],
            env=env,
            cwd=tmp_path,
            capture_output=True,
            text=True,
            timeout=600,
        )
        assert done.returncode == 0, done.stderr
        return done.stderr

    first = run()
    assert first.count("stewart-sim: compiling the kernels of") == 1, first
    assert str(tmp_path / "cache" / "stewart-sim") in first and "later runs load them" in first
    assert list((tmp_path / "cache").rglob("*.nbi"))
    second = run()
    assert "compiling" not in second, second
    # a path not run before, in the same (no longer empty) cache folder: it says so again
    code = "from stewart_sim.machine import loop; loop.new_machine_data()"
    third = run()
    assert third.count("stewart-sim: compiling the kernels of") == 1, third
    assert "stewart_sim.machine.loop.new_machine_data" in third, third
