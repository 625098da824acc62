"""Kinematics (derivation §3-4): J_A = dl/dX, Jdot = dJ/dt, J_B = J_A with the exact map, and how
the paper's map E_paper separates variants A and B."""

import numpy as np
import pytest

from stewart_sim.model.legs import LEG_MODELS
from support import FORMS, central_difference, directional_derivative, random_states, rel_err

# Finite-difference steps.  l(X) is smooth with derivatives of order 1 (m/m, m/rad): a central
# difference of step 1e-6 has truncation error ~1e-12 and rounding error ~eps*l/h ~ 3e-11.
FD_STEP = 1e-6
# J against the finite difference of l: 1e-7 relative to max |J| (~1).
JACOBIAN_RTOL = 1e-7
# Jdot against (J(x + h xd) - J(x - h xd)) / 2h with h = 1e-6 s: error ~eps |J| / h ~ 1e-10,
# compared with |Jdot| ~ 0.1-1 (|xd| up to 0.5 rad/s): 1e-7 relative to max |Jdot|.
JACOBIAN_DOT_RTOL = 1e-7
# Quantities that must agree "to rounding": 1e-10 relative to the larger one's max.
ROUNDING_RTOL = 1e-10


@pytest.fixture(scope="module")
def states(params):
    return random_states(seed=20240501, home=params.home_pose, n=100)


def test_jacobian_A_is_derivative_of_leg_lengths(models, states):
    m = models[("A", "exact", "massless")]
    worst = 0.0
    for x, _ in states:
        J = m.jacobian(x)
        J_fd = central_difference(m.leg_lengths, x, FD_STEP)
        worst = max(worst, rel_err(J, J_fd))
    assert worst < JACOBIAN_RTOL, (
        f"max |J_A - dl/dX (FD)| / max|J| = {worst:.3g} (tolerance {JACOBIAN_RTOL})"
    )


def test_jacobian_A_same_with_paper_map(models, states):
    """Variant A's J is dl/dX whichever angular-velocity map is chosen (the map enters only
    energy)."""
    for x, _ in states[:20]:
        assert (
            rel_err(
                models[("A", "paper", "lumped")].jacobian(x),
                models[("A", "exact", "lumped")].jacobian(x),
            )
            < ROUNDING_RTOL
        )


def test_leg_lengths_by_hand(params, models, states):
    """l_i = |P + R GT_i - B_i| with R = Rz Ry Rx computed here in numpy (1e-12 m)."""
    m = models[("A", "exact", "massless")]

    def rot(a, b, c):
        ca, sa, cb, sb, cc, sc = np.cos(a), np.sin(a), np.cos(b), np.sin(b), np.cos(c), np.sin(c)
        rx = np.array([[1, 0, 0], [0, ca, -sa], [0, sa, ca]])
        ry = np.array([[cb, 0, sb], [0, 1, 0], [-sb, 0, cb]])
        rz = np.array([[cc, -sc, 0], [sc, cc, 0], [0, 0, 1]])
        return rz @ ry @ rx

    for x, _ in states[:20]:
        T = x[:3] + params.platform_joints @ rot(*x[3:]).T
        l = np.linalg.norm(T - params.base_joints, axis=1)
        np.testing.assert_allclose(m.leg_lengths(x), l, rtol=0, atol=1e-12)


@pytest.mark.parametrize("form", FORMS, ids=lambda f: "-".join(f))
def test_jacobian_dot_is_time_derivative_of_jacobian(models, states, form):
    m = models[(*form, "massless")]
    worst = 0.0
    for x, xd in states[:30]:
        Jd = m.jacobian_dot(x, xd)
        Jd_fd = directional_derivative(m.jacobian, x, xd, FD_STEP)
        worst = max(worst, rel_err(Jd, Jd_fd))
    assert worst < JACOBIAN_DOT_RTOL, (
        f"max |Jdot - FD| / max|Jdot| = {worst:.3g} (tolerance {JACOBIAN_DOT_RTOL})"
    )


@pytest.mark.parametrize("legs", LEG_MODELS)
def test_exact_map_makes_B_equal_A(models, states, legs):
    """derivation §4: with the exact E, J_B == J_A, and then M, V_m, G of B equal those of A (1e-10
    rel)."""
    a, b = models[("A", "exact", legs)], models[("B", "exact", legs)]
    for x, xd in states[:20]:
        assert rel_err(b.jacobian(x), a.jacobian(x)) < ROUNDING_RTOL
        assert rel_err(b.jacobian_dot(x, xd), a.jacobian_dot(x, xd)) < ROUNDING_RTOL
        assert rel_err(b.mass_matrix(x), a.mass_matrix(x)) < ROUNDING_RTOL
        assert rel_err(b.coriolis_matrix(x, xd), a.coriolis_matrix(x, xd)) < ROUNDING_RTOL
        assert rel_err(b.coriolis_vector(x, xd), a.coriolis_vector(x, xd)) < ROUNDING_RTOL
        assert rel_err(b.gravity(x), a.gravity(x)) < ROUNDING_RTOL


