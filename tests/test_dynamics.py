"""Lagrange's equations (derivation §6) for every form (A/B x exact/paper) and leg model:
M symmetric positive definite, Mdot - 2 V_m skew-symmetric, V_m Xd from the energy,
G = dP/dX where it must be, and inverse dynamics undoing forward dynamics."""

import numpy as np
import pytest

from support import ALL_MODELS, model_id, random_states, rel_err

# Quantities that must agree to rounding: 1e-10 relative.
ROUNDING_RTOL = 1e-10
# Mdot by (M(x + h xd) - M(x - h xd)) / 2h with h = 1e-6 s: rounding error ~eps |M| / h ~ 4e-10
# and truncation ~h^2; the skew test allows 1e-6 relative to |M| scale times |xd| scale
# (max|M| * max|xd|), far above both and far below |V_m| ~ 1e-3..1e-1.
MDOT_STEP = 1e-6
SKEW_RTOL = 1e-6
# The energy-based Coriolis vector uses nested central differences of K (see below):
# 1e-5 relative to max |c| (observed ~4e-8).
ENERGY_CORIOLIS_RTOL = 1e-5
# Gradient of P (~7 J) with step 1e-6: rounding ~eps P / h ~ 1e-9 N against |G| ~ 20 N;
# allow 1e-7 relative to max |G|.
GRADIENT_STEP = 1e-6
GRADIENT_RTOL = 1e-7

N_STATES = 8


@pytest.fixture(scope="module")
def states(params):
    return random_states(seed=7, home=params.home_pose, n=N_STATES)


def kinetic(m, x, xd):
    return m.energy(x, xd)[0]


def potential(m, x):
    return m.energy(x, np.zeros(6))[1]


def energy_coriolis(m, x, xd, e=1e-2, h=1e-5, hx=1e-6):
    """c_k = d/dt(dK/dxd_k) - dK/dx_k at xdd = 0, from K alone, by nested central differences.

    dK/dxd_k: central difference in xd of step e; K is quadratic in xd, so this is exact up to
    rounding (~eps K / e).  d/dt along the motion at xdd = 0 is the derivative of that momentum
    along x + t xd at fixed xd: central difference of step h (truncation ~h^2 |xd|^3, rounding
    ~eps K / (e h) ~ 1e-11).  dK/dx_k: central difference of step hx.
    """
    eye = np.eye(6)

    def momentum(xx):
        return np.array(
            [
                (kinetic(m, xx, xd + e * eye[k]) - kinetic(m, xx, xd - e * eye[k])) / (2 * e)
                for k in range(6)
            ]
        )

    dpdt = (momentum(x + h * xd) - momentum(x - h * xd)) / (2 * h)
    dKdx = np.array(
        [
            (kinetic(m, x + hx * eye[k], xd) - kinetic(m, x - hx * eye[k], xd)) / (2 * hx)
            for k in range(6)
        ]
    )
    return dpdt - dKdx


@pytest.mark.parametrize("key", ALL_MODELS, ids=model_id)
def test_mass_matrix_symmetric_positive_definite(models, states, key):
    """M = M^T to 1e-12 relative; smallest eigenvalue > 0 (and > 1e-6 of the largest)."""
    m = models[key]
    for x, _ in states:
        M = m.mass_matrix(x)
        assert np.max(np.abs(M - M.T)) <= 1e-12 * np.max(np.abs(M))
        w = np.linalg.eigvalsh(0.5 * (M + M.T))
        assert w[0] > 1e-6 * w[-1] > 0, f"eigenvalues of M: {w}"


@pytest.mark.parametrize("key", ALL_MODELS, ids=model_id)
def test_kinetic_energy_is_half_xd_M_xd(models, states, key):
    """energy()'s K equals 1/2 xd^T M xd (1e-12 relative) and is positive for xd != 0."""
    m = models[key]
    for x, xd in states:
        K, _ = m.energy(x, xd)
        assert K > 0
        assert K == pytest.approx(0.5 * xd @ m.mass_matrix(x) @ xd, rel=1e-12)


@pytest.mark.parametrize("key", ALL_MODELS, ids=model_id)
def test_mdot_minus_2_coriolis_is_skew(models, states, key):
    m = models[key]
    for x, xd in states:
        Mdot = (m.mass_matrix(x + MDOT_STEP * xd) - m.mass_matrix(x - MDOT_STEP * xd)) / (
            2 * MDOT_STEP
        )
        V = m.coriolis_matrix(x, xd)
        S = Mdot - 2 * V
        tol = SKEW_RTOL * np.max(np.abs(m.mass_matrix(x))) * np.max(np.abs(xd))
        assert np.max(np.abs(S + S.T)) < tol, (
            f"|S + S^T| = {np.max(np.abs(S + S.T)):.3g}, tolerance {tol:.3g}"
        )
        # Not trivially so: V_m itself is far from zero and not skew.
        assert np.max(np.abs(V)) > 1e3 * tol


