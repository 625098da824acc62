"""The drives (actuators.DRIVES): a voltage amplifier (the paper's), a current-controlled
amplifier and an ideal force command, each checked against an independent computation: the
current drive's current equals its command at once (static) or follows it as
i(t) = i_target + (i0 - i_target) exp(-w_c t) (dynamic, its loop bandwidth), within its
current limit; the force drive's accelerations equal (M + m_a J^T J)^-1 (J^T (u - n_a J Xd -
m_a Jdot Xd) - V_m Xd - G) written here with the model's terms; every drive's linearization
equals central differences of Machine.derivative, rigid and compliant; a model-based controller
tracks through the current drive."""

import dataclasses
import math

import numpy as np
import pytest

from stewart_sim import (
    ArgumentError,
    ComputedTorque,
    Machine,
    MinimumJerk,
    Model,
    RunOptions,
    Start,
    linearize_machine,
    static_hold,
)
from stewart_sim.presets import paper

QUIET = RunOptions(progress=False)


def machine_of(drive, electrical="static", **fields):
    p = dataclasses.replace(paper.params(), **fields)
    return Machine(Model("A", "exact", params=p), electrical=electrical, drive=drive)


def test_current_drive_static_follows_its_command():
    """Commanded currents (0.3 A and -0.2 A on two legs, the rest 0) are the motor currents at
    every record, and the recorded voltage is R i + K_b w_m(J Xd) (1e-12)."""
    machine = machine_of("current")
    act = machine.actuator
    command = np.zeros((2000, 6))
    command[:, 0], command[:, 3] = 0.3, -0.2
    r = machine.simulate(command, 1e-4, options=QUIET)
    np.testing.assert_allclose(r.current[:-1], command, rtol=0, atol=1e-15)
    ld = np.array([machine.model.jacobian(x) @ xd for x, xd in zip(r.x, r.xd, strict=True)])
    emf = act.K_b * act.motor_speed_per_leg_speed * ld
    np.testing.assert_allclose(r.voltage, act.R * r.current + emf, rtol=1e-12, atol=1e-12)


def test_current_drive_dynamic_is_first_order():
    """From the equilibrium start a step of +0.5 A on leg 1's command: its current is
    i_hold + 0.5 (1 - exp(-w_c t)) to 1e-7 A (w_c = 2 pi 2 kHz, dt 5 us), whatever the platform
    does (the loop rejects the back emf while the supply suffices)."""
    machine = machine_of("current", "dynamic")
    hold = static_hold(machine).current
    command = np.tile(hold, (400, 1))
    command[:, 0] += 0.5
    r = machine.simulate(command, 5e-6, start=Start(equilibrium=True), options=QUIET)
    expected = hold[0] + 0.5 * (1 - np.exp(-machine.actuator.w_c * r.t))
    np.testing.assert_allclose(r.current[:, 0], expected, rtol=0, atol=1e-7)
    np.testing.assert_allclose(r.current[:, 1:], np.tile(hold[1:], (len(r.t), 1)), atol=1e-15)


@pytest.mark.parametrize("electrical", ["static", "dynamic"])
def test_current_drive_never_passes_its_limits(electrical):
    """A 5 A command against a 1 A current limit: the current stays within 1 A (1e-12), and
    the events say the limit acted; a 2 V supply keeps the motors' voltages within 2 V."""
    machine = machine_of("current", electrical, current_limit=1.0, supply_voltage=2.0)
    command = np.zeros((4000, 6))
    command[:, 2] = 5.0
    r = machine.simulate(command, 1e-5, options=QUIET)
    assert np.abs(r.current).max() <= 1.0 * (1 + 1e-12)
    assert np.abs(r.voltage).max() <= 2.0 * (1 + 1e-12)
    assert 3 in r.events["current_limited"] and 3 in r.events["supply_limited"]


