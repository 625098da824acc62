"""Compliant legs (derivation §16): Params.leg_stiffness and leg_damping make the actuators'
outputs states of their own, joined to the leg lengths l(X) by a spring and a damper.

Checked against independent computations: the energy balance of a run (the platform's energy
from Model.energy, the actuators' and the springs' from the records, the power of the motors
and dampers integrated by Simpson's rule); the linearization against central differences of
Machine.derivative; the linearization's undamped modes against the generalized eigenvalues of
the 12-DOF mass-spring system built from Model.modes' stiffness; the rigid legs as the limit
of stiffer springs (the error falls as 1/k); the fixed-step bound; Params' checks and round
trips through the run file and the NPZ."""

import dataclasses
import math

import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import cumulative_simpson

from stewart_sim import (
    ArgumentError,
    Machine,
    MinimumJerk,
    Model,
    RunOptions,
    Start,
    frequency_response,
    linearize_machine,
    static_hold,
)
from stewart_sim.io.params_toml import params_toml, read_params_toml
from stewart_sim.io.readers import read_params
from stewart_sim.io.series import params_metadata
from stewart_sim.model.geometry import angular_velocity_map
from stewart_sim.presets import paper

QUIET = RunOptions(progress=False)
STIFFNESS = 5e6  # N/m: modes of a few hundred Hz on the paper's machine, steps of 1e-5 s


def compliant(stiffness=STIFFNESS, damping=300.0, **fields):
    """The paper's machine on compliant legs."""
    return dataclasses.replace(
        paper.params(), leg_stiffness=stiffness, leg_damping=damping, **fields
    )


@pytest.fixture(scope="module")
def model():
    return Model("A", "exact", params=compliant())


@pytest.mark.parametrize("electrical", ["static", "dynamic"])
def test_energy_balance(model, electrical):
    """E(t) - E(0) = the work of the motors' forces minus the actuators' and legs' damping,
    to 1e-7 of the energy exchanged, over 4000 steps of 1e-5 s from undeflected springs (the
    platform drops onto them and rings) under constant voltages.

    E = K(X, Xd) + U(X) + 1/2 m_a |qdot|^2 + 1/2 k |q - l(X)|^2;
    P = sum (K_t i/K_a - (N_a/K_a) qdot) qdot - c |qdot - J Xd|^2."""
    machine = Machine(model, electrical=electrical)
    act, p = machine.actuator, model.params
    voltage = static_hold(machine).voltage + [1.0, -0.5, 0.0, 0.3, 0.0, 0.0]
    r = machine.simulate(np.tile(voltage, (4000, 1)), 1e-5, options=QUIET)
    q, qd = r.leg_lengths_integrated, r.travel_rate
    platform = np.array([sum(model.energy(x, xd)) for x, xd in zip(r.x, r.xd, strict=True)])
    ld = np.einsum("nij,nj->ni", np.array([model.jacobian(x) for x in r.x]), r.xd)
    energy = (
        platform
        + 0.5 * act.reflected_mass * (qd**2).sum(1)
        + 0.5 * p.leg_stiffness * ((q - r.leg_lengths) ** 2).sum(1)
    )
    power = ((act.K_t / act.K_a * r.current - act.reflected_damping * qd) * qd).sum(1)
    power -= p.leg_damping * ((qd - ld) ** 2).sum(1)
    work = cumulative_simpson(power, x=r.t, initial=0.0)
    exchanged = np.abs(energy - energy[0]).max()
    assert exchanged > 1e-4  # J: the run does something
    assert np.abs(q - r.leg_lengths).max() > 1e-7  # m: the springs deflect
    np.testing.assert_allclose(energy - energy[0], work, rtol=0, atol=1e-7 * exchanged)


