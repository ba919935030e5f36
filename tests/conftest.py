import numpy as np
import pytest

from suspension.rig.test_rig import ValveTestRig


@pytest.fixture(scope="session")
def rig() -> ValveTestRig:
    return ValveTestRig()


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261212)
