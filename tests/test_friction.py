"""Coulomb and Stribeck friction of the actuators (derivation §7): the friction force against
numpy, the results of before friction without it, the power balance of the machine with it, a
leg under a force below and above its breakaway force, the step limit of its slope at rest, the
inverse dynamics' open-loop replay and the exact linearization with friction on."""

import dataclasses
import math

import numba
import numpy as np
import pytest
from scipy.optimize import brentq
from test_sizing import DURATION, quintic, replay_voltages, sines

from stewart_sim import ArgumentError, Machine, Model, RunOptions, Start
from stewart_sim.analysis import linearization as lin
from stewart_sim.analysis import sizing
from stewart_sim.core.codes import ControlLaw, EventRow, Status
from stewart_sim.machine import loop as core
from stewart_sim.machine.actuators import (
    RK4_STABILITY_LIMIT,
    Actuator,
)
from stewart_sim.machine.actuators import friction_force as compiled_friction_force
from stewart_sim.machine.actuators import friction_slope_at as compiled_friction_slope
from stewart_sim.presets import paper
from support import central_difference, random_states, rel_err


@numba.njit
def friction_force(act, v):
    return compiled_friction_force(act, v)


@numba.njit
def friction_slope_at(act, v):
    return compiled_friction_slope(act, v)


P = paper.params()
FRICTION = dict(
    coulomb_friction=30.0,
    stribeck_friction=20.0,
    stribeck_velocity=2e-3,
    friction_smoothing_velocity=1e-4,
)
"""A ball screw's dry friction of the order of the paper's actuator (its stall force is 1.4 kN)."""
TRAVEL = 0.045
"""Params.leg_travel (m) that keeps the end stops out of the way of the random states here (their
legs reach 22 mm from home) and of the power balance's run: about the most Params allows (the
0.22 m lower leg must fit in the shortest leg, 0.267 m - leg_travel)."""


def with_friction(params=P, **changes):
    return dataclasses.replace(params, **{**FRICTION, **changes})


def numpy_friction(v, F_c, F_s, v_s, v_eps):
    """F_f(v) = -(F_c + F_s exp(-(v/v_s)^2)) tanh(v/v_eps), N."""
    v = np.asarray(v, dtype=float)
    return -(F_c + F_s * np.exp(-((v / v_s) ** 2))) * np.tanh(v / v_eps)


# -- the force law ----------------------------------------------------------------------------
def test_params_fields_default_to_no_friction_and_are_checked():
    """The forces default to 0 (the paper has no dry friction); negative forces and non-positive
    velocities are refused, naming the field."""
    assert P.coulomb_friction == 0.0 and P.stribeck_friction == 0.0
    assert P.stribeck_velocity > 0 and P.friction_smoothing_velocity > 0
    assert (
        P.units()["coulomb_friction"] == "N" and P.units()["friction_smoothing_velocity"] == "m/s"
    )
    assert not Actuator.from_params(P).has_friction and Actuator.from_params(P).friction_pole == 0.0
    for field, value in (
        ("coulomb_friction", -1.0),
        ("stribeck_friction", -1e-9),
        ("stribeck_velocity", 0.0),
        ("friction_smoothing_velocity", -1e-4),
        ("coulomb_friction", math.nan),
    ):
        with pytest.raises(ArgumentError, match=field) as info:
            dataclasses.replace(P, **{field: value})
        assert info.value.argument == f"Params.{field}"


def test_friction_force_and_slope_against_numpy():
    """The compiled F_f(v) equals the numpy formula (1e-15 relative to F_c + F_s) from rest to
    1 m/s of either sign, opposes the motion, is odd, is F_c + F_s just off rest (breakaway) and
    tends to F_c fast; its slope equals central differences of the numpy formula (h = 1e-9 m/s:
    1e-7 relative to the largest slope) and is -(F_c + F_s)/v_eps at rest (1e-15)."""
    act = Actuator.from_params(with_friction())
    F_c, F_s, v_s, v_eps = act.F_c, act.F_s, act.v_s, act.v_eps
    v = np.r_[0.0, np.geomspace(1e-7, 1.0, 200)]
    v = np.r_[-v[::-1], v]
    compiled = np.array([friction_force(act, s) for s in v])
    expected = numpy_friction(v, F_c, F_s, v_s, v_eps)
    assert np.max(np.abs(compiled - expected)) <= 1e-15 * (F_c + F_s)
    assert np.all(compiled * v <= 0) and np.array_equal(compiled, -compiled[::-1])
    assert friction_force(act, -20 * v_eps) == pytest.approx(
        F_c + F_s * math.exp(-((20 * v_eps / v_s) ** 2)), rel=1e-15
    )
    assert friction_force(act, -1.0) == pytest.approx(F_c, rel=1e-15)
    slope = np.array([friction_slope_at(act, s) for s in v])
    h = 1e-9
    numeric = (
        numpy_friction(v + h, F_c, F_s, v_s, v_eps) - numpy_friction(v - h, F_c, F_s, v_s, v_eps)
    ) / (2 * h)
    assert rel_err(slope, numeric) < 1e-7
    assert friction_slope_at(act, 0.0) == pytest.approx(-(F_c + F_s) / v_eps, rel=1e-15)
    assert act.friction_slope == pytest.approx((F_c + F_s) / v_eps, rel=1e-15)
    assert np.max(slope) > 0  # the Stribeck force fading with speed: a negative damping there


# -- no friction: the results of before ---------------------------------------------------------
CASES = [
    (("A", "exact", "lumped"), "dynamic"),
    (("A", "exact", "lumped"), "static"),
    (("B", "paper", "two_mass"), "dynamic"),
    (("B", "paper", "two_mass"), "static"),
]
GOLDEN_RTOL = 1e-12
"""Relative to the largest entry of each block.  GOLDEN (at the end of this file) holds the values
computed by the code before friction was added (commit f7e0902), on an x86-64 Intel machine where
that code reproduced its own SHA-256 records of them bit for bit (numba 0.68.1, numpy 2.4.6); the
code with friction (and the default Params) gives the very same bits there (measured difference
0).  Another CPU, BLAS or libm changes the last bits, by ~1e-15 of each block (the 6x6 solves
amplify rounding by their conditioning, ~1e3): 1e-12 allows for that and no more, where a change
of the model's equations moves some entry by far more."""


