"""The whole machine: actuators (derivation §7), task-space model (derivation §8), RK4 and
solve_ivp."""

import dataclasses

import numpy as np
import pytest
from scipy.linalg import expm
from test_control import LEG_LOOP, user_law

from stewart_sim import ArgumentError, Model
from stewart_sim.app.runs import reference_lengths
from stewart_sim.machine import LegLoop, Machine, RunOptions, Start, UserController
from stewart_sim.machine import loop as core
from stewart_sim.presets import paper
from stewart_sim.presets.paper import DEFAULT_OMEGA

P = paper.params()
PAPER = Model(params=P)
"""Model("A", "exact", "lumped") with the paper's parameters (what Model() was)."""


def free_actuators_params():
    """A platform of negligible mass (1e-12 kg, 1e-12 kg m^2: the smallest Params allows), massless
    legs, no gravity: each actuator runs unloaded (F = 0)."""
    return dataclasses.replace(P, platform_mass=1e-12, platform_inertia=np.full(3, 1e-12), g=0.0)


def test_unloaded_actuator_matches_closed_form():
    """Under a constant voltage from rest, leg speed and current follow the linear ODE of
    derivation §7
    (matrix exponential) to 1e-6 relative, reach the closed-form steady state, and the two time
    constants are L/R ~ 37 us and ~12 ms."""
    mach = Machine(Model(legs="massless", params=free_actuators_params()), electrical="dynamic")
    a = mach.actuator
    volts, dt, n = 2.0, 2e-6, 5000
    res = mach.simulate(np.full((n, 6), volts), dt, options=RunOptions(record_every=500))
    w = a.motor_speed_per_leg_speed
    # d/dt [ldot, i] = A [ldot, i] + b V  from  K_t i = M_a ldd + N_a ld,  L di/dt = V - R i - K_b
    # w ld
    A = np.array([[-a.N_a / a.M_a, a.K_t / a.M_a], [-a.K_b * w / a.L, -a.R / a.L]])
    bvec = np.array([0.0, volts / a.L])
    steady = -np.linalg.solve(A, bvec)
    ld = np.array([(mach.model.jacobian(x) @ xd)[0] for x, xd in zip(res.x, res.xd, strict=True)])
    for t, l_rate, i in zip(res.t, ld, res.current[:, 0], strict=True):
        expected = steady - expm(A * t) @ steady
        assert l_rate == pytest.approx(expected[0], rel=1e-6, abs=1e-12)
        assert i == pytest.approx(expected[1], rel=1e-6, abs=1e-12)
    # closed-form steady state: ld = K_t V / (R N_a + K_t K_b w), i = N_a ld / K_t
    ld_ss = a.K_t * volts / (a.R * a.N_a + a.K_t * a.K_b * w)
    assert steady[0] == pytest.approx(ld_ss, rel=1e-12)
    assert steady[1] == pytest.approx(a.N_a * ld_ss / a.K_t, rel=1e-12)
    taus = sorted(-1.0 / np.linalg.eigvals(A).real)
    assert taus[0] == pytest.approx(a.L / a.R, rel=0.02)  # 37 us
    assert taus[1] == pytest.approx(12.4e-3, rel=0.05)  # derivation §7: ~12 ms
    # all six legs alike
    assert np.allclose(res.current, res.current[:, :1], rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("jacobian", ["A", "B"])
@pytest.mark.parametrize("angular_velocity", ["exact", "paper"])
def test_spd_form_equals_papers_task_space_form(jacobian, angular_velocity):
    """Xdd of the SPD form equals M_c^-1 (tau - N_c Xd - G_c) of [59]-[65], to 1e-9 relative
    (with the end stops out of the way: the random poses reach the +-25 mm travel, and 37 mm; 45 mm
    is about the most Params allows, the 0.22 m lower leg fitting in the shortest leg)."""
    model = Model(jacobian, angular_velocity, params=dataclasses.replace(P, leg_travel=0.045))
    mach = Machine(model)
    a = mach.actuator
    rng = np.random.default_rng(3)
    for _ in range(5):
        x = P.home_pose + np.r_[rng.uniform(-0.02, 0.02, 3), np.radians(rng.uniform(-10, 10, 3))]
        xd = np.r_[rng.uniform(-0.05, 0.05, 3), rng.uniform(-0.5, 0.5, 3)]
        current = rng.uniform(-1, 1, 6)
        y = mach.initial_state(Start(x, xd, current))
        xdd = mach.derivative(y, np.zeros(6))[core.XD]
        J, Jd = model.jacobian(x), model.jacobian_dot(x, xd)
        JiT = np.linalg.inv(J.T)
        Mc = a.K_a * JiT @ model.mass_matrix(x) + a.M_a * J
        Nc = a.K_a * JiT @ model.coriolis_matrix(x, xd) + a.N_a * J + a.M_a * Jd
        Gc = a.K_a * JiT @ model.gravity(x)
        tau = a.K_t * current
        expected = np.linalg.solve(Mc, tau - Nc @ xd - Gc)
        assert np.allclose(xdd, expected, rtol=1e-9, atol=1e-9 * np.abs(expected).max())


def test_step_above_stability_limit_is_refused():
    mach = Machine(PAPER, electrical="dynamic")
    assert mach.max_step == pytest.approx(104e-6, rel=0.01)  # derivation §7: ~104 us
    with pytest.raises(ArgumentError, match="stability limit"):
        mach.simulate(np.zeros((10, 6)), 2e-4)
    static = Machine(PAPER, electrical="static")
    static.simulate(np.zeros((10, 6)), 2e-4)  # allowed without the inductance
    with pytest.raises(ArgumentError, match="stability limit"):
        static.simulate(np.zeros((10, 6)), 0.05)


def test_bad_inputs():
    with pytest.raises(ArgumentError, match="dynamic, static"):
        Machine(PAPER, electrical="quasi")
    mach = Machine(PAPER, electrical="static")
    with pytest.raises(ArgumentError, match="shape"):
        mach.simulate(np.zeros((10, 5)), 1e-4)
    with pytest.raises(ArgumentError, match="finite"):
        mach.simulate(np.full((10, 6), np.nan), 1e-4)
    with pytest.raises(ArgumentError, match="record_every"):
        mach.simulate(np.zeros((10, 6)), 1e-4, options=RunOptions(record_every=0))
    with pytest.raises(ArgumentError, match="LegLoop.kp"):
        LegLoop(kp=-1.0)


def test_rk4_converges_at_fourth_order():
    """Constant voltages (a smooth input) on the dynamic model: halving the step divides the
    error by about 16 (between 14 and 20; at larger steps, nearer the stability limit, more)."""
    mach = Machine(PAPER, electrical="dynamic")
    volts = np.array([3.0, -2.0, 1.0, 2.5, -1.5, 0.5])
    duration = 4e-3

    def final(dt):
        n = int(round(duration / dt))
        res = mach.simulate(np.tile(volts, (n, 1)), dt, options=RunOptions(record_every=n))
        return np.r_[res.x[-1], res.xd[-1], res.current[-1]]

    reference = final(6.25e-7)
    errors = [np.abs(final(dt) - reference).max() for dt in (2e-5, 1e-5, 5e-6)]
    ratios = [errors[0] / errors[1], errors[1] / errors[2]]
    assert all(14 < r < 20 for r in ratios), (errors, ratios)  # measured: 18.2, 16.9


def test_fixed_step_agrees_with_radau_on_experiment_1():
    """Experiment 1 through the leg loop: RK4 and solve_ivp (Radau, rtol 1e-10) with the same
    per-step voltages agree to 2e-11 m in leg length and 5e-8 A in current (static electrical,
    0.5 ms steps, the first 5 ms, while the loop pulls the legs off rest and the currents rise
    to 0.7 A).  Measured 5.9e-13 m and 2.0e-9 A; the difference is made in the first steps: over
    0.2 s it is 3.0e-12 m and 1.6e-8 A, no more than over 0.05 s (this test ran the whole 2 s,
    4000 steps of solve_ivp, a minute, asserting 1e-7 m and 1e-5 A).  A step of 0.25 ms instead
    (the same reference rows) changes them by 3.6e-9 m and 1e-4 A."""
    mach = Machine(Model("A", "paper", params=P), electrical="static")
    dt = 5e-4
    t = np.arange(10) * dt
    ref = reference_lengths(mach.model, 1, t, DEFAULT_OMEGA)
    rk4 = mach.track(ref, dt)
    radau = mach.track(ref, dt, options=RunOptions(method="Radau"))
    assert (
        np.abs(rk4.leg_lengths_integrated - rk4.leg_lengths_integrated[0]).max() > 3e-6
    )  # the legs move
    assert np.abs(rk4.current).max() > 0.5
    assert np.abs(rk4.leg_lengths_integrated - radau.leg_lengths_integrated).max() < 2e-11
    assert np.abs(rk4.current - radau.current).max() < 5e-8


def test_user_controller_runs_in_the_compiled_loop():
    """A user's compiled controller with the default loop's law (test_control.user_law, LEG_LOOP)
    gives the default loop's run exactly (same operations), and its gains are its own."""
    mach = Machine(PAPER, electrical="static")
    dt = 5e-4
    t = np.arange(400) * dt
    ref = reference_lengths(mach.model, 3, t, DEFAULT_OMEGA)
    every = RunOptions(record_every=10)
    builtin = mach.track(ref, dt, options=every)  # controller None: LegLoop()
    user = mach.track(
        ref,
        dt,
        UserController(user_law, n_gains=4, gains=[LEG_LOOP, *LegLoop().vector()]),
        options=every,
    )
    assert np.array_equal(builtin.x, user.x) and np.array_equal(builtin.voltage, user.voltage)
    weak = mach.track(
        ref,
        dt,
        UserController(user_law, n_gains=4, gains=[LEG_LOOP, 1000.0, 0.0, 60.0]),
        options=every,
    )
    assert np.abs(weak.x - builtin.x).max() > 1e-4
    with pytest.raises(ArgumentError, match="numba"):
        UserController(lambda *a: None, 3)
    with pytest.raises(ArgumentError, match="UserController"):
        mach.track(ref, dt, controller=user_law)
    with pytest.raises(ArgumentError, match="UserController"):
        mach.track(ref, dt, controller=np.zeros(6, dtype=[("a", float)]))


def test_user_controller_gains_are_checked_against_what_it_reads():
    """Gains shorter (or longer) than the controller declares are refused before any compiled
    code could read past them (it used to read neighbouring memory and not move): the
    UserController holding them is refused, naming UserController.gains."""
    for bad in (
        [LEG_LOOP],
        [LEG_LOOP, 1.0, 2.0, 3.0, 4.0],
        None,
        [LEG_LOOP, np.nan, 0.0, 60.0],
        ["a", "b", "c", "d"],
    ):
        with pytest.raises(ArgumentError, match="gains") as info:
            UserController(user_law, n_gains=4, gains=bad)
        assert info.value.argument == "UserController.gains"
    with pytest.raises(ArgumentError, match="gains"):
        UserController(user_law, n_gains=4)  # no gains: () for 4


def test_chunked_run_with_progress_equals_one_pass(monkeypatch):
    """The loop advanced in chunks (as for the progress bar) gives the same records bit for
    bit as one pass."""
    import stewart_sim.machine.machine as machine_module

    mach = Machine(PAPER, electrical="dynamic")
    volts = np.tile([1.0, 2.0, -1.0, 0.5, 0.0, 3.0], (2500, 1))
    one = mach.simulate(volts, 1e-5, options=RunOptions(record_every=7, progress=False))
    monkeypatch.setattr(machine_module, "CHUNK_STEPS", 333)
    chunked = mach.simulate(volts, 1e-5, options=RunOptions(record_every=7, progress=True))
    for name, series in one.arrays().items():
        assert np.array_equal(series, getattr(chunked, name)), name
    assert len(one.t) == 2500 // 7 + 2  # every 7th step, and the final state
    assert one.t[-1] == pytest.approx(2500 * 1e-5) and one.t[-2] == pytest.approx(2499 * 1e-5)


@pytest.mark.parametrize("n_steps, record_every", [(10, 3), (10, 10), (5, 50), (1, 1)])
def test_last_record_is_the_final_state(n_steps, record_every):
    """Whatever record_every, the last record is the state after the last step (it used to be
    dropped, and with record_every > n_steps only t = 0 was kept)."""
    mach = Machine(PAPER, electrical="static")
    volts = np.tile([3.0, -2.0, 1.0, 2.5, -1.5, 0.5], (n_steps, 1))
    every = mach.simulate(volts, 5e-4, options=RunOptions(record_every=1))
    sparse = mach.simulate(volts, 5e-4, options=RunOptions(record_every=record_every))
    assert sparse.t[-1] == pytest.approx(n_steps * 5e-4)
    np.testing.assert_array_equal(sparse.x[-1], every.x[-1])
    np.testing.assert_array_equal(sparse.x, every.x[mach.record_steps(n_steps, record_every)])
