"""The model-based controllers (controllers, control_laws, references; derivation §14), checked
from outside: computed torque and Slotine-Li written again in plain numpy from their docstrings
and run as PythonControllers, tracking against the leg loop, the zero-order hold of the
samples, user controllers' memory and terms, what the controllers sense, and the errors.

Every run here uses electrical="static" and dt = 1e-4 s (0.1 ms: the static model's fastest
pole allows ~1 ms; checked below against 1e-5 s)."""

import numba
import numpy as np
import pytest

from stewart_sim import ArgumentError, Model, SimulationError
from stewart_sim.machine import Machine, RunOptions
from stewart_sim.machine.actuators import Actuator
from stewart_sim.machine.controllers import (
    CONTROLLERS,
    ComputedTorque,
    FeedforwardPD,
    PassivityBased,
    PythonController,
    UserController,
)
from stewart_sim.machine.references import reference_rows
from stewart_sim.motion.trajectories import MinimumJerk
from stewart_sim.presets import paper
from stewart_sim.presets.paper import EXPERIMENTS

DT = 1e-4


def records_every(n):
    """RunOptions recording every n-th step."""
    return RunOptions(record_every=n)


@pytest.fixture(scope="module")
def exact(params):
    """Model("A", "exact"): its Jacobian is the exact dl/dX, the one the controllers use."""
    return Machine(Model("A", "exact", params=params), electrical="static")


def home_of(machine):
    return np.array(machine.model.params.home_pose, dtype=float)


def small_move(machine, duration=0.2, t0=0.02):
    """A rest-to-rest move of a few mm and degrees in every coordinate (no leg near its stroke;
    computed torque needs at most 37 V along it, below the 60 V limit)."""
    home = home_of(machine)
    goal = home + np.r_[0.006, -0.004, 0.005, np.radians([3.0, -2.0, 4.0])]
    return MinimumJerk(tuple(home), tuple(goal), duration, t0=t0)


def rms_after(result, t_from):
    keep = result.t >= t_from - 1e-12
    return float(
        np.sqrt(np.mean((result.leg_lengths_integrated[keep] - result.reference[keep]) ** 2))
    )


# -- 1. the laws written again -----------------------------------------------------------------
def numpy_law(model, law, gains, feedback):
    """The law of ``law`` ("computed-torque" or "passivity") in plain numpy through Model's public
    API, as a PythonController function; it senses on its own (forward kinematics of the encoder
    lengths from its last pose, Xd = J^-1 ld) and records how far the sensed state and the terms
    it is handed are from its own (``checked``)."""
    act = Actuator.from_params(model.params)
    home = np.array(model.params.home_pose, dtype=float)
    state = {
        "reference": home.copy(),
        "sensed": home.copy(),
        "sense_error": 0.0,
        "terms_error": 0.0,
        "samples": 0,
    }

    def controller(t, row, l, ld, x, xd, terms, memory):
        state["samples"] += 1
        if feedback == "encoders":
            xs = model.forward_kinematics(l, x0=state["sensed"])
            state["sensed"] = xs
            xds = np.linalg.solve(model.jacobian(xs), ld)
        else:
            xs, xds = x, xd
        state["sense_error"] = max(
            state["sense_error"], np.abs(xs - x).max(), np.abs(xds - xd).max()
        )
        J, M = model.jacobian(xs), model.mass_matrix(xs)
        c, G = model.coriolis_vector(xs, xds), model.gravity(xs)
        Jd = model.jacobian_dot(xs, xds)
        for name, mine in (("J", J), ("M", M), ("c", c), ("G", G), ("jdot_xd", Jd @ xds)):
            scale = max(np.abs(mine).max(), 1.0)
            state["terms_error"] = max(
                state["terms_error"], np.abs(terms[name] - mine).max() / scale
            )
        # the reference pose by forward kinematics of row[:6], its rates by the exact Jacobian
        x_ref = model.forward_kinematics(row[:6], x0=state["reference"])
        state["reference"] = x_ref
        J_ref = model.jacobian(x_ref)
        xd_ref = np.linalg.solve(J_ref, row[6:12])
        xdd_ref = np.linalg.solve(J_ref, row[12:18] - model.jacobian_dot(x_ref, xd_ref) @ xd_ref)
        e, e_d = x_ref - xs, xd_ref - xds
        if law == "computed-torque":
            a = xdd_ref + gains.kd * e_d + gains.kp * e
            force = np.linalg.solve(J.T, M @ a + c + G)
            ldd, ld_force = J @ a + Jd @ xds, J @ xds
        else:  # Slotine-Li
            xd_r, xdd_r = xd_ref + gains.lam * e, xdd_ref + gains.lam * e_d
            s = xd_r - xds
            force = np.linalg.solve(
                J.T, M @ xdd_r + model.coriolis_matrix(xs, xds) @ xd_r + G + gains.kd * M @ s
            )
            ldd, ld_force = J @ xdd_r + Jd @ xd_r, J @ xd_r
        current = (
            act.K_a / act.K_t * (force + act.M_a / act.K_a * ldd + act.N_a / act.K_a * ld_force)
        )
        volts = act.R * current + act.K_b * act.motor_speed_per_leg_speed * (J @ xds)
        return np.clip(volts, -gains.voltage_limit, gains.voltage_limit)

    return controller, state