# A pose away from home with alpha and gamma nonzero, where E_paper != E (derivation §4, §12).
OFF_HOME_DELTA = np.array([0.005, -0.008, 0.01, np.radians(8.0), np.radians(-5.0), np.radians(9.0)])
# "Clearly different": at such a pose the maps differ by O(sin 8 deg) ~ 0.1, so J_B - J_A is
# of order 1e-3..1e-2 (lever arm ~0.1 m); require a difference above 1e-4 relative.
CLEAR_DIFFERENCE = 1e-4


@pytest.mark.parametrize("legs", LEG_MODELS)
def test_paper_map_separates_A_and_B_away_from_home(params, models, legs):
    x = params.home_pose + OFF_HOME_DELTA
    a, b = models[("A", "paper", legs)], models[("B", "paper", legs)]
    assert rel_err(b.jacobian(x), a.jacobian(x)) > CLEAR_DIFFERENCE
    if legs == "massless":
        # The platform energy is the same in both (derivation §5): with massless legs M and G agree.
        assert rel_err(b.mass_matrix(x), a.mass_matrix(x)) < ROUNDING_RTOL
        assert rel_err(b.gravity(x), a.gravity(x)) < ROUNDING_RTOL
    else:
        # The legs' V_i and dz_Ti/dX are formed with each variant's map: M and G differ.
        assert rel_err(b.mass_matrix(x), a.mass_matrix(x)) > CLEAR_DIFFERENCE
        # G is dominated by its vertical force (~19 N), identical in both; the difference is in
        # the moments (angular rows, ~0.01-0.04 N m), so compare those among themselves.
        assert rel_err(b.gravity(x)[3:], a.gravity(x)[3:]) > CLEAR_DIFFERENCE


def test_paper_J_B_is_not_derivative_of_leg_lengths(params, models):
    """J_B with E_paper is not dl/dX away from home (that is the point of derivation §4's
    Reading)."""
    m = models[("B", "paper", "massless")]
    x = params.home_pose + OFF_HOME_DELTA
    assert rel_err(m.jacobian(x), central_difference(m.leg_lengths, x, FD_STEP)) > CLEAR_DIFFERENCE


@pytest.mark.parametrize("legs", LEG_MODELS)
def test_paper_map_A_and_B_agree_at_home(params, models, legs):
    """At home E_paper = E (alpha = gamma = 0): J, M, G of A and B paper agree to rounding;
    V_m(home, 0) = 0 for both, so their forward dynamics agree at home at rest (1e-10 rel)."""
    x0, zero = params.home_pose, np.zeros(6)
    a, b = models[("A", "paper", legs)], models[("B", "paper", legs)]
    assert rel_err(b.jacobian(x0), a.jacobian(x0)) < ROUNDING_RTOL
    assert rel_err(b.mass_matrix(x0), a.mass_matrix(x0)) < ROUNDING_RTOL
    assert rel_err(b.gravity(x0), a.gravity(x0)) < ROUNDING_RTOL
    for m in (a, b):
        assert np.max(np.abs(m.coriolis_matrix(x0, zero))) == 0.0
        assert np.max(np.abs(m.coriolis_vector(x0, zero))) == 0.0
    forces = np.array([3.0, 4.0, 2.5, 3.5, 5.0, 3.0])  # N, arbitrary
    assert (
        rel_err(b.forward_dynamics(x0, zero, forces), a.forward_dynamics(x0, zero, forces))
        < ROUNDING_RTOL
    )


def test_paper_map_A_and_B_differ_at_home_in_motion(params, models):
    """derivation §5: at home the two maps' derivatives differ, so Jdot (and V_m with leg mass)
    differ
    for a nonzero velocity: a difference above 1e-4 relative."""
    x0 = params.home_pose
    xd = np.array([0.02, -0.03, 0.01, 0.4, -0.3, 0.5])
    a, b = models[("A", "paper", "lumped")], models[("B", "paper", "lumped")]
    assert rel_err(b.jacobian_dot(x0, xd), a.jacobian_dot(x0, xd)) > CLEAR_DIFFERENCE
    assert rel_err(b.coriolis_vector(x0, xd), a.coriolis_vector(x0, xd)) > CLEAR_DIFFERENCE
