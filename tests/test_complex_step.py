"""The complex-step derivatives of the model's terms (model.derivatives.terms_derivative,
derivation §13) against central differences of the real kernels, for every model form."""

import numba
import numpy as np
import pytest

from stewart_sim.model import derivatives, mechanics
from support import ALL_MODELS, directional_derivative, model_id, random_states


@numba.njit
def _machine_terms(model, x, xd):
    data = mechanics.new_data()
    mechanics.machine_terms(model, x, xd, data)
    return data


@numba.njit
def _terms_derivative(model, x, xd, dx, dxd):
    value, slope = mechanics.new_data(), mechanics.new_data()
    derivatives.terms_derivative(
        model, x, xd, dx, dxd, derivatives.new_complex_data(), value, slope
    )
    return value, slope


def terms(model, x, xd):
    data = _machine_terms(model.compiled, x, xd)
    return np.concatenate([data.l, data.J.ravel(), data.jdot_xd, data.M.ravel(), data.c, data.G])


@pytest.mark.parametrize("key", ALL_MODELS, ids=model_id)
def test_terms_derivative_matches_central_differences(models, key):
    model = models[key]
    rng = np.random.default_rng(3)
    for x, xd in random_states(11, model.params.home_pose, 3):
        dx, dxd = rng.normal(size=6) * [0.01, 0.01, 0.01, 0.1, 0.1, 0.1], rng.normal(size=6)
        value, slope = _terms_derivative(model.compiled, x, xd, dx, dxd)
        exact = np.concatenate(
            [slope.l, slope.J.ravel(), slope.jdot_xd, slope.M.ravel(), slope.c, slope.G]
        )
        values = np.concatenate(
            [value.l, value.J.ravel(), value.jdot_xd, value.M.ravel(), value.c, value.G]
        )
        np.testing.assert_array_equal(
            values, terms(model, x, xd)
        )  # the real parts are the terms, bit for bit
        z = np.r_[x, xd]
        numeric = directional_derivative(
            lambda z: terms(model, z[:6], z[6:]), z, np.r_[dx, dxd], 1e-6
        )
        # central differences of step 1e-6 are good to ~1e-9 of the largest entry
        scale = np.maximum(np.abs(numeric), np.abs(exact).max())
        assert np.max(np.abs(exact - numeric) / scale) < 1e-7
