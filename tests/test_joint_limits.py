"""A passive joint past ``Params.joint_angle_limit`` during a run is an event (it was silent:
a 25 deg limit let a run reach 29.9 deg): the legs, the first time, the fraction of the records
and the largest angle, against angles computed here from scipy's rotations; none without a
limit; said by the run's summary; the same when the records are read in blocks."""

import dataclasses
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from stewart_sim import Machine, Model
from stewart_sim.app import runs
from stewart_sim.machine import machine as machine_module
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


@pytest.mark.parametrize("rows", [machine_module.JOINT_ROWS, 7])
def test_joints_past_the_limit_are_reported(run_without_limit, monkeypatch, rows):
    """A limit 2 deg below the largest angle the run reaches: every leg whose recorded angle
    passes it is reported, with the first such record's time, the fraction of the records and
    the largest angle (1e-9 deg), the same whether the records are read at once or 7 at a time."""
    params, trajectory, free = run_without_limit
    limit = _angles(params, free.x).max() - math.radians(2.0)
    limited = dataclasses.replace(params, joint_angle_limit=limit)
    monkeypatch.setattr(machine_module, "JOINT_ROWS", rows)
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
        assert event["records"] == pytest.approx(column.mean(), abs=1e-12)
        assert event["max_deg"] == pytest.approx(math.degrees(angles[:, leg - 1].max()), abs=1e-9)
    [line] = [s for s in runs.events_summary("run", result.events) if "passive joint" in s]
    assert all(f"leg {leg} from" in line for leg in events)
