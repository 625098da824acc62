"""Batched inverse dynamics (stewart_sim.analysis.sizing): microseconds per sample, best of
several repeats.

``run()`` prints, for two model forms, the compiled loop's time per sample (forces, their rates
by complex step, currents, voltages, joint angles, the conditioning check), the same samples'
forces alone through ``Model.inverse_dynamics`` from Python, and the sizing report's time
(checked against the default leg loop's 60 V limit, as the report did before it stopped
taking the limit from the machine).
"""

import numpy as np

from benchmarks.timing import best


def run(n=20000):
    print(
        "\n== batched inverse dynamics (stewart_sim.analysis.sizing), the pose trajectory of "
        "Exp. 2 [68]"
    )
    for form in (("A", "exact"), ("B", "paper")):
        bench_form(form, n)


def bench_form(form, n):
    """The line of the model form (jacobian, angular_velocity), n samples."""
    from stewart_sim import LegLoop, Machine, Model
    from stewart_sim.analysis import sizing
    from stewart_sim.presets import paper

    machine = Machine(Model(*form, params=paper.params()))
    t = np.linspace(0.0, 2.0, n)
    x, xd, xdd, xddd = paper.EXPERIMENTS[2].evaluate(t, order=3)
    sizing.inverse_dynamics(machine, t[:2], x[:2], xd[:2], xdd[:2], xddd[:2])
    batched = best(lambda: sizing.inverse_dynamics(machine, t, x, xd, xdd, xddd)) / n
    m, k = machine.model, min(n, 2000)
    single = best(lambda: [m.inverse_dynamics(x[i], xd[i], xdd[i]) for i in range(k)], repeat=3)
    result = sizing.inverse_dynamics(machine, t, x, xd, xdd, xddd)
    voltage_limit = LegLoop().voltage_limit
    report = best(lambda: sizing.sizing_report(result, voltage_limit)) / n
    print(
        f"{m!r}: {batched * 1e6:.2f} us per sample batched (F, dF/dt, i, di/dt, V, joints); "
        f"Model.inverse_dynamics (F only) from Python {single / k * 1e6:.1f} us; "
        f"sizing_report {report * 1e6:.3f} us per sample"
    )


if __name__ == "__main__":
    run()
