"""Forward kinematics and the controllers in the loop, printed: best of repeats."""

import numpy as np

from benchmarks.timing import best, best_with_result
from stewart_sim import Machine, Model, RunOptions
from stewart_sim.core.codes import Status
from stewart_sim.machine.controllers import CONTROLLERS
from stewart_sim.model import mechanics
from stewart_sim.presets import paper


def bench_forward_kinematics(n=20000):
    print(
        "\n== forward kinematics (Model.forward_kinematics: Newton with the exact dl/dX), "
        "the paper's platform"
    )
    model = Model(params=paper.params())
    t = np.arange(n) * 1e-4
    along = paper.EXPERIMENTS[3].poses(t)  # consecutive poses 0.1 ms apart
    rng = np.random.default_rng(0)
    box = np.array([0.02, 0.02, 0.02, 0.17, 0.17, 0.17])
    scattered = model.params.home_pose + rng.uniform(-1, 1, (n, 6)) * box
    out, status = np.empty((n, 6)), np.empty(n, dtype=np.int64)
    kinematic = model.kinematic
    for name, poses, start in (
        ("along experiment 3, each from the last", along, along[0]),
        ("random poses (+-20 mm, +-10 deg), each from the last", scattered, model.params.home_pose),
    ):
        lengths = model.leg_lengths(poses)
        mechanics.forward_kinematics_along(kinematic, lengths[:2], start, out[:2], status[:2])

        def solve(lengths=lengths, start=start):
            return mechanics.forward_kinematics_along(kinematic, lengths, start, out, status)

        seconds, failed = best_with_result(solve, repeat=5)
        solved = n if failed < 0 else failed + 1  # the solves stop at the first failure
        converged = int(np.count_nonzero(status[:solved] == Status.OK))
        print(
            f"{name}: {seconds / n * 1e6:.2f} us per solve compiled, {converged}/{n} converged"
            + ("" if failed < 0 else f" (stopped at row {failed}: {Status(status[failed]).name})")
            + f", round trip {np.abs(out[:solved] - poses[:solved]).max():.1e}"
        )
    lengths = model.leg_lengths(along[:200])
    seconds = best(lambda: [model.forward_kinematics(row) for row in lengths]) / len(lengths)
    print(f"one solve from Python (from home, checks included): {seconds * 1e6:.1f} us")


def bench_controllers(n_steps=20000, dt=1e-5):
    print(
        f"\n== controllers in the loop: Exp. 2, Model A/paper, dynamic, dt {dt:g} s, "
        f"{n_steps} steps"
    )
    machine = Machine(Model("A", "paper", params=paper.params()))
    trajectory = paper.EXPERIMENTS[2]
    names = [name for name in CONTROLLERS if name != "open-loop"]
    options = RunOptions(record_every=100)
    times = {}
    for name in names:
        machine.track(trajectory, dt, controller=name, n_steps=10)

        def track(name=name):
            return machine.track(trajectory, dt, name, n_steps=n_steps, options=options)

        times[name] = best(track, repeat=3) / n_steps
    for name in names:
        period = CONTROLLERS[name].gains().sample_period
        every = "every step" if period is None else f"sampled every {period * 1e3:g} ms"
        print(
            f"{name:>16} ({every}): {times[name] * 1e6:.2f} us per step, "
            f"{times[name] / times['leg-loop']:.2f}x the leg loop"
        )


def run():
    bench_forward_kinematics()
    bench_controllers()


if __name__ == "__main__":
    run()