@pytest.mark.parametrize("feedback", ["encoders", "true"])
@pytest.mark.parametrize(
    "law, gains_type", [("computed-torque", ComputedTorque), ("passivity", PassivityBased)]
)
def test_compiled_laws_equal_a_numpy_reimplementation(exact, law, gains_type, feedback):
    """The compiled ComputedTorque / PassivityBased runs equal the same laws written in numpy
    (numpy_law) and run as PythonControllers with the same sample period and feedback: the first
    0.12 s of a small MinimumJerk move (static, dt 1e-4, 1 ms samples): from rest through its
    acceleration to its peak speed at mid-move, where the voltages peak (36.7 V, as over the
    whole move, which ends at 0.22 s; running on to rest, 0.3 s, took 2.5x as long to check no
    more).  Measured: poses
    within 3.3e-16 m, voltages within 7e-12 V (all four cases); the sensed state and the terms
    handed to a PythonController equal ours to 6e-16 (relative); the integrated lengths track
    the reference within 1e-5 m (the last record compared with the previous step's row).
    Tolerances 1e-12 m and 1e-9 V; halving kp's square root (w = 100 rad/s) moves the poses by
    far more (2.9e-5 m; asserted > 1e-7 m)."""
    model = exact.model
    gains = gains_type(feedback=feedback, voltage_limit=exact.command_limit)
    n_steps = 1200
    trajectory = small_move(exact)
    compiled = exact.track(trajectory, DT, gains, n_steps, options=records_every(10))
    function, state = numpy_law(model, law, gains, feedback)
    # the same rows as an array, so that both runs read the very same reference
    rows = reference_rows(model, trajectory, np.arange(n_steps) * DT)
    mine = exact.track(
        rows,
        DT,
        PythonController(function, sample_period=gains.sample_period, feedback=feedback),
        options=records_every(10),
    )
    assert state["samples"] == n_steps // 10 + 1
    assert state["sense_error"] < 1e-10 and state["terms_error"] < 1e-10, state
    assert np.array_equal(compiled.t, mine.t)
    assert np.abs(compiled.x - mine.x).max() < 1e-12
    assert np.abs(compiled.voltage - mine.voltage).max() < 1e-9
    assert (
        np.abs(compiled.voltage).max() < gains.voltage_limit
    )  # the clip is not what makes them agree
    assert (
        np.abs(compiled.leg_lengths_integrated - compiled.reference).max() < 2e-5
    )  # it tracks (9.7e-6, 7.8e-6)
    if law == "computed-torque" and feedback == "encoders":
        slower = exact.track(
            trajectory, DT, ComputedTorque(kp=1e4, kd=200.0), n_steps, options=records_every(10)
        )
        assert np.abs(slower.x - compiled.x).max() > 1e-7


