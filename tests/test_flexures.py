"""The passive joints as flexures (derivation §18): their elastic energy against a computation
written apart from the derivation (angles by arccos, the twist from the quaternion of the leg's
relative rotation), their forces against its gradient, their stiffness at home against closed
forms, conservation of energy in the model and the energy balance of the compliant machine,
the machine's linearization, the modes, the MJCF's hinges and the checks of the fields."""

import dataclasses
import warnings

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from test_compliant_legs import (
    test_energy_balance as compliant_energy_balance,
)
from test_compliant_legs import (
    test_linearization_matches_central_differences as compliant_linearization_check,
)

from stewart_sim import ArgumentError, Machine, Model
from stewart_sim.io.mjcf import export_mjcf
from stewart_sim.model.geometry import rotation
from stewart_sim.presets import paper
from support import central_difference, random_states

P = paper.params()
K_BEND, K_TWIST = 33.0, 236.0
"""N m/rad: a published flexure's bending and torsion stiffness (the compliance issue's)."""
FLEX = dataclasses.replace(P, joint_bending_stiffness=K_BEND, joint_torsion_stiffness=K_TWIST)


def independent_energy(params, x):
    """Sum over the legs of k_b (1 - cos theta_B) + k_b (1 - cos theta_T) + k_t/2 (1 - cos tau):
    theta_B the leg's angle from its home direction n0, theta_T its angle from R n0 (the
    platform flexure's axis), tau the twist about n0 of the rotation that remains of R after
    the least rotation from n0 to the leg (its quaternion's: tau = 2 atan2(v . n0, w))."""
    R = rotation(x)
    legs = x[:3] + params.platform_joints @ R.T - params.base_joints
    n = legs / np.linalg.norm(legs, axis=1, keepdims=True)
    home = params.home_pose[:3] + params.platform_joints - params.base_joints
    n0 = home / np.linalg.norm(home, axis=1, keepdims=True)
    kb, kt = params.joint_bending_stiffness, params.joint_torsion_stiffness
    total = 0.0
    for i in range(6):
        theta_b = np.arccos(np.clip(n0[i] @ n[i], -1, 1))
        theta_t = np.arccos(np.clip(n[i] @ (R @ n0[i]), -1, 1))
        axis = np.cross(n0[i], n[i])
        swing = Rotation.from_rotvec(axis / np.linalg.norm(axis) * theta_b)
        *v, w = (swing.inv() * Rotation.from_matrix(R)).as_quat()
        tau = 2 * np.arctan2(np.array(v) @ n0[i], w)
        total += kb * (2 - np.cos(theta_b) - np.cos(theta_t)) + kt / 2 * (1 - np.cos(tau))
    return total


@pytest.fixture(scope="module")
def models():
    return {
        key: (Model(*key, params=FLEX), Model(*key, params=P))
        for key in (("A", "exact"), ("B", "paper"))
    }


def test_energy_matches_an_independent_computation(models):
    """Model.energy's potential with flexures, less the ideal joints', is the independent
    energy to 1e-12 J (it is 1e-3 to 1 J at these poses), and zero at home (to 1e-13 J of the
    7 J of gravity)."""
    flex, ideal = models[("A", "exact")]
    np.testing.assert_allclose(
        flex.energy(P.home_pose, np.zeros(6))[1],
        ideal.energy(P.home_pose, np.zeros(6))[1],
        rtol=0,
        atol=1e-13,
    )
    seen = []
    for x, _ in random_states(31, P.home_pose, 20):
        ours = flex.energy(x, np.zeros(6))[1] - ideal.energy(x, np.zeros(6))[1]
        seen.append(ours)
        assert abs(ours - independent_energy(FLEX, x)) < 1e-12
    assert min(seen) > 1e-4  # J: every pose bends or twists the flexures


@pytest.mark.parametrize("key", [("A", "exact"), ("B", "paper")])
def test_forces_are_the_gradient_of_the_energy(models, key):
    """The flexures' part of G (with flexures less without) is dV/dX of the independent
    energy, by central differences, to 1e-7 of its largest entry, in both forms (their
    elastic forces are exact whatever the variant's gravity rule)."""
    flex, ideal = models[key]
    for x, _ in random_states(37, P.home_pose, 5):
        ours = flex.gravity(x) - ideal.gravity(x)
        numeric = central_difference(lambda s: np.array([independent_energy(FLEX, s)]), x, 1e-6)[0]
        assert np.abs(ours - numeric).max() < 1e-7 * np.abs(numeric).max()