def _results(form, electrical):
    """What GOLDEN records, computed now as it was then: Machine.derivative at 3 random states
    (its blocks Xdd, di/dt and ldd = J Xdd + Jdot Xd), the rows of the machine's A below the first
    six ([0 I 0]), and the sizing voltages and current rates at 3 of 11 samples."""
    machine = Machine(Model(*form, params=P), electrical=electrical)
    rng = np.random.default_rng(3)
    derivative = []
    for x, xd in random_states(5, machine.model.params.home_pose, 3):
        y = machine.initial_state(Start(x, xd, rng.normal(size=6)))
        dy = machine.derivative(y, 10 * rng.normal(size=6))
        np.testing.assert_array_equal(dy[core.X], y[core.XD])
        np.testing.assert_array_equal(dy[core.LENGTH_INTEGRATED], y[core.RATE_INTEGRATED])
        derivative.append(np.r_[dy[core.XD], dy[core.CURRENT], dy[core.RATE_INTEGRATED]])
    x, xd = random_states(6, machine.model.params.home_pose, 1)[0]
    A = lin.linearize_machine(machine, x, xd).A
    n = A.shape[0]
    np.testing.assert_array_equal(
        A[:6], np.hstack([np.zeros((6, 6)), np.eye(6), np.zeros((6, n - 12))])
    )
    t = np.linspace(0, 1, 11)
    xs = [
        np.tile(x, (11, 1)) + 1e-3 * np.sin(t)[:, None] * np.arange(1, 7),
        np.tile(xd, (11, 1)),
        np.ones((11, 6)) * 0.1,
        np.ones((11, 6)),
    ]
    r = sizing.inverse_dynamics(machine, t, *xs)
    samples = [0, 5, 10]
    return dict(
        derivative=np.array(derivative),
        A=A[6:],
        voltage=r.voltage[samples],
        current_rate=r.current_rate[samples],
    )


@pytest.mark.blas
@pytest.mark.parametrize(
    "form, electrical", CASES, ids=lambda v: "-".join(v) if isinstance(v, tuple) else v
)
def test_without_friction_results_are_those_of_before(form, electrical):
    """Machine.derivative, the machine's linearization and the sizing voltages and current rates
    with the default Params (no friction) are those of the code before friction was added
    (GOLDEN) to GOLDEN_RTOL of the largest entry of each block (Xdd, di/dt, ldd; the rows of A
    for Xdd and di/dt by the columns of X, Xd and i; V; di/dt); the copied blocks (dX/dt = Xd,
    the integrated lengths' rate, A's first rows [0 I 0]) exactly."""
    now, then = _results(form, electrical), GOLDEN[form, electrical]
    n = then["A"].shape[1]
    derivative_blocks = [slice(0, 6), slice(6, 12), slice(12, 18)]
    row_blocks = [slice(k, k + 6) for k in range(0, n - 6, 6)]
    column_blocks = [slice(k, k + 6) for k in range(0, n, 6)]
    checks = [("derivative", (slice(None), b)) for b in derivative_blocks]
    checks += [("A", (r, c)) for r in row_blocks for c in column_blocks]
    checks += [("voltage", ...), ("current_rate", ...)]
    for name, block in checks:
        mine, golden = now[name][block], then[name][block]
        assert mine.shape == golden.shape and mine.size > 0, (name, block)
        assert np.max(np.abs(mine - golden), initial=0.0) <= GOLDEN_RTOL * np.abs(golden).max(), (
            name,
            block,
            rel_err(mine, golden),
        )


def test_zero_forces_skip_the_friction_whatever_its_velocities():
    """With F_c = F_s = 0 the velocities do not matter (the friction is skipped, not evaluated):
    Machine.derivative is equal to the bit for the most extreme v_s and v_eps Params allows
    (1e-12 and 1e12 m/s)."""
    base = Machine(Model(params=P))
    odd = Machine(
        Model(
            params=dataclasses.replace(P, stribeck_velocity=1e-12, friction_smoothing_velocity=1e12)
        )
    )
    rng = np.random.default_rng(4)
    for x, xd in random_states(8, P.home_pose, 3):
        y, v = base.initial_state(Start(x, xd, rng.normal(size=6))), rng.normal(size=6)
        assert base.derivative(y, v).tobytes() == odd.derivative(y, v).tobytes()


# -- the machine with friction: energy, breakaway, step limit -------------------------------------
POWER_DT, POWER_STEPS, TRANSIENT_STEPS = 1e-5, 3000, 50
POWER_RTOL, POWER_RTOL_TRANSIENT = 1e-8, 3e-3
"""The balance over two steps, E(t+dt) - E(t-dt) against Simpson's rule of the power over them,
relative to 2 dt max |power|.  Measured 4.4e-10 after the first 0.5 ms; 9.8e-4 within it (the
voltage step excites the 37 us electrical pole, badly resolved at 10 us; the error falls as dt^4:
5.9e-6 at 2.5 us).  Leaving out the friction's power F_f ld misses by 0.3."""


def test_power_balance_with_friction():
    """d/dt (K + P of platform and legs + (1/2)(M_a/K_a) ld^2 + (1/2) L i^2) = sum V i - R i^2 -
    (N_a/K_a) ld^2 + F_f(ld) ld along an RK4 run under constant voltages near the static hold, some
    legs held below their breakaway force (creeping inside the tanh band) and some above it (past
    the Stribeck velocity).  K_b is set equal to K_t (in SI), so that the motor converts power
    without loss; end stops out of the way (TRAVEL)."""
    p = with_friction(
        dataclasses.replace(P, back_emf_constant=P.torque_constant, leg_travel=TRAVEL)
    )
    machine = Machine(Model("A", "exact", "lumped", params=p), electrical="dynamic")
    model, act = machine.model, machine.actuator
    hold = lin.static_hold(machine)
    volts = hold.voltage + np.array([3.0, -2.0, 1.0, 0.2, -3.0, 0.05])  # breakaway 50 N ~ 2.2 V
    res = machine.simulate(
        np.tile(volts, (POWER_STEPS, 1)), POWER_DT, start=Start(x=hold.x, current=hold.current)
    )
    assert (
        not res.events["end_stop"]
        and np.abs(res.leg_lengths_integrated - res.leg_lengths[0]).max() < TRAVEL
    )
    ld = np.array([model.jacobian(x) @ xd for x, xd in zip(res.x, res.xd, strict=True)])
    i = res.current
    assert np.abs(ld).max() > 1.5 * act.v_s and np.abs(ld[-1]).min() < act.v_eps  # both regimes
    kinetic_potential = np.array(
        [sum(model.energy(x, xd)) for x, xd in zip(res.x, res.xd, strict=True)]
    )
    energy = (
        kinetic_potential + 0.5 * act.reflected_mass * (ld**2).sum(1) + 0.5 * act.L * (i**2).sum(1)
    )
    friction_power = (numpy_friction(ld, act.F_c, act.F_s, act.v_s, act.v_eps) * ld).sum(1)
    power = (
        (volts * i).sum(1)
        - act.R * (i**2).sum(1)
        - act.reflected_damping * (ld**2).sum(1)
        + friction_power
    )
    change = energy[2:] - energy[:-2]
    simpson = lambda w: 2 * POWER_DT / 6 * (w[:-2] + 4 * w[1:-1] + w[2:])
    scale = 2 * POWER_DT * np.abs(power).max()
    miss = np.abs(change - simpson(power)) / scale
    assert miss[TRANSIENT_STEPS:].max() < POWER_RTOL
    assert miss.max() < POWER_RTOL_TRANSIENT
    assert (np.abs(change - simpson(power - friction_power)) / scale).max() > 1e6 * POWER_RTOL


def unloaded(**changes):
    """The paper's actuators under a platform of negligible mass (1e-12 kg, 1e-12 kg m^2: the least
    Params allows), massless legs, no gravity: each leg runs unloaded, on its own (as
    tests/test_machine.py's free actuators)."""
    return with_friction(
        dataclasses.replace(P, platform_mass=1e-12, platform_inertia=np.full(3, 1e-12), g=0.0),
        **changes,
    )


