"""Timings of the linearizations: microseconds per linearization (best of several repeats).

``run()`` prints, for the model (12 states, forces in: ``Model.linearize``) and the machine
(``analysis.linearization.linearize_machine``; dynamic: 18 states, static: 12; voltages in),
the time of the public call from Python (input checks, the model's pose, reach and
conditioning checks, the compiled chain rule on 12 complex-step directional derivatives) and
of the compiled kernel alone (``model.derivatives.model_linearization``,
``machine.derivatives.machine_linearization``), and the time of the modes (numpy's eig) and of
a frequency response at 251 frequencies (through python-control).
"""

import numpy as np

from benchmarks.timing import best
from stewart_sim.model.kernels import COMPLEX_TERMS


def run():
    from stewart_sim import Model
    from stewart_sim.model.derivatives import model_linearization
    from stewart_sim.model.sampling import random_state_arrays
    from stewart_sim.presets import paper

    print("\n== linearization (exact: complex-step terms, chain rule in compiled code)")
    model = Model("A", "exact", "lumped", params=paper.params())
    xs, xds = random_state_arrays(0, model.params.home_pose, 1)
    x, xd = xs[0], xds[0]
    forces = model.inverse_dynamics(x, xd, np.zeros(6))
    A, B = np.empty((12, 12)), np.empty((12, 6))
    model.linearize(x, xd, forces)
    t_call = best(lambda: model.linearize(x, xd, forces), number=200)
    t_kernel = best(
        lambda: model_linearization(model.compiled_with(*COMPLEX_TERMS), x, xd, forces, A, B),
        number=200,
    )
    print(
        f"{'Model.linearize':>34}: {t_call * 1e6:8.1f} us from Python, "
        f"{t_kernel * 1e6:8.1f} us compiled kernel"
    )
    for electrical in ("dynamic", "static"):
        bench_machine(model, electrical)


def bench_machine(model, electrical):
    """The line of the machine with the ``electrical`` option."""
    from stewart_sim import Machine
    from stewart_sim.analysis import linearization as lin
    from stewart_sim.machine.derivatives import machine_linearization

    machine = Machine(model, electrical=electrical)
    system = lin.linearize_machine(machine)
    n = system.A.shape[0]
    p = system.operating_point
    A, B, C, D = np.empty((n, n)), np.empty((n, 6)), np.empty((12, n)), np.empty((12, 6))
    xdd, f = np.empty(6), np.empty(6)

    def kernel():
        machine_linearization(
            machine.compiled, p.x, p.xd, p.current, p.voltage, p.wrench, A, B, C, D, xdd, f
        )

    t_call = best(lambda: lin.linearize_machine(machine), number=200)
    t_kernel = best(kernel, number=200)
    t_modes = best(lambda: lin.modes(system), number=50)
    lin.frequency_response(system)  # imports python-control
    t_response = best(lambda: lin.frequency_response(system), number=20)
    print(
        f"{'linearize_machine (' + electrical + ')':>34}: {t_call * 1e6:8.1f} us from Python, "
        f"{t_kernel * 1e6:8.1f} us compiled kernel; modes {t_modes * 1e6:.0f} us, "
        f"frequency response (251 frequencies) {t_response * 1e3:.2f} ms"
    )


if __name__ == "__main__":
    run()
