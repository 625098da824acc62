"""Kinetic and potential energies of the platform and of one leg (derivation §5)."""

import sympy as sp

from .kinematics import rotation, top_joint
from .symbols import GT, Q0, Q1, S0, S1, S2, I_x, I_y, I_z, Xd, g, m_up, pz

THETA_D = Xd[3:, :]
P_D = Xd[:3, :]


def platform_angular_velocity(angular_velocity_map):
    """w_T = R^T E Thetadot, the platform's angular velocity in {T} (derivation §5, §12)."""
    return rotation().T * angular_velocity_map * THETA_D


def platform_kinetic_energy(angular_velocity_map):
    """K_up = 1/2 m_up |Pdot|^2 + 1/2 w_T^T I_mf w_T [24]-[30]."""
    w = platform_angular_velocity(angular_velocity_map)
    inertia = sp.diag(I_x, I_y, I_z)
    return m_up * P_D.dot(P_D) / 2 + (w.T * inertia * w)[0, 0] / 2


def platform_potential_energy():
    """P_up = m_up g Pz [31]."""
    return m_up * g * pz


def leg_kinetic_energy_of_top_joint(b, t, v):
    """K_Li for point masses m_k at a_k + c_k l_i from B_i (derivation §5), as a function of the top
    joint's position t and velocity v:

    K = 1/2 sum_k m_k (c_k^2 ldot^2 + ((a_k + c_k l)/l)^2 |V_perp|^2)
      = 1/2 (S2 ldot^2 + (S0/l^2 + 2 S1/l + S2) (|v|^2 - ldot^2)),
    with l = |t - b|, ldot = u . v and the moments S0 = sum m a^2, S1 = sum m a c,
    S2 = sum m c^2 (computed by the runtime, ``stewart_sim.params``).  The paper's lumped leg
    [32]-[36] is the case of one mass.
    """
    L = t - b
    l = sp.sqrt(L.dot(L))
    ldot = L.dot(v) / l
    across = S0 / l**2 + 2 * S1 / l + S2
    return (S2 * ldot**2 + across * (v.dot(v) - ldot**2)) / 2


def leg_kinetic_energy(b, velocity_map):
    """K_Li in X and Xd: the top joint at T_i(X) [5], moving at V_i = D_i Xd (derivation §5)."""
    return leg_kinetic_energy_of_top_joint(b, top_joint(GT), velocity_map * Xd)


def leg_potential_energy_of_top_joint(b, t):
    """P_Li as a function of the top joint position t (derivation §5, [38]):

    g sum_k m_k z_k = g (Q0 (t_z - b_z)/l + Q1 (t_z - b_z)) + const, l = |t - b|,
    with Q0 = sum m a, Q1 = sum m c; for the lumped leg M_l g (Ihat/l + m2/M_l) z_T.
    Written in t so that gravity can use each variant's velocity map (lagrange.gravity).
    """
    L = t - b
    l = sp.sqrt(L.dot(L))
    return g * (Q0 / l + Q1) * L[2]
