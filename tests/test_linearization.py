"""Linearization (stewart_sim.analysis.linearization, Model.linearize): A, B of the model and
A, B, C, D of the machine against central differences of the nonlinear equations, the static
hold, the modes, the python-control system (LinearSystem.to_control) and the frequency response
against a simulated sinusoidal voltage, the margins of loops computed by hand, and the files
(io.results.write_result) and figure (viz.figures) of a linearization."""

import csv
import dataclasses
import json
import math

import numpy as np
import pytest

from stewart_sim import ArgumentError, Machine, Model, RunOptions, Start
from stewart_sim.analysis import linearization as lin
from stewart_sim.io.files import RunFolder
from stewart_sim.io.results import write_result
from stewart_sim.machine import loop
from stewart_sim.model.geometry import rotation
from stewart_sim.presets import paper
from stewart_sim.viz.figures import bode_figure, figure_of
from stewart_sim.viz.plots import save_png
from support import ALL_MODELS, central_difference, model_id, random_states, rel_err

P = paper.params()
WIDE = dataclasses.replace(P, leg_travel=0.045)
"""End stops at +-45 mm, so that the random poses (+-20 mm, +-10 deg; the seeds used here move a
leg by at most 35 mm) keep every leg inside them.  (Params refuses more than 47 mm: the lower leg,
0.22 m, must fit in the shortest leg, the home length 0.267 m less leg_travel.)"""
H = 1e-6
"""Central-difference step (m, rad, m/s, rad/s, A): truncation ~H^2 and rounding ~1e-16/H of
the scale, so the differences are good to ~1e-9 relative; the tolerances below are 1e-6."""


@pytest.mark.parametrize("key", ALL_MODELS, ids=model_id)
def test_model_linearization_matches_central_differences(models, key):
    """A = d[Xd, Xdd]/d[X, Xd] and B = d[Xd, Xdd]/dF of the model against central differences of
    Model.forward_dynamics, to 1e-6 of the largest entry of each block (B to 1e-9: Xdd is linear in
    F)."""
    model = models[key]
    rng = np.random.default_rng(7)
    for x, xd in random_states(5, model.params.home_pose, 2):
        forces = model.inverse_dynamics(x, xd, rng.normal(size=6)) + rng.normal(size=6)
        A, B = model.linearize(x, xd, forces)
        f = lambda s: np.r_[s[6:], model.forward_dynamics(s[:6], s[6:], forces)]
        numeric = central_difference(f, np.r_[x, xd], H)
        np.testing.assert_array_equal(A[:6], np.c_[np.zeros((6, 6)), np.eye(6)])
        assert rel_err(A[6:, :6], numeric[6:, :6]) < 1e-6
        assert rel_err(A[6:, 6:], numeric[6:, 6:]) < 1e-6
        numeric_B = central_difference(lambda F: model.forward_dynamics(x, xd, F), forces, 1.0)
        assert np.all(B[:6] == 0) and rel_err(B[6:], numeric_B) < 1e-9


def close(exact, numeric, tolerance=1e-6):
    """max |exact - numeric| within tolerance of max |numeric| (a zero block must be exactly
    zero)."""
    return np.max(np.abs(exact - numeric)) <= tolerance * np.abs(numeric).max()


def machine_outputs(machine, x, xd, current, voltage):
    """Leg lengths by inverse kinematics and the current the machine records at step 0 of a
    one-step simulation (with "static", the current of i = (V - K_b w_m)/R)."""
    res = machine.simulate(
        np.atleast_2d(voltage),
        1e-6,
        start=Start(x, xd, current),
        options=RunOptions(progress=False),
    )
    return np.r_[machine.model.leg_lengths(x), res.current[0]]


