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


@pytest.fixture(scope="session")
def ray_cluster():
    """One local Ray cluster of 2 CPUs for every test that needs one (started on first use,
    seconds; shut down at the end of the session), its workers in the seam's environment.
    Skips without Ray (an optional extra)."""
    ray = pytest.importorskip("ray", reason='Ray not installed (pip install -e ".[ray]")')
    from suspension.execution import worker_env

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False,
             runtime_env={"env_vars": worker_env()})  # fmt: skip
    yield ray
    ray.shutdown()
