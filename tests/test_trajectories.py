"""Trajectories: exact derivatives against central differences, the splines' continuity and
rest, the paper's [67]-[69] written out again, pose and leg-length files, TOML tables."""

import dataclasses
import math
import re
from pathlib import Path

import numpy as np
import pytest

from stewart_sim import ArgumentError
from stewart_sim.app.trajectory_table import trajectory_from_table
from stewart_sim.io.readers import read_leg_length_samples, read_pose_csv, read_pose_samples
from stewart_sim.motion.trajectories import (
    LegLengthSamples,
    MinimumJerk,
    PoseSamples,
    SumOfSines,
    Term,
    Waypoints,
)
from stewart_sim.presets.paper import DEFAULT_OMEGA, EXPERIMENTS, HOME_HEIGHT_M

HOME = np.array([0.0, 0.0, HOME_HEIGHT_M, 0.0, 0.0, 0.0])
RNG = np.random.default_rng(20240611)
WAYPOINT_TIMES = np.array([0.0, 0.3, 0.45, 1.1, 1.6, 2.0])
WAYPOINT_POSES = HOME + RNG.uniform(-1, 1, (6, 6)) * [0.02, 0.02, 0.02, 0.15, 0.15, 0.15]
SAMPLE_TIMES = np.sort(np.r_[0.5, 2.5, RNG.uniform(0.5, 2.5, 18)])
SAMPLE_POSES = HOME + 0.01 * np.sin(np.outer(SAMPLE_TIMES, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]))
HOME_LEGS = np.full(6, 0.26718)
SAMPLE_LENGTHS = HOME_LEGS + 0.02 * np.cos(np.outer(SAMPLE_TIMES, [1.0, 1.5, 2.0, 2.5, 3.0, 3.5]))

TRAJECTORIES = {
    "experiment-3": EXPERIMENTS[3],
    "sum-of-sines": SumOfSines(
        "mixed",
        (
            Term.in_mm_deg("x", 4.0, "cos", 3),
            Term.in_mm_deg("beta", 7.0, "sin", 2),
            Term.in_mm_deg("beta", -2.0, "cos", 1),
        ),
        omega=2.5,
        offset=HOME,
    ),
    "minimum-jerk": MinimumJerk(HOME, HOME + [0.01, -0.02, 0.015, 0.1, -0.05, 0.2], 1.3, t0=0.4),
    "waypoints": Waypoints(WAYPOINT_TIMES, WAYPOINT_POSES),
    "waypoints-stop": Waypoints(WAYPOINT_TIMES, WAYPOINT_POSES, stop=True),
    "sum-of-sines-faded": SumOfSines(
        "faded",
        (Term.in_mm_deg("z", 3.0, "sin", 2), Term.in_mm_deg("alpha", 4.0, "cos", 1)),
        omega=3.0,
        offset=HOME,
        fade_in=0.7,
    ),
    "pose-samples": PoseSamples(SAMPLE_TIMES, SAMPLE_POSES),
    "pose-samples-smoothed": PoseSamples(SAMPLE_TIMES, SAMPLE_POSES, smoothing=1e-4),
    "leg-length-samples": LegLengthSamples(SAMPLE_TIMES, SAMPLE_LENGTHS),
}
SPLINES = (
    "waypoints",
    "waypoints-stop",
    "pose-samples",
    "pose-samples-smoothed",
    "leg-length-samples",
)


def evaluate(trajectory, t, order):
    if isinstance(trajectory, LegLengthSamples):
        return trajectory.evaluate_lengths(t, order)
    return trajectory.evaluate(t, order)


def span(trajectory):
    """(first, last) time of the motion, s; a window for the periodic ones."""
    if isinstance(trajectory, MinimumJerk):
        return trajectory.t0, trajectory.end_time
    if isinstance(trajectory, SumOfSines):
        return 0.0, 2.0
    return float(trajectory.times[0]), float(trajectory.times[-1])


def knots(trajectory):
    if isinstance(trajectory, MinimumJerk):
        return np.array([trajectory.t0, trajectory.end_time])
    if isinstance(trajectory, SumOfSines):
        return np.array([0.0, trajectory.fade_in])
    return trajectory.times


