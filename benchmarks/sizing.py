"""Batched inverse dynamics (stewart_sim.sizing): microseconds per sample, best of several repeats.

``run()`` prints, for two model forms, the compiled loop's time per sample (forces, their rates
by complex step, currents, voltages, joint angles, the conditioning check), the same samples'
forces alone through ``Model.inverse_dynamics`` from Python, and the sizing report's time.
"""
import math
import time

import numpy as np


def _best(fn, repeat=5):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def _experiment_2(home, t, w=math.pi):
    """The pose trajectory of the paper's Exp. 2 [68] (mm and degrees about home) and its three
    time derivatives, analytic: each term a sin(k w t + phase)."""
    mm, deg = 1e-3, math.pi / 180
    terms = [(0, 5 * mm, 1, 0.0), (1, 5 * mm, 1, math.pi / 2), (2, 1 * mm, 1, 0.0),
             (3, 10 * deg, 2, math.pi / 2), (4, 10 * deg, 2, 0.0), (5, 10 * deg, 2, math.pi / 2)]
    out = [np.tile(home, (len(t), 1))] + [np.zeros((len(t), 6)) for _ in range(3)]
    for j, a, k, phase in terms:
        for order in range(4):
            out[order][:, j] += a * (k * w)**order * np.sin(k * w * t + phase + order * math.pi / 2)
    return out


def run(n=20000):
    from stewart_sim import Machine, Model, sizing
    print("\n== batched inverse dynamics (stewart_sim.sizing), Exp. 2 trajectory")
    for form in (("A", "exact"), ("B", "paper")):
        machine = Machine(Model(*form))
        t = np.linspace(0.0, 2.0, n)
        x, xd, xdd, xddd = _experiment_2(machine.model.params.home_pose, t)
        sizing.inverse_dynamics(machine, t[:2], x[:2], xd[:2], xdd[:2], xddd[:2])
        batched = _best(lambda: sizing.inverse_dynamics(machine, t, x, xd, xdd, xddd)) / n
        m, k = machine.model, min(n, 2000)
        single = _best(lambda: [m.inverse_dynamics(x[i], xd[i], xdd[i]) for i in range(k)], repeat=3) / k
        result = sizing.inverse_dynamics(machine, t, x, xd, xdd, xddd)
        report = _best(lambda: sizing.sizing_report(result)) / n
        print(f"{m!r}: {batched * 1e6:.2f} us per sample batched (F, dF/dt, i, di/dt, V, joints); "
              f"Model.inverse_dynamics (F only) from Python {single * 1e6:.1f} us; "
              f"sizing_report {report * 1e6:.3f} us per sample")


if __name__ == "__main__":
    run()
