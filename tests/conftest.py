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


@pytest.fixture(autouse=True)
def python_sigint_handler():
    """Every test runs with Python's own SIGINT handler (KeyboardInterrupt), whatever the runner
    was started with: a process started in the background by a non-interactive shell inherits
    SIGINT ignored, and Python then keeps it ignored; the tests that send SIGINT need the real
    thing. The handler found is put back after the test."""
    import signal

    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)
