"""Coulomb and Stribeck friction of the actuators (derivation §7): the friction force against
numpy, bit-identical results without friction, the power balance of the machine with it, a leg
under a force below and above its breakaway force, the step limit of its slope at rest, the
inverse dynamics' open-loop replay and the exact linearization with friction on."""
import dataclasses
import hashlib
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from stewart_sim import Machine, Model, Params, sizing
from stewart_sim import linearization as lin
from stewart_sim import machine_core as core
from stewart_sim.actuators import RK4_STABILITY_LIMIT, Actuator, friction_force, friction_slope_at
from stewart_sim.controllers import OPEN_LOOP
from support import central_difference, random_states, rel_err
from test_sizing import DURATION, quintic, sines

P = Params.paper()
FRICTION = dict(coulomb_friction=30.0, stribeck_friction=20.0, stribeck_velocity=2e-3,
                friction_smoothing_velocity=1e-4)
"""A ball screw's dry friction of the order of the paper's actuator (its stall force is 1.4 kN)."""


def with_friction(params=P, **changes):
    return dataclasses.replace(params, **{**FRICTION, **changes})


def numpy_friction(v, F_c, F_s, v_s, v_eps):
    """F_f(v) = -(F_c + F_s exp(-(v/v_s)^2)) tanh(v/v_eps), N."""
    v = np.asarray(v, dtype=float)
    return -(F_c + F_s * np.exp(-(v / v_s) ** 2)) * np.tanh(v / v_eps)


# -- the force law ----------------------------------------------------------------------------
def test_params_fields_default_to_no_friction_and_are_checked():
    """The forces default to 0 (the paper has no dry friction); negative forces and non-positive
    velocities are refused, naming the field."""
    assert P.coulomb_friction == 0.0 and P.stribeck_friction == 0.0
    assert P.stribeck_velocity > 0 and P.friction_smoothing_velocity > 0
    assert P.units()["coulomb_friction"] == "N" and P.units()["friction_smoothing_velocity"] == "m/s"
    assert not Actuator.from_params(P).has_friction and Actuator.from_params(P).friction_pole == 0.0
    for field, value in (("coulomb_friction", -1.0), ("stribeck_friction", -1e-9), ("stribeck_velocity", 0.0),
                         ("friction_smoothing_velocity", -1e-4), ("coulomb_friction", math.nan)):
        with pytest.raises(ValueError, match=field):
            dataclasses.replace(P, **{field: value})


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
    assert friction_force(act, -20 * v_eps) == pytest.approx(F_c + F_s * math.exp(-(20 * v_eps / v_s) ** 2), rel=1e-15)
    assert friction_force(act, -1.0) == pytest.approx(F_c, rel=1e-15)
    slope = np.array([friction_slope_at(act, s) for s in v])
    h = 1e-9
    numeric = (numpy_friction(v + h, F_c, F_s, v_s, v_eps) - numpy_friction(v - h, F_c, F_s, v_s, v_eps)) / (2 * h)
    assert rel_err(slope, numeric) < 1e-7
    assert friction_slope_at(act, 0.0) == pytest.approx(-(F_c + F_s) / v_eps, rel=1e-15)
    assert act.friction_slope == pytest.approx((F_c + F_s) / v_eps, rel=1e-15)
    assert np.max(slope) > 0      # the Stribeck force fading with speed: a negative damping there


# -- no friction: the results of before, to the bit ----------------------------------------------
GOLDEN = {
    (("A", "exact", "lumped"), "dynamic"): {"derivative": "4dfabc52ecc34e9c", "A": "13ad15babbf39db9",
                                          "sizing": "2efd1aeeb09256be"},
    (("A", "exact", "lumped"), "static"): {"derivative": "f3d22fe50814e431", "A": "4e99345f1f9fc737",
                                         "sizing": "ddeaeea30632f7e2"},
    (("B", "paper", "two_mass"), "dynamic"): {"derivative": "dff40a1dede45882", "A": "de05502a701c8d5b",
                                            "sizing": "083a6c0148f1b14f"},
    (("B", "paper", "two_mass"), "static"): {"derivative": "c60c33038ee7921a", "A": "760da50d976b816a",
                                           "sizing": "68c7558878b501ba"},
}
"""SHA-256 (first 16 hex digits) of the bytes of Machine.derivative at 3 random states (and of the
machine's A, the sizing voltages and current rates) with Params.paper(), recorded with the code
before friction was added (commit f7e0902, numba 0.68 on x86-64): a change of the last bit of any
entry changes them.  (Another numba, LLVM or libm may change the last bits of the model itself;
then record them again from that commit.)"""