def test_stiffness_at_home_against_closed_forms(models):
    """At home Model.flexure_stiffness is symmetric (1e-12 relative), equals central differences
    of the flexures' forces (1e-7), and its heave and yaw entries are the small-angle sums
    K_zz = 2 k_b sum (1 - n_z^2)/l^2 and K_gg = sum k_b (|a|^2 + |a - (1 - n n^T)(e_z x n)|^2)
    + k_t/2 n_z^2, a = (1 - n n^T)(e_z x GT)/l, the rates of the legs' directions (1e-10)."""
    flex, ideal = models[("A", "exact")]
    x = P.home_pose
    K = flex.flexure_stiffness(x)
    assert np.abs(K - K.T).max() < 1e-12 * np.abs(K).max()
    numeric = central_difference(lambda s: flex.gravity(s) - ideal.gravity(s), x, 1e-6)
    assert np.abs(K - numeric).max() < 1e-7 * np.abs(K).max()
    legs = x[:3] + P.platform_joints - P.base_joints
    lengths = np.linalg.norm(legs, axis=1)
    n = legs / lengths[:, None]
    ez = np.array([0.0, 0.0, 1.0])
    zz, gg = 0.0, 0.0
    for i in range(6):
        across = np.eye(3) - np.outer(n[i], n[i])
        zz += 2 * K_BEND * (1 - n[i, 2] ** 2) / lengths[i] ** 2
        a = across @ np.cross(ez, P.platform_joints[i]) / lengths[i]
        b = a - across @ np.cross(ez, n[i])
        gg += K_BEND * (a @ a + b @ b) + K_TWIST / 2 * n[i, 2] ** 2
    assert abs(K[2, 2] - zz) < 1e-10 * zz
    assert abs(K[5, 5] - gg) < 1e-10 * gg
    assert np.all(ideal.flexure_stiffness(x) == 0)


def test_energy_is_conserved_under_constant_forces(models):
    """Model.rk4 under the forces that hold home, from a push: K + V - F . l (V with the
    flexures' energy) is conserved to 1e-8 of the largest kinetic energy over 3000 steps of
    1e-4 s, and the flexures' energy reaches 1 % of it (they take part)."""
    flex, ideal = models[("A", "exact")]
    x0 = P.home_pose
    F = flex.inverse_dynamics(x0, np.zeros(6), np.zeros(6))
    xs, xds = flex.rk4(x0, np.array([0.02, -0.01, 0.01, 0.3, -0.2, 0.5]), F, 1e-4, 3000)
    parts = np.array([flex.energy(x, xd) for x, xd in zip(xs, xds, strict=True)])
    elastic = np.array(
        [flex.energy(x, xd)[1] - ideal.energy(x, xd)[1] for x, xd in zip(xs, xds, strict=True)]
    )
    W = parts.sum(1) - np.array([F @ flex.leg_lengths(x) for x in xs])
    assert np.abs(W - W[0]).max() < 1e-8 * parts[:, 0].max()
    assert elastic.max() > 1e-2 * parts[:, 0].max()


COMPLIANT_FLEX = dataclasses.replace(FLEX, leg_stiffness=5e6, leg_damping=300.0)


@pytest.fixture(scope="module")
def compliant():
    return Model("A", "exact", params=COMPLIANT_FLEX)


@pytest.mark.parametrize("electrical", ["static", "dynamic"])
def test_compliant_machine_energy_balance(compliant, electrical):
    """The compliant legs' energy balance (test_compliant_legs) holds with the flexures, their
    energy in the platform's potential: 1e-7 of the energy exchanged."""
    compliant_energy_balance(compliant, electrical)