@pytest.mark.parametrize("loaded", [False, True], ids=["unloaded", "wrench"])
@pytest.mark.parametrize("electrical", ["static", "dynamic"])
def test_linearization_matches_central_differences(model, electrical, loaded):
    """linearize_machine's A (24 or 30 states) equals central differences of
    Machine.derivative in the states kept, to 1e-7 of each row's largest entry, at a moving
    state with the springs at their hold deflection; also under a held external wrench (a
    payload's 80 N off-centre, moments of a few N m) at a tilted pose, where the wrench's
    moment moves with E(x)."""
    machine = Machine(model, electrical=electrical)
    xd = np.array([0.01, 0.02, -0.01, 0.1, -0.05, 0.2])
    x = model.params.home_pose + ([0.002, -0.003, 0.004, 0.05, -0.08, 0.1] if loaded else 0.0)
    wrench = np.array([10.0, -20.0, -80.0, 3.0, -2.0, 4.0]) if loaded else np.zeros(6)
    system = linearize_machine(machine, x=x, xd=xd, wrench=wrench)
    np.testing.assert_array_equal(system.operating_point.wrench, wrench)
    point = system.operating_point
    y = machine.initial_state()
    y[0:6], y[6:12], y[12:18] = point.x, point.xd, point.current
    y[18:24] = model.leg_lengths(point.x) + point.forces / model.params.leg_stiffness
    y[24:30] = model.jacobian(point.x) @ point.xd
    kept = [*range(12), *range(18, 30)] + ([*range(12, 18)] if electrical == "dynamic" else [])
    assert system.A.shape == (len(kept), len(kept))
    assert system.state_names[12] == "travel1_m" and system.state_names[18] == "travel1_rate_m_s"
    fd = np.empty_like(system.A)
    for column, slot in enumerate(kept):
        h = 1e-7 * max(1.0, abs(y[slot]))
        up, down = y.copy(), y.copy()
        up[slot] += h
        down[slot] -= h
        rate_up = machine.derivative(up, point.voltage, wrench)
        rate_down = machine.derivative(down, point.voltage, wrench)
        fd[:, column] = (rate_up[kept] - rate_down[kept]) / (2 * h)
    scale = np.abs(system.A).max(axis=1, keepdims=True)
    assert np.abs(fd - system.A).max() <= 1e-7 * scale.max()
    assert np.all(np.abs(fd - system.A) <= 1e-7 * scale)


def test_undamped_modes_are_those_of_the_mass_spring_system():
    """With no damping anywhere and the currents held (the mechanical 24x24 block of the
    dynamic linearization), the eigenvalues come in pairs +-lambda with -lambda^2 the
    generalized eigenvalues w^2 of K = [[K_X, -k J^T], [-k J, k I]] and diag(M, m_a I), K_X the
    stiffness of Model.modes (its elastic, geometric and gravity terms) at the static hold: to
    1e-9 of the largest.  Six of them are the platform's oscillating modes above 100 Hz; the
    six slowest (the whole machine riding on the free actuators) are near zero."""
    p = compliant(damping=0.0, motor_damping=0.0, screw_damping=0.0)
    model = Model("A", "exact", params=p)
    machine = Machine(model, electrical="dynamic")
    x = p.home_pose + [0.003, -0.002, 0.004, 0.02, -0.03, 0.05]
    mechanical = linearize_machine(machine, x=x).A[:24, :24]  # X, Xd, q, qdot
    squares = np.linalg.eigvals(mechanical) ** 2
    omega_squared = np.sort(-squares.real)[::2]  # each pair once
    assert np.abs(squares.imag).max() <= 1e-9 * np.abs(squares).max()
    held = model.modes(x, p.leg_stiffness)
    k, J, m_a = p.leg_stiffness, model.jacobian(x), machine.actuator.reflected_mass
    stiffness = np.block([[held.stiffness, -k * J.T], [-k * J, k * np.eye(6)]])
    mass = scipy.linalg.block_diag(held.mass_matrix, m_a * np.eye(6))
    expected = np.sort(scipy.linalg.eigh(stiffness, mass, eigvals_only=True))
    np.testing.assert_allclose(omega_squared, expected, rtol=0, atol=1e-9 * expected.max())
    assert np.sqrt(expected[6:].min()) / (2 * math.pi) > 100  # Hz


def test_stiff_legs_tend_to_the_rigid_machine():
    """A tracked move on legs of 5e8 and 5e9 N/m against the rigid machine: the platform's pose
    differs by less than 2e-8 m at 5e9 N/m, and ten times the stiffness gives between 7 and 13
    times less difference (first order in 1/k)."""
    p0 = paper.params()
    move = MinimumJerk(
        start=p0.home_pose,
        end=p0.home_pose + [0.002, -0.001, 0.004, 0, 0.01, 0.005],
        duration=0.02,
        t0=0.0,
    )
    options = RunOptions(record_every=10, progress=False)

    def run(params):
        machine = Machine(Model("A", "exact", params=params), electrical="static")
        return machine.track(move, 1e-5, n_steps=3000, options=options).x

    rigid = run(p0)
    differences = [np.abs(run(compliant(k, 2e-2 * math.sqrt(k))) - rigid).max() for k in (5e8, 5e9)]
    assert differences[1] < 2e-8
    assert 7 < differences[0] / differences[1] < 13


