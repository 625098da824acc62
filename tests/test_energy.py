"""Energy along RK4 trajectories (derivation §5-6): conservation with F = 0, the power balance
d(K + P)/dt = F . ldot under constant leg forces, and the forces that hold the platform at home."""

import numpy as np
import pytest

from stewart_sim.model.legs import LEG_MODELS
from support import ALL_MODELS, model_id, random_pose, random_rate

DT = 1e-3
FREE_FALL_STEPS = 200
# F = 0 conservation: RK4's energy error at dt = 1e-3 s over 200 steps is ~dt^4; require
# max |E(t) - E(0)| < 1e-7 of the largest kinetic energy along the run.
CONSERVATION_RTOL = 1e-7
# Under constant forces: the central difference (E(t+dt) - E(t-dt)) / 2dt differs from dE/dt by
# dt^2/6 E''' + O(dt^4), and E''' = d^2(F . ldot)/dt^2: allow 1.5 dt^2/6 max|P''| (P'' of the power
# series by second differences) plus 1e-9 of the largest power.  (About 1e-5..5e-5 of the
# largest power here.)
POWER_TRUNCATION_SAFETY = 1.5
# The same balance integrated by Simpson's rule over [t-dt, t+dt] (error ~dt^5): 1e-8.
SIMPSON_RTOL = 1e-8
# Holding forces at home: accelerations below 1e-9 (m/s^2, rad/s^2); RK4 stays within 1e-9.
HOLD_ATOL = 1e-9

CONSERVATIVE_FORMS = [k for k in ALL_MODELS if k[:2] in (("A", "exact"), ("A", "paper"))]
EXACT_JACOBIAN_FORMS = [
    k for k in ALL_MODELS if k[:2] in (("A", "exact"), ("A", "paper"), ("B", "exact"))
]


@pytest.fixture(scope="module")
def start(params):
    """A random pose near home, starting at rest, and a random small velocity (20% of the
    test range: <= 0.01 m/s, 0.1 rad/s)."""
    rng = np.random.default_rng(1)
    return random_pose(rng, params.home_pose), 0.2 * random_rate(rng)


def holding_forces(m, x):
    """F with J^T F = G(x): leg forces that balance gravity at x at rest."""
    return np.linalg.solve(m.jacobian(x).T, m.gravity(x))


def energies(m, xs, xds):
    KP = np.array([m.energy(x, xd) for x, xd in zip(xs, xds, strict=True)])
    return KP[:, 0], KP[:, 0] + KP[:, 1]


@pytest.mark.parametrize("key", CONSERVATIVE_FORMS, ids=model_id)
@pytest.mark.parametrize("moving", [False, True], ids=["at_rest", "small_velocity"])
def test_energy_conserved_without_forces(models, start, key, moving):
    """With F = 0 the platform falls freely: in 0.2 s it drops ~0.2 m, staying above the base
    plane (the model refuses poses below it) with legs longer than 2 cm, so nothing is singular.
    K + P is conserved for variant A with either map: the paper's platform energy is still a
    Lagrangian."""
    m = models[key]
    x0, xd0 = start
    xs, xds = m.rk4(x0, xd0 if moving else np.zeros(6), np.zeros(6), DT, FREE_FALL_STEPS)
    assert min(np.min(m.leg_lengths(x)) for x in xs[::10]) > 0.02
    K, E = energies(m, xs, xds)
    drift = np.max(np.abs(E - E[0]))
    assert drift < CONSERVATION_RTOL * np.max(K), f"drift {drift:.3g} J, max K {np.max(K):.3g} J"


@pytest.mark.parametrize("legs", ["lumped", "two_mass"])
def test_energy_not_conserved_B_paper(models, start, legs):
    """derivation §5: with E_paper, variant B's leg gravity is not a gradient, so K + P drifts:
    more than
    10x the conservation tolerance over the same free-fall run."""
    m = models[("B", "paper", legs)]
    x0, xd0 = start
    xs, xds = m.rk4(x0, xd0, np.zeros(6), DT, FREE_FALL_STEPS)
    K, E = energies(m, xs, xds)
    assert np.max(np.abs(E - E[0])) > 10 * CONSERVATION_RTOL * np.max(K)


