import os

# Ray reads its loopback switch once, when it is first imported, and a test may import ray (e.g.
# pytest.importorskip) before a sweep starts its own cluster in this process: set it as a user who
# imports ray before cooparm must (cooparm_mj.experiments.sweep.ray_backend.LOOPBACK_ENV).
os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from cooparm_mj.plant.params import load_preset  # noqa: E402


@pytest.fixture(scope="session")
def paper():
    return load_preset("paper")


@pytest.fixture(scope="session")
def steel():
    return load_preset("steel_beam")


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
