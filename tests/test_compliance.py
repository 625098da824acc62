"""The platform on compliant legs (model.compliance, Model.stiffness, Model.modes): the
stiffness against finite differences of the legs' spring forces, the modes against the
generalized eigenproblem, the scaling with the legs' stiffness, an exactly decoupled heave mode,
the gravity stiffness, and the checks of the inputs."""

import dataclasses
import math

import numpy as np
import pytest

from stewart_sim import ArgumentError, Model
from stewart_sim.presets import paper
from support import central_difference

K_LEG = 50e6  # N/m: 50 N/um, a stiff positioning stage's legs
POSE = np.array(paper.HOME_POSE) + np.r_[0.008, -0.005, 0.01, 0.06, -0.04, 0.1]


@pytest.fixture(scope="module")
def model():
    return Model("A", "exact", "two_mass", params=paper.params())


@pytest.fixture(scope="module")
def weightless():
    return Model("A", "exact", "two_mass", params=dataclasses.replace(paper.params(), g=0.0))


def test_stiffness_is_minus_the_derivative_of_the_spring_forces(model):
    """Q(X) = J(X)^T F(X) with springs F = F0 - k (l(X) - l(x)) about x carrying F0: K(x, F0)
    equals -dQ/dX by central differences (h = 1e-6, to 1e-6 relative), legs of six different
    stiffnesses, soft enough (2 N/mm) that the geometric term is more than 1 % of K."""
    k = 2e3 * np.linspace(0.5, 1.5, 6)
    F0 = np.array([120.0, -80.0, 45.0, 200.0, -150.0, 60.0])
    l0 = model.leg_lengths(POSE)

    def Q(X):
        return model.jacobian(X).T @ (F0 - k * (model.leg_lengths(X) - l0))

    K = model.stiffness(POSE, k, F0)
    numeric = -central_difference(Q, POSE, 1e-6)
    np.testing.assert_allclose(K, numeric, rtol=1e-6, atol=1e-6 * np.abs(numeric).max())
    geometric = K - model.stiffness(POSE, k)
    assert np.abs(geometric).max() > 1e-2 * np.abs(K).max()  # the check sees the force term


def test_unloaded_stiffness_is_jt_k_j_symmetric(model):
    J = model.jacobian(POSE)
    K = model.stiffness(POSE, K_LEG)
    np.testing.assert_allclose(K, K_LEG * J.T @ J, rtol=1e-14, atol=1e-14 * np.abs(K).max())
    np.testing.assert_array_equal(K, model.stiffness(POSE, np.full(6, K_LEG)))
    assert np.abs(K - K.T).max() <= 1e-14 * np.abs(K).max()


def test_modes_solve_the_eigenproblem_and_scale_with_the_square_root_of_k(weightless):
    """Weightless (g = 0: no load, no geometric stiffness), K v = (2 pi f)^2 M v to 1e-10,
    the shapes M-orthonormal, the frequencies ascending and positive; legs 4x stiffer double
    every frequency (1e-12)."""
    modes = weightless.modes(POSE, K_LEG)
    w2 = (2 * math.pi * modes.frequencies) ** 2
    K, M, V = modes.stiffness, modes.mass_matrix, modes.shapes
    residual = K @ V - M @ V * w2
    assert np.abs(residual).max() <= 1e-10 * np.abs(K @ V).max()
    np.testing.assert_allclose(V.T @ M @ V, np.eye(6), atol=1e-10)
    assert np.all(np.diff(modes.frequencies) >= 0) and modes.frequencies[0] > 0
    np.testing.assert_array_equal(modes.forces, 0.0)
    stiffer = weightless.modes(POSE, 4 * K_LEG)
    np.testing.assert_allclose(stiffer.frequencies, 2 * modes.frequencies, rtol=1e-12)


def test_heave_mode_of_the_symmetric_platform_at_home(weightless):
    """At home the paper's platform is symmetric about z: heave is decoupled in M and in K
    (checked, to 1e-12), so one mode is pure z at f = sqrt(K_zz / M_zz) / (2 pi), to 1e-10."""
    home = np.array(paper.HOME_POSE)
    modes = weightless.modes(home, K_LEG)
    K, M = modes.stiffness, modes.mass_matrix
    others = [0, 1, 3, 4, 5]
    assert np.abs(K[2, others]).max() <= 1e-12 * K[2, 2]
    assert np.abs(M[2, others]).max() <= 1e-12 * M[2, 2]
    heave = math.sqrt(K[2, 2] / M[2, 2]) / (2 * math.pi)
    n = int(np.argmin(np.abs(modes.frequencies - heave)))
    assert modes.frequencies[n] == pytest.approx(heave, rel=1e-10)
    shape = modes.shapes[:, n] / np.abs(modes.shapes[:, n]).max()
    assert abs(abs(shape[2]) - 1.0) <= 1e-9 and np.abs(shape[others]).max() <= 1e-9


def test_modes_stiffness_adds_the_gravity_stiffness(model):
    """Held against gravity, K_total = K(x, F*) + dG/dX: the elastic and geometric stiffness
    of the holding forces F* (J^T F* = G) and the gravity's, here by central differences of G
    (h = 1e-6, to 1e-6 of the gravity term's size)."""
    modes = model.modes(POSE, K_LEG)
    np.testing.assert_allclose(
        model.jacobian(POSE).T @ modes.forces, model.gravity(POSE), rtol=1e-10, atol=1e-12
    )
    gravity_term = modes.stiffness - model.stiffness(POSE, K_LEG, modes.forces)
    dG = central_difference(model.gravity, POSE, 1e-6)
    dG = 0.5 * (dG + dG.T)
    assert np.abs(dG).max() > 0
    np.testing.assert_allclose(gravity_term, dG, atol=1e-6 * np.abs(dG).max() + 1e-9)


def test_soft_legs_under_load_are_refused_not_imaginary(model):
    """Legs so soft that the load's geometric and gravity stiffness wins: an error naming x,
    never NaN or imaginary frequencies."""
    with pytest.raises(ArgumentError) as e:
        model.modes(POSE, 1e-3)
    assert e.value.argument == "x" and "not stable" in str(e.value)


@pytest.mark.parametrize(
    "value", [0.0, -1.0, math.inf, math.nan, [1e6] * 5, "stiff", [[1e6] * 6], True]
)
def test_bad_leg_stiffness_is_named(model, value):
    for call in (model.stiffness, model.modes):
        with pytest.raises(ArgumentError) as e:
            call(POSE, value)
        assert e.value.argument == "leg_stiffness"


@pytest.mark.parametrize("forces", [np.zeros(5), [np.nan] * 6, "none"])
def test_bad_forces_are_named(model, forces):
    with pytest.raises(ArgumentError) as e:
        model.stiffness(POSE, K_LEG, forces)
    assert e.value.argument == "forces"