@pytest.mark.parametrize("kind", TRAJECTORIES)
def test_derivatives_are_central_differences_of_the_lower_order(kind):
    """Xd, Xdd, Xddd equal central differences (h = 3e-6 s) of X, Xd, Xdd to 1e-6 of the
    largest value of each, inside the motion and held outside it (away from its ends by 10 h,
    where the jerk steps)."""
    trajectory = TRAJECTORIES[kind]
    a, b = span(trajectory)
    h = 3e-6
    t = np.r_[RNG.uniform(a, b, 300), a - 0.3, a - 1e-3, b + 1e-3, b + 0.3]
    t = t[np.min(np.abs(t[:, None] - [a, b]), axis=1) > 10 * h]
    d = evaluate(trajectory, t, 3)
    plus, minus = evaluate(trajectory, t + h, 2), evaluate(trajectory, t - h, 2)
    for m in range(1, 4):
        difference = (plus[m - 1] - minus[m - 1]) / (2 * h)
        scale = np.abs(d[m]).max()
        assert scale > 0
        assert np.abs(d[m] - difference).max() <= 1e-6 * scale, f"order {m}"


@pytest.mark.parametrize("kind", TRAJECTORIES)
def test_orders_are_prefixes(kind):
    """evaluate(t, k) is the first k + 1 of evaluate(t, 3); poses(t) is evaluate(t, 0)[0]."""
    trajectory = TRAJECTORIES[kind]
    t = np.linspace(*span(trajectory), 50)
    full = evaluate(trajectory, t, 3)
    for k in range(4):
        part = evaluate(trajectory, t, k)
        assert len(part) == k + 1 and all(p.shape == (50, 6) for p in part)
        for p, f in zip(part, full, strict=False):
            np.testing.assert_array_equal(p, f)
    if not isinstance(trajectory, LegLengthSamples):
        np.testing.assert_array_equal(trajectory.poses(t), full[0])


@pytest.mark.parametrize("kind", SPLINES + ("minimum-jerk",))
def test_continuous_at_the_joints_and_at_rest_at_the_ends(kind):
    """Across every interior knot, X .. Xddd change by less than 1e-6 of their largest value
    (X .. Xdd where the segments stop at the waypoints)
    over +-1e-8 s; at the ends X is continuous to 1e-12, Xd and Xdd vanish (1e-9 of their
    largest value; 1e-8 s beside the end, within 1.5 times what the largest jerk gives), and
    outside the motion X is the end value exactly and Xd .. Xddd are exactly 0."""
    trajectory = TRAJECTORIES[kind]
    a, b = span(trajectory)
    scales = [np.abs(v).max(axis=0) for v in evaluate(trajectory, np.linspace(a, b, 2001), 3)]
    delta = 1e-8
    smooth = 3 if kind == "waypoints-stop" else 4  # rest-to-rest segments: the jerk steps
    for tau in knots(trajectory)[1:-1]:
        left, right = evaluate(trajectory, [tau - delta], 3), evaluate(trajectory, [tau + delta], 3)
        for m in range(smooth):
            assert np.all(np.abs(right[m] - left[m]) <= 1e-6 * scales[m]), (tau, m)
    for end, outside in ((a, a - 1.0), (b, b + 1.0)):
        near = evaluate(trajectory, [end - delta, end, end + delta], 3)
        held = evaluate(trajectory, [outside], 3)
        assert np.abs(near[0] - held[0]).max() <= 1e-12
        for m in (1, 2):  # at rest at the end; just beside it, Xdd ~ delta Xddd
            assert np.all(np.abs(near[m][1]) <= 1e-9 * scales[m]), (end, m)
            assert np.all(
                np.abs(near[m]) <= 1e-9 * scales[m] + 1.5 * delta ** (3 - m) * scales[3]
            ), (end, m)
        for m in (1, 2, 3):
            assert np.all(held[m] == 0.0)
    assert trajectory.end_time == b


def test_waypoints_are_passed_through():
    """Waypoints, pose samples and leg-length samples interpolate: 1e-12 at their times."""
    assert np.abs(TRAJECTORIES["waypoints"].poses(WAYPOINT_TIMES) - WAYPOINT_POSES).max() <= 1e-12
    assert np.abs(TRAJECTORIES["pose-samples"].poses(SAMPLE_TIMES) - SAMPLE_POSES).max() <= 1e-12
    lengths = TRAJECTORIES["leg-length-samples"].evaluate_lengths(SAMPLE_TIMES, 0)[0]
    assert np.abs(lengths - SAMPLE_LENGTHS).max() <= 1e-12