# -- 2. tracking -----------------------------------------------------------------------------
def test_computed_torque_tracks_experiment_2_far_better_than_the_leg_loop():
    """Exp. 2, Model("A", "paper"), static, dt 1e-4, 1 s: RMS of (integrated leg lengths -
    reference) over t >= 0.5 s.  Measured: leg loop 6.78e-4 m, computed torque 4.52e-7 m (1500x
    smaller; asserted 10x, and each within a factor ~2-10 of its measured value).  Static at 1e-4
    behaves: at 1e-5 the computed-torque run agrees to 8.9e-14 m (asserted 1e-10; checked over
    the first 0.2 s, which hold the largest difference, made at the jump of the reference at
    t = 0: the same 8.9e-14 m over 1 s, 5x the time), the leg loop's RMS to 1e-8 m (6.78136e-4;
    dynamic at 1e-5: 6.78135e-4 and 4.66e-7)."""
    mach = Machine(Model("A", "paper", params=paper.params()), electrical="static")
    n_steps = 10000
    leg_loop = mach.track(EXPERIMENTS[2], DT, n_steps=n_steps)
    computed = mach.track(EXPERIMENTS[2], DT, controller="computed-torque", n_steps=n_steps)
    assert np.array_equal(leg_loop.reference, computed.reference)  # the same saturated reference
    rms_loop, rms_computed = rms_after(leg_loop, 0.5), rms_after(computed, 0.5)
    assert rms_computed * 10 < rms_loop
    assert 4e-4 < rms_loop < 1e-3
    assert rms_computed < 5e-6
    n_fine = 2000  # 0.2 s
    fine = mach.track(
        EXPERIMENTS[2], DT / 10, "computed-torque", 10 * n_fine, options=records_every(10)
    )
    np.testing.assert_allclose(fine.t, computed.t[: n_fine + 1], rtol=0, atol=1e-12)
    assert (
        np.abs(fine.leg_lengths_integrated - computed.leg_lengths_integrated[: n_fine + 1]).max()
        < 1e-10
    )


# -- 3. sampling -----------------------------------------------------------------------------
def voltage_changes(result):
    """The record indices (steps, with record_every=1) where any voltage differs from the step
    before."""
    return np.flatnonzero(np.any(np.diff(result.voltage, axis=0) != 0.0, axis=1)) + 1