def test_step_bound_includes_the_springs(model):
    """max_step falls below 2.785 over the springs' fastest pole at home, which is within 2 %
    of the linearization's fastest mechanical mode; a step above it is refused, naming
    Params.leg_stiffness."""
    machine = Machine(model, electrical="static")
    assert machine.compliant and not Machine(Model(params=paper.params())).compliant
    assert machine.max_step <= 2.785 / machine.spring_pole * (1 + 1e-12)
    system = linearize_machine(machine)
    fastest = np.abs(np.linalg.eigvals(system.A)).max()
    assert abs(machine.spring_pole / fastest - 1) < 0.02
    with pytest.raises(ArgumentError, match="leg_stiffness") as err:
        machine.check_step(1.2 * machine.max_step)
    assert err.value.argument == "dt"
    assert machine.check_step(0.99 * machine.max_step) == 0.99 * machine.max_step


def test_travel_rate_only_for_compliant_legs(model):
    """A compliant run's result has the travel rates (also in its CSV columns); a rigid run's
    has none, and its linearization refuses a travel."""
    r = Machine(model).simulate(np.zeros((10, 6)), 1e-5, options=QUIET)
    assert r.travel_rate.shape == (11, 6) and "travel_rate" in r.arrays()
    rigid = Machine(Model(params=paper.params()))
    assert rigid.simulate(np.zeros((10, 6)), 1e-5, options=QUIET).travel_rate is None
    with pytest.raises(ArgumentError) as err:
        linearize_machine(rigid, travel=np.ones(6))
    assert err.value.argument == "travel"


@pytest.mark.parametrize(
    "field, value",
    [
        ("leg_stiffness", 0.0),
        ("leg_stiffness", -1e6),
        ("leg_stiffness", math.nan),
        ("leg_stiffness", -math.inf),
        ("leg_stiffness", 1e13),
        ("leg_damping", -1.0),
        ("leg_damping", math.inf),
    ],
)
def test_params_refuse_bad_compliance(field, value):
    with pytest.raises(ArgumentError) as err:
        dataclasses.replace(paper.params(), **{field: value})
    assert err.value.argument == f"Params.{field}"


@pytest.mark.parametrize("stiffness", [math.inf, 5e7])
def test_compliance_round_trips(stiffness, tmp_path):
    """The rigid default (inf) and a finite stiffness come back from the NPZ's JSON and from a
    run file's [params] table as the same Params."""
    p = compliant(stiffness, 12.5)
    assert paper.params().leg_stiffness == math.inf and paper.params().leg_damping == 0.0
    np.savez(tmp_path / "run.npz", **params_metadata(p))
    assert read_params(tmp_path / "run.npz") == p
    (tmp_path / "p.toml").write_text(params_toml(p))
    assert read_params_toml(tmp_path / "p.toml") == p


def test_compliance_response_matches_a_simulated_sinusoidal_wrench(model):
    """The linearization's response from a vertical force to the platform's z at 150 Hz
    (python-control) equals the one fitted to a simulated run under a 5 N sinusoidal force
    from the equilibrium start, held over each step (the hold's half-step delay taken out):
    to 2e-3 of its magnitude."""
    pytest.importorskip("control")
    machine = Machine(model, electrical="static")
    frequency, amplitude, dt = 150.0, 5.0, 1e-5
    system = linearize_machine(machine, wrench_input=True)
    assert system.input_names[6:] == (
        "force_x_N",
        "force_y_N",
        "force_z_N",
        "moment_x_N_m",
        "moment_y_N_m",
        "moment_z_N_m",
    )
    assert system.output_names[12:] == ("x_m", "y_m", "z_m", "alpha_rad", "beta_rad", "gamma_rad")
    expected = frequency_response(system, [frequency], "force_z_N", "z_m").response[0, 0, 0]
    expected *= np.exp(-1j * math.pi * frequency * dt)  # the zero-order hold's delay

    def wrench(t):
        return np.outer(amplitude * np.sin(2 * math.pi * frequency * t), [0, 0, 1, 0, 0, 0])

    voltage = np.tile(static_hold(machine).voltage, (20000, 1))
    r = machine.simulate(voltage, dt, start=Start(equilibrium=True), wrench=wrench, options=QUIET)
    late = r.t > 0.06  # the start's transients have died out
    phase = 2 * math.pi * frequency * r.t[late]
    basis = np.column_stack([np.sin(phase), np.cos(phase), np.ones(late.sum()), r.t[late]])
    a, b, _, _ = np.linalg.lstsq(basis, r.x[late, 2], rcond=None)[0]
    measured = complex(a, b) / amplitude  # z = amplitude Im(H exp(i w t))
    assert abs(measured - expected) <= 2e-3 * abs(expected)


