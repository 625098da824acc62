"""An independent Newton-Euler model of the platform on massless legs (derivation §1, 3), written
here
in numpy, against Model.forward_dynamics with the exact angular-velocity map.

Body: m a = sum F_i u_i - m g z;  I_B dw/dt + w x (I_B w) = sum (R GT_i) x (F_i u_i),
I_B = R diag(I) R^T, w = E(X) thetadot.  The Lagrangian model's Euler-angle accelerations are
converted with dw/dt = E thetadd + Edot thetad.  Only the exact map describes a rigid body, and
with it variants A and B are the same model, so both are checked.  Tolerance: 1e-9 relative to
the largest acceleration (linear and angular compared separately).
"""

import numpy as np
import pytest

from support import random_states

NE_RTOL = 1e-9


def rotation(alpha, beta, gamma):
    ca, sa, cb, sb, cg, sg = (
        np.cos(alpha),
        np.sin(alpha),
        np.cos(beta),
        np.sin(beta),
        np.cos(gamma),
        np.sin(gamma),
    )
    rx = np.array([[1.0, 0.0, 0.0], [0.0, ca, -sa], [0.0, sa, ca]])
    ry = np.array([[cb, 0.0, sb], [0.0, 1.0, 0.0], [-sb, 0.0, cb]])
    rz = np.array([[cg, -sg, 0.0], [sg, cg, 0.0], [0.0, 0.0, 1.0]])
    return rz @ ry @ rx


def euler_rate_map(beta, gamma):
    """E with w = E thetadot (in {B}) for R = Rz Ry Rx."""
    cb, sb, cg, sg = np.cos(beta), np.sin(beta), np.cos(gamma), np.sin(gamma)
    return np.array([[cb * cg, -sg, 0.0], [cb * sg, cg, 0.0], [-sb, 0.0, 1.0]])


def euler_rate_map_dot(beta, gamma, beta_dot, gamma_dot):
    """dE/dt = dE/dbeta betadot + dE/dgamma gammadot, differentiated by hand."""
    cb, sb, cg, sg = np.cos(beta), np.sin(beta), np.cos(gamma), np.sin(gamma)
    dE_dbeta = np.array([[-sb * cg, 0.0, 0.0], [-sb * sg, 0.0, 0.0], [-cb, 0.0, 0.0]])
    dE_dgamma = np.array([[-cb * sg, -cg, 0.0], [cb * cg, -sg, 0.0], [0.0, 0.0, 0.0]])
    return dE_dbeta * beta_dot + dE_dgamma * gamma_dot


def newton_euler(params, x, xd, forces):
    """(a, dw/dt) of the platform's centre of mass and body under the leg forces and gravity."""
    m, inertia, g = params.platform_mass, np.asarray(params.platform_inertia), params.g
    R = rotation(*x[3:])
    arms = params.platform_joints @ R.T  # R GT_i, rows
    legs = x[:3] + arms - params.base_joints  # L_i = T_i - B_i
    u = legs / np.linalg.norm(legs, axis=1)[:, None]
    leg_forces = forces[:, None] * u  # F_i u_i
    a = leg_forces.sum(axis=0) / m - np.array([0.0, 0.0, g])
    I_B = R @ np.diag(inertia) @ R.T
    w = euler_rate_map(x[4], x[5]) @ xd[3:]
    torque = np.cross(arms, leg_forces).sum(axis=0)
    dw = np.linalg.solve(I_B, torque - np.cross(w, I_B @ w))
    return a, dw


def lagrange_to_body(x, xd, xdd):
    """(a, dw/dt) from the Euler-angle accelerations of the Lagrangian model."""
    E = euler_rate_map(x[4], x[5])
    Edot = euler_rate_map_dot(x[4], x[5], xd[4], xd[5])
    return xdd[:3], E @ xdd[3:] + Edot @ xd[3:]


def test_euler_rate_map_dot_by_finite_difference():
    """The hand-written Edot equals (E(x + h xd) - E(x - h xd))/2h (h = 1e-6; 1e-8 absolute)."""
    rng = np.random.default_rng(3)
    for _ in range(10):
        beta, gamma, bd, gd = rng.uniform(-0.5, 0.5, 4)
        h = 1e-6
        fd = (
            euler_rate_map(beta + h * bd, gamma + h * gd)
            - euler_rate_map(beta - h * bd, gamma - h * gd)
        ) / (2 * h)
        np.testing.assert_allclose(euler_rate_map_dot(beta, gamma, bd, gd), fd, rtol=0, atol=1e-8)


