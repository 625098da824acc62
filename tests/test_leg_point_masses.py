"""Independent numpy check of the energies against the legs' point masses (derivation §1-5).

Everything the reference side needs is written here from the physics, with no use of the
project's own leg moments (``Params.leg_point_masses`` / ``leg_vector``), of ``derive/`` or of
the generated kinematics:

* pose X = [P, alpha, beta, gamma], R = Rz(gamma) Ry(beta) Rx(alpha), T_i = P + R GT_i,
  L_i = T_i - B_i, l_i = |L_i|, u_i = L_i / l_i, gravity along -z;
* each leg is a set of point masses on its axis at B_i + s u_i:
  massless: none; lumped [33]: M_l = m1 + m2 at s = Ihat + (m2/M_l) l_i,
  Ihat = (m1 l1 - m2 l2) / (2 M_l); two_mass: m1 at s = l1/2 and m2 at s = l_i - l2/2;
* the velocity of a point is the central difference in time of its position along the motion
  x(t) = x + t xd; the platform's angular velocity comes from R^T Rdot = S(w_T), with Rdot by the
  same central difference;
* K = 1/2 m_up |Pdot|^2 + 1/2 w_T^T diag(I) w_T + 1/2 sum m |v|^2,
  P = m_up g Pz + g sum m z, less the constant g sum m b_z,i that the model drops (derivation §5).

Tolerances (the model's energies are float64 kernels, good to ~1e-15 relative):
* kinetic energy: central differences with h = 1e-6 s have a truncation error ~ h^2/6 |p'''|
  ~ 1e-14 m/s (p''' ~ r w^3 ~ 0.3 m * 0.1 rad^3/s^3) and a rounding error ~ eps |p| / h ~ 1e-10 m/s
  on speeds of ~0.1 m/s, i.e. ~1e-9 relative in K.  Tolerance: 1e-7 of the total kinetic energy
  (+1e-13 J), 100x above that noise and far below any error in the leg moments (those change the
  leg energy, a few percent of K or more, by O(1) relative).
* potential energy: no differencing, so 1e-11 of the total (+1e-13 J).
"""

import dataclasses

import numpy as np
import pytest

from stewart_sim import Model
from stewart_sim.model import sampling
from stewart_sim.presets import paper

FORMS_EXACT = (("A", "exact"), ("B", "exact"))
LEGS = ("massless", "lumped", "two_mass")
N_STATES = 12
H = 1e-6  # s, step of the central differences in time
K_RTOL, K_ATOL = 1e-7, 1e-13  # see the module docstring
P_RTOL, P_ATOL = 1e-11, 1e-13

# A base lifted off z = 0 by a different amount at each joint (m), so that the potential energy
# depends on the b_z,i and on the leg masses' positions s in a way that z = 0 would hide.
BASE_LIFT_M = np.array([0.012, -0.008, 0.020, 0.003, -0.015, 0.009])


# -- the independent reference ----------------------------------------------------------------
def rotation(alpha, beta, gamma):
    ca, sa, cb, sb, cg, sg = (
        np.cos(alpha),
        np.sin(alpha),
        np.cos(beta),
        np.sin(beta),
        np.cos(gamma),
        np.sin(gamma),
    )
    rx = np.array([[1, 0, 0], [0, ca, -sa], [0, sa, ca]])
    ry = np.array([[cb, 0, sb], [0, 1, 0], [-sb, 0, cb]])
    rz = np.array([[cg, -sg, 0], [sg, cg, 0], [0, 0, 1]])
    return rz @ ry @ rx


def top_joints(x, p):
    """T_i = P + R GT_i, (6, 3)."""
    return x[:3] + p.platform_joints @ rotation(*x[3:]).T


def leg_point_masses(x, p, legs):
    """[(mass, positions (6, 3))] of the point masses of the six legs at pose x."""
    b = np.asarray(p.base_joints)
    L = top_joints(x, p) - b
    l = np.linalg.norm(L, axis=1)
    u = L / l[:, None]
    m1, m2 = p.lower_leg_mass, p.upper_leg_mass
    l1, l2 = p.lower_leg_length, p.upper_leg_length
    if legs == "massless":
        distances = []
    elif legs == "lumped":
        M = m1 + m2
        ihat = (m1 * l1 - m2 * l2) / (2 * M)
        distances = [(M, ihat + (m2 / M) * l)]
    elif legs == "two_mass":
        distances = [(m1, np.full(6, l1 / 2)), (m2, l - l2 / 2)]
    else:
        raise ValueError(legs)
    return [(m, b + s[:, None] * u) for m, s in distances]