def steady_rate(act, volts):
    """The first rate v >= 0 from rest where an unloaded leg under the voltage settles:
    (K_t/K_a)(V - K_b w v)/R - (N_a/K_a) v + F_f(v) = 0, by brentq on the first sign change."""

    def net(v):
        return (
            act.K_t / act.K_a * (volts - act.K_b * act.motor_speed_per_leg_speed * v) / act.R
            - act.reflected_damping * v
            + numpy_friction(v, act.F_c, act.F_s, act.v_s, act.v_eps)
        )

    grid = np.r_[0.0, np.geomspace(1e-9, 1.0, 4000)]
    values = net(grid)
    k = int(np.flatnonzero(values[1:] <= 0)[0])
    return brentq(net, grid[k], grid[k + 1], xtol=1e-15, rtol=1e-14)


def test_breakaway_below_holds_above_moves():
    """Unloaded legs from rest under constant voltages whose stall force (K_t/K_a) V/R is 0.5, 0.9
    and 0.99 of the breakaway force F_c + F_s (legs 1-3) and 1.5, 2, 3 times it (legs 4-6): after
    0.35 s each leg's rate equals the steady rate of its force balance (solved here, 1e-9 relative;
    measured 7e-13, the slowest leg settling as exp(-t/12 ms));
    below breakaway the legs creep under 3 v_eps (25x to 55x slower than without friction), above
    it they run faster than the Stribeck velocity."""
    machine = Machine(Model(legs="massless", params=unloaded()), electrical="dynamic")
    act = machine.actuator
    breakaway = act.F_c + act.F_s
    ratios = np.array([0.5, 0.9, 0.99, 1.5, 2.0, 3.0])
    volts = ratios * breakaway * act.R * act.K_a / act.K_t
    res = machine.simulate(np.tile(volts, (35000, 1)), 1e-5, options=RunOptions(record_every=5000))
    ld = machine.model.jacobian(res.x[-1]) @ res.xd[-1]
    expected = np.array([steady_rate(act, v) for v in volts])
    assert rel_err(ld, expected) < 1e-9
    free = (
        act.K_t * volts / (act.R * act.N_a + act.K_t * act.K_b * act.motor_speed_per_leg_speed)
    )  # no friction
    assert np.all(ld[:3] < 3 * act.v_eps) and np.all(ld[:3] < free[:3] / 25)
    assert np.all(ld[3:] > act.v_s)


@pytest.mark.parametrize("electrical", ["dynamic", "static"])
def test_max_step_includes_the_friction_pole(electrical):
    """Machine.max_step = 2.785/|pole| of the unloaded leg at rest with the friction's slope
    (F_c + F_s)/v_eps as a damping (static: a real pole; dynamic: the 2x2 system in (ld, i),
    eigenvalues by numpy), when that is the fastest; every eigenvalue of the machine linearized at
    its static hold is within the RK4 limit at that step and the fastest is within 10 % of it
    (the estimate is tight).  A v_eps 100x smaller refuses the step of 10 us, naming
    friction_smoothing_velocity, where the machine without friction takes it."""
    p = with_friction(friction_smoothing_velocity=1e-6)
    machine = Machine(Model(params=p), electrical=electrical)
    act = machine.actuator
    m, s = act.reflected_mass, (act.F_c + act.F_s) / act.v_eps
    if electrical == "static":
        pole = -(act.reflected_damping + act.back_emf_damping + s) / m
    else:
        A = np.array(
            [
                [-(act.reflected_damping + s) / m, act.K_t / (act.K_a * m)],
                [-act.K_b * act.motor_speed_per_leg_speed / act.L, -act.R / act.L],
            ]
        )
        pole = -np.abs(np.linalg.eigvals(A)).max()
    assert machine.max_step == pytest.approx(RK4_STABILITY_LIMIT / abs(pole), rel=1e-12)
    assert act.friction_pole == pytest.approx(-s / m, rel=1e-15)
    eigenvalues = np.linalg.eigvals(lin.linearize_machine(machine).A)
    fastest = np.abs(eigenvalues).max() * machine.max_step
    assert fastest <= RK4_STABILITY_LIMIT and fastest > 0.9 * RK4_STABILITY_LIMIT
    plain = Machine(Model(params=P), electrical=electrical)
    assert plain.check_step(1e-5) == 1e-5 and machine.max_step < 1e-5
    with pytest.raises(ArgumentError, match="friction_smoothing_velocity"):
        machine.simulate(np.zeros((3, 6)), 1e-5)


# -- inverse dynamics and linearization with friction ---------------------------------------------
REPLAY_DT = 1e-5
REPLAY_FRICTION_TOLERANCE = (5e-9, 7e-10)
"""(pose m and rad, leg lengths m) of the replay with friction at 10 us (dynamic).  Measured over
2 s (the sines, worst): 4.9e-10 rad and 6.7e-11 m (the quintic 2.1e-12 rad); 2.0e-9, 1.2e-10
rad at 20 and 5 us: 4x per halving of dt, as without friction, but 35x larger (the friction turns
within ~4 ms at each reversal).  Over the REPLAY_WINDOW: the sines 2.3e-10 rad and 4.4e-11 m, the
quintic 1.2e-12 rad.  10x to 20x margin."""
REPLAY_WINDOW = 0.25
"""How long the replays run, s (they ran 2 s, 200000 steps): the quintic until every leg has broken
away from rest (its slowest leg at 3.2 v_eps, where tanh(v/v_eps) is 0.997 of its limit); the sines
through the reversals of four legs (legs 1 and 2 at 0.07 s and 0.09 s, 4 and 5 at 0.19 s and 0.21 s;
the other two turn at 0.43 s and 0.44 s, which would double the run for the same check)."""
PLAIN_WINDOW = 0.1
"""s of the replay of the frictionless voltages on the machine with friction: they miss by 1.2e-5 m
(the quintic) and 3.1e-4 m (the sines) by then, already above 1000x the tolerance (7e-7 m)."""