def _hashes(form, electrical):
    """The hashes of GOLDEN for one form and electrical option (computed as they were recorded)."""
    machine = Machine(Model(*form), electrical=electrical)
    rng = np.random.default_rng(3)
    h = hashlib.sha256()
    for x, xd in random_states(5, machine.model.params.home_pose, 3):
        y = machine.initial_state(x, xd, rng.normal(size=6))
        h.update(machine.derivative(y, 10 * rng.normal(size=6)).tobytes())
    out = {"derivative": h.hexdigest()[:16]}
    x, xd = random_states(6, machine.model.params.home_pose, 1)[0]
    out["A"] = hashlib.sha256(lin.linearize_machine(machine, x, xd).A.tobytes()).hexdigest()[:16]
    t = np.linspace(0, 1, 11)
    xs = [np.tile(x, (11, 1)) + 1e-3 * np.sin(t)[:, None] * np.arange(1, 7), np.tile(xd, (11, 1)),
          np.ones((11, 6)) * 0.1, np.ones((11, 6))]
    r = sizing.inverse_dynamics(machine, t, *xs)
    out["sizing"] = hashlib.sha256(r.voltage.tobytes() + r.current_rate.tobytes()).hexdigest()[:16]
    return out


@pytest.mark.parametrize("form, electrical", list(GOLDEN), ids=lambda v: "-".join(v) if isinstance(v, tuple) else v)
def test_without_friction_results_are_those_of_before_to_the_bit(form, electrical):
    """Machine.derivative, the machine's linearization and the sizing voltages with the default
    Params (no friction) hash as they did before friction was added (GOLDEN)."""
    assert _hashes(form, electrical) == GOLDEN[form, electrical]


