"""Issue 15's edges of the inputs and analyses: sums of sines that overflow or alias, spline
times a spline of floats cannot resolve, workspace grids too large for memory, workspace bounds
that missed reachable positions, and identify's replay step, noise and unit warnings.

The identify tests use a short record (120 rows 0.1 ms apart, 12 ms) of the dynamic machine
(the paper's with R -15 %), replayed by the true machine at a twenty times finer step, plus
2 um and 5 mA of noise; a fit of R alone takes a few seconds.
"""

import dataclasses
import math
import re
import time
import warnings

import numpy as np
import pytest

from stewart_sim import ArgumentError, Machine, Model, RunOptions
from stewart_sim.analysis import identification as ident
from stewart_sim.analysis import workspace as ws
from stewart_sim.analysis.identification import MeasuredRecord
from stewart_sim.model.params import Params
from stewart_sim.motion.trajectories import (
    MAX_RATE,
    MAX_SPLINE_TIME_S,
    MIN_RELATIVE_SPACING,
    PoseSamples,
    SumOfSines,
    Term,
    Waypoints,
)
from stewart_sim.presets import paper

QUIET = RunOptions(progress=False)
HOME = paper.params().home_pose


# -- case 1: sums of sines -----------------------------------------------------------------
def test_term_harmonic_beyond_a_float_is_refused():
    with pytest.raises(ArgumentError, match=r"Term.harmonic = 9223372036854775807.*2\^53"):
        Term("z", 1.0, "sin", 9223372036854775807)


def test_sum_of_sines_faster_than_any_run_is_refused():
    with pytest.raises(ArgumentError, match=r"SumOfSines.omega.*1e\+300 rad/s.*MAX_RATE") as e:
        SumOfSines("a", (Term("z", 1.0, "sin", 1),), omega=1e300)
    assert e.value.argument == "SumOfSines.omega"
    with pytest.raises(ArgumentError, match=r"SumOfSines.terms\[1\].*Nyquist") as e:
        SumOfSines("a", (Term("z", 1.0, "sin", 1), Term("x", 1.0, "sin", 2**40)))
    assert e.value.argument == "SumOfSines.terms[1]"
    SumOfSines("a", (Term("z", 1.0, "sin", 1),), omega=0.99 * MAX_RATE)  # at the limit: taken


def test_sum_of_sines_whose_derivatives_overflow_is_refused():
    """1e308 mm at 10 pi rad/s: its jerk, 1e305 m (31.4 rad/s)^3, is beyond a float; two terms
    of 1e306 mm at about 100 pi rad/s: each acceleration is a float, their sum is not."""
    with pytest.raises(ArgumentError, match=r"terms\[0\].*overflows a float in the jerk of z"):
        SumOfSines("a", (Term.in_mm_deg("z", 1e308, "sin", 10),))
    with pytest.raises(ArgumentError, match=r"terms\[1\].*overflows a float in the acceler"):
        SumOfSines(
            "a", (Term.in_mm_deg("y", 1e306, "sin", 100), Term.in_mm_deg("y", 1e306, "cos", 101))
        )  # the sum
    finite = SumOfSines("a", (Term.in_mm_deg("z", 1e300, "sin", 10),))  # every derivative too
    assert all(np.isfinite(d).all() for d in finite.evaluate(np.linspace(0, 1, 11), 3))


def test_steps_beyond_the_nyquist_rate_are_refused():
    """3000 rad/s: a step must be below pi/3000 = 1.047 ms; ``check_step`` refuses 2 ms."""
    fast = SumOfSines("a", (Term("z", 1.0, "sin", 1), Term("x", 1.0, "sin", 30)), omega=100.0)
    assert fast.max_rate == 3000.0
    with pytest.raises(ArgumentError, match=r"dt = 0.002 s .*term 1 \(x, harmonic 30.*Nyquist"):
        fast.check_step(2e-3)
    assert fast.check_step(1e-3) == 1e-3
    assert paper.EXPERIMENTS[2].check_step(1e-4) == 1e-4  # the paper's: far within


