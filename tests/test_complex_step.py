"""The complex-step derivatives of the model's terms (mechanics.terms_derivative, derivation
§13) against central differences of the real kernels, for every model form."""
import numpy as np
import pytest

from stewart_sim import Model, mechanics
from support import ALL_MODELS, directional_derivative, model_id, random_states


def terms(model, x, xd):
    ws = mechanics.new_workspace()
    mechanics.machine_terms(model.data, x, xd, ws)
    return np.concatenate([ws.l, ws.J.ravel(), ws.jdot_xd, ws.M.ravel(), ws.c, ws.G])


@pytest.mark.parametrize("key", ALL_MODELS, ids=model_id)
def test_terms_derivative_matches_central_differences(key):
    model = Model(*key)
    rng = np.random.default_rng(3)
    for x, xd in random_states(11, model.params.home_pose, 3):
        dx, dxd = rng.normal(size=6) * [0.01, 0.01, 0.01, 0.1, 0.1, 0.1], rng.normal(size=6)
        value, slope = mechanics.new_workspace(), mechanics.new_workspace()
        mechanics.terms_derivative(model.data, x, xd, dx, dxd, mechanics.new_complex_workspace(), value, slope)
        exact = np.concatenate([slope.l, slope.J.ravel(), slope.jdot_xd, slope.M.ravel(), slope.c, slope.G])
        values = np.concatenate([value.l, value.J.ravel(), value.jdot_xd, value.M.ravel(), value.c, value.G])
        np.testing.assert_array_equal(values, terms(model, x, xd))   # the real parts are the terms, bit for bit
        z = np.r_[x, xd]
        numeric = directional_derivative(lambda z: terms(model, z[:6], z[6:]), z, np.r_[dx, dxd], 1e-6)
        # central differences of step 1e-6 are good to ~1e-9 of the largest entry
        scale = np.maximum(np.abs(numeric), np.abs(exact).max())
        assert np.max(np.abs(exact - numeric) / scale) < 1e-7
