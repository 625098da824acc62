"""python -m benchmarks [--skip-derive]: the figures of `make bench`, printed, not asserted.

Timings are the best of several repeats on this machine; ratios are measured side by side
in the same run.  Compile times run in a fresh process with an empty numba cache.
"""

import argparse
import os
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import numpy as np

from benchmarks.timing import best

ROOT = Path(__file__).resolve().parent.parent


def section(title):
    print(f"\n== {title}")


def bench_derive():
    section("derivation (python -m stewart_sim.derive into a temporary folder)")
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        subprocess.run(
            [sys.executable, "-m", "stewart_sim.derive", "--out", tmp],
            cwd=ROOT,
            check=True,
            stdout=subprocess.DEVNULL,
        )
        print(f"make derive: {time.perf_counter() - t0:.1f} s")


def bench_operation_counts():
    import importlib

    from stewart_sim.model.kernels import dispatch, kinematics

    section("operations after CSE, per kernel (one leg or the platform)")
    for module in [kinematics] + [
        importlib.import_module(f"stewart_sim.generated.{m}") for m in dispatch.MODULES
    ]:
        counts = ", ".join(f"{k} {n}" for k, n in module.OPERATION_COUNTS.items())
        print(f"{module.__name__.split('.')[-1]:>15}: {counts}")


COMPILE_SCRIPT = textwrap.dedent("""
    import time, numpy as np
    t0 = time.perf_counter()
    from stewart_sim import Model
    from stewart_sim.presets import paper
    m = Model({form}, params=paper.params())
    x = m.params.home_pose
    m.forward_dynamics(x, np.zeros(6), np.zeros(6))
    m.rk4(x, np.zeros(6), np.zeros(6), 1e-3, 2)
    print(time.perf_counter() - t0)
""")


def bench_compile():
    section("numba compile (fresh process, forward dynamics + RK4 of the mechanical model)")
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache, STEWART_SIM_CACHE_DIR=cache)  # an empty cache
        script = COMPILE_SCRIPT.format(form='"A", "exact"')

        def start():
            return float(
                subprocess.run(
                    [sys.executable, "-c", script],
                    env=env,
                    check=True,
                    capture_output=True,
                    text=True,
                ).stdout
            )

        cold, cached = start(), start()
    print(
        f"Model('A', 'exact'): cold {cold:.1f} s (the dispatch compiles this form's kernels only), "
        f"cached start {cached:.2f} s"
    )


def random_states(model, n_states=64, seed=0):
    """Poses within +-20 mm and +-10 deg of home and rates within 0.05 m/s, 0.5 rad/s."""
    from stewart_sim.model.sampling import random_state_arrays

    return random_state_arrays(seed, model.params.home_pose, n_states)


def bench_kernels(model, n=20000):
    from benchmarks import loops
    from stewart_sim.model.kernels import KERNEL_FIELDS

    section(f"per-call times, {model!r}")
    data = model.compiled_with(*KERNEL_FIELDS)
    form, b, gt, platform, leg, *_ = data
    xs, xds = random_states(model)
    qs = loops.pose_rows(xs)
    x, xd = xs[0], xds[0]
    F = model.inverse_dynamics(x, xd, np.zeros(6))
    rows = [
        (
            "leg_terms (one leg)",
            lambda: loops.time_leg_terms(data, 1, qs, xds),  # from Python, one call
            lambda k: loops.time_leg_terms(data, k, qs, xds),
        ),
        (
            "platform_terms",
            lambda: loops.time_platform_terms(data, 1, qs, xds),  # from Python, one call
            lambda k: loops.time_platform_terms(data, k, qs, xds),
        ),
        (
            "coriolis matrix (platform + 6 legs)",
            lambda: model.coriolis_matrix(x, xd),
            lambda k: loops.time_coriolis_matrix(data, k, xs, xds),
        ),
        (
            "forward_dynamics",
            lambda: model.forward_dynamics(x, xd, F),
            lambda k: loops.time_forward_dynamics(data, k, xs, xds, F),
        ),
        (
            "leg_machine_terms (fused, with Jdot Xd)",
            None,
            lambda k: loops.time_leg_fused_jdot(data, k, qs, xds),
        ),
        (
            "leg_terms + leg_jacobian_dot (split)",
            None,
            lambda k: loops.time_leg_split_jdot(data, k, qs, xds),
        ),
        (
            "six legs: 6 x leg_machine_terms",
            None,
            lambda k: loops.time_six_leg_calls(data, k, qs, xds),
        ),
        (
            "six legs: legs_machine_terms (lanes)",
            None,
            lambda k: loops.time_legs_kernel(data, k, qs, xds),
        ),
    ]
    for name, python_call, compiled_loop in rows:
        compiled_loop(1)
        jit = best(lambda loop=compiled_loop: loop(n)) / n
        line = f"{name:>40}: {jit * 1e6:8.3f} us in a compiled loop"
        if python_call is not None:
            python_call()
            py = best(lambda call=python_call: [call() for _ in range(2000)]) / 2000
            line += f", {py * 1e6:8.2f} us from Python"
        print(line)