def test_a_run_beyond_the_nyquist_rate_is_refused():
    """Machine.track checks its step against the reference: 5 ms steps of a 1000 rad/s term."""
    fast = SumOfSines(
        "fast", (Term("z", 1e-4, "sin", 1),), omega=1000.0, offset=paper.params().home_pose
    )
    machine = Machine(Model(params=paper.params()), electrical="static")
    with pytest.raises(ArgumentError, match="dt = 0.005 s samples 'fast'.*Nyquist") as e:
        machine.track(fast, 5e-3, n_steps=4, options=QUIET)
    assert e.value.argument == "dt"


# -- case 2: spline times ------------------------------------------------------------------
@pytest.mark.parametrize(
    "times, message",
    [
        ([0.0, 1e-200], r"times\[0\] = 0.0 s and .*times\[1\] = 1e-200 s .*less than 1e-09 s"),
        ([1e308, 1.5e308], r"times\[1\] = 1.5e\+308 s is beyond \+-1e\+12 s"),
        ([0.0, 5e3, 5e3 + 1e-6, 1e4], r"times\[1\] = 5000.0 s .*1e-10 of .*1e-09 of it"),
        (1.7e9 + np.arange(3) * 1e-3, r"times\[0\] = 1700000000.0 s .*size \(1.7e\+09 s\)"),
    ],
)
def test_spline_times_beyond_what_floats_resolve_are_refused(times, message):
    waypoints = np.tile(HOME, (len(times), 1))
    with pytest.raises(ArgumentError, match=f"Waypoints.{message}") as e:
        Waypoints(times, waypoints)
    assert e.value.argument == "Waypoints.times"
    with pytest.raises(ArgumentError, match="PoseSamples.times"):
        PoseSamples(times, waypoints)


def test_spline_times_within_the_limits_are_taken():
    """At the limits: the spline passes through its waypoints and stays finite."""
    for times in (
        [0.0, 1e-9],
        [0.0, 0.5, 0.5 + 2 * MIN_RELATIVE_SPACING, 1.0],
        [0.9 * MAX_SPLINE_TIME_S, MAX_SPLINE_TIME_S],
    ):
        poses = np.tile(HOME, (len(times), 1))
        poses[:, 2] += 1e-3 * np.arange(len(times))
        path = Waypoints(times, poses)
        assert np.abs(path.poses(np.array(times)) - poses).max() <= 1e-8
        assert all(np.isfinite(d).all() for d in path.evaluate(np.array(times), 3))


# -- case 3: workspace grids ---------------------------------------------------------------
@pytest.fixture(scope="module")
def paper_model():
    return Model(params=paper.params())


def test_workspace_grid_too_large_for_memory_is_refused_before_allocating(paper_model):
    t0 = time.perf_counter()
    with pytest.raises(ArgumentError, match=r"resolution = 600 .*5.03 GiB.*at most resolution 441"):
        ws.constant_orientation(paper_model, resolution=600)
    with pytest.raises(ArgumentError, match=r"resolution = 2000 .*186 GiB .*MAX_GRID_BYTES"):
        ws.constant_orientation(paper_model, resolution=2000)
    with pytest.raises(ArgumentError, match=r"resolution = 401 .*orientations is more than 400"):
        ws.orientation(paper_model, resolution=401)
    assert time.perf_counter() - t0 < 5.0  # refused before any computation
    assert ws.max_resolution() ** 3 * ws.GRID_BYTES_PER_CELL <= ws.MAX_GRID_BYTES


def test_workspace_grid_in_blocks_is_the_whole_grid(paper_model, monkeypatch):
    """The reachable grid built 1000 cells at a time is the one built at once."""
    whole = ws.constant_orientation(paper_model, (0.02, -0.03, 0.1), resolution=14)
    monkeypatch.setattr(ws, "GRID_BLOCK", 1000)
    blocks = ws.constant_orientation(paper_model, (0.02, -0.03, 0.1), resolution=14)
    assert np.array_equal(whole.reachable, blocks.reachable) and whole.reachable.any()
    header, rows = blocks.tables()[""]
    assert header == ("x_m", "y_m", "z_m") and np.array_equal(np.asarray(rows), whole.points)


