"""Forward kinematics and the controllers in the loop, printed: best of repeats."""

import numpy as np

from benchmarks.timing import best
from stewart_sim import Machine, Model, mechanics, paper
from stewart_sim.controllers import CONTROLLERS


def bench_forward_kinematics(n=20000):
    print("\n== forward kinematics (Model.forward_kinematics: Newton with the exact dl/dX), the paper's platform")
    model = Model()
    t = np.arange(n) * 1e-4
    along = paper.EXPERIMENTS[3].poses(t)                     # consecutive poses 0.1 ms apart
    rng = np.random.default_rng(0)
    scattered = model.params.home_pose + rng.uniform(-1, 1, (n, 6)) * [0.02, 0.02, 0.02, 0.17, 0.17, 0.17]
    out, status = np.empty((n, 6)), np.empty(n, dtype=np.int64)
    data = model.kinematic_data
    for name, poses, start in (("along experiment 3, each from the last", along, along[0]),
                               ("random poses (+-20 mm, +-10 deg), each from the last", scattered,
                                model.params.home_pose)):
        lengths = model.leg_lengths(poses)
        mechanics.forward_kinematics_along(data, lengths[:2], start, out[:2], status[:2])
        seconds = best(lambda: mechanics.forward_kinematics_along(data, lengths, start, out, status))
        print(f"{name}: {seconds / n * 1e6:.2f} us per solve compiled, {status.mean():.2f} Newton iterations, "
              f"round trip {np.abs(out - poses).max():.1e}")
    lengths = model.leg_lengths(along[:200])
    seconds = best(lambda: [model.forward_kinematics(row) for row in lengths]) / len(lengths)
    print(f"one solve from Python (from home, checks included): {seconds * 1e6:.1f} us")


def bench_controllers(n_steps=20000, dt=1e-5):
    print(f"\n== controllers in the loop: Exp. 2, Model A/paper, dynamic, dt {dt:g} s, {n_steps} steps")
    machine = Machine(Model("A", "paper"))
    trajectory = paper.EXPERIMENTS[2]
    names = [name for name in CONTROLLERS if name != "open-loop"]
    times = {}
    for name in names:
        machine.track(trajectory, dt, controller=name, n_steps=10)
        times[name] = best(lambda: machine.track(trajectory, dt, controller=name, n_steps=n_steps,
                                                  record_every=100), repeat=3) / n_steps
    for name in names:
        period = CONTROLLERS[name].gains().sample_period
        every = "every step" if period is None else f"sampled every {period * 1e3:g} ms"
        print(f"{name:>16} ({every}): {times[name] * 1e6:.2f} us per step, "
              f"{times[name] / times['leg-loop']:.2f}x the leg loop")


def run():
    bench_forward_kinematics()
    bench_controllers()
