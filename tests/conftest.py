import numpy as np
import pytest

from cooparm_mj.plant.params import load_preset


@pytest.fixture(scope="session")
def paper():
    return load_preset("paper")


@pytest.fixture(scope="session")
def steel():
    return load_preset("steel_beam")


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