def test_two_waypoints_are_the_minimum_jerk_motion():
    """Through two waypoints the rest-to-rest quintic spline is the minimum-jerk polynomial
    (unique: six conditions, six coefficients): equal to 1e-12 in pose, 1e-9 relative in jerk."""
    start, end = HOME, HOME + [0.02, 0.0, -0.01, 0.0, 0.1, -0.2]
    t = np.linspace(-0.5, 2.5, 301)
    spline = Waypoints([0.5, 1.75], [start, end]).evaluate(t, 3)
    quintic = MinimumJerk(start, end, 1.25, t0=0.5).evaluate(t, 3)
    assert np.abs(spline[0] - quintic[0]).max() <= 1e-12
    assert np.abs(spline[3] - quintic[3]).max() <= 1e-9 * np.abs(quintic[3]).max()


def test_minimum_jerk_hits_start_and_end_at_rest():
    """At t0 and t0 + T: start and end to 1e-15, zero rate and acceleration; at the middle the
    mean of both and the textbook peak speed 1.875 (end - start) / T (1e-12)."""
    mj = TRAJECTORIES["minimum-jerk"]
    start, end = np.array(mj.start), np.array(mj.end)
    x, xd, xdd = mj.evaluate([mj.t0, mj.t0 + mj.duration / 2, mj.end_time], 2)
    np.testing.assert_allclose(x[0], start, rtol=0, atol=1e-15)
    np.testing.assert_allclose(x[2], end, rtol=0, atol=1e-15)
    np.testing.assert_allclose(x[1], (start + end) / 2, rtol=0, atol=1e-15)
    np.testing.assert_allclose(xd[1], 1.875 * (end - start) / mj.duration, rtol=0, atol=1e-12)
    assert np.all(xd[[0, 2]] == 0.0) and np.all(xdd[[0, 2]] == 0.0)
    assert mj.end_time == pytest.approx(mj.t0 + mj.duration)
    before, after = mj.poses([mj.t0 - 5.0, mj.end_time + 5.0])
    assert np.all(before == start) and np.all(after == end)


def paper_formula(number, t, w=math.pi):
    """[67]-[69] written out: mm and degrees about home, converted to m and rad."""
    mm, deg = 1e-3, math.pi / 180
    s, c = np.sin, np.cos
    zero = np.zeros_like(t)
    if number == 1:
        x = [zero, zero, 10 * s(w * t) * mm, zero, zero, zero]
    elif number == 2:
        x = [
            5 * s(w * t) * mm,
            5 * c(w * t) * mm,
            1 * s(w * t) * mm,
            10 * c(2 * w * t) * deg,
            10 * s(2 * w * t) * deg,
            10 * c(2 * w * t) * deg,
        ]
    else:
        x = [
            10 * s(2 * w * t) * mm,
            10 * c(3 * w * t) * mm,
            3 * s(w * t) * mm,
            5 * c(4 * w * t) * deg,
            5 * s(5 * w * t) * deg,
            5 * c(3 * w * t) * deg,
        ]
    return HOME + np.column_stack(x)


@pytest.mark.parametrize("number", [1, 2, 3])
def test_paper_experiments_are_equations_67_to_69(number):
    """EXPERIMENTS[n].poses(t) is [67]-[69] at omega = pi to 1e-15, and at another omega by
    dataclasses.replace; the experiments never come to rest (duration None)."""
    t = np.linspace(0.0, 2.0, 401)
    assert EXPERIMENTS[number].omega == DEFAULT_OMEGA == math.pi
    assert np.abs(EXPERIMENTS[number].poses(t) - paper_formula(number, t)).max() <= 1e-15
    slower = dataclasses.replace(EXPERIMENTS[number], omega=1.0)
    assert np.abs(slower.poses(t) - paper_formula(number, t, 1.0)).max() <= 1e-15
    assert EXPERIMENTS[number].duration is None


@pytest.mark.parametrize("order", [-1, 4, 1.0, True, "2", None])
def test_bad_order_refused(order):
    with pytest.raises(ArgumentError, match="order"):
        EXPERIMENTS[1].evaluate([0.0, 1.0], order)
    with pytest.raises(ArgumentError, match="order"):
        TRAJECTORIES["leg-length-samples"].evaluate_lengths([0.0, 1.0], order)


@pytest.mark.parametrize("t", [0.5, [[0.0, 1.0]], [0.0, np.nan], [0.0, np.inf], ["a"], [1j]])
@pytest.mark.parametrize("kind", TRAJECTORIES)
def test_bad_times_refused(kind, t):
    with pytest.raises(ArgumentError, match="t must"):
        evaluate(TRAJECTORIES[kind], t, 1)