def test_samples_are_held_zero_order(exact):
    """With sample_period = 10 dt the recorded voltages are constant, to the bit, over each block
    of 10 steps and change only at multiples of 10 (and at nearly all of them, while the platform
    moves); with sample_period = dt they change at every step.  The same for a PythonController."""
    trajectory = small_move(exact, duration=0.04, t0=0.0)
    n_steps = 400
    held = exact.track(
        trajectory, DT, controller=ComputedTorque(sample_period=10 * DT), n_steps=n_steps
    )
    changes = voltage_changes(held)
    assert len(held.voltage) == n_steps + 1
    assert np.all(changes % 10 == 0)
    assert len(changes) >= 0.9 * (n_steps // 10)
    for k in range(0, n_steps, 10):
        assert np.all(held.voltage[k : k + 10] == held.voltage[k])
    every = exact.track(
        trajectory, DT, controller=ComputedTorque(sample_period=DT), n_steps=n_steps
    )
    assert len(voltage_changes(every)) >= 0.9 * n_steps

    def ramp(t, row, l, ld, x, xd, terms, memory):
        return np.full(6, t)  # a new value at every sample

    python = exact.track(
        np.tile(exact.model.leg_lengths(home_of(exact)), (n_steps, 1)),
        DT,
        controller=PythonController(ramp, sample_period=10 * DT),
    )
    np.testing.assert_array_equal(voltage_changes(python), np.arange(10, n_steps + 1, 10))
    steps = np.arange(n_steps + 1)
    np.testing.assert_allclose(python.voltage[:, 0], (steps // 10) * 10 * DT, rtol=0, atol=1e-15)


# -- 4. user controllers: memory and terms ------------------------------------------------------
LEG_LOOP, COUNTING, HOLDING = 0.0, 1.0, 2.0
"""The laws of ``user_law``, its gains[0]."""


@numba.njit
def _solve_transposed(J, b, out):
    """out = J^-T b (6x6): Gaussian elimination with partial pivoting of J^T out = b, in plain
    loops (numba's np.linalg.solve, or array methods, add seconds to the compile of the user
    loop)."""
    a = np.empty((6, 6))
    for i in range(6):
        out[i] = b[i]
        for j in range(6):
            a[i, j] = J[j, i]
    for k in range(6):
        p = k
        for i in range(k + 1, 6):
            if abs(a[i, k]) > abs(a[p, k]):
                p = i
        if p != k:
            for j in range(6):
                swap = a[k, j]
                a[k, j] = a[p, j]
                a[p, j] = swap
            swap = out[k]
            out[k] = out[p]
            out[p] = swap
        for i in range(k + 1, 6):
            f = a[i, k] / a[k, k]
            for j in range(k, 6):
                a[i, j] -= f * a[k, j]
            out[i] -= f * out[k]
    for k in range(5, -1, -1):
        s = out[k]
        for j in range(k + 1, 6):
            s -= a[k, j] * out[j]
        out[k] = s / a[k, k]


@numba.njit
def user_law(t, row, l, ld, x, xd, terms, gains, memory, voltage):
    """The user controllers of these tests (and of tests/test_machine.py) as one numba function,
    the law chosen by gains[0]: every new function compiles the machine's user loop again (it
    cannot be cached: 6 s to 10 s of CPU each), so the tests share one.
      LEG_LOOP, gains [0, kp, kd, V_max]: the default leg loop written again,
          V = clip(kp (l_ref - l) - kd ldot, +-V_max), the same operations as the built-in's;
      COUNTING, gains [1]: counts its calls in memory[0]; writes 0 V but 1e-6 V times the count
          on leg 1;
      HOLDING, gains [2, K_a, K_t, R]: the static holding voltage from the terms: F = J^-T G,
          i = K_a/K_t F, V = R i."""
    law = gains[0]
    if law == LEG_LOOP:
        for i in range(6):
            voltage[i] = min(
                max(gains[1] * (row[i] - l[i]) - gains[2] * ld[i], -gains[3]), gains[3]
            )
    elif law == COUNTING:
        memory[0] += 1.0
        for i in range(6):
            voltage[i] = 0.0
        voltage[0] = 1e-6 * memory[0]
    else:
        _solve_transposed(terms.J, terms.G, voltage)  # the force F, then V = R K_a/K_t F
        for i in range(6):
            voltage[i] = gains[3] * gains[1] / gains[2] * voltage[i]


def test_user_controller_memory_persists_and_starts_at_zero(exact):
    """A numba controller counting its calls in its memory: the voltage recorded at step k is
    1e-6 V times the samples so far (k // 5 + 1 with sample_period = 5 dt), to the last record;
    a second run starts counting from zero again.  A PythonController's memory persists too."""
    n_steps = 1003
    hold = np.tile(exact.model.leg_lengths(home_of(exact)), (n_steps, 1))
    counting = UserController(
        user_law, n_gains=1, gains=[COUNTING], n_memory=1, sample_period=5 * DT
    )
    for _ in range(2):
        result = exact.track(hold, DT, controller=counting)
        steps = np.arange(n_steps + 1)
        np.testing.assert_allclose(
            result.voltage[:, 0], 1e-6 * (steps // 5 + 1), rtol=1e-12, atol=0
        )
        assert result.voltage[-1, 0] == pytest.approx(1e-6 * (n_steps // 5 + 1), rel=1e-12)
        assert np.all(result.voltage[:, 1:] == 0.0)

    def python_counting(t, row, l, ld, x, xd, terms, memory):
        assert memory.shape == (2,)
        memory[1] += 1.0
        return np.r_[1e-6 * memory[1], np.zeros(5)]

    result = exact.track(
        hold, DT, controller=PythonController(python_counting, n_memory=2, sample_period=5 * DT)
    )
    np.testing.assert_allclose(result.voltage[:, 0], 1e-6 * (steps // 5 + 1), rtol=1e-12, atol=0)


def test_user_controller_terms_hold_the_platform_at_home(exact):
    """A UserController (feedback "true") writing the static holding voltage from its terms
    (F = J^-T G, i = K_a/K_t F, V = R i) keeps the platform at home over 0.2 s: measured
    2.7e-19 m and 1.5e-18 m/s (asserted 1e-12); with 0 V it sinks 8.2e-5 m in that time."""
    act = Actuator.from_params(exact.model.params)
    home = home_of(exact)
    hold = np.tile(exact.model.leg_lengths(home), (2000, 1))
    holding = UserController(
        user_law, n_gains=4, gains=[HOLDING, act.K_a, act.K_t, act.R], feedback="true"
    )
    result = exact.track(hold, DT, holding, options=records_every(10))
    assert np.abs(result.x - home).max() < 1e-12
    assert np.abs(result.xd).max() < 1e-12
    expected = (
        act.R
        * act.K_a
        / act.K_t
        * np.linalg.solve(exact.model.jacobian(home).T, exact.model.gravity(home))
    )
    np.testing.assert_allclose(result.voltage[0], expected, rtol=1e-12)
    assert expected.min() > 0.1  # it holds a real load (0.15 V per leg)


# -- 5. what the controllers sense ---------------------------------------------------------------
def test_true_and_encoder_feedback_agree_on_the_exact_model(exact):
    """Model("A", "exact"), Exp. 2, 0.5 s: computed torque on the encoders and on the true state
    both track (RMS over t >= 0.3 s 6.6e-7 m each; asserted 5e-6), their poses differ by 6.9e-13 m,
    and the encoder poses (Machine.encoder_poses) equal the true pose to 7.0e-13 m (asserted
    1e-9): with the exact Jacobian the integrated lengths are the leg lengths of the pose."""
    runs = {
        feedback: exact.track(
            EXPERIMENTS[2], DT, ComputedTorque(feedback=feedback), 5000, options=records_every(10)
        )
        for feedback in ("encoders", "true")
    }
    for result in runs.values():
        assert rms_after(result, 0.3) < 5e-6
        assert np.abs(exact.encoder_poses(result) - result.x).max() < 1e-9
        assert np.abs(result.leg_lengths_integrated - result.leg_lengths).max() < 1e-9
    assert np.abs(runs["encoders"].x - runs["true"].x).max() < 1e-9


# -- 6. errors -------------------------------------------------------------------------------
def test_model_based_controllers_refuse_lengths_alone(exact):
    lengths = np.tile(exact.model.leg_lengths(home_of(exact)), (20, 1))
    for name in ("computed-torque", "passivity", "feedforward-pd"):
        assert CONTROLLERS[name].reference_width == 18
        with pytest.raises(ArgumentError, match=r"needs reference rows \[l, ld, ldd\].*trajectory"):
            exact.track(lengths, DT, controller=name)


def test_sample_period_must_be_whole_steps(exact):
    trajectory = small_move(exact, duration=0.01, t0=0.0)
    with pytest.raises(
        ArgumentError, match="sample_period = 0.00025 s must be a whole number of steps of dt"
    ):
        exact.track(trajectory, DT, controller=ComputedTorque(sample_period=2.5e-4))
    with pytest.raises(ArgumentError, match="whole number of steps"):
        exact.track(
            trajectory,
            DT,
            controller=PythonController(lambda *a: np.zeros(6), sample_period=1.5e-4),
        )
    with pytest.raises(ArgumentError, match="PythonController.sample_period"):
        PythonController(lambda *a: np.zeros(6), sample_period=None)


@pytest.mark.parametrize(
    "gains_type, field",
    [
        (ComputedTorque, "kp"),
        (ComputedTorque, "kd"),
        (PassivityBased, "lam"),
        (PassivityBased, "kd"),
        (FeedforwardPD, "kp"),
        (ComputedTorque, "voltage_limit"),
        (ComputedTorque, "sample_period"),
    ],
)
@pytest.mark.parametrize("value", [-1.0, np.nan, np.inf, True, "1"])
def test_bad_gains_are_refused_naming_the_field(gains_type, field, value):
    """A bad gain is refused, naming it; a voltage limit may be inf (none: a current or force
    drive without limits takes it so), never negative or nan."""
    if field == "voltage_limit" and value == np.inf:
        assert gains_type(voltage_limit=np.inf).vector()[2] == np.inf
        return
    with pytest.raises(ArgumentError, match=rf"{gains_type.__name__}\.{field} must be"):
        gains_type(**{field: value})


def test_bad_feedback_and_gains_with_a_builtin_are_refused(exact):
    for gains_type in (ComputedTorque, PassivityBased):
        with pytest.raises(
            ArgumentError, match=rf"{gains_type.__name__}\.feedback must be one of encoders, true"
        ):
            gains_type(feedback="x")
    with pytest.raises(ArgumentError, match="PythonController.feedback"):
        PythonController(lambda *a: np.zeros(6), feedback="x")
    with pytest.raises(ArgumentError, match="UserController.feedback"):
        UserController(user_law, n_gains=1, gains=[COUNTING], feedback="x")
    trajectory = small_move(exact, duration=0.01, t0=0.0)
    for controller in (
        "computed-torque",
        ComputedTorque(),
    ):  # a built-in's gains are its gains object:
        with pytest.raises(TypeError, match="gains"):  # track takes no other gains
            exact.track(trajectory, DT, controller=controller, gains=[1.0, 2.0, 3.0])


def test_bad_python_controller_output_is_refused_naming_it(exact):
    rows = reference_rows(exact.model, small_move(exact, duration=0.01, t0=0.0), np.arange(20) * DT)
    for output, why in (
        (np.zeros(5), r"must have shape \(6,\)"),
        (np.full(6, np.nan), "must be finite"),
        (None, "must be real numbers"),
    ):
        with pytest.raises(ArgumentError, match=rf"the voltages of mine at t = 0 s {why}"):
            exact.track(
                rows, DT, controller=PythonController(lambda *a, out=output: out, name="mine")
            )


def test_unreachable_references(exact):
    """Leg-length rows out of reach (10 mm legs) stop the run at step 0 with a SimulationError
    naming the controller's forward kinematics; a pose trajectory below the base is refused
    (ArgumentError naming Pz); one 0.5 m up is saturated to the stroke (references.saturate), not
    refused: every leg's reference ends at home + 25 mm, which computed torque reaches."""
    home = home_of(exact)
    rows = np.zeros((20, 18))
    rows[:, :6] = 0.01
    with pytest.raises(
        SimulationError,
        match=r"stopped at step 0 .*forward kinematics of the encoder or "
        r"reference lengths did not converge",
    ) as info:
        exact.track(rows, DT, controller="computed-torque")
    assert len(info.value.result.t) == 0  # the controller failed before step 0 was recorded
    below = MinimumJerk(tuple(home), tuple(home + [0.0, 0.0, -0.3, 0.0, 0.0, 0.0]), 0.01)
    with pytest.raises(
        ArgumentError, match=r"platform centre \(Pz = .*must be above the base joints"
    ):
        exact.track(below, DT, controller="computed-torque")
    up = MinimumJerk(tuple(home), tuple(home + [0.0, 0.0, 0.5, 0.0, 0.0, 0.0]), 0.1)
    result = exact.track(up, DT, "computed-torque", 3000, options=records_every(100))
    top = exact.model.leg_lengths(home) + exact.model.params.stroke
    np.testing.assert_allclose(result.reference[-1], top, rtol=0, atol=1e-15)
    assert set(result.events["reference_clipped"]) == {1, 2, 3, 4, 5, 6}  # and says so
    assert np.abs(result.leg_lengths_integrated[-1] - top).max() < 1e-6


# -- found: the lead's code against its own docs -------------------------------------------------
def test_a_trajectory_gives_user_controllers_reference_rows(exact):
    widths = set()

    def record_width(t, row, l, ld, x, xd, terms, memory):
        widths.add(row.shape)
        return np.zeros(6)

    exact.track(
        small_move(exact, duration=0.01, t0=0.0),
        DT,
        controller=PythonController(record_width),
        n_steps=20,
    )
    assert widths == {(18,)}


def test_track_reports_a_clipped_reference(exact):
    home = home_of(exact)
    up = MinimumJerk(tuple(home), tuple(home + [0.0, 0.0, 0.5, 0.0, 0.0, 0.0]), 0.1)
    result = exact.track(up, DT, "computed-torque", 1000, options=records_every(100))
    assert result.events.get("reference_clipped")


def test_a_controller_failure_keeps_only_recorded_states(exact):
    """The reference becomes unreachable (10 mm legs) at step 50: the run stops there, and the
    records it keeps are real states (the platform at rest at home, 0.15 V holding voltages)."""
    home = home_of(exact)
    rows = reference_rows(
        exact.model, MinimumJerk(tuple(home), tuple(home), 0.01), np.arange(100) * DT
    )
    rows[50:, :6] = 0.01
    with pytest.raises(SimulationError, match="stopped at step 50 .*forward kinematics") as info:
        exact.track(rows, DT, controller="computed-torque")
    partial = info.value.result
    assert np.abs(partial.x - home).max() < 1e-9
    assert np.abs(partial.voltage).max() < 1.0