@pytest.mark.parametrize("key", ALL_MODELS, ids=model_id)
def test_coriolis_matrix_times_xd_is_coriolis_vector(models, states, key):
    m = models[key]
    for x, xd in states:
        c = m.coriolis_vector(x, xd)
        assert rel_err(m.coriolis_matrix(x, xd) @ xd, c) < ROUNDING_RTOL


@pytest.mark.parametrize("key", ALL_MODELS, ids=model_id)
def test_coriolis_vector_from_energy(models, states, key):
    m = models[key]
    for x, xd in states[:4]:
        c = m.coriolis_vector(x, xd)
        c_fd = energy_coriolis(m, x, xd)
        err = rel_err(c, c_fd)
        assert err < ENERGY_CORIOLIS_RTOL, (
            f"|c - c_FD| / |c_FD| = {err:.3g} (tolerance {ENERGY_CORIOLIS_RTOL})"
        )


def test_coriolis_is_quadratic_in_velocity(models, states):
    """V_m Xd is homogeneous of degree 2 in Xd: c(x, s xd) = s^2 c(x, xd) (1e-12 relative)."""
    for key in [("A", "exact", "lumped"), ("B", "paper", "two_mass")]:
        m = models[key]
        for x, xd in states[:3]:
            np.testing.assert_allclose(
                m.coriolis_vector(x, -3.0 * xd),
                9.0 * m.coriolis_vector(x, xd),
                rtol=1e-12,
                atol=1e-12 * np.max(np.abs(m.coriolis_vector(x, xd))),
            )


GRADIENT_FORMS = [
    k for k in ALL_MODELS if k[:2] in (("A", "exact"), ("A", "paper"), ("B", "exact"))
]


@pytest.mark.parametrize("key", GRADIENT_FORMS, ids=model_id)
def test_gravity_is_gradient_of_potential(models, states, key):
    m = models[key]
    eye = np.eye(6)
    for x, _ in states:
        grad = np.array(
            [
                (
                    potential(m, x + GRADIENT_STEP * eye[k])
                    - potential(m, x - GRADIENT_STEP * eye[k])
                )
                / (2 * GRADIENT_STEP)
                for k in range(6)
            ]
        )
        err = rel_err(m.gravity(x), grad)
        assert err < GRADIENT_RTOL, f"|G - dP/dX| / |dP/dX| = {err:.3g} (tolerance {GRADIENT_RTOL})"


@pytest.mark.parametrize("legs", ["lumped", "two_mass"])
def test_gravity_B_paper_is_not_gradient(models, states, legs):
    """derivation §5: in variant B with E_paper the leg gravity terms are formed with the map,
    which is not
    the derivative of any position, so G is not dP/dX.  Assert the angular rows of G differ from
    the gradient by more than 1e-3 of their size at some random pose (A's G is within 1e-7)."""
    m = models[("B", "paper", legs)]
    eye = np.eye(6)
    worst = 0.0
    for x, _ in states:
        grad = np.array(
            [
                (
                    potential(m, x + GRADIENT_STEP * eye[k])
                    - potential(m, x - GRADIENT_STEP * eye[k])
                )
                / (2 * GRADIENT_STEP)
                for k in range(6)
            ]
        )
        worst = max(worst, rel_err(m.gravity(x)[3:], grad[3:]))
    assert worst > 1e-3


@pytest.mark.parametrize("key", ALL_MODELS, ids=model_id)
def test_inverse_dynamics_recovers_forces(models, states, key):
    """inverse_dynamics(x, xd, forward_dynamics(x, xd, F)) == F (1e-9 relative to max |F|)."""
    m = models[key]
    rng = np.random.default_rng(11)
    for x, xd in states:
        F = rng.uniform(-10.0, 10.0, 6) + 3.5  # N, around the forces that hold the platform up
        xdd = m.forward_dynamics(x, xd, F)
        assert rel_err(m.inverse_dynamics(x, xd, xdd), F) < 1e-9


@pytest.mark.parametrize("key", ALL_MODELS, ids=model_id)
def test_forward_dynamics_satisfies_equation_of_motion(models, states, key):
    """M xdd + V_m xd + G = J^T F with xdd from forward_dynamics (1e-10 relative to |J^T F| +
    |G|)."""
    m = models[key]
    rng = np.random.default_rng(12)
    for x, xd in states:
        F = rng.uniform(-10.0, 10.0, 6)
        xdd = m.forward_dynamics(x, xd, F)
        lhs = m.mass_matrix(x) @ xdd + m.coriolis_matrix(x, xd) @ xd + m.gravity(x)
        rhs = m.jacobian(x).T @ F
        scale = np.max(np.abs(rhs)) + np.max(np.abs(m.gravity(x)))
        assert np.max(np.abs(lhs - rhs)) < 1e-10 * scale
