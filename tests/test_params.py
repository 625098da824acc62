"""Validation: Params (ArgumentErrors naming the field, frozen), Model options and inputs,
gimbal lock, and no sympy at run time."""

import dataclasses
import subprocess
import sys

import numpy as np
import pytest

from stewart_sim import ArgumentError, Model, Params
from stewart_sim.model.params import LARGEST_MAGNITUDE, SMALLEST_POSITIVE
from stewart_sim.presets import paper


@pytest.fixture(scope="module")
def model(params):
    return Model("A", "exact", "lumped", params=params)


def _replace_raises(p, field, value):
    with pytest.raises(ArgumentError) as info:
        dataclasses.replace(p, **{field: value})
    assert field in str(info.value), f"message does not name {field}: {info.value}"
    assert info.value.argument == f"Params.{field}"
    return str(info.value)


@pytest.mark.parametrize(
    "field", ["platform_mass", "lower_leg_mass", "upper_leg_mass", "motor_inertia"]
)
def test_negative_mass_rejected(params, field):
    _replace_raises(params, field, -0.1)


@pytest.mark.parametrize(
    "field", ["platform_mass", "lower_leg_length", "home_height", "screw_lead"]
)
def test_non_positive_positive_fields_rejected(params, field):
    _replace_raises(params, field, 0.0)
    _replace_raises(params, field, -1.0)


@pytest.mark.parametrize("bad", [(0.0025, 0.0025, 0.0), (0.0025, -0.0025, 0.005)])
def test_non_positive_inertia_rejected(params, bad):
    _replace_raises(params, "platform_inertia", np.array(bad))


@pytest.mark.parametrize("field", ["base_joints", "platform_joints"])
def test_coincident_joints_rejected(params, field):
    joints = np.array(getattr(params, field))
    joints[3] = joints[1]
    msg = _replace_raises(params, field, joints)
    assert "2" in msg and "4" in msg  # names the joints (1-based)


@pytest.mark.parametrize(
    "field,value",
    [
        ("platform_mass", np.nan),
        ("g", np.inf),
        ("upper_leg_length", -np.inf),
        ("platform_inertia", np.array([0.0025, np.nan, 0.005])),
    ],
)
def test_non_finite_rejected(params, field, value):
    _replace_raises(params, field, value)


def test_non_finite_joint_rejected(params):
    joints = np.array(params.base_joints)
    joints[0, 2] = np.nan
    _replace_raises(params, "base_joints", joints)


@pytest.mark.parametrize(
    "field,value",
    [
        ("base_joints", np.zeros((5, 3))),
        ("platform_joints", np.zeros((6, 2))),
        ("platform_inertia", np.ones(4)),
        ("platform_mass", np.ones(2)),
    ],
)
def test_wrong_shape_rejected(params, field, value):
    _replace_raises(params, field, value)


def test_non_numeric_rejected(params):
    _replace_raises(params, "platform_mass", "heavy")


@pytest.mark.parametrize("inertia", [(0.001, 0.001, 0.005), (0.0025, 0.008, 0.005)])
def test_inertia_of_no_rigid_body_rejected(params, inertia):
    """A principal inertia above the sum of the other two is no rigid body's."""
    assert "rigid body" in _replace_raises(params, "platform_inertia", np.array(inertia))


def test_flat_plate_inertia_accepted(params):
    """The limit itself (I_z = I_x + I_y, a flat plate: the paper's platform) is a rigid body's."""
    plate = dataclasses.replace(params, platform_inertia=np.array([0.001, 0.004, 0.005]))
    assert plate.platform_inertia[2] == 0.005


@pytest.mark.parametrize(
    "field,value",
    [
        ("platform_mass", 10 * LARGEST_MAGNITUDE),
        ("motor_damping", -10 * LARGEST_MAGNITUDE),
        ("end_stop_stiffness", 2 * LARGEST_MAGNITUDE),
        ("platform_inertia", np.array([1, 1, 1]) * 2 * LARGEST_MAGNITUDE),
    ],
)
def test_magnitudes_beyond_the_largest_rejected(params, field, value):
    _replace_raises(params, field, value)