# -- case 4: workspace bounds --------------------------------------------------------------
@pytest.fixture(scope="module")
def limited_36():
    """examples/my_platform.toml's platform (0.5 m / 0.3 m circles, 0.5 + 0.2 m legs, 50 mm
    of travel) with its passive joints limited to 36 deg (27 deg at home)."""
    params = Params.circular(
        base_radius=0.5,
        platform_radius=0.3,
        base_separation_deg=20.0,
        platform_separation_deg=30.0,
        home_height=0.6,
        platform_mass=20.0,
        platform_inertia=[0.45, 0.45, 0.9],
        like=paper.params(),
        lower_leg_length=0.5,
        upper_leg_length=0.2,
        stroke=0.05,
        leg_travel=0.05,
    )
    return Model(params=dataclasses.replace(params, joint_angle_limit=math.radians(36.0)))


def test_workspace_bounds_hold_the_lowest_reachable_position(limited_36):
    """Tilted 0.05 rad about x: the scan's z-range (it was [0.5543, 0.6439] m) missed the
    lowest reachable positions, 0.5535 m, between its columns.  The exact intervals of 30 x 30
    columns over the bounds' (x, y), and of 21 x 21 columns about the lowest of them, each
    along a z-range 5 cm wider than the bounds, are all within the bounds, and so are the
    grid's points."""
    orientation = (0.05, 0.0, 0.0)
    result = ws.constant_orientation(limited_36, orientation, resolution=16)
    wide = result.bounds.copy()
    wide[2] += [-0.05, 0.05]
    exact = ws.constant_orientation(limited_36, orientation, resolution=4, bounds=wide)

    def extremes(xs, ys):
        """(lowest z, its x, y), (highest z, its x, y) of the columns xs by ys."""
        low, high = (math.inf, 0.0, 0.0), (-math.inf, 0.0, 0.0)
        for x in xs:
            for y in ys:
                intervals = exact.intervals(x, y)
                if len(intervals):
                    low = min(low, (intervals[0, 0], x, y))
                    high = max(high, (intervals[-1, 1], x, y))
        return low, high

    (x_box, y_box) = result.bounds[:2]
    (lowest, x, y), (highest, _, _) = extremes(np.linspace(*x_box, 30), np.linspace(*y_box, 30))
    cell = (x_box[1] - x_box[0]) / 29, (y_box[1] - y_box[0]) / 29
    (lowest, _, _), _ = extremes(  # 21 x 21 columns about the lowest of those
        np.linspace(x - cell[0], x + cell[0], 21), np.linspace(y - cell[1], y + cell[1], 21)
    )
    assert lowest < 0.5543  # below the old bounds
    assert result.bounds[2, 0] <= lowest and highest <= result.bounds[2, 1]
    assert abs(exact.volume - result.volume) <= exact.volume_error + result.volume_error
    z = result.points[:, 2]
    assert result.bounds[2, 0] <= z.min() and z.max() <= result.bounds[2, 1]


# -- case 5: identify ----------------------------------------------------------------------
ROW_S, ROWS, FINE = 1e-4, 120, 20


@pytest.fixture(scope="module")
def dynamic_record():
    """(true Params, the record with noise) of the dynamic machine."""
    p = paper.params()
    true = dataclasses.replace(p, motor_resistance=0.85 * p.motor_resistance)
    machine = Machine(Model(params=true))
    voltages = machine.track(paper.experiment(3), ROW_S, n_steps=ROWS, options=QUIET).voltage
    replay = machine.simulate(
        np.repeat(voltages[:-1], FINE, axis=0),
        ROW_S / FINE,
        options=RunOptions(record_every=FINE, progress=False),
    )
    rng = np.random.default_rng(1)
    n = ROWS + 1
    record = MeasuredRecord(
        replay.t,
        voltages,
        replay.leg_lengths_integrated + 2e-6 * rng.standard_normal((n, 6)),
        replay.current + 5e-3 * rng.standard_normal((n, 6)),
    )
    return true, record