@pytest.mark.parametrize(
    "build, message",
    [
        (
            lambda: Waypoints([0.0, 1.0, 1.0], np.tile(HOME, (3, 1))),
            "Waypoints.times must be strictly incr",
        ),
        (lambda: Waypoints([0.0], [HOME]), "Waypoints.times needs at least 2"),
        (lambda: Waypoints([0.0, np.nan], np.tile(HOME, (2, 1))), "Waypoints.times must be finite"),
        (lambda: Waypoints([0.0, 1.0], np.tile(HOME, (3, 1))), "Waypoints.waypoints has 3 rows"),
        (lambda: Waypoints([0.0, 1.0], np.zeros((2, 5))), r"Waypoints.waypoints must have shape"),
        (
            lambda: PoseSamples([0.0, 1.0], [HOME, [np.inf] * 6]),
            "PoseSamples.samples must be finite",
        ),
        (
            lambda: LegLengthSamples([0.0, 1.0], [HOME_LEGS, -HOME_LEGS]),
            "LegLengthSamples.lengths must be positive",
        ),
        (lambda: MinimumJerk(HOME, HOME, 0.0), "MinimumJerk.duration"),
        (lambda: MinimumJerk(HOME, HOME, 1.0, t0=np.nan), "MinimumJerk.t0"),
        (lambda: MinimumJerk(HOME[:5], HOME, 1.0), "MinimumJerk.start"),
        (lambda: SumOfSines("a", (Term("z", 1.0, "sin", 1),), omega=0.0), "SumOfSines.omega"),
        (lambda: SumOfSines("a", ("z",)), r"SumOfSines.terms\[0\]"),
        (lambda: SumOfSines("a", (), offset=[0.0] * 5), "SumOfSines.offset"),
        (lambda: Term("z", np.nan, "sin", 1), "Term.amplitude"),
        (lambda: SumOfSines(None, ()), "SumOfSines.name"),
        (lambda: MinimumJerk(HOME, HOME, 1.0, name=""), "MinimumJerk.name"),
        (lambda: PoseSamples([0.0, 1.0], [HOME, HOME], name=3), "PoseSamples.name"),
        (lambda: Term("z", 1.0, "sin", 0), "Term.harmonic"),
        (lambda: Term("w", 1.0, "sin", 1), "Term.coordinate"),
        (lambda: Term("z", 1.0, "tan", 1), "Term.function"),
    ],
)
def test_bad_construction_refused(build, message):
    with pytest.raises(ArgumentError, match=message):
        build()


# -- files -------------------------------------------------------------------------------
def write_csv(path, header, data):
    np.savetxt(path, data, delimiter=",", header=",".join(header), comments="", fmt="%.17g")
    return path


def test_pose_file_round_trip_and_units(tmp_path):
    """A pose file written by numpy in m and rad reads back exactly; the same poses in mm and
    degrees read back to 1e-15 m and rad; io.readers.read_pose_samples interpolates them (1e-12),
    named after the file (or as asked)."""
    data = np.column_stack([SAMPLE_TIMES, SAMPLE_POSES])
    si = write_csv(
        tmp_path / "si.csv",
        ["t_s", "x_m", "y_m", "z_m", "alpha_rad", "beta_rad", "gamma_rad"],
        data,
    )
    t, poses = read_pose_csv(si)
    np.testing.assert_array_equal(t, SAMPLE_TIMES)
    np.testing.assert_array_equal(poses, SAMPLE_POSES)
    mixed = np.column_stack(
        [SAMPLE_TIMES, 1e3 * SAMPLE_POSES[:, :3], np.degrees(SAMPLE_POSES[:, 3:])]
    )
    mm = write_csv(
        tmp_path / "mm.csv",
        ["t_s", "x_mm", "y_mm", "z_mm", "alpha_deg", "beta_deg", "gamma_deg"],
        mixed,
    )
    t, poses = read_pose_csv(mm)
    np.testing.assert_allclose(poses, SAMPLE_POSES, rtol=0, atol=1e-15)
    samples = read_pose_samples(mm)
    assert isinstance(samples, PoseSamples) and samples.name == "mm"
    assert read_pose_samples(mm, name="moves").name == "moves"
    assert np.abs(samples.poses(SAMPLE_TIMES) - SAMPLE_POSES).max() <= 1e-12