def test_euler_rate_map_is_angular_velocity():
    """S(w) = Rdot R^T with Rdot by finite differences (checks E itself; 1e-8 absolute)."""
    rng = np.random.default_rng(4)
    for _ in range(10):
        ang, rate = rng.uniform(-0.3, 0.3, 3), rng.uniform(-0.5, 0.5, 3)
        h = 1e-6
        Rdot = (rotation(*(ang + h * rate)) - rotation(*(ang - h * rate))) / (2 * h)
        W = Rdot @ rotation(*ang).T
        w = euler_rate_map(ang[1], ang[2]) @ rate
        np.testing.assert_allclose([W[2, 1], W[0, 2], W[1, 0]], w, rtol=0, atol=1e-8)
        np.testing.assert_allclose(W + W.T, 0.0, atol=1e-8)


@pytest.mark.parametrize("jacobian", ["A", "B"])
def test_forward_dynamics_matches_newton_euler(params, models, jacobian):
    m = models[(jacobian, "exact", "massless")]
    rng = np.random.default_rng(99)
    for x, xd in random_states(seed=2025, home=params.home_pose, n=50):
        forces = rng.uniform(-5.0, 12.0, 6)  # N, around the ~3.5 N holding forces
        a_ne, dw_ne = newton_euler(params, x, xd, forces)
        a_l, dw_l = lagrange_to_body(x, xd, m.forward_dynamics(x, xd, forces))
        np.testing.assert_allclose(a_l, a_ne, rtol=0, atol=NE_RTOL * np.max(np.abs(a_ne)))
        np.testing.assert_allclose(dw_l, dw_ne, rtol=0, atol=NE_RTOL * np.max(np.abs(dw_ne)))


@pytest.mark.parametrize("jacobian", ["A", "B"])
def test_inverse_dynamics_matches_newton_euler(params, models, jacobian):
    """Given a motion (x, xd, xdd), the leg forces that Newton-Euler needs are those of
    inverse_dynamics: solve the 6x6 linear Newton-Euler system for F here (1e-9 relative)."""
    m = models[(jacobian, "exact", "massless")]
    rng = np.random.default_rng(5)
    for x, xd in random_states(seed=31, home=params.home_pose, n=20):
        xdd = np.concatenate([rng.uniform(-1.0, 1.0, 3), rng.uniform(-10.0, 10.0, 3)])
        a, dw = lagrange_to_body(x, xd, xdd)
        # Newton-Euler is affine in F: build its matrix column by column.
        a0, dw0 = newton_euler(params, x, xd, np.zeros(6))
        cols = [
            np.concatenate(newton_euler(params, x, xd, e)) - np.concatenate([a0, dw0])
            for e in np.eye(6)
        ]
        F = np.linalg.solve(np.column_stack(cols), np.concatenate([a - a0, dw - dw0]))
        np.testing.assert_allclose(
            m.inverse_dynamics(x, xd, xdd), F, rtol=0, atol=NE_RTOL * np.max(np.abs(F))
        )


@pytest.mark.parametrize("jacobian", ["A", "B"])
def test_paper_map_is_not_rigid_body_dynamics(params, models, jacobian):
    """With E_paper the rotational energy is not that of a rigid body (derivation §5, §12): the
    angular accelerations disagree with Newton-Euler by more than 1e-3 relative at a random
    state."""
    m = models[(jacobian, "paper", "massless")]
    rng = np.random.default_rng(99)
    worst = 0.0
    for x, xd in random_states(seed=2025, home=params.home_pose, n=5):
        forces = rng.uniform(-5.0, 12.0, 6)
        _, dw_ne = newton_euler(params, x, xd, forces)
        _, dw_l = lagrange_to_body(x, xd, m.forward_dynamics(x, xd, forces))
        worst = max(worst, np.max(np.abs(dw_l - dw_ne)) / np.max(np.abs(dw_ne)))
    assert worst > 1e-3