@pytest.mark.parametrize("trajectory", [quintic, sines], ids=["quintic", "sines"])
def test_replay_with_friction_reproduces_the_trajectory(trajectory):
    """The voltages of the inverse dynamics with friction, replayed open loop (midpoint samples,
    tests/test_sizing.py's replay_voltages) through Machine.simulate with the same friction,
    reproduce the trajectory within REPLAY_FRICTION_TOLERANCE over the REPLAY_WINDOW, where legs
    pass through rest, where the friction turns (the quintic's break away from it, four legs of
    the sines turn; over 2 s every leg of the sines turns); the friction changes the voltages by
    more than 1 V, and the frictionless voltages replayed on the machine with friction miss by
    > 1000x the tolerance."""
    p = with_friction()
    machine = Machine(Model("A", "exact", params=p), electrical="dynamic")
    plain = Machine(Model("A", "exact", params=P), electrical="dynamic")
    traj = trajectory(p)
    window = REPLAY_WINDOW
    start = sizing.inverse_dynamics_of(machine, traj, np.zeros(1))
    begin = Start(start.x[0], start.xd[0], start.current[0])
    res = machine.simulate(
        replay_voltages(machine, traj, REPLAY_DT),
        REPLAY_DT,
        int(round(window / REPLAY_DT)),
        begin,
        RunOptions(record_every=1000),
    )
    assert res.t[-1] == pytest.approx(window)
    x_ref = traj.evaluate(res.t)[0]
    pose_tolerance, length_tolerance = REPLAY_FRICTION_TOLERANCE
    lengths = machine.model.leg_lengths(x_ref)
    assert np.abs(res.x - x_ref).max() < pose_tolerance
    assert np.abs(res.leg_lengths - lengths).max() < length_tolerance
    assert np.abs(res.leg_lengths_integrated - lengths).max() < length_tolerance
    t = np.linspace(0.0, DURATION, 2001)
    with_f, without = (
        sizing.inverse_dynamics_of(machine, traj, t),
        sizing.inverse_dynamics_of(plain, traj, t),
    )
    in_window = t <= window + 1e-12
    if trajectory is sines:  # every leg turns, through rest; four in the window
        turns = np.diff(np.sign(with_f.rate), axis=0) != 0
        assert (
            np.all(np.any(turns, axis=0))
            and np.count_nonzero(np.any(turns[in_window[1:]], axis=0)) >= 4
        )
    else:  # from rest to rest; broken away in the window
        assert np.abs(with_f.rate[[0, -1]]).max() == 0.0
        assert np.abs(with_f.rate[in_window][-1]).min() > 3 * p.friction_smoothing_velocity
    np.testing.assert_allclose(
        with_f.friction,
        numpy_friction(
            with_f.rate,
            **{
                "F_c": p.coulomb_friction,
                "F_s": p.stribeck_friction,
                "v_s": p.stribeck_velocity,
                "v_eps": p.friction_smoothing_velocity,
            },
        ),
        rtol=0,
        atol=1e-13,
    )
    drive = with_f.current * machine.actuator.K_t / machine.actuator.K_a
    np.testing.assert_allclose(
        drive - without.current * machine.actuator.K_t / machine.actuator.K_a,
        -with_f.friction,
        rtol=0,
        atol=1e-10 * np.abs(drive).max(),
    )
    assert np.abs(with_f.voltage - without.voltage).max() > 1.0
    res_plain = machine.simulate(
        replay_voltages(plain, traj, REPLAY_DT),
        REPLAY_DT,
        int(round(PLAIN_WINDOW / REPLAY_DT)),
        Start(begin.x, begin.xd, without.current[0]),
        RunOptions(record_every=1000),
    )
    plain_lengths = machine.model.leg_lengths(traj.evaluate(res_plain.t)[0])
    assert np.abs(res_plain.leg_lengths - plain_lengths).max() > 1000 * length_tolerance


H = 3e-8
"""Central-difference step (m, rad, m/s, rad/s, A) for the linearization with friction: at rest a
leg's rate changes by ~H against v_eps = 1e-4 m/s, a truncation of ~(H/v_eps)^2/3 = 3e-8 of the
friction's slope (at H = 1e-7 it was 3e-7, too near the tolerance), rounding ~1e-16/H of the scale.
Tolerance 1e-6 of each block; measured at most 2.6e-8 (the rate columns of the rate rows, at
rest)."""


def close(exact, numeric, tolerance=1e-6):
    """max |exact - numeric| within tolerance of max |numeric| (a zero block must be exactly
    zero)."""
    return np.max(np.abs(exact - numeric)) <= tolerance * np.abs(numeric).max()