@pytest.mark.parametrize(
    "header, column",
    [
        (["t_s", "x", "y_mm", "z_mm", "alpha_deg", "beta_deg", "gamma_deg"], "column 2 'x'"),
        (
            ["t_s", "x_mm", "y_mm", "z_deg", "alpha_deg", "beta_deg", "gamma_deg"],
            "column 4 'z_deg'",
        ),
        (
            ["t_s", "x_mm", "y_mm", "z_mm", "alpha_deg", "beta_mm", "gamma_deg"],
            "column 6 'beta_mm'",
        ),
        (["time", "x_mm", "y_mm", "z_mm", "alpha_deg", "beta_deg", "gamma_deg"], "column 1 'time'"),
        (["t_ms", "x_mm", "y_mm", "z_mm", "alpha_deg", "beta_deg", "gamma_deg"], "column 1 't_ms'"),
    ],
)
def test_pose_file_header_without_units_refused(tmp_path, header, column):
    path = write_csv(tmp_path / "bad.csv", header, np.column_stack([SAMPLE_TIMES, SAMPLE_POSES]))
    with pytest.raises(ArgumentError, match=f"bad.csv: row 1, {column}"):
        read_pose_csv(path)


def test_pose_file_rows_checked(tmp_path):
    header = "t_s,x_m,y_m,z_m,alpha_rad,beta_rad,gamma_rad\n"
    (tmp_path / "back.csv").write_text(
        header + "0,0,0,0.25,0,0,0\n1,0,0,0.25,0,0,0\n0.5,0,0,0.25,0,0,0\n"
    )
    with pytest.raises(ArgumentError, match="back.csv: time is not strictly increasing at row 4"):
        read_pose_csv(tmp_path / "back.csv")
    (tmp_path / "short.csv").write_text(header + "0,0,0,0.25,0,0\n")
    with pytest.raises(ArgumentError, match="short.csv: row 2 has 6 columns"):
        read_pose_csv(tmp_path / "short.csv")


def test_leg_length_file(tmp_path):
    """The measured format (t s, lengths mm) read into LegLengthSamples in m, interpolated
    (1e-12)."""
    path = write_csv(
        tmp_path / "legs.csv",
        ["t", *(f"l{i}_mm" for i in range(1, 7))],
        np.column_stack([SAMPLE_TIMES, 1e3 * SAMPLE_LENGTHS]),
    )
    legs = read_leg_length_samples(path)
    assert isinstance(legs, LegLengthSamples) and legs.name == "legs"
    assert legs.duration == SAMPLE_TIMES[-1]
    assert np.abs(legs.evaluate_lengths(SAMPLE_TIMES, 0)[0] - SAMPLE_LENGTHS).max() <= 1e-12


# -- TOML tables ---------------------------------------------------------------------------
def test_tables_of_every_kind(tmp_path):
    """Each kind builds the trajectory its keys describe; defaults: from = home, t0 = 0,
    omega = pi, offset = home."""
    home = HOME + [0.0, 0.0, 0.01, 0.0, 0.0, 0.0]
    t = np.linspace(-0.5, 3.0, 71)

    exp = trajectory_from_table({"kind": "experiment", "number": 2, "omega": 2.0}, tmp_path, home)
    np.testing.assert_allclose(
        exp.poses(t), paper_formula(2, t, 2.0) - HOME + home, rtol=0, atol=1e-15
    )
    assert exp.name == EXPERIMENTS[2].name

    sines = trajectory_from_table(
        {
            "kind": "sum-of-sines",
            "terms": [
                {"coordinate": "z", "amplitude_mm": 10, "function": "sin", "harmonic": 1},
                {"coordinate": "gamma", "amplitude_deg": 3.0, "function": "cos", "harmonic": 2},
                {"coordinate": "x", "amplitude": 0.002},  # m
            ],
        },
        tmp_path,
        home,
    )
    expected = home + np.column_stack(
        [
            0.002 * np.sin(math.pi * t),
            0 * t,
            0.01 * np.sin(math.pi * t),
            0 * t,
            0 * t,
            np.radians(3.0) * np.cos(2 * math.pi * t),
        ]
    )
    np.testing.assert_allclose(sines.poses(t), expected, rtol=0, atol=1e-15)

    to = [0.01, 0.0, 0.26, 0.0, 0.05, 0.0]
    mj = trajectory_from_table(
        {"kind": "minimum-jerk", "to": to, "duration": 1.0, "t0": 0.2}, tmp_path, home
    )
    assert mj == MinimumJerk(home, to, 1.0, 0.2)
    assert (
        trajectory_from_table({"kind": "minimum-jerk", "to": to, "duration": 2}, tmp_path, home).t0
        == 0.0
    )

    way = trajectory_from_table(
        {
            "kind": "waypoints",
            "times": WAYPOINT_TIMES.tolist(),
            "poses": WAYPOINT_POSES.tolist(),
            "name": "tour",
        },
        tmp_path,
        home,
    )
    assert way.name == "tour"
    assert np.abs(way.poses(WAYPOINT_TIMES) - WAYPOINT_POSES).max() <= 1e-12

    write_csv(
        tmp_path / "p.csv",
        ["t_s", "x_m", "y_m", "z_m", "alpha_rad", "beta_rad", "gamma_rad"],
        np.column_stack([SAMPLE_TIMES, SAMPLE_POSES]),
    )
    poses = trajectory_from_table({"kind": "poses", "file": "p.csv"}, tmp_path, home)
    assert (
        isinstance(poses, PoseSamples)
        and np.abs(poses.poses(SAMPLE_TIMES) - SAMPLE_POSES).max() <= 1e-12
    )

    write_csv(
        tmp_path / "l.csv",
        ["t_s", *(f"l{i}_mm" for i in range(6))],
        np.column_stack([SAMPLE_TIMES, 1e3 * SAMPLE_LENGTHS]),
    )
    legs = trajectory_from_table({"kind": "lengths", "file": "l.csv"}, tmp_path, home)
    assert isinstance(legs, LegLengthSamples)
    assert np.abs(legs.evaluate_lengths(SAMPLE_TIMES, 0)[0] - SAMPLE_LENGTHS).max() <= 1e-12