@pytest.mark.parametrize("electrical", ["dynamic", "static"])
@pytest.mark.parametrize(
    "key", [("A", "exact", "lumped"), ("B", "paper", "two_mass")], ids=model_id
)
def test_machine_linearization_matches_central_differences(key, electrical):
    """A, B, C, D of the machine against central differences of Machine.derivative (the kept
    states only) and of the outputs (inverse kinematics, the recorded current), to 1e-6 of the
    largest entry of each block, unloaded and (after the first state) under a held external
    wrench (tens of N, a few N m: its moment moves with E(x)); with "static" the current slots
    of the 30-entry state are not states: the derivative does not depend on them."""
    machine = Machine(Model(*key, params=WIDE), electrical=electrical)
    n = 18 if electrical == "dynamic" else 12
    rng = np.random.default_rng(11)
    for k, (x, xd) in enumerate(random_states(13, WIDE.home_pose, 3)):
        voltage, current = rng.normal(size=6), 0.1 * rng.normal(size=6)
        wrench = np.zeros(6) if k == 0 else rng.normal(size=6) * [20, 20, 50, 2, 2, 3]
        system = lin.linearize_machine(
            machine, x, xd, current if electrical == "dynamic" else None, voltage, wrench=wrench
        )
        assert system.A.shape == (n, n) and system.B.shape == (n, 6) and system.C.shape == (12, n)
        y0 = machine.initial_state(Start(x, xd, current))

        def state(s):
            y = y0.copy()
            y[:n] = s
            return y

        f = lambda s: machine.derivative(state(s), voltage, wrench)[:n]
        s0 = y0[:n]
        numeric_A = central_difference(f, s0, H)
        numeric_B = central_difference(
            lambda v: machine.derivative(y0, v, wrench)[:n], voltage, 1e-3
        )
        outputs = lambda s: machine_outputs(
            machine, s[:6], s[6:12], s[12:] if n == 18 else current, voltage
        )
        numeric_C = central_difference(outputs, s0, H)
        numeric_D = central_difference(
            lambda v: machine_outputs(machine, x, xd, current, v), voltage, 1e-3
        )
        blocks = [slice(0, 6), slice(6, 12), slice(12, n)][: n // 6]
        for r in blocks:
            for c in blocks:
                assert close(system.A[r, c], numeric_A[r, c])
            assert close(system.B[r], numeric_B[r])
        for r in (slice(0, 6), slice(6, 12)):
            for c in blocks:
                assert close(system.C[r, c], numeric_C[r, c])
            assert close(system.D[r], numeric_D[r])
        if electrical == "static":
            y = y0.copy()
            y[loop.CURRENT] += 1.0
            np.testing.assert_array_equal(
                machine.derivative(y, voltage), machine.derivative(y0, voltage)
            )
            assert np.all(system.D[6:] == np.eye(6) / machine.actuator.R)


@pytest.mark.parametrize("electrical", ["dynamic", "static"])
def test_static_hold_is_at_rest(electrical):
    """At the static hold the machine's derivative is 0 to 1e-9 (every entry), J^T F = G to
    1e-12 relative, F equals Model.inverse_dynamics(x, 0, 0), and the linearization about it has
    zero acceleration and the same forces."""
    model = Model(params=WIDE)
    machine = Machine(model, electrical=electrical)
    act = machine.actuator
    for x in [WIDE.home_pose] + [x for x, _ in random_states(17, WIDE.home_pose, 3)]:
        hold = lin.static_hold(machine, x)
        y = machine.initial_state(Start(x, np.zeros(6), hold.current))
        assert np.abs(machine.derivative(y, hold.voltage)).max() < 1e-9
        assert rel_err(model.jacobian(x).T @ hold.forces, model.gravity(x)) < 1e-12
        np.testing.assert_allclose(
            hold.forces, model.inverse_dynamics(x, np.zeros(6), np.zeros(6)), rtol=1e-12
        )
        np.testing.assert_allclose(
            hold.voltage, act.R * act.K_a / act.K_t * hold.forces, rtol=1e-12
        )
        point = lin.linearize_machine(machine, x).operating_point
        assert np.abs(point.xdd).max() < 1e-9
        np.testing.assert_allclose(point.forces, hold.forces, rtol=1e-9)
        np.testing.assert_allclose(point.current, hold.current, rtol=1e-12)


@pytest.mark.parametrize("electrical", ["dynamic", "static"])
def test_static_hold_under_a_wrench_is_at_rest(electrical):
    """Under a held external wrench, the static hold's forces balance gravity and the wrench's
    generalized force, computed here by virtual work (f . dP/dx_k + m . omega_k, omega_k from
    central differences of the rotation matrix, geometry.rotation): J^T F + Q = G to 1e-8
    relative; the machine's derivative there under that wrench is 0 to 1e-9, and the
    linearization about it has zero acceleration, the same forces, and records the wrench."""
    model = Model(params=WIDE)
    machine = Machine(model, electrical=electrical)
    rng = np.random.default_rng(23)
    for x, _ in random_states(29, WIDE.home_pose, 3):
        wrench = rng.normal(size=6) * [30, 30, 100, 3, 3, 3]
        hold = lin.static_hold(machine, x, wrench)
        Q = np.empty(6)
        for k in range(6):
            up, down = x.copy(), x.copy()
            up[k] += 1e-6
            down[k] -= 1e-6
            dP = (up[:3] - down[:3]) / 2e-6
            dR = (rotation(up) - rotation(down)) / 2e-6 @ rotation(x).T  # [omega_k]x
            omega = np.array([dR[2, 1], dR[0, 2], dR[1, 0]])
            Q[k] = wrench[:3] @ dP + wrench[3:] @ omega
        assert rel_err(model.jacobian(x).T @ hold.forces + Q, model.gravity(x)) < 1e-8
        np.testing.assert_array_equal(hold.wrench, wrench)
        y = machine.initial_state(Start(x, np.zeros(6), hold.current))
        assert np.abs(machine.derivative(y, hold.voltage, wrench)).max() < 1e-9
        assert np.abs(machine.derivative(y, hold.voltage)).max() > 1e-3  # the wrench matters
        point = lin.linearize_machine(machine, x, wrench=wrench).operating_point
        assert np.abs(point.xdd).max() < 1e-9
        np.testing.assert_allclose(point.forces, hold.forces, rtol=1e-9)
        np.testing.assert_array_equal(point.wrench, wrench)


def test_modes_of_the_paper_machine():
    """At home: the fastest pole of the dynamic machine is the electrical pole -R/L to 1 %, the
    static machine's fastest is the unloaded leg's mechanical pole (derivation §7) to 5 %; every
    mode is finite and the modes account for every state (a complex pair counts twice)."""
    for electrical in ("dynamic", "static"):
        machine = Machine(Model(params=P), electrical=electrical)
        system = lin.linearize_machine(machine)
        found = lin.modes(system)
        assert sum(2 if m.kind == "oscillatory" else 1 for m in found) == system.A.shape[0]
        assert all(math.isfinite(m.frequency_hz) and math.isfinite(m.damping_ratio) for m in found)
        fastest = found[-1]
        pole = (
            machine.actuator.electrical_pole
            if electrical == "dynamic"
            else machine.actuator.mechanical_pole
        )
        assert fastest.eigenvalue.real == pytest.approx(
            pole, rel=0.01 if electrical == "dynamic" else 0.05
        )
        assert fastest.damping_ratio == 1.0
        assert fastest.frequency_hz == pytest.approx(
            abs(fastest.eigenvalue) / (2 * math.pi), rel=1e-15
        )
        A = system.A
        for m in found:  # each shape is an eigenvector of A
            assert np.abs(A @ m.shape - m.eigenvalue * m.shape).max() < 1e-6 * np.abs(A).max()


def test_modes_of_known_systems():
    """A damped oscillator (w = 3 rad/s, zeta = 0.2), an integrator and an unstable pole: the
    closed-form frequency, damping ratio and kind, to 1e-12."""
    w, zeta = 3.0, 0.2
    A = np.zeros((4, 4))
    A[:2, :2] = [[0.0, 1.0], [-w * w, -2 * zeta * w]]
    A[3, 3] = 0.5
    point = lin.OperatingPoint(*(np.zeros(6),) * 6)
    system = lin.LinearSystem(
        A,
        np.zeros((4, 1)),
        np.zeros((1, 4)),
        np.zeros((1, 1)),
        ("a", "b", "c", "d"),
        ("u",),
        ("y",),
        point,
    )
    integrator, unstable, oscillator = lin.modes(system)
    assert (integrator.kind, integrator.frequency_hz, integrator.damping_ratio) == (
        "integrator",
        0.0,
        0.0,
    )
    assert integrator.shape[2] == 1.0
    assert unstable.kind == "real" and unstable.damping_ratio == -1.0
    assert unstable.frequency_hz == pytest.approx(0.5 / (2 * math.pi), rel=1e-12)
    assert oscillator.kind == "oscillatory" and oscillator.eigenvalue.imag > 0
    assert oscillator.frequency_hz == pytest.approx(w / (2 * math.pi), rel=1e-12)
    assert oscillator.damping_ratio == pytest.approx(zeta, rel=1e-12)


@pytest.mark.parametrize(
    "electrical, dt, frequency, duration",
    [("static", 2e-4, 5.0, 0.5), ("dynamic", 2e-5, 10.0, 0.3)],
)
def test_frequency_response_matches_simulated_sinusoid(electrical, dt, frequency, duration):
    """A 0.5 V sinusoid on leg 1's voltage about the static hold at home, simulated open loop
    (Machine.simulate, RK4): the complex amplitude of every leg length in the second half of the
    run (fitted with a quadratic for the drift of the slow poles) against the frequency response
    at that frequency, to 1e-4 of the direct gain (found: 3e-6 static, 2e-6 dynamic).  The voltage
    is sampled at the middle of each held step, so that the zero-order hold adds no delay (its
    sinc is within 2e-6 of 1 here).  The runs are short (2500 and 15000 steps): the mechanical
    poles (~12 Hz, real) settle in a few periods and the fit's quadratic takes the slow drift."""
    machine = Machine(Model(params=P), electrical=electrical)
    hold = lin.static_hold(machine)
    system = lin.linearize_machine(machine)
    G = lin.frequency_response(system, [frequency], inputs=["voltage1_V"]).response[0, :, 0]
    amplitude, w = 0.5, 2 * math.pi * frequency
    n = round(duration / dt)
    volts = np.tile(hold.voltage, (n, 1))
    volts[:, 0] += amplitude * np.sin(w * (np.arange(n) + 0.5) * dt)
    res = machine.simulate(
        volts,
        dt,
        start=Start(x=hold.x, current=hold.current),
        options=RunOptions(record_every=10, progress=False),
    )
    keep = res.t >= duration / 2
    t = res.t[keep]
    basis = np.c_[np.ones_like(t), t, t * t, np.sin(w * t), np.cos(w * t)]
    coef = np.linalg.lstsq(basis, res.leg_lengths[keep], rcond=None)[0]
    simulated = (
        coef[3] + 1j * coef[4]
    ) / amplitude  # l = Im(G a e^{jwt}) = a (Re G sin + Im G cos)
    assert np.abs(simulated - G).max() < 1e-4 * abs(G[0])


def test_frequency_response_is_the_transfer_matrix():
    """At one frequency the response equals C (jwI - A)^-1 B + D computed by inverting the
    matrix (1e-10), and the selections by name and by index agree (1e-12: one column solved
    alone rounds differently from six)."""
    system = lin.linearize_machine(Machine(Model(params=P), electrical="static"))
    f = 7.0
    full = system.C @ np.linalg.inv(2j * math.pi * f * np.eye(12) - system.A) @ system.B + system.D
    r = lin.frequency_response(system, [f], outputs=None)
    assert np.abs(r.response[0] - full).max() < 1e-10 * np.abs(full).max()
    by_name = lin.frequency_response(
        system, [f], inputs=["voltage2_V"], outputs=["l3_m", "current1_A"]
    )
    by_index = lin.frequency_response(system, [f], inputs=[1], outputs=[2, 6])
    np.testing.assert_array_equal(by_name.response, by_index.response)
    np.testing.assert_allclose(by_name.response[0], r.response[0][np.ix_([2, 6], [1])], rtol=1e-12)


def test_bad_inputs_name_the_argument(tmp_path):
    model = Model(params=P)
    machine = Machine(model, electrical="static")
    x, z = P.home_pose, np.zeros(6)
    folder = RunFolder(tmp_path / "out")
    cases = [
        (lambda: model.linearize(x[:5], z, z), "x must have shape"),
        (lambda: model.linearize(x, z, [np.nan] * 6), "forces"),
        (lambda: model.linearize(x, "abc", z), "xd"),
        (lambda: lin.linearize_machine(model), "machine must be a Machine"),
        (lambda: lin.linearize_machine(machine, current=z), "current"),
        (lambda: lin.linearize_machine(machine, voltage=[1.0] * 5), "voltage"),
        (lambda: lin.linearize_machine(machine, x + [0, 0, 0.05, 0, 0, 0]), "leg 1"),
        (lambda: lin.static_hold(machine, x - [0, 0, 0.05, 0, 0, 0]), "end stops"),
        (lambda: lin.static_hold(machine, x, [0, 0, np.inf, 0, 0, 0]), "wrench"),
        (lambda: lin.linearize_machine(machine, wrench=[1.0] * 5), "wrench must have shape"),
        (
            lambda: lin.frequency_response(lin.linearize_machine(machine), [1.0, -2.0]),
            "frequencies_hz",
        ),
        (lambda: lin.frequency_response(lin.linearize_machine(machine), [[1.0]]), "frequencies_hz"),
        (
            lambda: lin.frequency_response(lin.linearize_machine(machine), [1.0], inputs=["V9"]),
            "inputs",
        ),
        (lambda: lin.margins(lin.linearize_machine(machine), input="V9"), "input"),
        (lambda: lin.margins(lin.linearize_machine(machine), output=12), "output"),
        (lambda: lin.modes("A"), "system"),
        (lambda: lin.margins("A"), "system"),
        (
            lambda: lin.LinearSystem(
                np.eye(2),
                np.eye(2),
                np.eye(2),
                np.eye(2),
                ("a",),
                ("u", "v"),
                ("y", "z"),
                lin.static_hold(machine),
            ),
            "LinearSystem.A must have shape",
        ),
        (
            lambda: write_result(lin.analyse(lin.linearize_machine(machine), [1.0]), folder, "a/b"),
            "stem",
        ),
    ]
    for call, words in cases:
        with pytest.raises(ArgumentError, match=words):
            call()
    folder.abandon("test")


def test_linear_system_to_control():
    """LinearSystem.to_control() is a python-control StateSpace with the same matrices (bit for
    bit) and the system's state, input and output names; its frequency response at a few
    frequencies (around the mechanical poles and the electrical one) equals a direct numpy solve
    of C (jwI - A)^-1 B + D to 1e-10 of the largest gain, a pair selected by name is that entry
    (1e-12), and frequency_response (which goes through it) agrees with the same solve."""
    system = lin.linearize_machine(Machine(Model(params=P), electrical="dynamic"))
    sys_ = system.to_control()
    for key in "ABCD":
        np.testing.assert_array_equal(getattr(sys_, key), getattr(system, key))
    assert tuple(sys_.state_labels) == system.state_names and len(system.state_names) == 18
    assert (
        tuple(sys_.input_labels)
        == system.input_names
        == tuple(f"voltage{k}_V" for k in range(1, 7))
    )
    assert tuple(sys_.output_labels) == system.output_names
    assert system.output_names == tuple(f"l{k}_m" for k in range(1, 7)) + tuple(
        f"current{k}_A" for k in range(1, 7)
    )
    frequencies = np.array([0.5, 13.0, 200.0, 4300.0])
    got = np.asarray(sys_(2j * math.pi * frequencies, squeeze=False))  # (outputs, inputs, f)
    n = system.A.shape[0]
    for k, f in enumerate(frequencies):
        direct = (
            system.C @ np.linalg.solve(2j * math.pi * f * np.eye(n) - system.A, system.B) + system.D
        )
        assert np.abs(got[:, :, k] - direct).max() < 1e-10 * np.abs(direct).max()
        pair = complex(sys_["l3_m", "voltage2_V"](2j * math.pi * f))
        assert abs(pair - direct[2, 1]) <= 1e-12 * abs(direct[2, 1])
    r = lin.frequency_response(system, frequencies, outputs=None)
    assert r.input_names == system.input_names and r.output_names == system.output_names
    for k, f in enumerate(frequencies):
        direct = (
            system.C @ np.linalg.solve(2j * math.pi * f * np.eye(n) - system.A, system.B) + system.D
        )
        assert np.abs(r.response[k] - direct).max() < 1e-10 * np.abs(direct).max()


def _loop(numerator, denominator_roots):
    """A single-input single-output LinearSystem (controllable canonical form) of the loop gain
    numerator / prod(s - root), named u -> y."""
    den = np.real(np.poly(denominator_roots))
    n = len(den) - 1
    A = np.zeros((n, n))
    A[:-1, 1:] = np.eye(n - 1)
    A[-1] = -den[:0:-1]
    B = np.zeros((n, 1))
    B[-1, 0] = 1.0
    C = np.zeros((1, n))
    C[0, 0] = numerator
    point = lin.OperatingPoint(*(np.zeros(6),) * 6)
    return lin.LinearSystem(
        A, B, C, np.zeros((1, 1)), tuple(f"s{k}" for k in range(n)), ("u",), ("y",), point
    )


def test_margins_of_loops_computed_by_hand():
    """L(s) = 2 sqrt 2 / (s + 1)^3: each pole lags 60 deg at w = sqrt 3 rad/s, where |L| = 2 sqrt 2
    / 8,
    so the gain margin is 2 sqrt 2 at sqrt 3 / 2 pi Hz; |L| = 1 at w = 1 rad/s, where the phase is
    -135 deg, so the phase margin is 45 deg at 1 / 2 pi Hz; the stability margin is min |1 + L(jw)|,
    found here by a bounded scalar minimization (to 1e-8).  L(s) = 2 / (s + 1): the phase never
    reaches -180 deg (gain margin inf, no phase crossover: NaN, None in to_dict), |L| = 1 at
    w = sqrt 3 where the phase is -60 deg: phase margin 120 deg.  Tolerances 1e-9 relative."""
    from scipy.optimize import minimize_scalar

    k = 2 * math.sqrt(2)
    third = lin.margins(_loop(k, [-1.0, -1.0, -1.0]), "u", "y")
    assert third.gain_margin == pytest.approx(k, rel=1e-9)
    assert third.phase_crossover_hz == pytest.approx(math.sqrt(3) / (2 * math.pi), rel=1e-9)
    assert third.phase_margin_deg == pytest.approx(45.0, rel=1e-9)
    assert third.gain_crossover_hz == pytest.approx(1 / (2 * math.pi), rel=1e-9)
    distance = minimize_scalar(
        lambda w: abs(1 + k / (1j * w + 1) ** 3),
        bounds=(0.1, 10.0),
        method="bounded",
        options={"xatol": 1e-10},
    )
    assert third.stability_margin == pytest.approx(distance.fun, rel=1e-8)
    assert third.stability_crossover_hz == pytest.approx(distance.x / (2 * math.pi), rel=1e-4)
    assert (third.input_name, third.output_name) == ("u", "y")
    assert lin.margins(_loop(k, [-1.0, -1.0, -1.0]), 0, 0) == third  # by index: the same loop
    first = lin.margins(_loop(2.0, [-1.0]))
    assert first.gain_margin == math.inf and math.isnan(first.phase_crossover_hz)
    assert first.phase_margin_deg == pytest.approx(120.0, rel=1e-9)
    assert first.gain_crossover_hz == pytest.approx(math.sqrt(3) / (2 * math.pi), rel=1e-9)
    record = first.to_dict()
    assert record["gain_margin"] is None and record["phase_crossover_hz"] is None
    assert record["phase_margin_deg"] == pytest.approx(120.0, rel=1e-9)
    json.dumps(record, allow_nan=False)


def test_write_result_writes_every_file(tmp_path):
    """The CSV matrices read back bit for bit with their names; the JSON holds the modes and the
    operating point; the PNG (viz.figures) is a PNG."""
    system = lin.linearize_machine(Machine(Model(params=P), electrical="dynamic"))
    results = lin.analyse(system, np.logspace(0, 3, 31))
    out = tmp_path / "out"
    with RunFolder(out) as folder:
        names = write_result(results, folder, "lin")
        save_png(figure_of(results), folder.path("lin.png"))
        names.append("lin.png")
    assert all((out / name).is_file() for name in names) and len(names) == 8
    for key, rows_, cols in (
        ("A", system.state_names, system.state_names),
        ("C", system.output_names, system.state_names),
    ):
        table = list(csv.reader((out / f"lin_{key}.csv").open()))
        assert tuple(table[0][1:]) == cols and tuple(r[0] for r in table[1:]) == rows_
        np.testing.assert_array_equal(
            np.array([[float(v) for v in r[1:]] for r in table[1:]]), getattr(system, key)
        )
    record = json.loads((out / "lin.json").read_text())
    assert len(record["modes"]) == len(results.modes)
    assert record["operating_point"]["voltage"] == system.operating_point.voltage.tolist()
    bode = np.loadtxt(out / "lin_bode.csv", delimiter=",", skiprows=1)
    assert bode.shape == (31, 1 + 2 * 36)
    np.testing.assert_allclose(bode[:, 1], results.response.magnitude_db[:, 0, 0], rtol=1e-9)
    assert (out / "lin.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_tables_and_bode_figure():
    """What write_result writes, without the files: the matrices' tables hold the names and the
    values as repr (read back bit for bit), the Bode table 1 + 2 x 36 columns, dB of the first pair
    to 1e-9; the Bode figure draws the six diagonal pairs and the largest off-diagonal one on
    magnitude and phase axes."""
    system = lin.linearize_machine(Machine(Model(params=P), electrical="dynamic"))
    results = lin.analyse(system, np.logspace(0, 3, 31))
    tables = results.tables()
    assert set(tables) == {"_A", "_B", "_C", "_D", "_modes", "_bode"}
    for key, rows_, cols in (
        ("A", system.state_names, system.state_names),
        ("C", system.output_names, system.state_names),
    ):
        header, rows = tables[f"_{key}"]
        assert tuple(header[1:]) == cols and tuple(r[0] for r in rows) == rows_
        np.testing.assert_array_equal(
            np.array([[float(v) for v in r[1:]] for r in rows]), getattr(system, key)
        )
    header, rows = tables["_bode"]
    bode = np.array(rows, dtype=float)
    assert bode.shape == (31, 1 + 2 * 36) and len(header) == bode.shape[1]
    np.testing.assert_allclose(bode[:, 1], results.response.magnitude_db[:, 0, 0], rtol=1e-9)
    assert len(tables["_modes"][1]) == len(results.modes)
    summary = results.summary()
    assert len(summary["modes"]) == len(results.modes)
    assert summary["operating_point"]["voltage"] == system.operating_point.voltage.tolist()
    fig = bode_figure(results.response, "t")
    magnitude_ax, phase_ax = fig.axes[:2]
    assert len(magnitude_ax.lines) == len(phase_ax.lines) == 7 == len(results.response.pairs())
    np.testing.assert_array_equal(
        magnitude_ax.lines[0].get_ydata(), results.response.magnitude_db[:, 0, 0]
    )
    assert len(figure_of(results).axes) == 2