@pytest.mark.parametrize("legs", ["rigid", "compliant"])
def test_wrench_enters_as_its_generalized_force(model, legs):
    """Machine.derivative under a wrench [f, m] equals the derivative without it plus
    Mt^-1 [f, E^T m] in the pose rates (E the exact angular-velocity map, Mt = M + m_a J^T J
    for rigid legs, M for compliant ones), to 1e-12 relative; nothing else changes."""
    m = model if legs == "compliant" else Model("A", "exact", params=paper.params())
    machine = Machine(m)
    x = m.params.home_pose + [0.004, -0.003, 0.002, 0.05, -0.04, 0.1]
    y = machine.initial_state(Start(x=x, xd=[0.01, 0, -0.02, 0.1, 0, 0.05]))
    wrench = np.array([3.0, -2.0, 15.0, 0.4, -0.7, 1.1])
    change = machine.derivative(y, np.ones(6), wrench) - machine.derivative(y, np.ones(6))
    mass = m.mass_matrix(x)
    if legs == "rigid":
        J = m.jacobian(x)
        mass = mass + machine.actuator.reflected_mass * J.T @ J
    force = np.r_[wrench[:3], angular_velocity_map(x)[0].T @ wrench[3:]]
    expected = np.linalg.solve(mass, force)
    np.testing.assert_allclose(change[6:12], expected, rtol=1e-12, atol=1e-12 * abs(expected).max())
    assert np.all(change[:6] == 0) and np.all(change[12:18] == 0)
    if legs == "rigid":  # the integrated leg accelerations follow J Xdd
        np.testing.assert_allclose(change[24:30], J @ expected, rtol=1e-10, atol=1e-12)
    else:
        assert np.all(change[18:30] == 0)


def test_equilibrium_start_holds_still(model):
    """Start(equilibrium=True) under the static hold's voltages: the platform stays within
    1e-9 m of home over 0.05 s, rigid or compliant (its springs deflected by F/k); with a rate
    or currents given it is refused."""
    for params in (paper.params(), model.params):
        machine = Machine(Model("A", "exact", params=params), electrical="static")
        voltage = np.tile(static_hold(machine).voltage, (5000, 1))
        r = machine.simulate(voltage, 1e-5, start=Start(equilibrium=True), options=QUIET)
        assert np.abs(r.x - params.home_pose).max() < 1e-9
    y = Machine(model).initial_state(Start(equilibrium=True))
    forces = model.inverse_dynamics(model.params.home_pose, np.zeros(6), np.zeros(6))
    np.testing.assert_allclose(
        y[18:24] - model.leg_lengths(model.params.home_pose), forces / STIFFNESS, atol=1e-15
    )  # m: the rounding of l + F/k
    with pytest.raises(ArgumentError) as err:
        Start(equilibrium=True, current=np.ones(6))
    assert err.value.argument == "Start.equilibrium"


def test_wrench_is_checked(model):
    machine = Machine(model)
    with pytest.raises(ArgumentError) as err:
        machine.simulate(np.zeros((10, 6)), 1e-5, wrench=np.ones((9, 6)), options=QUIET)
    assert err.value.argument == "n_steps"
    with pytest.raises(ArgumentError) as err:
        machine.simulate(np.zeros((10, 6)), 1e-5, wrench=[0, 0, math.nan, 0, 0, 0], options=QUIET)
    assert err.value.argument == "wrench"
    with pytest.raises(ArgumentError) as err:
        linearize_machine(machine, wrench_input="yes")
    assert err.value.argument == "wrench_input"


def test_model_stiffness_and_modes_default_to_the_params(model):
    """Model.modes and Model.stiffness without a stiffness take Params.leg_stiffness (the
    same numbers as given explicitly); for rigid legs they ask for one, naming it."""
    x = model.params.home_pose
    np.testing.assert_array_equal(model.modes(x).frequencies, model.modes(x, STIFFNESS).frequencies)
    np.testing.assert_array_equal(model.stiffness(x), model.stiffness(x, STIFFNESS))
    with pytest.raises(ArgumentError) as err:
        Model(params=paper.params()).modes(x)
    assert err.value.argument == "leg_stiffness"