MJ = {"kind": "minimum-jerk", "to": HOME.tolist(), "duration": 1.0}
SINES = {"kind": "sum-of-sines", "terms": [{"coordinate": "z", "amplitude": 1.0}]}


@pytest.mark.parametrize(
    "table, message",
    [
        ({}, "trajectory.kind is missing"),
        ({"kind": "spiral"}, "trajectory.kind must be one of"),
        ({"kind": ["x"]}, "trajectory.kind must be one of"),
        ({**MJ, "speed": 1.0}, "trajectory.speed is not a key of kind = 'minimum-jerk'"),
        ({**MJ, "number": 1}, "trajectory.number is not a key"),
        ({"kind": "minimum-jerk", "duration": 1.0}, "trajectory.to is missing"),
        ({**MJ, "duration": 0.0}, "trajectory.duration"),
        ({**MJ, "duration": "1 s"}, "trajectory.duration"),
        ({**MJ, "t0": math.inf}, "trajectory.t0"),
        ({**MJ, "to": [0.0] * 5}, "trajectory.to"),
        ({**MJ, "from": [0.0, "a", 0, 0, 0, 0]}, "trajectory.from"),
        ({**MJ, "name": 3}, "trajectory.name"),
        ({"kind": "experiment", "number": 4}, "trajectory.number must be one of 1, 2, 3"),
        ({"kind": "experiment", "number": 1.0}, "trajectory.number"),
        ({"kind": "experiment", "number": 1, "omega": -1.0}, "trajectory.omega"),
        ({"kind": "experiment", "number": 1, "name": "x"}, "trajectory.name is not a key"),
        ({**SINES, "terms": []}, "trajectory.terms must be a non-empty array"),
        (
            {**SINES, "terms": [{"coordinate": "q", "amplitude": 1.0}]},
            r"trajectory.terms\[0\].coordinate",
        ),
        ({**SINES, "terms": [{"coordinate": "z"}]}, r"trajectory.terms\[0\]: give one amplitude"),
        (
            {**SINES, "terms": [{"coordinate": "z", "amplitude": 1e-3, "amplitude_mm": 1.0}]},
            r"trajectory.terms\[0\]: give one amplitude.*not amplitude and amplitude_mm",
        ),
        (
            {**SINES, "terms": [{"coordinate": "z", "amplitude_deg": 1.0}]},
            r"trajectory.terms\[0\].amplitude_deg is for alpha, beta, gamma",
        ),
        (
            {**SINES, "terms": [{"coordinate": "z", "amplitude": 1.0, "phase": 0}]},
            r"trajectory.terms\[0\].phase",
        ),
        (
            {**SINES, "terms": [{"coordinate": "z", "amplitude": 1.0, "harmonic": 0}]},
            r"trajectory.terms\[0\].harmonic",
        ),
        (
            {**SINES, "terms": [{"coordinate": "z", "amplitude": 1.0, "function": "tan"}]},
            r"trajectory.terms\[0\].function",
        ),
        ({**SINES, "offset": [0.0] * 7}, "trajectory.offset"),
        (
            {"kind": "waypoints", "times": [0.0, 1.0], "poses": [HOME.tolist()]},
            "trajectory.poses has 1 poses",
        ),
        (
            {"kind": "waypoints", "times": [1.0, 0.0], "poses": [HOME.tolist()] * 2},
            "trajectory.times must be strictly",
        ),
        (
            {"kind": "waypoints", "times": [0.0, 1.0], "poses": [[0.0] * 6, [0.0] * 5]},
            "trajectory.poses",
        ),
        ({"kind": "poses", "file": "missing.csv"}, "trajectory.file: cannot read"),
        ({"kind": "poses", "file": ""}, "trajectory.file must be a non-empty string"),
        ({"kind": "lengths"}, "trajectory.file is missing"),
    ],
)
def test_bad_tables_refused_naming_the_key(table, message):
    """The message names the key, and so does the error's ``argument`` (the dotted key)."""
    with pytest.raises(ArgumentError, match=message) as info:
        trajectory_from_table(table, Path("/nonexistent"), HOME)
    assert (
        info.value.argument == re.match(r"trajectory[\w.\[\]]*", message.replace("\\", "")).group()
    )