@pytest.fixture(scope="module")
def dynamic_machine():
    return Machine(Model(params=paper.params()))


def test_default_replay_step_keeps_a_margin_from_the_rk4_limit(dynamic_machine):
    """Rows 0.1 ms apart on the dynamic machine (RK4 limit 104 us): 4 steps of 25 us, within
    STEP_FRACTION of the limit (it was one step of 100 us, 96 % of it); the static machine's
    2 ms rows stay one step (22 % of its 9 ms limit)."""
    dt, k = ident._step(dynamic_machine, 1e-4, None)
    assert (dt, k) == (pytest.approx(2.5e-5), 4)
    assert dt <= ident.STEP_FRACTION * dynamic_machine.max_step
    static = Machine(Model(params=paper.params()), electrical="static")
    assert ident._step(static, 2e-3, None) == (2e-3, 1)


def test_identify_fits_within_the_noise_and_warns_at_the_rk4_limit(dynamic_record, dynamic_machine):
    """The default step: R within 4 of its std, the current residual the noise's (5 mA), no
    warning.  The old step, 1e-4 s (96 % of the limit): the current residuals are 3 times their
    row-to-row noise, and the warning says so and names the step."""
    true, record = dynamic_record
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        good = ident.identify(dynamic_machine, record, ["motor_resistance"])
    assert good.settings["dt_s"] == pytest.approx(2.5e-5)
    assert abs(good.value("motor_resistance") - true.motor_resistance) < 4 * good.std[0]
    assert abs(good.current_rms_a / 5e-3 - 1) < 0.1 and not good.warnings
    with pytest.warns(UserWarning, match=r"current residuals .* not white noise.*96 %") as w:
        ident.identify(dynamic_machine, record, ["motor_resistance"], dt=1e-4)
    assert any("dt = 0.0001 s is 96 % of the machine's RK4 limit" in str(m.message) for m in w)


def test_identify_warns_of_currents_in_milliamperes(dynamic_record, dynamic_machine):
    """The currents in mA: 1000 times what the machine draws on the record's voltages (the
    current residual read 770.8 A, and nothing warned)."""
    _, record = dynamic_record
    in_ma = dataclasses.replace(record, currents=1e3 * record.currents)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = ident.identify(dynamic_machine, in_ma, ["motor_resistance"])
    unit = r"record.currents \(RMS .* A\) are 1.\d+e\+03 times .* are they in mA\?"
    assert any(re.search(unit, str(w.message)) for w in caught)
    assert any(re.search(unit, w) for w in result.warnings)


@pytest.mark.parametrize("field", ["joint_angle_limit", "stroke"])
def test_fields_that_do_not_act_on_the_replay_are_refused(dynamic_record, dynamic_machine, field):
    """joint_angle_limit (default pi) failed on its own default bounds (pi/10, pi)."""
    _, record = dynamic_record
    with pytest.raises(ArgumentError, match=f"{field}.* does not act on the replay") as e:
        ident.identify(dynamic_machine, record, [field])
    assert e.value.argument == "fit"
    assert field not in ident.fittable_fields()


def test_record_row_spacing_is_named_as_the_records(dynamic_machine):
    """Rows 1e-10 s apart (it said 'dt must be ... >= 1e-09'), and 30000 rows 1 s apart
    (1.2e9 steps of 26 us)."""
    for spacing, rows, message in (
        (1e-10, 10, r"record.t: the record's rows are 1e-10 s apart, less than 1e-09 s"),
        (1.0, 30000, r"record.t: the record's 30000 rows, 1 s apart, .* more than 1e\+09"),
    ):
        record = MeasuredRecord(
            np.arange(rows) * spacing, np.zeros((rows, 6)), np.full((rows, 6), 0.3)
        )
        with pytest.raises(ArgumentError, match=message) as e:
            ident.identify(dynamic_machine, record, ["screw_damping"])
        assert e.value.argument == "record.t"
