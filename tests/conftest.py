import pytest

from stewart_sim import Model, Params

from support import ALL_MODELS


@pytest.fixture(scope="module")
def params():
    return Params.paper()


@pytest.fixture(scope="module")
def models(params):
    """Every (jacobian, angular_velocity, legs) model over the paper's parameters, built once."""
    return {key: Model(*key, params=params) for key in ALL_MODELS}
