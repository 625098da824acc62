import pytest

from stewart_sim import Model
from stewart_sim.presets import paper
from support import ALL_MODELS


@pytest.fixture(scope="module")
def params():
    return paper.params()


@pytest.fixture(scope="module")
def models(params):
    """Every (jacobian, angular_velocity, legs) model over the paper's parameters, built once."""
    return {key: Model(*key, params=params) for key in ALL_MODELS}