def test_force_drive_accelerations():
    """Machine.derivative with the force drive at a moving state equals the task-space
    equation of §8 written here with the model's M, J, Jdot, V_m Xd and G (1e-10 relative)."""
    machine = machine_of("force")
    model, act = machine.model, machine.actuator
    x = model.params.home_pose + [0.003, -0.002, 0.004, 0.02, -0.03, 0.05]
    xd = np.array([0.01, -0.02, 0.015, 0.1, 0.05, -0.2])
    u = np.array([5.0, -3.0, 8.0, 1.0, 0.0, -2.0])
    dy = machine.derivative(machine.initial_state(Start(x=x, xd=xd)), u)
    J, m_a, n_a = model.jacobian(x), act.reflected_mass, act.reflected_damping
    mass = model.mass_matrix(x) + m_a * J.T @ J
    jdot_xd = model.jacobian_dot(x, xd) @ xd
    rhs = J.T @ (u - n_a * J @ xd - m_a * jdot_xd) - model.coriolis_vector(x, xd)
    expected = np.linalg.solve(mass, rhs - model.gravity(x))
    np.testing.assert_allclose(dy[6:12], expected, rtol=1e-10, atol=1e-10 * abs(expected).max())


CASES = [
    ("current", "static", math.inf),
    ("current", "dynamic", math.inf),
    ("force", "dynamic", math.inf),
    ("current", "dynamic", 5e6),
    ("force", "static", 5e6),
]


@pytest.mark.parametrize("drive, electrical, stiffness", CASES)
def test_linearization_of_each_drive(drive, electrical, stiffness):
    """linearize_machine's A and B for each drive (rigid and compliant legs) equal central
    differences of Machine.derivative in the states kept and in the commands (1e-7 of each
    row's largest entry); its inputs are named in the drive's unit."""
    machine = machine_of(drive, electrical, leg_stiffness=stiffness, leg_damping=200.0)
    model = machine.model
    system = linearize_machine(machine, xd=[0.01, 0.02, -0.01, 0.1, -0.05, 0.2])
    unit = {"current": "_A", "force": "_N"}[drive]
    assert system.input_names[0].endswith(unit)
    point = system.operating_point
    y = machine.initial_state(Start(x=point.x, xd=point.xd))
    y[12:18] = point.current
    if machine.compliant:
        y[18:24] = model.leg_lengths(point.x) + point.forces / stiffness
    kept = [*range(12)] + ([*range(18, 30)] if machine.compliant else [])
    if electrical == "dynamic" and drive != "force":
        kept += [*range(12, 18)]
    assert system.A.shape == (len(kept), len(kept))
    u = point.voltage
    fd_A, fd_B = np.empty_like(system.A), np.empty_like(system.B)
    for column, slot in enumerate(kept):
        h = 1e-7 * max(1.0, abs(y[slot]))
        up, down = y.copy(), y.copy()
        up[slot] += h
        down[slot] -= h
        fd_A[:, column] = (machine.derivative(up, u) - machine.derivative(down, u))[kept] / (2 * h)
    for m in range(6):
        h = 1e-7 * max(1.0, abs(u[m]))
        du = np.zeros(6)
        du[m] = h
        fd_B[:, m] = (machine.derivative(y, u + du) - machine.derivative(y, u - du))[kept] / (2 * h)
    for fd, exact in ((fd_A, system.A), (fd_B, system.B)):
        scale = np.abs(exact).max(axis=1, keepdims=True) + 1e-300
        assert np.all(np.abs(fd - exact) <= 1e-7 * scale + 1e-9)


def test_computed_torque_through_the_current_drive():
    """ComputedTorque() on the current drive commands amperes (the drive's unit, unlimited
    here): a 5 mm lift tracked within 20 um; a voltage limit in V is refused for it."""
    machine = machine_of("current")
    p = machine.model.params
    move = MinimumJerk(
        start=p.home_pose, end=p.home_pose + [0, 0, 0.005, 0, 0, 0], duration=0.3, t0=0.0
    )
    r = machine.track(move, 1e-4, ComputedTorque(), n_steps=4000, options=QUIET)
    assert np.abs(r.leg_lengths_integrated - r.reference).max() < 2e-5
    with pytest.raises(ArgumentError) as err:
        machine.track(move, 1e-4, ComputedTorque(voltage_limit=60.0), n_steps=10)
    assert err.value.argument == "ComputedTorque.voltage_limit"
    with pytest.raises(ArgumentError) as err:
        Machine(machine.model, drive="torque")
    assert err.value.argument == "drive"
    for option, value in (("joint_limits", "warn"), ("sensing", 1e-6)):
        with pytest.raises(ArgumentError) as err:
            Machine(machine.model, **{option: value})
        assert err.value.argument == option
