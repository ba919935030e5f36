import os

import numpy as np
import pytest

from suspension.rig.test_rig import ValveTestRig

# The benchmark's runs in the tests write their reports but take no Chromium screenshot (two
# browser starts per run, seconds each); the screenshot's own test calls it directly.
os.environ.setdefault("SUSPENSION_SCREENSHOT", "0")


@pytest.fixture(scope="session")
def rig() -> ValveTestRig:
    return ValveTestRig()


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261212)