@pytest.mark.parametrize("electrical", ["dynamic", "static"])
@pytest.mark.parametrize("moving", [False, True], ids=["at_rest", "moving"])
def test_linearization_with_friction_matches_central_differences(electrical, moving):
    """A and B of the machine with friction against central differences of Machine.derivative (the
    kept states), to 1e-6 of the largest entry of each block: at rest (xd = 0, every leg at v = 0,
    the friction's slope -(F_c + F_s)/v_eps at its steepest) and moving (random rates, the legs'
    rates across the Stribeck velocity, chosen 0.02 m/s here); the friction changes A's rate
    columns there by more than 1e-3 of their largest entry (it is tested, not negligible)."""
    p = with_friction(dataclasses.replace(P, leg_travel=TRAVEL), stribeck_velocity=0.02)
    machine = Machine(Model("A", "exact", "lumped", params=p), electrical=electrical)
    plain = Machine(
        Model("A", "exact", "lumped", params=dataclasses.replace(P, leg_travel=TRAVEL)),
        electrical=electrical,
    )
    n = 18 if electrical == "dynamic" else 12
    rng = np.random.default_rng(12)
    for x, xd in random_states(14, P.home_pose, 2):
        xd = xd if moving else np.zeros(6)
        voltage, current = rng.normal(size=6), 0.1 * rng.normal(size=6)
        dynamic_current = current if electrical == "dynamic" else None
        system = lin.linearize_machine(machine, x, xd, dynamic_current, voltage)
        y0 = machine.initial_state(Start(x, xd, current))

        def state(s):
            y = y0.copy()
            y[:n] = s
            return y

        numeric_A = central_difference(
            lambda s: machine.derivative(state(s), voltage)[:n], y0[:n], H
        )
        numeric_B = central_difference(lambda v: machine.derivative(y0, v)[:n], voltage, 1e-3)
        blocks = [slice(0, 6), slice(6, 12), slice(12, n)][: n // 6]
        for r in blocks:
            for c in blocks:
                assert close(system.A[r, c], numeric_A[r, c]), (
                    r,
                    c,
                    rel_err(system.A[r, c], numeric_A[r, c]),
                )
            assert close(system.B[r], numeric_B[r])
        A_plain = lin.linearize_machine(plain, x, xd, dynamic_current, voltage).A
        rates = slice(6, 12)
        change = np.abs(system.A[rates, rates] - A_plain[rates, rates]).max()
        assert change > 1e-3 * np.abs(system.A[rates, rates]).max()
        if moving:
            ld = machine.model.jacobian(x) @ xd
            assert np.abs(ld).min() < p.stribeck_velocity < np.abs(ld).max()


def test_steps_past_max_step_give_wrong_creep_silently():
    """Why max_step must include the friction's pole: driven past it (the compiled loop called
    directly, check_step bypassed), RK4 does not blow up, it settles on a wrong rate.  An unloaded
    leg with v_eps = 1e-6 m/s under 5 % of its breakaway force creeps at the steady rate (1e-6
    relative) at 0.9 max_step; at 1.05 max_step the computed rate has the wrong sign."""
    machine = Machine(
        Model(legs="massless", params=unloaded(friction_smoothing_velocity=1e-6)),
        electrical="static",
    )
    act = machine.actuator
    volts = np.full(6, 0.05 * (act.F_c + act.F_s) * act.R * act.K_a / act.K_t)
    expected = steady_rate(act, volts[0])
    rates = {}
    for factor in (0.9, 1.05):
        n = 2000
        y = machine.initial_state()
        record, volt_record = (
            np.empty((n + 1, core.RECORD_SIZE)),
            np.empty((n + 1, core.VOLT_RECORD_SIZE)),
        )
        events = np.zeros((len(EventRow), 6), dtype=np.int64)
        events[EventRow.FIRST_CONTACT] = -1
        settings = core.RunSettings(factor * machine.max_step, n, 1, 1, math.inf, -1)
        step, why = core.run(
            machine.compiled,
            ControlLaw.OPEN_LOOP,
            settings,
            y,
            np.tile(volts, (n + 1, 1)),
            np.zeros(0),
            0,
            np.zeros(12),
            np.zeros(6),
            record,
            volt_record,
            events,
        )
        assert (step, why) == (-1, Status.OK)
        rates[factor] = machine.model.jacobian(record[-1, core.X]) @ record[-1, core.XD]
    assert rel_err(rates[0.9], np.full(6, expected)) < 1e-6
    assert np.all(rates[1.05] < 0)


# -- the values of before friction (test_without_friction_results_are_those_of_before) -------------
GOLDEN = {
    (("A", "exact", "lumped"), "dynamic"): dict(
        derivative=np.array(
            [
                [
                    1.3882978454710615,
                    -2.4393515279505484,
                    1.6580954606127498,
                    -45.2478365990117,
                    -13.240581786974593,
                    -29.04861412885684,
                    -87371.82514151851,
                    80514.51427992748,
                    -46619.407024997956,
                    149079.4253386801,
                    49968.33554095066,
                    57811.95300370834,
                    6.24011900466144,
                    -2.436510191591216,
                    0.36943047797108053,
                    -0.3398550354810136,
                    1.4238939449436063,
                    4.381349032130656,
                ],
                [
                    294.9462247484766,
                    -255.13463558697154,
                    -47.75853607910897,
                    -1293.131327818478,
                    632.2807833506643,
                    -2078.5649206042344,
                    37903.85528513108,
                    48965.783874624765,
                    30501.819744662156,
                    47234.64978364229,
                    -16772.834453758132,
                    -8224.639888043326,
                    -1.6756549807487389,
                    -376.00311265840384,
                    -9.48419395156482,
                    -4.02345112197515,
                    3.797989869737691,
                    -2.855355859435619,
                ],
                [
                    22.119664898373674,
                    0.02567862521988524,
                    9.93376288544963,
                    -175.56704507752295,
                    -91.69769040200389,
                    78.00086864792675,
                    -45282.37509604226,
                    -22187.178494776224,
                    -33038.68684338623,
                    40035.997413918034,
                    33149.09155403143,
                    -3171.353095312944,
                    13.660877087739907,
                    1.295196332955828,
                    1.6077129117579023,
                    0.3055386504134536,
                    1.4556628253183006,
                    34.961793656518594,
                ],
            ]
        ),
        A=np.array(
            [
                [
                    -3.0116755353436804,
                    -2.7011524385699848,
                    -2.469165884035563,
                    -0.3290847438183639,
                    0.9570618302777523,
                    -0.27768837336761143,
                    -42.43598685335284,
                    0.2133312755441182,
                    0.15717385331130354,
                    0.019748753851864864,
                    -0.06242798549383637,
                    0.01643583612558245,
                    -1.0497447133678006,
                    -1.0073349088381531,
                    1.2915158385978796,
                    -0.2684877709675158,
                    -0.24777145038690343,
                    1.285201031750954,
                ],
                [
                    -2.0789205675020703,
                    2.380046241004721,
                    1.3133930291695313,
                    0.962518847072307,
                    1.1260921716937022,
                    -0.7337333694699851,
                    0.1766804403414811,
                    -42.43937546256163,
                    -0.03920499024886967,
                    -0.047251208528662936,
                    -0.0646988390447692,
                    0.03279256351877885,
                    -0.9652852900162827,
                    0.9683676206262927,
                    -0.32078775573411883,
                    -1.4806720563708877,
                    1.40687956825946,
                    0.35939497792577996,
                ],
                [
                    2.270326927139126,
                    -2.083394919346427,
                    0.5239666703313617,
                    -0.10917149755098891,
                    -0.10695814350155967,
                    0.4777762293441604,
                    -0.14457865774678888,
                    0.18628627357657412,
                    -44.6882701288915,
                    0.006233103813945275,
                    0.005307942374958619,
                    -0.0295729318372965,
                    0.2731969758857655,
                    0.2951681592002445,
                    0.2849054604629743,
                    0.22001030682105058,
                    0.3207389619521493,
                    0.26879607169055136,
                ],
                [
                    -49.02027550591691,
                    -4.255821233056975,
                    -7.5663230239165875,
                    2.354422193796376,
                    2.037501851729435,
                    -2.3854129850267345,
                    3.381964632364217,
                    2.6644609734587172,
                    0.49018293285240383,
                    -44.80801206258626,
                    -0.09533408131108521,
                    0.1373440816814782,
                    -5.3294912229893425,
                    4.964789616018565,
                    5.6527372366689175,
                    0.07801494132198823,
                    -0.265899158268191,
                    -5.059928952869864,
                ],
                [
                    -13.352878605760871,
                    -41.23823534118881,
                    -9.065540854649331,
                    -0.6819379927390102,
                    4.073793216185447,
                    2.070310445418516,
                    -1.2832205744353586,
                    2.585180501053001,
                    0.43811681555004883,
                    0.03874233749851569,
                    -44.90418651416429,
                    -0.14578272492170888,
                    -3.0788456764650878,
                    -3.1253859679620937,
                    -2.9738104813963955,
                    5.73660084410463,
                    6.49501451477275,
                    -3.2084762294572715,
                ],
                [
                    -29.38459908736618,
                    -27.35172056461753,
                    -44.127375892022414,
                    10.498450620156666,
                    5.7995269215917,
                    -0.7639631208451189,
                    1.8396615365966866,
                    0.27054485311607374,
                    2.377148436612244,
                    -0.6639749900759042,
                    -0.28801042622332973,
                    -43.85509451581443,
                    -7.932819530057968,
                    7.890624143251314,
                    -6.9906990170232035,
                    8.127323057250504,
                    -8.197462016105572,
                    7.398910431957329,
                ],
                [
                    -155273.02200814875,
                    -44369.33129303913,
                    -59930.25042659914,
                    11008.981114564236,
                    19734.621188789766,
                    -13999.576087894986,
                    186551.94852842402,
                    124999.25263550718,
                    -575879.7571412487,
                    36622.65764067414,
                    35189.856651759794,
                    20685.966881017153,
                    -26792.45283018868,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                ],
                [
                    -3177.2498409632926,
                    2652.3667933944157,
                    -1671.9272088421508,
                    -12569.5171624265,
                    2249.227121105903,
                    -1144.0461199094038,
                    208249.64796358795,
                    -110692.77060231895,
                    -571352.0210900409,
                    -36904.70722469408,
                    33018.77266944541,
                    -21560.753597736708,
                    0.0,
                    -26792.45283018868,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                ],
                [
                    35112.2590001841,
                    28975.82031589076,
                    -5390.149900761956,
                    10004.172325820915,
                    2314.2241034751582,
                    -5546.550284740708,
                    -191027.68985929244,
                    124614.37443699,
                    -574494.2268943617,
                    -53283.960018026395,
                    16967.087905946508,
                    20232.77399724915,
                    0.0,
                    0.0,
                    -26792.45283018868,
                    0.0,
                    0.0,
                    0.0,
                ],
                [
                    -8191.3832615843685,
                    118020.31456510254,
                    47680.12784800823,
                    2389.394416315325,
                    480.34617336634284,
                    -13903.406665441318,
                    -1192.3221822680837,
                    231464.4552617462,
                    -573137.6114533466,
                    -11585.472035361585,
                    -51905.54788923345,
                    -21200.876987570453,
                    0.0,
                    0.0,
                    0.0,
                    -26792.45283018868,
                    0.0,
                    0.0,
                ],
                [
                    -46089.480675894425,
                    89006.32361971693,
                    -28070.873391784924,
                    2956.2360799903145,
                    -7386.219471432217,
                    -9830.483141585906,
                    -6287.376454509163,
                    -188863.3704898623,
                    -588519.3569703371,
                    12375.439136713741,
                    -53506.83751021606,
                    16732.023869268873,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    -26792.45283018868,
                    0.0,
                ],
                [
                    -67312.94510296921,
                    37788.77039689384,
                    17952.610929411607,
                    -3018.296319898579,
                    -6670.8435144973,
                    -5636.77663036648,
                    -207576.78673735695,
                    -97025.18681262432,
                    -574074.8453607941,
                    54526.38833803893,
                    16305.4550202748,
                    -21531.080397115395,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    -26792.45283018868,
                ],
            ]
        ),
        voltage=np.array(
            [
                [
                    19.227318535508477,
                    8.380728557602168,
                    -1.5522268113332451,
                    -3.0745624544955223,
                    -9.718412737537868,
                    29.18532300904041,
                ],
                [
                    19.340584253935965,
                    8.394386096183554,
                    -1.5781276776391835,
                    -3.1528066894256037,
                    -9.710267077006378,
                    29.188665107868832,
                ],
                [
                    19.425130879946675,
                    8.404432844285202,
                    -1.5973892710706707,
                    -3.2112218600725346,
                    -9.70409077241873,
                    29.19097123339026,
                ],
            ]
        ),
        current_rate=np.array(
            [
                [
                    1.9914400972233097,
                    2.712202920982556,
                    4.057861324005686,
                    2.7040354873936887,
                    4.839333110949057,
                    4.657516461879359,
                ],
                [
                    2.0276466913342475,
                    2.7323754093037755,
                    4.072815933728743,
                    2.7267754782874323,
                    4.848364279471822,
                    4.673819623923863,
                ],
                [
                    2.0548414657861613,
                    2.7473909284707596,
                    4.083890106809654,
                    2.7437601652046433,
                    4.855111486854424,
                    4.686016876173055,
                ],
            ]
        ),
    ),
    (("A", "exact", "lumped"), "static"): dict(
        derivative=np.array(
            [
                [
                    -0.05901304409863888,
                    0.3368468281382086,
                    3.9737476323611225,
                    -27.081678405874268,
                    36.00591374580143,
                    76.6464198228175,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    1.2442362056691194,
                    2.114293535102582,
                    -2.229391288959974,
                    8.275715217403796,
                    4.322615262485887,
                    7.68373240341106,
                ],
                [
                    292.12192285322874,
                    -258.73618697449996,
                    -46.11289268844728,
                    -1283.2667583742204,
                    627.3008106844894,
                    -2067.2832722689946,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    0.44551092087395716,
                    -373.166798895704,
                    -7.684305347081349,
                    -1.3674145311081958,
                    2.885663241375852,
                    -3.2722454405633954,
                ],
                [
                    22.062272754405292,
                    1.3008523506235903,
                    9.63706928353948,
                    -176.1721605193819,
                    -62.67042869968596,
                    96.29543509248117,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    11.05903447894529,
                    -0.016152277636545698,
                    -0.28793599702229544,
                    2.6367366850617664,
                    3.362019189106247,
                    34.76767832853178,
                ],
            ]
        ),
        A=np.array(
            [
                [
                    2.163434984706031,
                    0.14118940578667408,
                    0.3249244727341636,
                    -0.001659362486322946,
                    -0.04566196199176165,
                    0.006316143756143402,
                    -76.67041469520555,
                    0.2574306734935953,
                    0.15711130998127068,
                    0.021074796743138637,
                    -0.06760878668325897,
                    0.01679247027755063,
                ],
                [
                    0.10963995828763849,
                    2.385843812639035,
                    -0.3915292557451535,
                    -0.02550337897662442,
                    -0.03520723790704712,
                    -0.02774187887748852,
                    0.2208537101511331,
                    -76.44624071525561,
                    0.006835789602563828,
                    -0.04106465180103005,
                    -0.06467115164014643,
                    0.027429303767713607,
                ],
                [
                    -0.26891818416764146,
                    0.21529909768087052,
                    0.0727329585659906,
                    -0.004279730369061056,
                    -0.007743250036710141,
                    -0.02496331175933396,
                    -0.14702311961081702,
                    0.23288475256075838,
                    -80.47507969979037,
                    0.006533744027920138,
                    0.005129831730067712,
                    -0.030824996254502177,
                ],
                [
                    1.8316206288779693,
                    3.49857335519885,
                    -0.06522839943037476,
                    0.49368899848227393,
                    0.3515273526982681,
                    0.13874602717884701,
                    3.8209675159508736,
                    4.451547288358154,
                    0.5495301246466222,
                    -80.6277475859182,
                    -0.09640572791920973,
                    0.1344698140163521,
                ],
                [
                    -3.9023051733001237,
                    2.6560841362396133,
                    -0.13125991531553402,
                    -0.0014830705267768307,
                    0.39789142054807636,
                    -0.25681698475114406,
                    -2.7319992055679516,
                    2.696277196222135,
                    0.39256171923817124,
                    0.03923311255508797,
                    -80.7203253973842,
                    -0.1583209425492514,
                ],
                [
                    -0.4800622386767891,
                    -1.9900828226679834,
                    2.540830131126196,
                    -0.08647462711383491,
                    0.5784215905257813,
                    1.724971576086325,
                    2.0173956329162035,
                    -0.6501286907025531,
                    2.1869660599155476,
                    -0.716235358165454,
                    -0.28122302477853617,
                    -79.10532435085098,
                ],
            ]
        ),
        voltage=np.array(
            [
                [
                    19.226790803882714,
                    8.380009823828107,
                    -1.5533021445841069,
                    -3.0752790238996814,
                    -9.719695160812268,
                    29.18408876717801,
                ],
                [
                    19.34004692756276,
                    8.39366201670009,
                    -1.5792069738616217,
                    -3.15352928492735,
                    -9.711551893540438,
                    29.187426545668494,
                ],
                [
                    19.424586346958243,
                    8.403704785689156,
                    -1.5984715019489752,
                    -3.2119489565163137,
                    -9.705377376962746,
                    29.189729438918075,
                ],
            ]
        ),
        current_rate=np.array(
            [
                [
                    1.9914400972233097,
                    2.712202920982556,
                    4.057861324005686,
                    2.7040354873936887,
                    4.839333110949057,
                    4.657516461879359,
                ],
                [
                    2.0276466913342475,
                    2.7323754093037755,
                    4.072815933728743,
                    2.7267754782874323,
                    4.848364279471822,
                    4.673819623923863,
                ],
                [
                    2.0548414657861613,
                    2.7473909284707596,
                    4.083890106809654,
                    2.7437601652046433,
                    4.855111486854424,
                    4.686016876173055,
                ],
            ]
        ),
    ),
    (("B", "paper", "two_mass"), "dynamic"): dict(
        derivative=np.array(
            [
                [
                    1.3830787901152815,
                    -2.428221955597179,
                    1.6564879709631788,
                    -45.40445791881972,
                    -9.504838298042657,
                    -29.03357034622574,
                    -87582.64280169261,
                    80735.96813078254,
                    -46304.374465313864,
                    149113.51469545995,
                    49930.42000207933,
                    57491.11126706268,
                    6.216067853595743,
                    -2.4132752726724305,
                    0.38765486808582716,
                    -0.33780698591435043,
                    1.4213853437652277,
                    4.355540854592985,
                ],
                [
                    292.2040038005486,
                    -252.7794754518256,
                    -47.621234218320836,
                    -1283.989559342278,
                    382.57198331221156,
                    -2078.4769821894224,
                    39806.20419929922,
                    50937.590186259484,
                    31345.105269404456,
                    44370.54334464041,
                    -19401.904400824387,
                    -7414.364140370593,
                    -1.6429779697312696,
                    -373.3525221938302,
                    -10.0147469444059,
                    -4.302101508663586,
                    3.881721949971478,
                    -2.9454853705577193,
                ],
                [
                    22.484285585146022,
                    -0.7510257535863315,
                    10.670287747725212,
                    -205.34225920732771,
                    -56.031200266482166,
                    75.19606646301122,
                    -42771.670225736474,
                    -23413.643551371217,
                    -35106.9730311393,
                    38377.253085561344,
                    32966.354030389164,
                    -664.2148761246425,
                    15.761817058743624,
                    1.2370577900283002,
                    1.4257699381696756,
                    0.16996434663296667,
                    1.471085284663598,
                    36.99737189493747,
                ],
            ]
        ),
        A=np.array(
            [
                [
                    -2.829926835137715,
                    -2.784919975752644,
                    -2.363338237001717,
                    -0.35067669129066276,
                    0.8920792834197186,
                    -0.3067067041877488,
                    -42.28258130994453,
                    0.21857075336871226,
                    0.15414525359753148,
                    0.022385562225206043,
                    -0.060323538856505876,
                    0.01533059211903779,
                    -1.0456974779422759,
                    -1.0037156380010257,
                    1.2867195352043364,
                    -0.2673829609565399,
                    -0.2468372393613323,
                    1.2803186918484437,
                ],
                [
                    -2.18316133038852,
                    2.199097644031695,
                    1.1807463651613894,
                    0.9125258857258411,
                    1.144448764410895,
                    -0.6902795760212616,
                    0.18239751288460107,
                    -42.259958772379875,
                    -0.03296694689317889,
                    -0.0433186688060892,
                    -0.06598982384884328,
                    0.028404895295264344,
                    -0.9614284910430667,
                    0.9646106400585108,
                    -0.3199142771685587,
                    -1.4742721039134916,
                    1.4007459968707623,
                    0.35814668924328485,
                ],
                [
                    2.237001315913674,
                    -2.0760571090412276,
                    0.5085123003528912,
                    -0.11502591771289584,
                    -0.0970457507454585,
                    0.47530390303676967,
                    -0.14417083265519046,
                    0.1903331763683828,
                    -44.6460705875639,
                    0.0063060232684863686,
                    0.00506666555822938,
                    -0.029574629486776347,
                    0.27299003864561855,
                    0.29482732414717333,
                    0.28464414414149364,
                    0.21996194589290916,
                    0.3202850705748868,
                    0.26855391964378156,
                ],
                [
                    -48.167585179591974,
                    -2.322931362510469,
                    -7.569653529630614,
                    2.270900178424507,
                    1.8909963526360916,
                    -18.08795074413337,
                    3.4773152461125183,
                    2.6732696137566463,
                    0.48540711156850475,
                    -44.758863007896835,
                    -0.4404952101537065,
                    0.5633486008047142,
                    -5.170318015129487,
                    5.099502183433319,
                    5.78064008404857,
                    -0.18641473899928188,
                    -0.5748309632441484,
                    -4.901217744102208,
                ],
                [
                    -13.17333354048223,
                    -39.69058710311094,
                    -6.991609174673205,
                    -12.705816098964354,
                    3.5667291921624455,
                    15.364072935553038,
                    -1.3421325201801302,
                    2.704143388736599,
                    0.34210478104410236,
                    0.7656479237041953,
                    -44.84107463921277,
                    -0.9365368108649961,
                    -2.9723192559262466,
                    -3.2414787815068347,
                    -2.402154633434146,
                    5.375556323608807,
                    6.82875191164892,
                    -3.7541031427341536,
                ],
                [
                    -30.652350100572004,
                    -25.03864281709438,
                    -43.069136805091524,
                    10.309170266176007,
                    5.634944016052085,
                    -3.6833788016781472,
                    1.9110272996863795,
                    0.07280285022804216,
                    2.3405432501954513,
                    -0.6656607992862353,
                    -0.32967680313086506,
                    -43.66453191659526,
                    -7.8985205956231885,
                    7.907471147309987,
                    -6.9589953488286636,
                    8.066129651123193,
                    -8.233159991716962,
                    7.41444190869095,
                ],
                [
                    -154184.14292365595,
                    -43627.459619076755,
                    -59416.48706532135,
                    -2526.1284241206235,
                    18886.83412229482,
                    -17015.883173910606,
                    186551.94852842402,
                    124999.25263550718,
                    -575879.7571412487,
                    34972.98348522455,
                    37038.08836459755,
                    22288.198292935114,
                    -26792.45283018868,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                ],
                [
                    432.5420297284807,
                    2060.479458597309,
                    -241.53840281795243,
                    -23084.94180974271,
                    1481.5014256583693,
                    28678.73236715691,
                    208249.64796358795,
                    -110692.77060231895,
                    -571352.0210900409,
                    -38368.64613965453,
                    31077.09687410818,
                    -20179.049227852138,
                    0.0,
                    -26792.45283018868,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                ],
                [
                    33826.37682157348,
                    30665.27758162738,
                    -4596.112744313923,
                    5286.919960958207,
                    2187.205233086823,
                    22187.40570655588,
                    -191027.68985929244,
                    124614.37443699002,
                    -574494.2268943617,
                    -54005.070534640145,
                    14605.40813676483,
                    20853.00365669962,
                    0.0,
                    0.0,
                    -26792.45283018868,
                    0.0,
                    0.0,
                    0.0,
                ],
                [
                    -9233.433201031701,
                    115387.43043623403,
                    46618.99240820379,
                    20602.85635467692,
                    1239.3203888336154,
                    -27447.476565245186,
                    -1192.3221822680837,
                    231464.4552617462,
                    -573137.6114533466,
                    -9199.425316890332,
                    -52563.11376670003,
                    -23482.531012812058,
                    0.0,
                    0.0,
                    0.0,
                    -26792.45283018868,
                    0.0,
                    0.0,
                ],
                [
                    -47184.10067995196,
                    90464.10213864251,
                    -28526.998875666653,
                    21680.906085923376,
                    -7345.955452731237,
                    -37426.20279980339,
                    -6287.376454509163,
                    -188863.3704898623,
                    -588519.3569703371,
                    14801.974490834446,
                    -52734.544497682466,
                    14406.467102425122,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    -26792.45283018868,
                    0.0,
                ],
                [
                    -66580.8421129436,
                    38135.645418506676,
                    17629.267725118636,
                    -9428.219612310857,
                    -6484.988951737279,
                    -20619.791192754354,
                    -207576.78673735695,
                    -97025.18681262429,
                    -574074.8453607941,
                    53727.33828949262,
                    18679.479902217256,
                    -20692.356662888455,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    -26792.45283018868,
                ],
            ]
        ),
        voltage=np.array(
            [
                [
                    18.981599729422364,
                    7.136677109748634,
                    -2.5567513884879918,
                    -2.149902178695864,
                    -8.35699061128238,
                    29.485628966064553,
                ],
                [
                    19.115266100188606,
                    7.110508625955303,
                    -2.625779582824081,
                    -2.223777322277834,
                    -8.32319430405403,
                    29.521183810946305,
                ],
                [
                    19.215284569488123,
                    7.090381194609618,
                    -2.6777076237294697,
                    -2.278897149381259,
                    -8.29754540391944,
                    29.54773571256034,
                ],
            ]
        ),
        current_rate=np.array(
            [
                [
                    1.7535753423470715,
                    2.034588519451277,
                    3.545296173913774,
                    3.271080484548849,
                    5.621407999261329,
                    4.774364482734773,
                ],
                [
                    1.787927758814851,
                    2.0561208625577256,
                    3.5616410927191513,
                    3.2958121232655584,
                    5.629181293470705,
                    4.788461791628588,
                ],
                [
                    1.8137279755539462,
                    2.0721783951568606,
                    3.573778845871326,
                    3.3142732821805185,
                    5.6349756246697185,
                    4.799005523401788,
                ],
            ]
        ),
    ),
    (("B", "paper", "two_mass"), "static"): dict(
        derivative=np.array(
            [
                [
                    -0.059071493820848635,
                    0.3344159972950167,
                    3.96989740312338,
                    -25.051610864261832,
                    31.031931044593538,
                    76.30605117941472,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    1.2198861401567287,
                    2.1367976601147065,
                    -2.1821556395505963,
                    8.269064177000825,
                    4.316856310477466,
                    7.630803301855892,
                ],
                [
                    289.39305177679944,
                    -256.36353278297537,
                    -45.978015481279265,
                    -1274.1018659112585,
                    377.05803431176116,
                    -2067.2629191244628,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    0.5812371540985808,
                    -370.40491321935866,
                    -8.16512606119155,
                    -1.8204456858946578,
                    2.822659478359938,
                    -3.3108822624453467,
                ],
                [
                    22.42758840100261,
                    0.5201321921160296,
                    10.373878857360062,
                    -202.80929380176244,
                    -25.09172190315918,
                    93.97989325591512,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    13.309043468113561,
                    -0.14550971731103157,
                    -0.5867335779541998,
                    2.4031195097453413,
                    3.364624917920386,
                    36.94783722782594,
                ],
            ]
        ),
        A=np.array(
            [
                [
                    2.1413178689871253,
                    0.1507514563549069,
                    0.3839906981945905,
                    0.010747211670859546,
                    -0.05011036146979379,
                    -0.01802815654996183,
                    -76.38894220271223,
                    0.2649313061941592,
                    0.15321190646144314,
                    0.02406054104009455,
                    -0.06566541953239509,
                    0.015675718806983024,
                ],
                [
                    0.11251001766583905,
                    2.362759300569655,
                    -0.461963275194394,
                    -0.017292283865959147,
                    -0.04500847823087077,
                    -0.034093565525433016,
                    0.22882118923353648,
                    -76.12619862195184,
                    0.01613367779513178,
                    -0.03657434363998042,
                    -0.06561768862299516,
                    0.021833434882574485,
                ],
                [
                    -0.27708887755527795,
                    0.23888351870175514,
                    0.07004791306640575,
                    -0.004803054334155753,
                    -0.0077103652677412305,
                    -0.026193954060063595,
                    -0.14685745526793298,
                    0.23981760512257486,
                    -80.3993674668503,
                    0.0066396619770619884,
                    0.004888475032813009,
                    -0.03096658743356681,
                ],
                [
                    2.2233310237695383,
                    3.3845567483763617,
                    -0.07855927564160596,
                    0.621449952411233,
                    0.3354622253390935,
                    0.20729965330585404,
                    4.01439890529761,
                    4.559794504904995,
                    0.5500713451463035,
                    -80.54466550329396,
                    -0.4417110240913969,
                    0.5602687120849019,
                ],
                [
                    -3.7029716581663275,
                    3.0153346703589197,
                    -0.34625210909198717,
                    0.8740403162373748,
                    0.381118852924362,
                    -0.36398804266423723,
                    -2.8623507510585187,
                    2.9549325689012584,
                    0.3084348153688071,
                    0.76855260891872,
                    -80.62357736912095,
                    -0.9776699449090267,
                ],
                [
                    -0.5623190488303602,
                    -2.040930541597443,
                    3.249507037128446,
                    -0.20142134571875855,
                    0.7720261345158143,
                    1.5655346594064392,
                    2.123251409276436,
                    -0.9432621261940908,
                    2.134451765430221,
                    -0.7225914150543953,
                    -0.32052699276106017,
                    -78.8300753224004,
                ],
            ]
        ),
        voltage=np.array(
            [
                [
                    18.981135031956644,
                    7.136137943790979,
                    -2.5576908919740786,
                    -2.1507690150242693,
                    -8.358480284402185,
                    29.48436375947663,
                ],
                [
                    19.114792299332517,
                    7.109963753926725,
                    -2.6267234177136514,
                    -2.224650712490499,
                    -8.3246860370968,
                    29.519914868571526,
                ],
                [
                    19.2148039315746,
                    7.089832067334902,
                    -2.6786546751236253,
                    -2.279775431801037,
                    -8.299038672459977,
                    29.54646397609664,
                ],
            ]
        ),
        current_rate=np.array(
            [
                [
                    1.7535753423470715,
                    2.034588519451277,
                    3.545296173913774,
                    3.271080484548849,
                    5.621407999261329,
                    4.774364482734773,
                ],
                [
                    1.787927758814851,
                    2.0561208625577256,
                    3.5616410927191513,
                    3.2958121232655584,
                    5.629181293470705,
                    4.788461791628588,
                ],
                [
                    1.8137279755539462,
                    2.0721783951568606,
                    3.573778845871326,
                    3.3142732821805185,
                    5.6349756246697185,
                    4.799005523401788,
                ],
            ]
        ),
    ),
}
"""Per form and electrical option, from the code before friction (commit f7e0902; see GOLDEN_RTOL):
derivative (3, 18) [Xdd, di/dt, ldd] of Machine.derivative at the 3 states of ``_results``; A the
rows 6.. of the machine's A (Xdd, and di/dt for "dynamic") at random_states(6, home, 1); voltage
and current_rate (3, 6) of sizing.inverse_dynamics at samples 0, 5 and 10 of its 11."""