@pytest.mark.parametrize("loaded", [False, True], ids=["unloaded", "wrench"])
def test_machine_linearization_with_flexures(compliant, loaded):
    """The compliant machine's A with flexures against central differences of its derivative
    (test_compliant_legs' check, 1e-7 of each row), and their stiffness in it: at home (where
    they carry no load, so the hold is the ideal joints') A's acceleration-by-pose block is the
    ideal joints' less M^-1 K_flex (1e-6 of the largest)."""
    compliant_linearization_check(compliant, "static", loaded)
    from stewart_sim.analysis.linearization import linearize_machine

    ideal = Model(
        "A",
        "exact",
        params=dataclasses.replace(
            COMPLIANT_FLEX, joint_bending_stiffness=0.0, joint_torsion_stiffness=0.0
        ),
    )
    x = P.home_pose
    with_flexures = linearize_machine(Machine(compliant, electrical="static"), x=x).A
    without = linearize_machine(Machine(ideal, electrical="static"), x=x).A
    shift = with_flexures[6:12, :6] - without[6:12, :6]
    expected = -np.linalg.solve(compliant.mass_matrix(x), compliant.flexure_stiffness(x))
    assert np.abs(shift - expected).max() < 1e-6 * np.abs(expected).max()


def test_modes_of_a_weightless_platform_on_flexures():
    """Weightless (g = 0), at home: Model.modes' frequencies are the generalized eigenvalues of
    (J^T k J + K_flex, M), K_flex by central differences of the flexures' forces (1e-6), and
    each is above the ideal joints' one."""
    p = dataclasses.replace(COMPLIANT_FLEX, g=0.0)
    model, ideal = (
        Model(params=p),
        Model(
            params=dataclasses.replace(p, joint_bending_stiffness=0.0, joint_torsion_stiffness=0.0)
        ),
    )
    x = p.home_pose
    J, M = model.jacobian(x), model.mass_matrix(x)
    K_flex = central_difference(lambda s: model.gravity(s), x, 1e-6)
    import scipy.linalg

    expected = np.sqrt(
        scipy.linalg.eigh(
            J.T @ (p.leg_stiffness * J) + 0.5 * (K_flex + K_flex.T), M, eigvals_only=True
        )
    ) / (2 * np.pi)
    frequencies = model.modes(x).frequencies
    np.testing.assert_allclose(frequencies, expected, rtol=1e-6)
    assert np.all(frequencies > ideal.modes(x).frequencies)


def test_mjcf_writes_the_base_hinges_stiffness_and_says_what_it_leaves_out():
    """The base hinges carry stiffness k_bend; a UserWarning names the platform flexures and
    the torsion; ideal joints write no stiffness and warn nothing."""
    with pytest.warns(UserWarning, match="joint_torsion_stiffness"):
        xml = export_mjcf(Model(params=FLEX))
    import xml.etree.ElementTree as ET

    hinges = [j for j in ET.fromstring(xml).iter("joint") if j.get("type") == "hinge"]
    assert len(hinges) == 12 and all(float(j.get("stiffness")) == K_BEND for j in hinges)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        plain = export_mjcf(Model(params=P))
    assert all(
        j.get("stiffness") is None
        for j in ET.fromstring(plain).iter("joint")
        if j.get("type") == "hinge"
    )


@pytest.mark.parametrize("field", ["joint_bending_stiffness", "joint_torsion_stiffness"])
@pytest.mark.parametrize("value", [-1.0, np.inf, np.nan])
def test_bad_flexure_stiffness_is_named(field, value):
    with pytest.raises(ArgumentError, match=f"Params.{field}"):
        dataclasses.replace(P, **{field: value})


def test_ideal_joints_compile_no_flexure_code():
    """The paper's Params carry no flexures (CompiledModel.flexures is None), so its runs keep
    their code and numbers."""
    assert not P.has_flexures and Model(params=P).compiled_with().flexures is None
    assert FLEX.has_flexures and Model(params=FLEX).compiled_with().flexures is not None


@pytest.mark.parametrize("x", [[0.0] * 5, [0.0, 0.0, np.nan, 0.0, 0.0, 0.0]], ids=["short", "nan"])
def test_flexure_stiffness_names_a_bad_pose(x):
    with pytest.raises(ArgumentError, match="x"):
        Model(params=FLEX).flexure_stiffness(x)