@pytest.mark.parametrize("field", ["platform_mass", "screw_lead", "motor_resistance"])
def test_positive_fields_below_the_smallest_rejected(params, field):
    _replace_raises(params, field, SMALLEST_POSITIVE / 2)
    small = 2 * SMALLEST_POSITIVE
    assert getattr(dataclasses.replace(params, **{field: small}), field) == small


@pytest.mark.parametrize("field", ["lower_leg_length", "upper_leg_length"])
def test_leg_part_longer_than_the_shortest_leg_rejected(params, field):
    """Each part of a leg fits in the leg at its shortest, home length - leg_travel."""
    shortest = params.home_leg_lengths().min() - params.leg_travel
    assert "shortest leg" in _replace_raises(params, field, shortest * 1.001)
    fits = shortest * 0.999
    assert getattr(dataclasses.replace(params, **{field: fits}), field) == fits


def test_required_fields_are_those_without_default(params):
    required = Params.required_fields()
    assert "platform_mass" in required and "end_stop_stiffness" not in required
    with pytest.raises(TypeError):
        Params(**{f: getattr(params, f) for f in required[1:]})
    # the paper's Params keeps every default
    assert Params(**{f: getattr(params, f) for f in required}) == params


def test_replace_works(params):
    q = dataclasses.replace(params, platform_mass=1.5)
    assert q.platform_mass == 1.5
    assert params.platform_mass == pytest.approx(1.1324)  # the original is untouched
    np.testing.assert_array_equal(q.base_joints, params.base_joints)
    # The replaced parameters act: the platform's translational mass grows by 1.5 - 1.1324 kg.
    x0 = params.home_pose
    dM = Model("A", "exact", "massless", params=q).mass_matrix(x0) - Model(
        "A", "exact", "massless", params=params
    ).mass_matrix(x0)
    np.testing.assert_allclose(np.diag(dM)[:3], 1.5 - 1.1324, rtol=1e-12)


def test_params_frozen(params):
    with pytest.raises(dataclasses.FrozenInstanceError):
        params.platform_mass = 2.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        params.base_joints = np.zeros((6, 3))


def test_params_arrays_read_only(params):
    """Frozen all the way down: the stored arrays cannot be written in place either."""
    with pytest.raises(ValueError):
        params.base_joints[0, 0] = 1.0
    with pytest.raises(ValueError):
        params.platform_inertia[0] = 1.0


@pytest.mark.parametrize(
    "option,value,allowed",
    [
        ("jacobian", "C", ["A", "B"]),
        ("angular_velocity", "approx", ["exact", "paper"]),
        ("legs", "three_mass", ["massless", "lumped", "two_mass"]),
    ],
)
def test_unknown_model_option(params, option, value, allowed):
    with pytest.raises(ArgumentError) as info:
        Model(**{option: value}, params=params)
    assert info.value.argument == option
    msg = str(info.value)
    assert value in msg
    for a in allowed:
        assert a in msg, f"{a!r} not listed in {msg!r}"


def test_params_must_be_params():
    with pytest.raises(ArgumentError) as info:
        Model(params={"platform_mass": 1.0})
    assert info.value.argument == "params"
    with pytest.raises(TypeError, match="params"):  # no default machine: params is required
        Model()


def _methods(model, x, xd):
    """Every public method of Model taking (x[, xd[, third]]) as lambdas of (x, xd)."""
    f = np.zeros(6)
    return {
        "leg_lengths": lambda x, xd: model.leg_lengths(x),
        "jacobian": lambda x, xd: model.jacobian(x),
        "jacobian_dot": lambda x, xd: model.jacobian_dot(x, xd),
        "mass_matrix": lambda x, xd: model.mass_matrix(x),
        "coriolis_matrix": lambda x, xd: model.coriolis_matrix(x, xd),
        "coriolis_vector": lambda x, xd: model.coriolis_vector(x, xd),
        "gravity": lambda x, xd: model.gravity(x),
        "forward_dynamics": lambda x, xd: model.forward_dynamics(x, xd, f),
        "inverse_dynamics": lambda x, xd: model.inverse_dynamics(x, xd, f),
        "energy": lambda x, xd: model.energy(x, xd),
        "rk4": lambda x, xd: model.rk4(x, xd, f, 1e-3, 2),
    }


