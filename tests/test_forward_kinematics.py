"""Forward kinematics (Model.forward_kinematics) against inverse kinematics, and the circular
layout constructor (Params.circular) against the paper's geometry and by hand."""

import dataclasses

import numpy as np
import pytest

from stewart_sim import ArgumentError, Model, Params
from stewart_sim.model.sampling import random_state_arrays
from support import ALL_MODELS, model_id


@pytest.mark.parametrize("key", ALL_MODELS[::3], ids=model_id)
def test_round_trip_through_inverse_kinematics(models, key):
    model = models[key]
    poses, _ = random_state_arrays(4, model.params.home_pose, 300)
    lengths = model.leg_lengths(poses)
    solved = model.forward_kinematics(lengths)  # each row from the previous one's pose
    assert np.abs(solved - poses).max() < 1e-10
    assert np.abs(model.leg_lengths(solved) - lengths).max() < 1e-13
    one = model.forward_kinematics(lengths[7])  # one pose, from home
    assert one.shape == (6,) and np.abs(one - poses[7]).max() < 1e-10


def test_round_trip_along_a_trajectory_and_far_from_home(models):
    model = models["A", "exact", "lumped"]
    t = np.linspace(0, 2, 401)
    poses = model.params.home_pose + np.column_stack(
        [
            0.02 * np.sin(3 * t),
            0.02 * np.cos(2 * t),
            0.01 * np.sin(t),
            0.2 * np.sin(t),
            -0.15 * t,
            0.3 * np.cos(t),
        ]
    )
    solved = model.forward_kinematics(model.leg_lengths(poses), x0=poses[0])
    assert np.abs(solved - poses).max() < 1e-10


def test_unreachable_lengths_are_refused_by_row(models):
    model = models["A", "exact", "lumped"]
    lengths = np.tile(model.leg_lengths(model.params.home_pose), (3, 1))
    lengths[1, 0] = 1.0  # one leg 1 m long with the others at home: no pose has these
    with pytest.raises(ArgumentError, match="row 1") as info:
        model.forward_kinematics(lengths)
    assert info.value.argument == "leg_lengths"
    for bad, what in (
        (np.zeros(6), "positive"),
        (np.full(5, 0.3), "shape"),
        (np.full(6, np.nan), "finite"),
        (np.zeros((0, 6)), "shape"),
    ):
        with pytest.raises(ArgumentError, match=what) as info:
            model.forward_kinematics(bad)
        assert info.value.argument == "leg_lengths"


def test_circular_layout_reproduces_the_paper_and_its_pairing(params):
    p = Params.circular(
        0.29326616983 / 2,
        0.18867975191 / 2,
        16.41456206,
        25.68141134,
        params.home_height,
        params.platform_mass,
        params.platform_inertia,
        like=params,
    )
    assert np.abs(p.base_joints - params.base_joints).max() < 1e-15
    assert np.abs(p.platform_joints - params.platform_joints).max() < 1e-15
    assert p == params  # every other field from like
    mine = Params.circular(
        0.5, 0.3, 20.0, 30.0, 0.6, 20.0, [0.4, 0.4, 0.8], like=params, leg_travel=0.05
    )
    angles = np.degrees(np.arctan2(mine.base_joints[:, 1], mine.base_joints[:, 0])) % 360
    np.testing.assert_allclose(angles, [350, 10, 110, 130, 230, 250], atol=1e-12)
    angles = np.degrees(np.arctan2(mine.platform_joints[:, 1], mine.platform_joints[:, 0])) % 360
    np.testing.assert_allclose(angles, [315, 45, 75, 165, 195, 285], atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(mine.base_joints, axis=1), 0.5, rtol=1e-15)
    assert mine.leg_travel == 0.05 and mine.motor_resistance == params.motor_resistance
    # every leg has the same length at home, by the three-fold symmetry of the layout
    home = Model(params=mine).leg_lengths(mine.home_pose)
    np.testing.assert_allclose(home, home[0], rtol=1e-14)


@pytest.mark.parametrize(
    "bad, match",
    [
        (dict(base_radius=0.0), "base_radius"),
        (dict(platform_radius=np.nan), "platform_radius"),
        (dict(base_separation_deg=120.0), "under 120"),
        (dict(platform_separation_deg="30"), "platform_separation_deg"),
        (dict(home_height=-1.0), "home_height"),
        (dict(platform_inertia=[1, 1]), "platform_inertia"),
    ],
)
def test_circular_layout_refuses_bad_values_by_name(params, bad, match):
    args = dict(
        base_radius=0.5,
        platform_radius=0.3,
        base_separation_deg=20.0,
        platform_separation_deg=30.0,
        home_height=0.6,
        platform_mass=20.0,
        platform_inertia=[0.4, 0.4, 0.8],
        like=params,
    )
    with pytest.raises(ArgumentError, match=match) as info:
        Params.circular(**{**args, **bad})
    assert next(iter(bad)) in info.value.argument
    assert dataclasses.is_dataclass(Params.circular(**args))


CIRCULAR_GIVES = (
    "base_joints",
    "platform_joints",
    "home_height",
    "platform_mass",
    "platform_inertia",
)
"""The fields Params.circular sets from its own arguments."""


def test_circular_layout_without_like_needs_every_other_field(params):
    """Without ``like`` the fields that have no default must be given: ArgumentError naming the
    first missing one; with all of them given it builds the same Params as with ``like``."""
    layout = (0.5, 0.3, 20.0, 30.0, 0.6, 20.0, [0.4, 0.4, 0.8])
    with pytest.raises(ArgumentError, match="missing") as info:
        Params.circular(*layout)
    others = {f: getattr(params, f) for f in Params.required_fields() if f not in CIRCULAR_GIVES}
    assert info.value.argument == f"Params.{next(iter(others))}"
    assert Params.circular(*layout, **others) == Params.circular(*layout, like=params)
