"""The platform's centre of mass off P (Params.platform_com, derivation §19): forward and
inverse dynamics against a Newton-Euler model of the platform written here with its centre of
mass at P + R C (massless legs, the exact map, both Jacobian variants), Mdot - 2 V_m skew and
V_m Xd the Coriolis vector with the paper's map too, energy conserved, the static hold, the
MJCF's inertial, and the field's checks."""

import dataclasses
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from stewart_sim import ArgumentError, Model
from stewart_sim.io.mjcf import export_mjcf
from stewart_sim.model.geometry import angular_velocity_map, rotation
from stewart_sim.presets import paper
from support import random_states

P = paper.params()
C = np.array([0.01, -0.02, 0.05])
"""m: a payload's centre of mass above and beside the plate's centre (the platform's joints lie
within 0.1 m of it)."""
OFF = dataclasses.replace(P, platform_com=C)
NE_RTOL = 1e-9


def newton_euler(params, x, xd, forces):
    """(Pdd, dw/dt) of the platform under the leg forces and gravity, its centre of mass at
    r = R C from P: m a_C = sum F_i u_i - m g z, I_B dw/dt + w x I_B w = sum (R GT_i - r) x
    F_i u_i, Pdd = a_C - dw/dt x r - w x (w x r)."""
    m, g = params.platform_mass, params.g
    R = rotation(x)
    arms = params.platform_joints @ R.T
    legs = x[:3] + arms - params.base_joints
    u = legs / np.linalg.norm(legs, axis=1)[:, None]
    f = forces[:, None] * u
    offset = R @ params.platform_com
    a_c = f.sum(axis=0) / m - np.array([0.0, 0.0, g])
    I_B = R @ np.diag(params.platform_inertia) @ R.T
    w = angular_velocity_map(x)[0] @ xd[3:]
    torque = np.cross(arms - offset, f).sum(axis=0)
    dw = np.linalg.solve(I_B, torque - np.cross(w, I_B @ w))
    return a_c - np.cross(dw, offset) - np.cross(w, np.cross(w, offset)), dw


def body_accelerations(x, xd, xdd):
    """(Pdd, dw/dt) from the Euler-angle accelerations: dw/dt = E thetadd + Edot thetad."""
    E, dE_db, dE_dg = angular_velocity_map(x)
    Edot = dE_db * xd[4] + dE_dg * xd[5]
    return xdd[:3], E @ xdd[3:] + Edot @ xd[3:]


@pytest.fixture(scope="module")
def models():
    return {
        (j, w): Model(j, w, "massless", params=OFF)
        for j, w in (("A", "exact"), ("B", "exact"), ("A", "paper"))
    }


@pytest.mark.parametrize("jacobian", ["A", "B"])
def test_forward_dynamics_matches_newton_euler(models, jacobian):
    """Forward dynamics with the centre of mass off P against Newton-Euler (1e-9 of the largest
    acceleration), and different from the model with it at P (the offset matters)."""
    m = models[(jacobian, "exact")]
    at_p = Model(jacobian, "exact", "massless", params=P)
    rng = np.random.default_rng(41)
    for x, xd in random_states(seed=43, home=P.home_pose, n=20):
        forces = rng.uniform(-5.0, 12.0, 6)
        a_ne, dw_ne = newton_euler(OFF, x, xd, forces)
        a, dw = body_accelerations(x, xd, m.forward_dynamics(x, xd, forces))
        np.testing.assert_allclose(a, a_ne, rtol=0, atol=NE_RTOL * np.abs(a_ne).max())
        np.testing.assert_allclose(dw, dw_ne, rtol=0, atol=NE_RTOL * np.abs(dw_ne).max())
        other = at_p.forward_dynamics(x, xd, forces)
        assert np.abs(other - m.forward_dynamics(x, xd, forces)).max() > 1e-3


def test_inverse_dynamics_matches_newton_euler(models):
    """inverse_dynamics gives the forces for which Newton-Euler has the asked motion (1e-9)."""
    m = models[("A", "exact")]
    rng = np.random.default_rng(47)
    for x, xd in random_states(seed=53, home=P.home_pose, n=10):
        xdd = np.r_[rng.uniform(-1, 1, 3), rng.uniform(-10, 10, 3)]
        F = m.inverse_dynamics(x, xd, xdd)
        a_ne, dw_ne = newton_euler(OFF, x, xd, F)
        a, dw = body_accelerations(x, xd, xdd)
        np.testing.assert_allclose(a_ne, a, rtol=0, atol=NE_RTOL * np.abs(a).max())
        np.testing.assert_allclose(dw_ne, dw, rtol=0, atol=NE_RTOL * np.abs(dw).max())


@pytest.mark.parametrize("key", [("A", "exact"), ("A", "paper")], ids=str)
def test_christoffel_form_with_the_offset(models, key):
    """Mdot - 2 V_m is skew (central differences of M along xd, 1e-6 of |M| |xd|) and
    V_m Xd is the Coriolis vector (1e-12), with either map."""
    m = models[key]
    for x, xd in random_states(seed=59, home=P.home_pose, n=5):
        h = 1e-6
        Mdot = (m.mass_matrix(x + h * xd) - m.mass_matrix(x - h * xd)) / (2 * h)
        S = Mdot - 2 * m.coriolis_matrix(x, xd)
        assert np.abs(S + S.T).max() < 1e-6 * np.abs(m.mass_matrix(x)).max() * np.abs(xd).max()
        c = m.coriolis_vector(x, xd)
        assert np.abs(m.coriolis_matrix(x, xd) @ xd - c).max() < 1e-12 * np.abs(c).max()