def test_bad_file_contents_named_as_the_key(tmp_path):
    (tmp_path / "p.csv").write_text(
        "t_s,x,y_m,z_m,alpha_rad,beta_rad,gamma_rad\n0,0,0,0.25,0,0,0\n"
    )
    with pytest.raises(ArgumentError, match="trajectory.file: .*p.csv: row 1, column 2 'x'"):
        trajectory_from_table({"kind": "poses", "file": "p.csv"}, tmp_path, HOME)


def test_waypoints_that_stop_do_not_overshoot():
    """Waypoints(stop=True): at every waypoint exactly (1e-15 m) and at rest (its rate and
    acceleration 0), and every coordinate stays between the two waypoints of its segment
    (no overshoot: the spline through the same points, at rest only at the ends, passes them
    by more than 1 %)."""
    stops = TRAJECTORIES["waypoints-stop"]
    x, xd, xdd = stops.evaluate(WAYPOINT_TIMES, 2)
    np.testing.assert_allclose(x, WAYPOINT_POSES, rtol=0, atol=1e-15)
    assert np.abs(xd).max() < 1e-12 and np.abs(xdd).max() < 1e-9
    t = np.linspace(WAYPOINT_TIMES[0], WAYPOINT_TIMES[-1], 4001)
    k = np.clip(np.searchsorted(WAYPOINT_TIMES, t, side="right") - 1, 0, len(WAYPOINT_TIMES) - 2)
    low = np.minimum(WAYPOINT_POSES[k], WAYPOINT_POSES[k + 1])
    high = np.maximum(WAYPOINT_POSES[k], WAYPOINT_POSES[k + 1])
    poses = stops.poses(t)
    assert np.all(poses >= low - 1e-15) and np.all(poses <= high + 1e-15)
    through = TRAJECTORIES["waypoints"].poses(t)
    assert np.max(np.maximum(through - high, low - through) / (high - low + 1e-300)) > 0.01


def test_sines_fade_in_from_rest():
    """SumOfSines(fade_in=T): at t = 0 the offset at rest (rate and acceleration 0, 1e-15),
    after T the same motion as without the fade (1e-15)."""
    faded = TRAJECTORIES["sum-of-sines-faded"]
    plain = dataclasses.replace(faded, fade_in=0.0)
    x, xd, xdd = faded.evaluate(np.array([0.0]), 2)
    np.testing.assert_allclose(x[0], HOME, rtol=0, atol=1e-15)
    assert np.abs(xd).max() < 1e-15 and np.abs(xdd).max() < 1e-15
    assert np.abs(plain.evaluate(np.array([0.0]), 1)[1]).max() > 1e-3  # the plain one jumps
    late = np.linspace(0.71, 3.0, 50)  # after T (at T the jerk still steps)
    for a, b in zip(faded.evaluate(late, 3), plain.evaluate(late, 3), strict=True):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-15 * max(1.0, np.abs(b).max()))
    with pytest.raises(ArgumentError) as err:
        SumOfSines("a", (Term("z", 1e-3, "sin", 1),), fade_in=-1.0)
    assert err.value.argument == "SumOfSines.fade_in"
    with pytest.raises(ArgumentError) as err:
        Waypoints(WAYPOINT_TIMES, WAYPOINT_POSES, stop="yes")
    assert err.value.argument == "Waypoints.stop"


