"""The first run of each path a user takes: cold (an empty numba cache) and warm (loaded).

Each path runs in a fresh process, first with an empty cache folder of its own, then again with
the folder it filled; the times are wall seconds of the whole process (import included), as a
user waits for them.  Then the further paths (``FURTHER``) run once each with a copy of the
cache that the first experiment filled: what a user waits for a path taken after the first.
``python -m benchmarks.paths [NAME ...]`` runs some of them.
"""

import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

_MODEL = (
    "from stewart_sim import Model; from stewart_sim.presets import paper; import numpy as np; "
    "m = Model(params=paper.params()); "
)
PATHS = {
    "model": (
        "Model() and one forward dynamics",
        [
            sys.executable,
            "-c",
            _MODEL + "m.forward_dynamics(m.params.home_pose, np.zeros(6), np.zeros(6))",
        ],
    ),
    "experiment-1": (
        "stewart-sim experiments 1 --electrical static --dt 5e-4",
        [
            sys.executable,
            "-m",
            "stewart_sim",
            "experiments",
            "1",
            "--electrical",
            "static",
            "--dt",
            "5e-4",
            "--out",
            "{out}",
        ],
    ),
    "experiments": (
        "stewart-sim experiments (the default: all three, dynamic, 10 us)",
        [sys.executable, "-m", "stewart_sim", "experiments", "--out", "{out}"],
    ),
    "linearize": (
        "linearize_machine at home",
        [
            sys.executable,
            "-c",
            _MODEL + "from stewart_sim import Machine, linearize_machine; "
            "linearize_machine(Machine(m), m.params.home_pose, np.zeros(6))",
        ],
    ),
    "sizing": (
        "sizing of experiment 2",
        [
            sys.executable,
            "-c",
            _MODEL + "from stewart_sim import Machine; "
            "from stewart_sim.analysis import sizing; "
            "sizing.sizing_report(sizing.inverse_dynamics_of(Machine(m), "
            "paper.experiment(2, home=m.params.home_pose), np.linspace(0, 2, 201)))",
        ],
    ),
    "computed-torque": (
        "track experiment 2 with ComputedTorque (0.1 s)",
        [
            sys.executable,
            "-c",
            _MODEL + "from stewart_sim import ComputedTorque, Machine; "
            "Machine(m).track(paper.experiment(2, home=m.params.home_pose), 1e-5, "
            "ComputedTorque(), n_steps=10000)",
        ],
    ),
}
"""name -> (what it is, the command; ``{out}`` an output folder)."""


def _timed(command, cache, out):
    env = dict(os.environ, STEWART_SIM_CACHE_DIR=cache, NUMBA_CACHE_DIR=cache)
    t0 = time.perf_counter()
    done = subprocess.run(
        [part.format(out=out) for part in command],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
    )
    elapsed = time.perf_counter() - t0
    if done.returncode != 0:
        raise RuntimeError(f"{command}: exit {done.returncode}: {done.stderr[-2000:]}")
    return elapsed


FURTHER = ("linearize", "sizing", "computed-torque")
"""The paths timed after the first experiment (its cache copied)."""
BASE = "experiment-1"


def run(names=None):
    print("\n== first run of each path: cold (empty numba cache) and warm, whole process, s")
    for name in names or PATHS:
        what, command = PATHS[name]
        with tempfile.TemporaryDirectory() as cache, tempfile.TemporaryDirectory() as out:
            cold = _timed(command, cache, out)
            warm = _timed(command, cache, out)
        print(f"{name:>16}: cold {cold:7.1f}  warm {warm:6.1f}   ({what})", flush=True)
    if names:
        return
    print(f"== further paths, each with a copy of the cache that {BASE} filled, s")
    with tempfile.TemporaryDirectory() as base, tempfile.TemporaryDirectory() as out:
        _timed(PATHS[BASE][1], base, out)
        for name in FURTHER:
            with tempfile.TemporaryDirectory() as folder:
                cache = os.path.join(folder, "cache")
                shutil.copytree(base, cache)
                first = _timed(PATHS[name][1], cache, out)
            print(f"{name:>16}: first {first:6.1f}   ({PATHS[name][0]})", flush=True)


if __name__ == "__main__":
    run(sys.argv[1:] or None)