def test_energy_is_conserved_without_forces(models):
    """With F = 0 the platform falls and tumbles: K + P (P with m g (R C)_z) is conserved to
    1e-8 of the kinetic energy reached over 1000 steps of 1e-4 s."""
    m = models[("A", "exact")]
    xs, xds = m.rk4(P.home_pose, np.array([0.0, 0.0, 0.0, 0.5, -0.3, 0.8]), np.zeros(6), 1e-4, 1000)
    energy = np.array([m.energy(x, xd) for x, xd in zip(xs, xds, strict=True)])
    total = energy.sum(1)
    assert np.abs(total - total[0]).max() < 1e-8 * energy[:, 0].max()


def test_static_hold_carries_the_offset_weight(models):
    """At home the holding forces balance the weight at C: their resultant is m g up and their
    moment about P is C x (m g z), from the legs' lines of action (1e-12 relative)."""
    m = models[("A", "exact")]
    x = P.home_pose
    F = m.inverse_dynamics(x, np.zeros(6), np.zeros(6))
    legs = x[:3] + P.platform_joints - P.base_joints
    u = legs / np.linalg.norm(legs, axis=1)[:, None]
    f = F[:, None] * u
    weight = P.platform_mass * P.g
    np.testing.assert_allclose(f.sum(0), [0, 0, weight], rtol=0, atol=1e-12 * weight)
    moment = np.cross(P.platform_joints, f).sum(0)
    np.testing.assert_allclose(moment, np.cross(C, [0, 0, weight]), rtol=0, atol=1e-12 * weight)


def test_mjcf_places_the_inertial_at_the_centre_of_mass():
    """The platform body's inertial sits at C; with it at P at "0 0 0" (as before)."""

    def platform_inertial(model):
        body = next(
            b for b in ET.fromstring(export_mjcf(model)).iter("body") if b.get("name") == "platform"
        )
        return body.find("inertial")

    np.testing.assert_allclose(
        [float(v) for v in platform_inertial(Model(params=OFF)).get("pos").split()], C
    )
    assert platform_inertial(Model(params=P)).get("pos") == "0 0 0"


@pytest.mark.parametrize("value", [[0.0, 0.0], [0.0, np.nan, 0.0], [0.0, 0.0, 1e13]])
def test_bad_offset_is_named(value):
    with pytest.raises(ArgumentError, match="Params.platform_com"):
        dataclasses.replace(P, platform_com=value)


def test_the_paper_platform_compiles_no_offset_code():
    assert not P.has_com_offset and Model(params=P).compiled_with().com is None
    assert Model(params=OFF).compiled_with().com is not None


def test_mujoco_agrees_with_the_offset():
    """MuJoCo's accelerations of the exported machine (two-mass legs, the inertial at C) agree
    with forward dynamics to 2e-3 relative, as they do with the centre of mass at P
    (test_export's tolerance for these legs), while the offset moves them by far more."""
    mujoco = pytest.importorskip("mujoco")
    from stewart_sim.io import mjcf

    model = Model("A", "exact", "two_mass", params=OFF)
    at_p = Model("A", "exact", "two_mass", params=P)
    mj_model = mujoco.MjModel.from_xml_string(mjcf.export_mjcf(model, actuators=False))
    data = mujoco.MjData(mj_model)
    rng = np.random.default_rng(61)
    for x, xd in random_states(seed=67, home=P.home_pose, n=3):
        forces = at_p.inverse_dynamics(x, np.zeros(6), np.zeros(6)) + rng.normal(size=6)
        mujoco.mj_resetData(mj_model, data)
        mjcf.set_state(mj_model, data, model, x, xd)
        data.ctrl[:] = forces
        mujoco.mj_forward(mj_model, data)
        ours = model.forward_dynamics(x, xd, forces)
        theirs = mjcf.euler_accelerations(x, xd, data.qacc[:6])
        moved = at_p.forward_dynamics(x, xd, forces) - ours
        for part in (slice(0, 3), slice(3, 6)):
            error = np.linalg.norm(theirs[part] - ours[part]) / np.linalg.norm(ours[part])
            assert error < 2e-3
            assert np.linalg.norm(moved[part]) > 20 * error * np.linalg.norm(ours[part])


def test_the_offset_is_optional_in_a_layout_of_ones_own(tmp_path):
    """platform_com has a default: a run file's own layout need not give it (it was taken for
    a required field: its default is a factory), and a given one is read."""
    from stewart_sim import Params
    from stewart_sim.io.params_toml import params_toml, read_params_toml

    assert "platform_com" not in Params.required_fields()
    path = tmp_path / "p.toml"
    path.write_text(params_toml(OFF))
    np.testing.assert_array_equal(read_params_toml(path).platform_com, C)