METHODS = [
    "leg_lengths",
    "jacobian",
    "jacobian_dot",
    "mass_matrix",
    "coriolis_matrix",
    "coriolis_vector",
    "gravity",
    "forward_dynamics",
    "inverse_dynamics",
    "energy",
    "rk4",
]
VELOCITY_METHODS = [
    "jacobian_dot",
    "coriolis_matrix",
    "coriolis_vector",
    "forward_dynamics",
    "inverse_dynamics",
    "energy",
    "rk4",
]


@pytest.mark.parametrize("name", METHODS)
@pytest.mark.parametrize(
    "bad",
    [np.zeros(5), np.zeros(7), np.zeros((6, 1)), np.zeros((2, 6))],
    ids=["5", "7", "6x1", "2x6"],
)
def test_wrong_pose_shape(params, model, name, bad):
    if name == "leg_lengths" and bad.shape == (2, 6):
        # leg_lengths also takes many poses, one per row
        assert model.leg_lengths(bad + params.home_pose).shape == (2, 6)
        return
    with pytest.raises(ArgumentError):
        _methods(model, None, None)[name](bad, np.zeros(6))


@pytest.mark.parametrize("name", VELOCITY_METHODS)
def test_wrong_velocity_shape(params, model, name):
    with pytest.raises(ArgumentError):
        _methods(model, None, None)[name](params.home_pose, np.zeros(5))


@pytest.mark.parametrize("third", ["forward_dynamics", "inverse_dynamics", "rk4"])
def test_wrong_third_argument_shape(params, model, third):
    x0, z = params.home_pose, np.zeros(6)
    call = {
        "forward_dynamics": lambda: model.forward_dynamics(x0, z, np.zeros(3)),
        "inverse_dynamics": lambda: model.inverse_dynamics(x0, z, np.zeros(3)),
        "rk4": lambda: model.rk4(x0, z, np.zeros(3), 1e-3, 2),
    }[third]
    with pytest.raises(ArgumentError):
        call()


@pytest.mark.parametrize("name", METHODS)
def test_non_finite_pose_rejected(params, model, name):
    x = params.home_pose.copy()
    x[0] = np.nan
    with pytest.raises(ArgumentError):
        _methods(model, None, None)[name](x, np.zeros(6))


@pytest.mark.parametrize("dt,n", [(0.0, 2), (-1e-3, 2), (np.nan, 2), (1e-3, -1)])
def test_rk4_bad_step(params, model, dt, n):
    with pytest.raises(ArgumentError):
        model.rk4(params.home_pose, np.zeros(6), np.zeros(6), dt, n)


@pytest.mark.parametrize("name", METHODS)
@pytest.mark.parametrize("beta", [np.pi / 2, -np.pi / 2])
def test_gimbal_lock_rejected(params, model, name, beta):
    x = params.home_pose.copy()
    x[4] = beta
    with pytest.raises(ArgumentError) as info:
        _methods(model, None, None)[name](x, np.zeros(6))
    assert "gimbal" in str(info.value)


def test_paper_map_singular_alpha_rejected(params):
    """E_paper is singular at cos(alpha) = 0 (derivation §5): refused for the paper map only."""
    x = params.home_pose.copy()
    x[3] = np.pi / 2
    with pytest.raises(ArgumentError, match="paper's angular-velocity map is singular"):
        Model("B", "paper", "massless", params=params).mass_matrix(x)
    Model("B", "exact", "massless", params=params).mass_matrix(x)  # the exact map: regular there


def test_import_and_model_do_not_load_sympy():
    """Neither ``import stewart_sim`` nor building and evaluating a Model (hash check included)
    loads sympy: one fresh interpreter (the shared numba cache) checks after each."""
    code = (
        "import sys, stewart_sim; print('sympy' in sys.modules); "
        "from stewart_sim import Model; from stewart_sim.presets import paper; "
        "m = Model(params=paper.params()); m.leg_lengths(m.params.home_pose); "
        "print('sympy' in sys.modules)"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=300
    )
    assert out.stdout.split()[-2:] == ["False", "False"], out.stdout + out.stderr


def test_params_equality_and_hash():
    p, q = paper.params(), paper.params()
    assert p == q
    assert p != dataclasses.replace(q, platform_mass=1.5)
    assert hash(p) == hash(q)


def test_boolean_is_not_a_number():
    with pytest.raises(ArgumentError, match="platform_mass"):
        dataclasses.replace(paper.params(), platform_mass=True)