# Constant forces: those that hold the platform at home plus a fixed offset (N).  Home is an
# unstable equilibrium under constant forces, so the runs last 0.2 s (angles stay below ~15 deg).
FORCE_OFFSET_N = np.array([0.3, -0.2, 0.1, 0.25, -0.3, 0.2])
POWER_STEPS = 200


@pytest.fixture(scope="module")
def forced_runs(params, models, start):
    runs = {}
    x0, xd0 = start
    for key in EXACT_JACOBIAN_FORMS:
        m = models[key]
        F = holding_forces(m, params.home_pose) + FORCE_OFFSET_N
        xs, xds = m.rk4(x0, xd0, F, DT, POWER_STEPS)
        K, E = energies(m, xs, xds)
        power = np.array([F @ (m.jacobian(x) @ xd) for x, xd in zip(xs, xds, strict=True)])
        runs[key] = dict(F=F, xs=xs, xds=xds, K=K, E=E, power=power)
    return runs


@pytest.mark.parametrize("key", EXACT_JACOBIAN_FORMS, ids=model_id)
def test_power_balance_under_constant_forces(forced_runs, key):
    r = forced_runs[key]
    E, power = r["E"], r["power"]
    dE = (E[2:] - E[:-2]) / (2 * DT)
    err = np.max(np.abs(dE - power[1:-1]))
    assert np.max(np.abs(power)) > 0.1  # the forces do real work (W)
    power_dd = (power[2:] - 2 * power[1:-1] + power[:-2]) / DT**2
    tol = POWER_TRUNCATION_SAFETY * DT**2 / 6 * np.max(np.abs(power_dd)) + 1e-9 * np.max(
        np.abs(power)
    )
    assert err < tol, (
        f"{err:.3g} W, tolerance {tol:.3g} W (max power {np.max(np.abs(power)):.3g} W)"
    )
    assert tol < 1e-4 * np.max(np.abs(power))  # and the tolerance itself is small
    simpson = (power[2:] + 4 * power[1:-1] + power[:-2]) / 6
    err = np.max(np.abs(dE - simpson))
    assert err < SIMPSON_RTOL * np.max(np.abs(power)), f"Simpson: {err:.3g} W"


@pytest.mark.parametrize("key", EXACT_JACOBIAN_FORMS, ids=model_id)
def test_constant_forces_are_conservative(models, forced_runs, key):
    """With an exact Jacobian, F . ldot = d(F . l)/dt, so K + P - F . l is conserved
    (1e-8 of the largest kinetic energy along the run)."""
    m, r = models[key], forced_runs[key]
    W = r["E"] - np.array([r["F"] @ m.leg_lengths(x) for x in r["xs"]])
    assert np.max(np.abs(W - W[0])) < 1e-8 * np.max(r["K"])


@pytest.mark.parametrize("key", ALL_MODELS, ids=model_id)
def test_holding_forces_keep_platform_at_home(params, models, key):
    m = models[key]
    x0, zero = params.home_pose, np.zeros(6)
    F = holding_forces(m, x0)
    # By symmetry every leg carries the same force at home (1e-9 relative).
    np.testing.assert_allclose(F, np.mean(F), rtol=1e-9)
    np.testing.assert_allclose(m.forward_dynamics(x0, zero, F), 0.0, rtol=0, atol=HOLD_ATOL)
    xs, xds = m.rk4(x0, zero, F, DT, 500)
    np.testing.assert_allclose(xs, np.broadcast_to(x0, xs.shape), rtol=0, atol=HOLD_ATOL)
    np.testing.assert_allclose(xds, 0.0, rtol=0, atol=HOLD_ATOL)


@pytest.mark.parametrize("legs", LEG_MODELS)
def test_holding_force_massless_is_weight_share(params, models, legs):
    """Massless legs: 6 F u_z = m_up g, u_z = (Pz - 0)/l at home (1e-12 relative); with leg mass
    the legs need more (their own weight)."""
    m = models[("A", "exact", legs)]
    x0 = params.home_pose
    F = holding_forces(m, x0)
    weight_share = params.platform_mass * params.g / 6 / (params.home_height / m.leg_lengths(x0)[0])
    if legs == "massless":
        np.testing.assert_allclose(F, weight_share, rtol=1e-12)
    else:
        assert np.all(F > weight_share)
