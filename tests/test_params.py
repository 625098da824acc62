"""Validation: Params (named-field ValueErrors, frozen), Model options and inputs, gimbal lock,
no sympy at run time, and the stale-generated-code guard."""
import dataclasses
import subprocess
import sys

import numpy as np
import pytest

from stewart_sim import Model, Params


@pytest.fixture(scope="module")
def model(params):
    return Model("A", "exact", "lumped", params=params)


def _replace_raises(p, field, value):
    with pytest.raises(ValueError) as info:
        dataclasses.replace(p, **{field: value})
    assert field in str(info.value), f"message does not name {field}: {info.value}"
    return str(info.value)


@pytest.mark.parametrize("field", ["platform_mass", "lower_leg_mass", "upper_leg_mass", "motor_inertia"])
def test_negative_mass_rejected(params, field):
    _replace_raises(params, field, -0.1)


@pytest.mark.parametrize("field", ["platform_mass", "lower_leg_length", "home_height", "screw_lead"])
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
    assert "2" in msg and "4" in msg   # names the joints (1-based)


@pytest.mark.parametrize("field,value", [
    ("platform_mass", np.nan), ("g", np.inf), ("upper_leg_length", -np.inf),
    ("platform_inertia", np.array([0.0025, np.nan, 0.005])),
])
def test_non_finite_rejected(params, field, value):
    _replace_raises(params, field, value)


def test_non_finite_joint_rejected(params):
    joints = np.array(params.base_joints)
    joints[0, 2] = np.nan
    _replace_raises(params, "base_joints", joints)


@pytest.mark.parametrize("field,value", [
    ("base_joints", np.zeros((5, 3))), ("platform_joints", np.zeros((6, 2))),
    ("platform_inertia", np.ones(4)), ("platform_mass", np.ones(2)),
])
def test_wrong_shape_rejected(params, field, value):
    _replace_raises(params, field, value)


def test_non_numeric_rejected(params):
    _replace_raises(params, "platform_mass", "heavy")


def test_replace_works(params):
    q = dataclasses.replace(params, platform_mass=1.5)
    assert q.platform_mass == 1.5
    assert params.platform_mass == pytest.approx(1.1324)      # the original is untouched
    np.testing.assert_array_equal(q.base_joints, params.base_joints)
    # The replaced parameters act: the platform's translational mass grows by 1.5 - 1.1324 kg.
    x0 = params.home_pose
    dM = Model("A", "exact", "massless", params=q).mass_matrix(x0) - Model("A", "exact", "massless",
                                                                            params=params).mass_matrix(x0)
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


@pytest.mark.parametrize("option,value,allowed", [
    ("jacobian", "C", ["A", "B"]),
    ("angular_velocity", "approx", ["exact", "paper"]),
    ("legs", "three_mass", ["massless", "lumped", "two_mass"]),
])
def test_unknown_model_option(params, option, value, allowed):
    with pytest.raises(ValueError) as info:
        Model(**{option: value}, params=params)
    msg = str(info.value)
    assert value in msg
    for a in allowed:
        assert a in msg, f"{a!r} not listed in {msg!r}"


def test_params_must_be_params():
    with pytest.raises(ValueError):
        Model(params={"platform_mass": 1.0})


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


METHODS = ["leg_lengths", "jacobian", "jacobian_dot", "mass_matrix", "coriolis_matrix", "coriolis_vector",
           "gravity", "forward_dynamics", "inverse_dynamics", "energy", "rk4"]
VELOCITY_METHODS = ["jacobian_dot", "coriolis_matrix", "coriolis_vector", "forward_dynamics",
                    "inverse_dynamics", "energy", "rk4"]


@pytest.mark.parametrize("name", METHODS)
@pytest.mark.parametrize("bad", [np.zeros(5), np.zeros(7), np.zeros((6, 1)), np.zeros((2, 6))],
                         ids=["5", "7", "6x1", "2x6"])
def test_wrong_pose_shape(params, model, name, bad):
    if name == "leg_lengths" and bad.shape == (2, 6):
        # leg_lengths also takes many poses, one per row
        assert model.leg_lengths(bad + params.home_pose).shape == (2, 6)
        return
    with pytest.raises(ValueError):
        _methods(model, None, None)[name](bad, np.zeros(6))


@pytest.mark.parametrize("name", VELOCITY_METHODS)
def test_wrong_velocity_shape(params, model, name):
    with pytest.raises(ValueError):
        _methods(model, None, None)[name](params.home_pose, np.zeros(5))


@pytest.mark.parametrize("third", ["forward_dynamics", "inverse_dynamics", "rk4"])
def test_wrong_third_argument_shape(params, model, third):
    x0, z = params.home_pose, np.zeros(6)
    call = {"forward_dynamics": lambda: model.forward_dynamics(x0, z, np.zeros(3)),
            "inverse_dynamics": lambda: model.inverse_dynamics(x0, z, np.zeros(3)),
            "rk4": lambda: model.rk4(x0, z, np.zeros(3), 1e-3, 2)}[third]
    with pytest.raises(ValueError):
        call()


@pytest.mark.parametrize("name", METHODS)
def test_non_finite_pose_rejected(params, model, name):
    x = params.home_pose.copy()
    x[0] = np.nan
    with pytest.raises(ValueError):
        _methods(model, None, None)[name](x, np.zeros(6))


@pytest.mark.parametrize("dt,n", [(0.0, 2), (-1e-3, 2), (np.nan, 2), (1e-3, -1)])
def test_rk4_bad_step(params, model, dt, n):
    with pytest.raises(ValueError):
        model.rk4(params.home_pose, np.zeros(6), np.zeros(6), dt, n)


@pytest.mark.parametrize("name", METHODS)
@pytest.mark.parametrize("beta", [np.pi / 2, -np.pi / 2])
def test_gimbal_lock_rejected(params, model, name, beta):
    x = params.home_pose.copy()
    x[4] = beta
    with pytest.raises(ValueError) as info:
        _methods(model, None, None)[name](x, np.zeros(6))
    assert "gimbal" in str(info.value)


def test_paper_map_singular_alpha_rejected(params):
    """E_paper is singular at cos(alpha) = 0 (derivation §5): refused for the paper map only."""
    x = params.home_pose.copy()
    x[3] = np.pi / 2
    with pytest.raises(ValueError):
        Model("B", "paper", "massless", params=params).mass_matrix(x)


def test_import_does_not_load_sympy():
    code = "import sys, stewart_sim; print('sympy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120)
    assert out.stdout.strip() == "False", out.stdout + out.stderr


def test_model_does_not_load_sympy():
    """Building and evaluating a Model (hash check included) needs no sympy either."""
    code = ("import sys, numpy as np; from stewart_sim import Model; m = Model();"
            "m.leg_lengths(m.params.home_pose); print('sympy' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=300)
    assert out.stdout.strip().splitlines()[-1] == "False", out.stdout + out.stderr


def test_params_equality_and_hash():
    p, q = Params.paper(), Params.paper()
    assert p == q
    assert p != dataclasses.replace(q, platform_mass=1.5)
    assert hash(p) == hash(q)


def test_boolean_is_not_a_number():
    with pytest.raises(ValueError, match="platform_mass"):
        dataclasses.replace(Params.paper(), platform_mass=True)
