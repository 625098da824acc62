"""The runtime refuses generated code that is not what derive/ produces (derivation §12 of
the docs lists the choice): by content, before any kernel runs, whatever numba has cached."""

import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from stewart_sim.core.errors import StaleGeneratedCode
from stewart_sim.derive.fingerprint import derivation_hash, source_without_comments
from stewart_sim.generated import manifest
from stewart_sim.model.kernels import verify

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture()
def generated_copy(tmp_path):
    folder = tmp_path / "generated"
    shutil.copytree(ROOT / "generated", folder, ignore=shutil.ignore_patterns("__pycache__"))
    return folder


def _verify(folder):
    verify(folder, manifest.FILES, manifest.DERIVATION_HASH, derivation_hash())


def test_checked_in_files_pass():
    _verify(ROOT / "generated")
    assert set(manifest.FILES) == {p.name for p in (ROOT / "generated").glob("*.py")} - {
        "manifest.py"
    }


def test_hand_edited_number_is_refused(generated_copy):
    path = generated_copy / "legs_B_paper.py"
    text = path.read_text()
    assert "0.5*" in text
    path.write_text(text.replace("0.5*", "0.5000001*", 1))
    with pytest.raises(StaleGeneratedCode) as info:
        _verify(generated_copy)
    assert "legs_B_paper.py edited" in str(info.value) and "make derive" in str(info.value)


def test_missing_and_extra_files_are_refused(generated_copy):
    (generated_copy / "platform_paper.py").unlink()
    (generated_copy / "legs_C.py").write_text("")
    with pytest.raises(StaleGeneratedCode) as info:
        _verify(generated_copy)
    assert "platform_paper.py missing" in str(info.value) and "legs_C.py not derived" in str(
        info.value
    )


def test_other_derive_sources_are_refused(generated_copy):
    with pytest.raises(StaleGeneratedCode, match="derived from other derive/ sources"):
        verify(generated_copy, manifest.FILES, "0" * 16, derivation_hash())


def test_comment_only_edits_of_derive_do_not_count():
    """The derivation hash leaves out comments, trailing spaces and blank lines; code and
    docstrings (which flow into the generated docstrings) count, and a '#' in a string is no
    comment."""
    code = 'def f(x):\n    """Doc."""\n    return x + len("#1")\n'
    same = '# a comment\ndef f(x):  # why\n\n    """Doc."""   \n    return x + len("#1")  # more\n'
    assert source_without_comments(code) == source_without_comments(same)
    assert source_without_comments(code) != source_without_comments(
        code.replace("Doc.", "Other doc.")
    )
    assert source_without_comments(code) != source_without_comments(code.replace('"#1"', '"#2"'))
    assert source_without_comments(code) != source_without_comments(code.replace("x +", "x -"))


def test_edit_refused_even_with_warm_numba_cache(tmp_path):
    """An installed layout (stewart_sim with generated/ and derive/ inside) runs once to fill
    numba's cache (its own, empty folder: this test is about that cache), then a number in
    generated/kinematics.py is edited by hand: the next run refuses before any kernel runs and
    says to run `make derive`.  To keep the fresh compile small, the run calls the two kernels of
    generated/kinematics.py that a leg length needs, through stewart_sim.model.kernels (the
    module that checks generated/ and that every model imports) rather than a whole Model."""
    package = tmp_path / "site" / "stewart_sim"
    ignore = shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc")
    shutil.copytree(ROOT / "stewart_sim", package, ignore=ignore)
    for folder in ("generated", "derive", "examples"):
        shutil.copytree(ROOT / folder, package / folder, ignore=ignore)
    env = dict(
        os.environ, PYTHONPATH=str(tmp_path / "site"), STEWART_SIM_CACHE_DIR=str(tmp_path / "cache")
    )
    script = textwrap.dedent("""
        import numpy as np
        import stewart_sim
        from stewart_sim.model.kernels import kinematics
        q, l, joints = np.empty(9), np.empty(6), np.zeros((6, 3))
        kinematics.pose_coordinates(np.array([0.0, 0.0, 0.25, 0.0, 0.0, 0.0]), q)
        kinematics.leg_length(q, joints, joints, 0, l)
        print(stewart_sim.__file__, l[0])
    """)

    def run():
        return subprocess.run(
            [sys.executable, "-c", script],
            cwd=tmp_path,
            env=env,
            capture_output=True,
            text=True,
            timeout=600,
        )

    first = run()
    assert first.returncode == 0, first.stderr
    assert first.stdout.startswith(str(package)) and list((tmp_path / "cache").rglob("*.nbc"))
    # the kernels ran: |P - B| with B = GT = 0
    assert float(first.stdout.split()[-1]) == pytest.approx(0.25, rel=1e-15)
    kinematics = package / "generated" / "kinematics.py"
    text = kinematics.read_text()
    assert "l[i] = (np.sqrt(" in text
    kinematics.write_text(text.replace("l[i] = (np.sqrt(", "l[i] = 1.001*(np.sqrt(", 1))
    second = run()
    assert second.returncode != 0
    assert "StaleGeneratedCode" in second.stderr and "kinematics.py edited" in second.stderr
    assert "make derive" in second.stderr


def _other_pythons():
    """Other CPython 3.10+ interpreters on this machine (pyenv's or on PATH), for the check
    below."""
    here = f"{sys.version_info.major}.{sys.version_info.minor}"
    found = {}
    for minor in range(10, 15):
        pyenv = sorted(Path.home().glob(f".pyenv/versions/3.{minor}.*/bin/python3"))
        path = str(pyenv[-1]) if pyenv else shutil.which(f"python3.{minor}")
        if path and here != f"3.{minor}":
            found[f"3.{minor}"] = path
    return found


@pytest.mark.parametrize(
    "version",
    sorted(_other_pythons())
    or [
        pytest.param(
            "none", marks=pytest.mark.skip(reason="no other CPython 3.10+ on this machine")
        )
    ],
)
def test_derivation_hash_is_the_same_on_other_pythons(version):
    """A wheel installed on another Python computes the derivation hash of its shipped derive/
    sources: it must be this one, or the runtime would refuse its own generated code."""
    script = (
        "import importlib.util as u, sys; s = u.spec_from_file_location('fp', sys.argv[1]); "
        "m = u.module_from_spec(s); s.loader.exec_module(m); print(m.derivation_hash())"
    )
    done = subprocess.run(
        [_other_pythons()[version], "-c", script, str(ROOT / "derive" / "fingerprint.py")],
        capture_output=True,
        text=True,
        timeout=60,
    )
    if done.returncode != 0 and "pyenv" in done.stderr:
        pytest.skip(
            f"python{version} is a pyenv shim without an interpreter: {done.stderr.strip()}"
        )
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == derivation_hash()