def test_zero_forces_skip_the_friction_whatever_its_velocities():
    """With F_c = F_s = 0 the velocities do not matter (the friction is skipped, not evaluated):
    Machine.derivative is equal to the bit for extreme v_s and v_eps."""
    base = Machine(Model(params=P))
    odd = Machine(Model(params=dataclasses.replace(P, stribeck_velocity=5e-324, friction_smoothing_velocity=1e300)))
    rng = np.random.default_rng(4)
    for x, xd in random_states(8, P.home_pose, 3):
        y, v = base.initial_state(x, xd, rng.normal(size=6)), rng.normal(size=6)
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
    without loss; end stops out of the way."""
    p = with_friction(dataclasses.replace(P, back_emf_constant=P.torque_constant, leg_travel=0.1))
    machine = Machine(Model("A", "exact", "lumped", params=p), electrical="dynamic")
    model, act = machine.model, machine.actuator
    hold = lin.static_hold(machine)
    volts = hold.voltage + np.array([3.0, -2.0, 1.0, 0.2, -3.0, 0.05])     # breakaway 50 N ~ 2.2 V
    res = machine.simulate(np.tile(volts, (POWER_STEPS, 1)), POWER_DT, x0=hold.x, current0=hold.current)
    ld = np.array([model.jacobian(x) @ xd for x, xd in zip(res.x, res.xd)])
    i = res.current
    assert np.abs(ld).max() > 1.5 * act.v_s and np.abs(ld[-1]).min() < act.v_eps    # both regimes
    kinetic_potential = np.array([sum(model.energy(x, xd)) for x, xd in zip(res.x, res.xd)])
    energy = kinetic_potential + 0.5 * act.reflected_mass * (ld**2).sum(1) + 0.5 * act.L * (i**2).sum(1)
    friction_power = (numpy_friction(ld, act.F_c, act.F_s, act.v_s, act.v_eps) * ld).sum(1)
    power = (volts * i).sum(1) - act.R * (i**2).sum(1) - act.reflected_damping * (ld**2).sum(1) + friction_power
    change = energy[2:] - energy[:-2]
    simpson = lambda w: 2 * POWER_DT / 6 * (w[:-2] + 4 * w[1:-1] + w[2:])
    scale = 2 * POWER_DT * np.abs(power).max()
    miss = np.abs(change - simpson(power)) / scale
    assert miss[TRANSIENT_STEPS:].max() < POWER_RTOL
    assert miss.max() < POWER_RTOL_TRANSIENT
    assert (np.abs(change - simpson(power - friction_power)) / scale).max() > 1e6 * POWER_RTOL


def unloaded(**changes):
    """The paper's actuators under a platform of negligible mass, massless legs, no gravity: each leg
    runs unloaded, on its own (as tests/test_machine.py's free actuators)."""
    return with_friction(dataclasses.replace(P, platform_mass=1e-12, platform_inertia=np.full(3, 1e-15), g=0.0),
                         **changes)


def steady_rate(act, volts):
    """The first rate v >= 0 from rest where an unloaded leg under the voltage settles:
    (K_t/K_a)(V - K_b w v)/R - (N_a/K_a) v + F_f(v) = 0, by brentq on the first sign change."""
    def net(v):
        return (act.K_t / act.K_a * (volts - act.K_b * act.motor_speed_per_leg_speed * v) / act.R
                - act.reflected_damping * v + numpy_friction(v, act.F_c, act.F_s, act.v_s, act.v_eps))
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
    res = machine.simulate(np.tile(volts, (35000, 1)), 1e-5, record_every=5000)
    ld = machine.model.jacobian(res.x[-1]) @ res.xd[-1]
    expected = np.array([steady_rate(act, v) for v in volts])
    assert rel_err(ld, expected) < 1e-9
    free = act.K_t * volts / (act.R * act.N_a + act.K_t * act.K_b * act.motor_speed_per_leg_speed)   # no friction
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
        A = np.array([[-(act.reflected_damping + s) / m, act.K_t / (act.K_a * m)],
                      [-act.K_b * act.motor_speed_per_leg_speed / act.L, -act.R / act.L]])
        pole = -np.abs(np.linalg.eigvals(A)).max()
    assert machine.max_step == pytest.approx(RK4_STABILITY_LIMIT / abs(pole), rel=1e-12)
    assert act.friction_pole == pytest.approx(-s / m, rel=1e-15)
    eigenvalues = np.linalg.eigvals(lin.linearize_machine(machine).A)
    fastest = np.abs(eigenvalues).max() * machine.max_step
    assert fastest <= RK4_STABILITY_LIMIT and fastest > 0.9 * RK4_STABILITY_LIMIT
    plain = Machine(Model(), electrical=electrical)
    assert plain.check_step(1e-5) == 1e-5 and machine.max_step < 1e-5
    with pytest.raises(ValueError, match="friction_smoothing_velocity"):
        machine.simulate(np.zeros((3, 6)), 1e-5)


# -- inverse dynamics and linearization with friction ---------------------------------------------
REPLAY_DT = 1e-5
REPLAY_FRICTION_TOLERANCE = (5e-9, 7e-10)
"""(pose m and rad, leg lengths m) over 2 s of the replay with friction at 10 us (dynamic).
Measured (the sines, worst): 4.9e-10 rad and 6.7e-11 m (the quintic 2.1e-12 rad); 2.0e-9, 1.2e-10
rad at 20 and 5 us: 4x per halving of dt, as without friction, but 35x larger (the friction turns
within ~4 ms at each reversal).  About 10x margin."""


@pytest.mark.parametrize("trajectory", [quintic, sines], ids=["quintic", "sines"])
def test_replay_with_friction_reproduces_the_trajectory(trajectory):
    """The voltages of the inverse dynamics with friction, replayed open loop (midpoint samples,
    as tests/test_sizing.py's replay) through Machine.simulate with the same friction, reproduce
    the trajectory within REPLAY_FRICTION_TOLERANCE over 2 s; the legs pass through rest (the sines
    several times), where the friction turns; the friction changes the voltages by more than 1 V,
    and the frictionless voltages replayed on the machine with friction miss by > 1000x the tolerance."""
    p = with_friction()
    machine = Machine(Model("A", "exact", params=p), electrical="dynamic")
    plain = Machine(Model("A", "exact", params=P), electrical="dynamic")
    traj = trajectory(p)
    start = sizing.inverse_dynamics_of(machine, traj, np.zeros(1))
    n_steps = int(round(DURATION / REPLAY_DT))
    mid = lambda m: (lambda t: sizing.inverse_dynamics_of(m, traj, t + REPLAY_DT / 2).voltage)
    kwargs = dict(x0=start.x[0], xd0=start.xd[0], current0=start.current[0], n_steps=n_steps, record_every=1000)
    res = machine.simulate(mid(machine), REPLAY_DT, **kwargs)
    x_ref = traj.evaluate(res.t)[0]
    pose_tolerance, length_tolerance = REPLAY_FRICTION_TOLERANCE
    lengths = machine.model.leg_lengths(x_ref)
    assert np.abs(res.x - x_ref).max() < pose_tolerance
    assert np.abs(res.leg_lengths - lengths).max() < length_tolerance
    assert np.abs(res.leg_lengths_integrated - lengths).max() < length_tolerance
    t = np.linspace(0.0, DURATION, 2001)
    with_f, without = sizing.inverse_dynamics_of(machine, traj, t), sizing.inverse_dynamics_of(plain, traj, t)
    if trajectory is sines:                                  # every leg turns, through rest
        assert np.all(np.any(np.diff(np.sign(with_f.rate), axis=0) != 0, axis=0))
    else:                                                    # from rest to rest
        assert np.abs(with_f.rate[[0, -1]]).max() == 0.0
    np.testing.assert_allclose(with_f.friction, numpy_friction(with_f.rate, **{
        "F_c": p.coulomb_friction, "F_s": p.stribeck_friction, "v_s": p.stribeck_velocity,
        "v_eps": p.friction_smoothing_velocity}), rtol=0, atol=1e-13)
    drive = with_f.current * machine.actuator.K_t / machine.actuator.K_a
    np.testing.assert_allclose(drive - without.current * machine.actuator.K_t / machine.actuator.K_a,
                               -with_f.friction, rtol=0, atol=1e-10 * np.abs(drive).max())
    assert np.abs(with_f.voltage - without.voltage).max() > 1.0
    res_plain = machine.simulate(mid(plain), REPLAY_DT, **{**kwargs, "current0": without.current[0]})
    assert np.abs(res_plain.leg_lengths - lengths).max() > 1000 * length_tolerance


H = 3e-8
"""Central-difference step (m, rad, m/s, rad/s, A) for the linearization with friction: at rest a
leg's rate changes by ~H against v_eps = 1e-4 m/s, a truncation of ~(H/v_eps)^2/3 = 3e-8 of the
friction's slope (at H = 1e-7 it was 3e-7, too near the tolerance), rounding ~1e-16/H of the scale.
Tolerance 1e-6 of each block; measured at most 2.6e-8 (the rate columns of the rate rows, at rest)."""


def close(exact, numeric, tolerance=1e-6):
    """max |exact - numeric| within tolerance of max |numeric| (a zero block must be exactly zero)."""
    return np.max(np.abs(exact - numeric)) <= tolerance * np.abs(numeric).max()


@pytest.mark.parametrize("electrical", ["dynamic", "static"])
@pytest.mark.parametrize("moving", [False, True], ids=["at_rest", "moving"])
def test_linearization_with_friction_matches_central_differences(electrical, moving):
    """A and B of the machine with friction against central differences of Machine.derivative (the
    kept states), to 1e-6 of the largest entry of each block: at rest (xd = 0, every leg at v = 0,
    the friction's slope -(F_c + F_s)/v_eps at its steepest) and moving (random rates, the legs'
    rates across the Stribeck velocity, chosen 0.02 m/s here); the friction changes A's rate
    columns there by more than 1e-3 of their largest entry (it is tested, not negligible)."""
    p = with_friction(dataclasses.replace(P, leg_travel=0.1), stribeck_velocity=0.02)
    machine = Machine(Model("A", "exact", "lumped", params=p), electrical=electrical)
    plain = Machine(Model("A", "exact", "lumped", params=dataclasses.replace(P, leg_travel=0.1)),
                    electrical=electrical)
    n = 18 if electrical == "dynamic" else 12
    rng = np.random.default_rng(12)
    for x, xd in random_states(14, P.home_pose, 2):
        xd = xd if moving else np.zeros(6)
        voltage, current = rng.normal(size=6), 0.1 * rng.normal(size=6)
        dynamic_current = current if electrical == "dynamic" else None
        system = lin.linearize_machine(machine, x, xd, dynamic_current, voltage)
        y0 = machine.initial_state(x, xd, current)

        def state(s):
            y = y0.copy()
            y[:n] = s
            return y
        numeric_A = central_difference(lambda s: machine.derivative(state(s), voltage)[:n], y0[:n], H)
        numeric_B = central_difference(lambda v: machine.derivative(y0, v)[:n], voltage, 1e-3)
        blocks = [slice(0, 6), slice(6, 12), slice(12, n)][: n // 6]
        for r in blocks:
            for c in blocks:
                assert close(system.A[r, c], numeric_A[r, c]), (r, c, rel_err(system.A[r, c], numeric_A[r, c]))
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
    machine = Machine(Model(legs="massless", params=unloaded(friction_smoothing_velocity=1e-6)), electrical="static")
    act = machine.actuator
    volts = np.full(6, 0.05 * (act.F_c + act.F_s) * act.R * act.K_a / act.K_t)
    expected = steady_rate(act, volts[0])
    rates = {}
    for factor in (0.9, 1.05):
        n = 2000
        y = machine.initial_state()
        record, volt_record = np.empty((n + 1, core.RECORD_SIZE)), np.empty((n + 1, 6))
        events = np.zeros((3, 6), dtype=np.int64)
        events[core.FIRST_CONTACT] = -1
        step, why = core.run(machine.data, OPEN_LOOP, y, np.tile(volts, (n + 1, 1)), np.zeros(0),
                             factor * machine.max_step, 0, n, 1, 1, np.zeros(12), np.zeros(6), record, volt_record,
                             events)
        assert (step, why) == (-1, core.OK)
        rates[factor] = machine.model.jacobian(record[-1, core.X]) @ record[-1, core.XD]
    assert rel_err(rates[0.9], np.full(6, expected)) < 1e-6
    assert np.all(rates[1.05] < 0)
