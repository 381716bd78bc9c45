import numpy as np
import pytest

from cooparm_mj.plant.params import load_config, load_preset


@pytest.fixture(scope="session")
def paper():
    return load_preset("paper")


@pytest.fixture(scope="session")
def steel():
    from pathlib import Path

    return load_config(Path(__file__).resolve().parent.parent / "configs" / "steel_beam.toml")


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
