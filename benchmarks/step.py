"""One RK4 step of the mechanical model against one MuJoCo step of the exported MJCF model,
measured side by side in one process, in alternating rounds (shared, noisy machines).

``Model.rk4`` takes four evaluations of the dynamics per step (compiled, no Python per step);
MuJoCo's step (``mujoco.mj_step`` with ``nstep``, no Python per step either) integrates the
MJCF that ``io.mjcf.export_mjcf`` writes for the same machine, with its closed-loop constraints.
The ratio of each round is printed, and that of the best times.
"""

import numpy as np

from benchmarks.timing import best

STEPS = 20000
ROUNDS = 5


def run(steps=STEPS, rounds=ROUNDS):
    from stewart_sim import Model
    from stewart_sim.presets import paper

    print(f"\n== one RK4 step of the mechanical model against MuJoCo's step ({steps} steps)")
    model = Model("A", "exact", params=paper.params())
    x, zero = np.array(model.params.home_pose), np.zeros(6)
    model.rk4(x, zero, zero, 1e-4, 10)

    def ours():
        model.rk4(x, zero, zero, 1e-4, steps)

    try:
        import mujoco

        from stewart_sim.io.mjcf import export_mjcf
    except ImportError:
        t = best(ours, repeat=rounds) / steps
        print(f"Model.rk4: {t * 1e6:.2f} us per step (mujoco is not installed: no comparison)")
        return
    mj_model = mujoco.MjModel.from_xml_string(export_mjcf(model, actuators=False))
    data = mujoco.MjData(mj_model)

    def theirs():
        mujoco.mj_resetDataKeyframe(mj_model, data, 0)
        mujoco.mj_step(mj_model, data, nstep=steps)

    theirs()
    mine, their = [], []
    for _ in range(rounds):
        mine.append(best(ours, repeat=1) / steps)
        their.append(best(theirs, repeat=1) / steps)
    ratios = [t / m for m, t in zip(mine, their, strict=True)]
    print(
        f"Model.rk4 {min(mine) * 1e6:.2f} us per step, mujoco.mj_step {min(their) * 1e6:.2f} us "
        f"(MuJoCo {min(their) / min(mine):.1f}x slower at the best times; per round "
        + ", ".join(f"{r:.1f}x" for r in ratios)
        + f"; timestep {mj_model.opt.timestep:g} s, {mj_model.nv} degrees of freedom)"
    )


if __name__ == "__main__":
    run()