def bench_rk4(model, n=20000):
    section(f"RK4 of the mechanical model, {model!r}")
    x0 = model.params.home_pose
    F = model.inverse_dynamics(x0, np.zeros(6), np.zeros(6))
    model.rk4(x0, np.zeros(6), F, 1e-4, 1)
    t = best(lambda: model.rk4(x0, np.zeros(6), F, 1e-4, n), repeat=3)
    print(f"{n / t:,.0f} steps/s, {t / n * 1e6:.2f} us per step")


def bench_lambdify(model):
    import sympy as sp

    from benchmarks import loops
    from stewart_sim.derive import kernels
    from stewart_sim.derive.symbols import GT, LEG_PARAMETERS, PLATFORM_PARAMETERS, B, X, Xd

    section("baseline: the same M, V_m, G through sympy.lambdify (numpy), platform + 6 legs")
    t0 = time.perf_counter()
    leg_q = kernels.leg_quantities(model.jacobian_variant, model.angular_velocity)
    plat_q = kernels.platform_quantities(model.angular_velocity)
    args = (
        list(X) + list(Xd) + list(B) + list(GT) + list(PLATFORM_PARAMETERS) + list(LEG_PARAMETERS)
    )
    leg_f = sp.lambdify(args, [leg_q["M"], leg_q["V"], leg_q["G"]], "numpy", cse=True)
    plat_f = sp.lambdify(args, [plat_q["M"], plat_q["V"], plat_q["G"]], "numpy", cse=True)
    print(f"building the lambdified functions: {time.perf_counter() - t0:.1f} s")
    p = model.params
    from stewart_sim.model.kernels import KERNEL_FIELDS

    data = model.compiled_with(*KERNEL_FIELDS)
    platform, leg = data.platform, data.leg

    def lambdified():
        values = plat_f(*x, *xd, *p.base_joints[0], *p.platform_joints[0], *platform, *leg)
        M, V, G = (np.array(v, dtype=float) for v in values)
        for i in range(6):
            Mi, Vi, Gi = leg_f(*x, *xd, *p.base_joints[i], *p.platform_joints[i], *platform, *leg)
            M, V, G = M + Mi, V + Vi, G + np.ravel(Gi)
        return M, V, G

    xs, xds = random_states(model)
    x, xd = xs[0], xds[0]
    M, V, G = lambdified()
    assert np.allclose(M, model.mass_matrix(x)) and np.allclose(V, model.coriolis_matrix(x, xd))

    def compiled():
        return model.mass_matrix(x), model.coriolis_matrix(x, xd), model.gravity(x)

    t_lamb = best(lambda: [lambdified() for _ in range(20)]) / 20
    t_python = best(lambda: [compiled() for _ in range(500)]) / 500
    loops.time_mass_coriolis_gravity(data, 1, xs, xds)
    t_loop = best(lambda: loops.time_mass_coriolis_gravity(data, 20000, xs, xds)) / 20000
    print(f"lambdify: {t_lamb * 1e6:.0f} us per evaluation of M, V_m, G")
    print(
        f"generated kernels, three Model calls from Python: {t_python * 1e6:.1f} us "
        f"({t_lamb / t_python:.0f}x)"
    )
    print(f"generated kernels in a compiled loop: {t_loop * 1e6:.2f} us ({t_lamb / t_loop:.0f}x)")


