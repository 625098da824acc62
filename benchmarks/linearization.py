"""Timings of stewart_sim.linearization: microseconds per linearization (best of several repeats).

``run()`` prints, for the model (12 states, forces in) and the machine (dynamic: 18 states,
static: 12; voltages in), the time of the public call from Python (input checks, the model's
pose and reach checks, the compiled chain rule on 12 complex-step directional derivatives)
and of the compiled kernel alone, and the time of the modes (numpy's eig) and of a frequency
response at 251 frequencies.
"""

import numpy as np

from benchmarks.timing import best


def run():
    from stewart_sim import Machine, Model
    from stewart_sim import linearization as lin
    from stewart_sim.sampling import random_state_arrays

    print("\n== linearization (exact: complex-step terms, chain rule in compiled code)")
    model = Model("A", "exact", "lumped")
    xs, xds = random_state_arrays(0, model.params.home_pose, 1)
    x, xd = xs[0], xds[0]
    forces = model.inverse_dynamics(x, xd, np.zeros(6))
    A, B = np.empty((12, 12)), np.empty((12, 6))
    lin.linearize_model(model, x, xd, forces)
    t_call = best(lambda: lin.linearize_model(model, x, xd, forces), number=200)
    t_kernel = best(lambda: lin.model_linearization(model.data, x, xd, forces, A, B), number=200)
    print(f"{'linearize_model':>34}: {t_call * 1e6:8.1f} us from Python, {t_kernel * 1e6:8.1f} us compiled kernel")
    for electrical in ("dynamic", "static"):
        machine = Machine(model, electrical=electrical)
        system = lin.linearize_machine(machine)
        n = system.A.shape[0]
        point = system.operating_point
        A, B, C, D = np.empty((n, n)), np.empty((n, 6)), np.empty((12, n)), np.empty((12, 6))
        xdd, f = np.empty(6), np.empty(6)
        t_call = best(lambda: lin.linearize_machine(machine), number=200)
        t_kernel = best(lambda: lin.machine_linearization(machine.data, point.x, point.xd, point.current,
                                                          point.voltage, A, B, C, D, xdd, f), 200)
        t_modes = best(lambda: lin.modes(system), number=50)
        t_response = best(lambda: lin.frequency_response(system), number=20)
        print(f"{'linearize_machine (' + electrical + ')':>34}: {t_call * 1e6:8.1f} us from Python, "
              f"{t_kernel * 1e6:8.1f} us compiled kernel; modes {t_modes * 1e6:.0f} us, "
              f"frequency response (251 frequencies) {t_response * 1e3:.2f} ms")


if __name__ == "__main__":
    run()