def test_tables_stop_and_fade_in(tmp_path):
    """[trajectory] stop = true and fade_in = s make the same trajectories as Python; a stop
    that is not a boolean is refused naming trajectory.stop."""
    table = {
        "kind": "waypoints",
        "times": WAYPOINT_TIMES.tolist(),
        "poses": WAYPOINT_POSES.tolist(),
    }
    stops = trajectory_from_table({**table, "stop": True}, tmp_path, HOME)
    t = np.linspace(-0.5, 2.5, 301)
    np.testing.assert_array_equal(stops.poses(t), TRAJECTORIES["waypoints-stop"].poses(t))
    with pytest.raises(ArgumentError) as err:
        trajectory_from_table({**table, "stop": 1}, tmp_path, HOME)
    assert err.value.argument == "trajectory.stop"
    sines = {"kind": "sum-of-sines", "terms": [{"coordinate": "z", "amplitude": 1e-3}]}
    faded = trajectory_from_table({**sines, "fade_in": 0.5}, tmp_path, HOME)
    assert faded.fade_in == 0.5 and np.abs(faded.evaluate(np.array([0.0]), 2)[1]).max() == 0.0


def test_smoothing_sampled_poses_takes_the_kinks_out():
    """A recorded triangle wave (10 mm, kinks every 0.5 s, 20 um of noise) sampled every 50 ms:
    through the samples exactly its interior acceleration peaks at 1.18 m/s^2; smoothed with
    lam = 1e-4 s^3 at less than a third of that, within 1 mm of the samples; "auto" (cross-
    validation) lowers it too; smoothing 0 is the exact spline; bad values are refused."""
    t = np.linspace(0.0, 2.0, 41)
    poses = np.tile(HOME, (len(t), 1))
    noise = 2e-5 * np.random.default_rng(3).standard_normal(len(t))
    poses[:, 2] += 0.01 * np.abs((t / 0.5) % 2 - 1) + noise
    inside = np.linspace(0.3, 1.7, 2001)

    def peak(trajectory):
        return np.abs(trajectory.evaluate(inside, 2)[2][:, 2]).max()

    exact = PoseSamples(t, poses)
    smoothed = PoseSamples(t, poses, smoothing=1e-4)
    assert peak(smoothed) < peak(exact) / 3
    assert np.abs(smoothed.poses(t) - poses).max() < 1e-3
    assert peak(PoseSamples(t, poses, smoothing="auto")) < 0.8 * peak(exact)
    np.testing.assert_array_equal(
        PoseSamples(t, poses, smoothing=0.0).poses(inside), exact.poses(inside)
    )
    np.testing.assert_array_equal(smoothed.samples, poses)  # kept as given
    for bad in (-1.0, np.nan, "yes"):
        with pytest.raises(ArgumentError) as err:
            PoseSamples(t, poses, smoothing=bad)
        assert err.value.argument == "PoseSamples.smoothing"
    with pytest.raises(ArgumentError) as err:
        PoseSamples(t[:4], poses[:4], smoothing=1e-4)
    assert err.value.argument == "PoseSamples.smoothing"


def test_a_run_file_smooths_sampled_poses(tmp_path):
    """kind = "poses" takes smoothing = lam or "auto": the trajectory is PoseSamples with it (the
    same poses as built in Python, to the bit), and a bad value is refused naming
    trajectory.smoothing; a leg-length file takes no smoothing."""
    t = np.linspace(0.0, 2.0, 41)
    poses = np.tile(HOME, (len(t), 1))
    poses[:, 2] += 0.01 * np.abs((t / 0.5) % 2 - 1)
    write_csv(
        tmp_path / "p.csv",
        ["t_s", "x_m", "y_m", "z_m", "alpha_rad", "beta_rad", "gamma_rad"],
        np.column_stack([t, poses]),
    )
    table = {"kind": "poses", "file": "p.csv"}
    inside = np.linspace(0.3, 1.7, 101)
    for smoothing in (1e-4, "auto"):
        smoothed = trajectory_from_table({**table, "smoothing": smoothing}, tmp_path, HOME)
        assert isinstance(smoothed, PoseSamples) and smoothed.smoothing == smoothing
        t_read, poses_read = read_pose_csv(tmp_path / "p.csv")
        np.testing.assert_array_equal(
            smoothed.poses(inside),
            PoseSamples(t_read, poses_read, smoothing=smoothing).poses(inside),
        )
    assert trajectory_from_table(table, tmp_path, HOME).smoothing == 0.0
    for bad in (-1.0, "yes"):
        with pytest.raises(ArgumentError, match="trajectory.smoothing must be") as err:
            trajectory_from_table({**table, "smoothing": bad}, tmp_path, HOME)
        assert err.value.argument == "trajectory.smoothing"
    with pytest.raises(
        ArgumentError, match="trajectory.smoothing is not a key of kind = 'lengths'"
    ):
        trajectory_from_table(
            {"kind": "lengths", "file": "l.csv", "smoothing": 1e-4}, tmp_path, HOME
        )