def bench_machine(params):
    from benchmarks import loops
    from stewart_sim.app.runs import reference_lengths, run_experiment
    from stewart_sim.machine import Machine, RunOptions, Start
    from stewart_sim.model import Model
    from stewart_sim.presets.paper import DEFAULT_OMEGA, EXPERIMENTS

    section("the whole machine (18 states + integrated legs), lumped legs")
    mach = Machine(Model("A", "paper", params=params), electrical="dynamic")
    xs, xds = random_states(mach.model)
    ys = np.array(
        [mach.initial_state(Start(x, xd, np.full(6, 0.5))) for x, xd in zip(xs, xds, strict=True)]
    )
    loops.time_machine_derivative(mach.compiled, 1, ys, np.ones(6))
    n = 20000
    t = best(lambda: loops.time_machine_derivative(mach.compiled, n, ys, np.ones(6))) / n
    print(f"right-hand side in a compiled loop: {t * 1e6:.2f} us")
    volts = np.ones((20000, 6))
    mach.simulate(volts[:10], 1e-5)
    every_100 = RunOptions(record_every=100)
    t = best(lambda: mach.simulate(volts, 1e-5, options=every_100), repeat=3) / len(volts)
    print(f"RK4 step of the full machine: {t * 1e6:.2f} us ({1 / t:,.0f} steps/s)")
    sim_a = {"Sim-A": ("A", "paper")}
    for electrical, dt in (("dynamic", 1e-5), ("static", 5e-4)):
        for number in EXPERIMENTS:

            def experiment(number=number, dt=dt, electrical=electrical):
                return run_experiment(number, dt=dt, electrical=electrical, simulations=sim_a)

            experiment()
            t = best(experiment, repeat=2)
            print(
                f"experiment {number}, {electrical}, dt {dt:g} s: {t:.3f} s for one simulation "
                "of 2 s"
            )

    section(
        "experiment 3: fixed-step RK4 against solve_ivp (Radau), static electrical, 0.5 ms steps"
    )
    dt = 5e-4
    static = Machine(Model("A", "paper", params=params), electrical="static")
    ref = reference_lengths(static.model, 3, np.arange(int(2.0 / dt)) * dt, DEFAULT_OMEGA)
    every_20 = RunOptions(record_every=20)
    truth = static.track(
        ref, dt, options=RunOptions(record_every=20, method="Radau", rtol=1e-11, atol=1e-13)
    ).leg_lengths_integrated
    t_rk4 = best(lambda: static.track(ref, dt, options=every_20), repeat=3)
    err_rk4 = np.abs(static.track(ref, dt, options=every_20).leg_lengths_integrated - truth).max()
    print(f"RK4: {t_rk4:.3f} s, max leg-length error {err_rk4:.1e} m")
    for rtol in (1e-5, 1e-7, 1e-9):
        t0 = time.perf_counter()
        res = static.track(
            ref,
            dt,
            options=RunOptions(record_every=20, method="Radau", rtol=rtol, atol=rtol * 1e-3),
        )
        t = time.perf_counter() - t0
        err = np.abs(res.leg_lengths_integrated - truth).max()
        print(f"Radau rtol {rtol:g}: {t:.2f} s, error {err:.1e} m ({t / t_rk4:.0f}x the RK4 time)")


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__)
    parser.add_argument("--skip-derive", action="store_true", help="do not time the derivation")
    args = parser.parse_args(argv)
    from stewart_sim import Model
    from stewart_sim.presets import paper

    if not args.skip_derive:
        bench_derive()
    bench_operation_counts()
    bench_compile()
    params = paper.params()
    model = Model("A", "exact", "lumped", params=params)
    bench_kernels(model)
    bench_kernels(Model("B", "paper", "lumped", params=params))
    bench_rk4(model)
    bench_lambdify(model)
    bench_machine(params)
    from benchmarks import (
        batch,
        batched_kernels,
        linearization,
        llvm_kernels,
        paths,
        sizing,
        step,
        sweep,
        toolkit,
        workspace,
    )

    paths.run()
    llvm_kernels.run()
    step.run()

    batch.run()
    sweep.run()
    batched_kernels.run()
    toolkit.run()
    workspace.run()
    sizing.run()
    linearization.run()


if __name__ == "__main__":
    main()
