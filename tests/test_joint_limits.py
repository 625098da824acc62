"""A passive joint past ``Params.joint_angle_limit`` during a run is an event (it was silent:
a 25 deg limit let a run reach 29.9 deg): the legs, the first time, the fraction of the records
and the largest angle, against angles computed here from scipy's rotations; none without a
limit; said by the run's summary; in the error mode the run stops at the first step past it.
Two legs closer than twice Params.leg_radius likewise, against the distances of their axes
found here by scipy's bounded minimization."""

import dataclasses
import math

import numpy as np
import pytest
from scipy.optimize import minimize
from scipy.spatial.transform import Rotation

from stewart_sim import Machine, Model, SimulationError
from stewart_sim.app import runs
from stewart_sim.presets import paper

DT, STEPS = 5e-4, 4000  # 2 s of experiment 3, static electrical option


def _angles(params, x):
    """Each leg's largest passive-joint angle (rad) at each pose, from scipy's R = Rz Ry Rx."""
    R = Rotation.from_euler("ZYX", x[:, [5, 4, 3]]).as_matrix()  # (n, 3, 3)
    legs = x[:, None, :3] + np.einsum("nij,kj->nki", R, params.platform_joints) - params.base_joints
    unit = legs / np.linalg.norm(legs, axis=-1, keepdims=True)
    base = np.arccos(np.clip(unit[..., 2], -1, 1))
    platform = np.arccos(np.clip(np.einsum("nki,ni->nk", unit, R[:, :, 2]), -1, 1))
    return np.maximum(base, platform)


@pytest.fixture(scope="module")
def run_without_limit():
    params = paper.params()
    model = Model(params=params)
    trajectory = runs.experiment_trajectory(model, 3, paper.DEFAULT_OMEGA)
    result = Machine(model, electrical="static").track(trajectory, DT, n_steps=STEPS)
    return params, trajectory, result


def test_no_limit_no_event(run_without_limit):
    params, _, result = run_without_limit
    assert params.joint_angle_limit == math.pi and result.events["joint_angle"] == {}
    assert math.degrees(_angles(params, result.x).max()) > 30  # the run does tilt its joints


def test_joints_past_the_limit_are_reported(run_without_limit):
    """A limit 2 deg below the largest angle the run reaches, checked at every step in the
    compiled loop: every leg whose angle passes it is reported, with the first such step's
    time, the fraction of the steps (every step is recorded here) and the largest angle (to the
    1e-9 rad the events keep), against scipy's rotations; the run itself is unchanged."""
    params, trajectory, free = run_without_limit
    limit = _angles(params, free.x).max() - math.radians(2.0)
    limited = dataclasses.replace(params, joint_angle_limit=limit)
    result = Machine(Model(params=limited), electrical="static").track(
        trajectory, DT, n_steps=STEPS
    )
    np.testing.assert_array_equal(result.x, free.x)  # the limit is reported, not acted on
    angles = _angles(limited, result.x)
    past = angles > limit
    events = result.events["joint_angle"]
    assert set(events) == {leg + 1 for leg in range(6) if past[:, leg].any()} != set()
    for leg, event in events.items():
        column = past[:, leg - 1]
        assert event["first_t_s"] == pytest.approx(result.t[np.argmax(column)], abs=1e-12)
        assert event["steps"] == pytest.approx(column.mean(), abs=1e-12)
        assert event["max_deg"] == pytest.approx(math.degrees(angles[:, leg - 1].max()), abs=1e-7)
    [line] = [s for s in runs.events_summary("run", result.events) if "passive joint" in s]
    assert all(f"leg {leg} from" in line for leg in events)


def test_error_mode_stops_at_the_first_step_past(run_without_limit):
    """Machine(joint_limits="error"): the run stops with a SimulationError at the first step
    whose angle passes the limit, its result holding the records up to that step."""
    params, trajectory, free = run_without_limit
    limit = _angles(params, free.x).max() - math.radians(2.0)
    first = int(np.argmax((_angles(params, free.x) > limit).any(axis=1)))
    machine = Machine(
        Model(params=dataclasses.replace(params, joint_angle_limit=limit)),
        electrical="static",
        joint_limits="error",
    )
    with pytest.raises(SimulationError, match="joint_angle_limit") as err:
        machine.track(trajectory, DT, n_steps=STEPS)
    assert err.value.step == first and len(err.value.result.t) == first + 1
    np.testing.assert_array_equal(err.value.result.x, free.x[: first + 1])


def _axis_distance(a0, a1, b0, b1):
    """The smallest distance between the segments a0-a1 and b0-b1, by L-BFGS-B over (s, t)
    in [0, 1]^2 from two corners and the middle (the squared distance is convex)."""

    def gap(st):
        d = a0 + st[0] * (a1 - a0) - b0 - st[1] * (b1 - b0)
        return d @ d

    starts = [(0, 0), (1, 1), (0.5, 0.5)]
    return math.sqrt(min(minimize(gap, s, bounds=[(0, 1), (0, 1)], tol=1e-14).fun for s in starts))


def test_clearance_between_legs(run_without_limit):
    """Params.leg_radius just above half the closest approach of two legs' axes over the run:
    the legs that come closer are reported, from the first such step, with the smallest
    distance (to 1e-6 mm), against the distances of scipy's bounded minimization at every
    200th pose and at the first step reported."""
    params, trajectory, free = run_without_limit
    tops = free.x[:, None, :3] + np.einsum(
        "nij,kj->nki",
        Rotation.from_euler("ZYX", free.x[:, [5, 4, 3]]).as_matrix(),
        params.platform_joints,
    )
    B = params.base_joints
    sampled = range(0, len(free.t), 200)
    nearest = {
        (n, i): min(_axis_distance(B[i], tops[n, i], B[j], tops[n, j]) for j in range(6) if j != i)
        for n in sampled
        for i in range(6)
    }
    radius = 0.5 * min(nearest.values()) + 1e-4  # m: some legs come closer than 2 r
    machine = Machine(Model(params=dataclasses.replace(params, leg_radius=radius)), "static")
    result = machine.track(trajectory, DT, n_steps=STEPS)
    np.testing.assert_array_equal(result.x, free.x)
    events = result.events["clearance"]
    assert events
    for leg, event in events.items():
        n = int(round(event["first_t_s"] / DT))
        here = min(
            _axis_distance(B[leg - 1], tops[n, leg - 1], B[j], tops[n, j])
            for j in range(6)
            if j != leg - 1
        )
        assert here < 2 * radius  # it was closer there
        assert event["min_mm"] <= 1e3 * min(nearest[(m, leg - 1)] for m in sampled) + 1e-6
        assert 0 < event["steps"] <= 1
    [line] = [s for s in runs.events_summary("run", result.events) if "leg_radius" in s]
    assert all(f"leg {leg} from" in line for leg in events)
