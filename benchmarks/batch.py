"""Many simulations at once (stewart_sim.machine.batch): the batch against one by one, side by
side."""

import numpy as np

from benchmarks.timing import best
from stewart_sim import Machine, Model, RunOptions, simulate_many
from stewart_sim.presets import paper


def run(n_runs=8, n_steps=20000, dt=1e-5):
    print(
        f"\n== {n_runs} runs of {n_steps} steps (dynamic, dt {dt:g} s, Model A/paper): "
        "simulate_many against one by one"
    )
    machine = Machine(Model("A", "paper", params=paper.params()))
    volts = [np.full((n_steps, 6), 0.2 * (k + 1)) for k in range(n_runs)]
    options = RunOptions(record_every=100, progress=False)  # what simulate_many gives each run
    machine.simulate(volts[0][:10], dt)
    one_by_one = best(lambda: [machine.simulate(v, dt, options=options) for v in volts], repeat=3)
    per_step = one_by_one / (n_runs * n_steps)
    print(f"one by one: {one_by_one:.2f} s ({per_step * 1e6:.2f} us per step)")
    for workers in (1, 2):
        seconds = best(
            lambda w=workers: simulate_many(machine, volts, dt, options=options, workers=w),
            repeat=3,
        )
        print(
            f"simulate_many, {workers} worker{'s' * (workers > 1)}: {seconds:.2f} s "
            f"({seconds / one_by_one:.2f}x the one-by-one time)"
        )


if __name__ == "__main__":
    run()