def time_derivative(f, x, xd):
    """d/dt f(x + t xd) at t = 0, by a central difference of step H."""
    return (f(x + H * xd) - f(x - H * xd)) / (2 * H)


def platform_energy(x, xd, p):
    """(K_up, P_up) with the true angular velocity: R^T Rdot = S(w_T)."""
    R = rotation(*x[3:])
    S = R.T @ time_derivative(lambda y: rotation(*y[3:]), x, xd)
    w_T = np.array([S[2, 1], S[0, 2], S[1, 0]])
    K = 0.5 * p.platform_mass * xd[:3] @ xd[:3] + 0.5 * w_T @ (np.asarray(p.platform_inertia) * w_T)
    return K, p.platform_mass * p.g * x[2]


def leg_energy(x, xd, p, legs):
    """(K_legs, P_legs) of the six legs' point masses, P without the constant g sum m b_z."""
    K = P = 0.0
    bz = np.asarray(p.base_joints)[:, 2]
    for k, (m, pos) in enumerate(leg_point_masses(x, p, legs)):
        v = time_derivative(lambda y: leg_point_masses(y, p, legs)[k][1], x, xd)
        K += 0.5 * m * np.sum(v * v)
        P += p.g * m * np.sum(pos[:, 2] - bz)
    return K, P


def reference_energy(x, xd, p, legs):
    kp, pp = platform_energy(x, xd, p)
    kl, pl = leg_energy(x, xd, p, legs)
    return kp + kl, pp + pl


# -- states and parameters ----------------------------------------------------------------
def random_states(seed, home, n=N_STATES):
    """n (pose, rate) pairs: +-20 mm, +-10 deg about home; +-0.05 m/s, +-0.5 rad/s."""
    return sampling.random_states(seed, home, n)


def lifted(p):
    b = np.array(p.base_joints, dtype=float)
    b[:, 2] += BASE_LIFT_M
    return dataclasses.replace(p, base_joints=b)


def unusual_params():
    """Leg masses and lengths unlike the paper's, so that no coincidence can pass.  Each part
    fits in the shortest leg (Params refuses a lower or upper part longer than home length less
    leg_travel: 0.242 m here, about 0.223 m with the lifted base)."""
    p = paper.params()
    heavy = dict(
        lower_leg_mass=0.9, upper_leg_mass=0.05, lower_leg_length=0.2, upper_leg_length=0.12
    )
    return {
        "heavy-lower": dataclasses.replace(p, **heavy),
        "no-lower": dataclasses.replace(
            p, lower_leg_mass=0.0, upper_leg_mass=0.31, lower_leg_length=0.17, upper_leg_length=0.08
        ),
        "no-upper": dataclasses.replace(
            p, lower_leg_mass=0.37, upper_leg_mass=0.0, lower_leg_length=0.14, upper_leg_length=0.09
        ),
        "heavy-upper-lifted": lifted(
            dataclasses.replace(
                p,
                lower_leg_mass=0.08,
                upper_leg_mass=0.6,
                lower_leg_length=0.12,
                upper_leg_length=0.21,
            )
        ),
        "heavy-lower-lifted": lifted(dataclasses.replace(p, **heavy)),
    }


PARAMS = {"paper": paper.params(), **unusual_params()}
_MODELS = {}


def model(jacobian, angular_velocity, legs, params_name):
    key = (jacobian, angular_velocity, legs, params_name)
    if key not in _MODELS:
        _MODELS[key] = Model(jacobian, angular_velocity, legs, params=PARAMS[params_name])
    return _MODELS[key]


def assert_energy(model_value, reference, scale, rtol, atol, what):
    err = abs(model_value - reference)
    assert err <= rtol * abs(scale) + atol, (
        f"{what}: model {model_value!r}, reference {reference!r}, error {err:.3e}"
    )


# -- checks of the reference itself -------------------------------------------------------------
def test_reference_geometry_matches_model_leg_lengths():
    """The conventions here (R, T_i, L_i) are the model's: same leg lengths to 1e-13 m."""
    for name in ("paper", "heavy-lower-lifted"):
        p = PARAMS[name]
        m = model("A", "exact", "massless", name)
        for x, _ in random_states(1, p.home_pose, 4):
            l_ref = np.linalg.norm(top_joints(x, p) - p.base_joints, axis=1)
            np.testing.assert_allclose(m.leg_lengths(x), l_ref, rtol=0, atol=1e-13)


