"""Forward kinematics (Model.forward_kinematics) against inverse kinematics, and the circular
layout constructor (Params.circular) against the paper's geometry and by hand."""
import dataclasses

import numpy as np
import pytest

from stewart_sim import Model, Params
from stewart_sim.sampling import random_state_arrays
from support import ALL_MODELS, model_id


@pytest.mark.parametrize("key", ALL_MODELS[::3], ids=model_id)
def test_round_trip_through_inverse_kinematics(key):
    model = Model(*key)
    poses, _ = random_state_arrays(4, model.params.home_pose, 300)
    lengths = model.leg_lengths(poses)
    solved = model.forward_kinematics(lengths)          # each row from the previous one's pose
    assert np.abs(solved - poses).max() < 1e-10
    assert np.abs(model.leg_lengths(solved) - lengths).max() < 1e-13
    one = model.forward_kinematics(lengths[7])          # one pose, from home
    assert one.shape == (6,) and np.abs(one - poses[7]).max() < 1e-10


def test_round_trip_along_a_trajectory_and_far_from_home():
    model = Model()
    t = np.linspace(0, 2, 401)
    poses = model.params.home_pose + np.column_stack(
        [0.02 * np.sin(3 * t), 0.02 * np.cos(2 * t), 0.01 * np.sin(t), 0.2 * np.sin(t), -0.15 * t, 0.3 * np.cos(t)])
    solved = model.forward_kinematics(model.leg_lengths(poses), x0=poses[0])
    assert np.abs(solved - poses).max() < 1e-10


def test_unreachable_lengths_are_refused_by_row():
    model = Model()
    lengths = np.tile(model.leg_lengths(model.params.home_pose), (3, 1))
    lengths[1, 0] = 1.0        # one leg 1 m long with the others at home: no pose has these
    with pytest.raises(ValueError, match="row 1"):
        model.forward_kinematics(lengths)
    for bad, what in ((np.zeros(6), "positive"), (np.full(5, 0.3), "shape"), (np.full(6, np.nan), "finite"),
                      (np.zeros((0, 6)), "shape")):
        with pytest.raises(ValueError, match=what):
            model.forward_kinematics(bad)


def test_circular_layout_reproduces_the_paper_and_its_pairing():
    paper = Params.paper()
    p = Params.circular(0.29326616983 / 2, 0.18867975191 / 2, 16.41456206, 25.68141134, paper.home_height,
                        paper.platform_mass, paper.platform_inertia)
    assert np.abs(p.base_joints - paper.base_joints).max() < 1e-15
    assert np.abs(p.platform_joints - paper.platform_joints).max() < 1e-15
    mine = Params.circular(0.5, 0.3, 20.0, 30.0, 0.6, 20.0, [0.4, 0.4, 0.8], leg_travel=0.05)
    angles = np.degrees(np.arctan2(mine.base_joints[:, 1], mine.base_joints[:, 0])) % 360
    np.testing.assert_allclose(angles, [350, 10, 110, 130, 230, 250], atol=1e-12)
    angles = np.degrees(np.arctan2(mine.platform_joints[:, 1], mine.platform_joints[:, 0])) % 360
    np.testing.assert_allclose(angles, [315, 45, 75, 165, 195, 285], atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(mine.base_joints, axis=1), 0.5, rtol=1e-15)
    assert mine.leg_travel == 0.05 and mine.motor_resistance == paper.motor_resistance
    # every leg has the same length at home, by the three-fold symmetry of the layout
    home = Model(params=mine).leg_lengths(mine.home_pose)
    np.testing.assert_allclose(home, home[0], rtol=1e-14)


@pytest.mark.parametrize("bad, match", [
    (dict(base_radius=0.0), "base_radius"), (dict(platform_radius=np.nan), "platform_radius"),
    (dict(base_separation_deg=120.0), "under 120"), (dict(platform_separation_deg="30"), "platform_separation_deg"),
    (dict(home_height=-1.0), "home_height"), (dict(platform_inertia=[1, 1]), "platform_inertia"),
])
def test_circular_layout_refuses_bad_values_by_name(bad, match):
    args = dict(base_radius=0.5, platform_radius=0.3, base_separation_deg=20.0, platform_separation_deg=30.0,
                home_height=0.6, platform_mass=20.0, platform_inertia=[0.4, 0.4, 0.8])
    with pytest.raises(ValueError, match=match):
        Params.circular(**{**args, **bad})
    assert dataclasses.is_dataclass(Params.circular(**args))
