"""Batched inverse dynamics (stewart_sim.sizing): microseconds per sample, best of several repeats.

``run()`` prints, for two model forms, the compiled loop's time per sample (forces, their rates
by complex step, currents, voltages, joint angles, the conditioning check), the same samples'
forces alone through ``Model.inverse_dynamics`` from Python, and the sizing report's time.
"""
import numpy as np

from benchmarks.timing import best


def run(n=20000):
    from stewart_sim import Machine, Model, sizing
    from stewart_sim.paper import EXPERIMENTS
    print("\n== batched inverse dynamics (stewart_sim.sizing), the pose trajectory of Exp. 2 [68]")
    for form in (("A", "exact"), ("B", "paper")):
        machine = Machine(Model(*form))
        t = np.linspace(0.0, 2.0, n)
        x, xd, xdd, xddd = EXPERIMENTS[2].evaluate(t, order=3)
        sizing.inverse_dynamics(machine, t[:2], x[:2], xd[:2], xdd[:2], xddd[:2])
        batched = best(lambda: sizing.inverse_dynamics(machine, t, x, xd, xdd, xddd)) / n
        m, k = machine.model, min(n, 2000)
        single = best(lambda: [m.inverse_dynamics(x[i], xd[i], xdd[i]) for i in range(k)], repeat=3) / k
        result = sizing.inverse_dynamics(machine, t, x, xd, xdd, xddd)
        report = best(lambda: sizing.sizing_report(result)) / n
        print(f"{m!r}: {batched * 1e6:.2f} us per sample batched (F, dF/dt, i, di/dt, V, joints); "
              f"Model.inverse_dynamics (F only) from Python {single * 1e6:.1f} us; "
              f"sizing_report {report * 1e6:.3f} us per sample")


if __name__ == "__main__":
    run()