def test_reference_velocities_against_rigid_body_formula():
    """The central difference reproduces V_T = Pdot + w x (R GT) with w = E Thetadot (derivation §1)
    to 1e-9 m/s, so the finite-difference noise is as small as the docstring says."""
    p = PARAMS["paper"]
    for x, xd in random_states(2, p.home_pose, 4):
        _, b, g = x[3:]
        E = np.array(
            [
                [np.cos(b) * np.cos(g), -np.sin(g), 0],
                [np.cos(b) * np.sin(g), np.cos(g), 0],
                [-np.sin(b), 0, 1],
            ]
        )
        w = E @ xd[3:]
        rgt = p.platform_joints @ rotation(*x[3:]).T
        v_exact = xd[:3] + np.cross(w, rgt)
        v_fd = time_derivative(lambda y: top_joints(y, p), x, xd)
        np.testing.assert_allclose(v_fd, v_exact, rtol=0, atol=1e-9)


# -- 1 and 2: total energies of the exact forms -------------------------------------------------
@pytest.mark.parametrize("params_name", list(PARAMS))
@pytest.mark.parametrize("legs", LEGS)
@pytest.mark.parametrize("form", FORMS_EXACT, ids=lambda f: "-".join(f))
def test_energy_equals_platform_plus_point_masses(form, legs, params_name):
    """K and P of the exact models (A and B) = platform + legs' point masses, at 12 random states.

    P is compared absolutely, with the constant g sum m b_z,i removed from the reference
    (derivation §5: the model refers the potential energy to Pz = 0 and to the base joints)."""
    p = PARAMS[params_name]
    m = model(*form, legs, params_name)
    seed = 100 + list(PARAMS).index(params_name)
    for x, xd in random_states(seed, p.home_pose):
        K, P = m.energy(x, xd)
        K_ref, P_ref = reference_energy(x, xd, p, legs)
        assert_energy(K, K_ref, K_ref, K_RTOL, K_ATOL, f"K at x={x}, xd={xd}")
        assert_energy(P, P_ref, P_ref, P_RTOL, P_ATOL, f"P at x={x}")


@pytest.mark.parametrize("params_name", ["heavy-upper-lifted", "heavy-lower-lifted"])
@pytest.mark.parametrize("legs", LEGS)
@pytest.mark.parametrize("form", FORMS_EXACT, ids=lambda f: "-".join(f))
def test_potential_energy_differences_with_lifted_base(form, legs, params_name):
    """P(x1) - P(x2) = the true difference g sum m (z(x1) - z(x2)) + m_up g (Pz1 - Pz2),
    independent of any constant the model may drop, with the base joints off z = 0."""
    p = PARAMS[params_name]
    m = model(*form, legs, params_name)
    states = random_states(7, p.home_pose)
    for (x1, _), (x2, _) in zip(states[:-1], states[1:], strict=True):
        dP = m.energy(x1, np.zeros(6))[1] - m.energy(x2, np.zeros(6))[1]
        dP_ref = (
            reference_energy(x1, np.zeros(6), p, legs)[1]
            - reference_energy(x2, np.zeros(6), p, legs)[1]
        )
        scale = abs(reference_energy(x1, np.zeros(6), p, legs)[1])
        assert_energy(dP, dP_ref, scale, P_RTOL, P_ATOL, f"P(x1) - P(x2), x1={x1}, x2={x2}")


# -- 3: the legs of the mixed model A with the paper's map ----------------------------------------
@pytest.mark.parametrize("params_name", list(PARAMS))
@pytest.mark.parametrize("legs", ["lumped", "two_mass"])
def test_legs_of_A_paper_are_true_point_mass_energies(legs, params_name):
    """Variant A forms the top-joint velocity exactly, whatever the angular-velocity map, so
    K(legs) - K(massless) and P(legs) - P(massless) of ("A", "paper") are the true energies of the
    legs' point masses (the platform's rotational energy, from the paper's map, cancels)."""
    p = PARAMS[params_name]
    with_legs, without = (
        model("A", "paper", legs, params_name),
        model("A", "paper", "massless", params_name),
    )
    seed = 200 + list(PARAMS).index(params_name)
    for x, xd in random_states(seed, p.home_pose):
        K1, P1 = with_legs.energy(x, xd)
        K0, P0 = without.energy(x, xd)
        K_ref, P_ref = leg_energy(x, xd, p, legs)
        assert_energy(K1 - K0, K_ref, K1, K_RTOL, K_ATOL, f"K_legs at x={x}, xd={xd}")
        assert_energy(P1 - P0, P_ref, P1, P_RTOL, P_ATOL, f"P_legs at x={x}")
