"""The two baselines, and the seed paper's 2-6 Hz claim measured fairly between them.

The seed's claim: the spool regulates the strut pressure by itself in 2-6 Hz, so the
valve at a constant current rides better there than a conventional strut. Fairly
measured: ``passive`` (the regulating valve at its static current, with the height
hold a pressure valve needs) against ``sealed`` (the valve's ports blocked: the
conventional hydro-pneumatic car, which holds its height by itself), same roads.
"""

import numpy as np
import pytest

from benchmarks.ride_comfort import run_suite, suites
from controllers import Sealed
from envs.config import EnvConfig


@pytest.fixture(scope="module")
def random_roads():
    sc = [s for s in suites()["quick"] if s.name in ("iso_C_20", "iso_B_30")]
    runs, _ = run_suite(sc, ["sealed", "passive"], "full_valve")
    return runs


def _mean(runs, controller, scenario, key, band=None):
    ms = [r["metrics"] for r in runs if r["controller"] == controller and r["scenario"] == scenario]
    return float(np.mean([m[key][band] if band else m[key] for m in ms]))


@pytest.mark.parametrize("scenario", ["iso_C_20", "iso_B_30"])
def test_the_regulating_valve_rides_better_than_the_sealed_strut_below_6_Hz(random_roads, scenario):
    runs = random_roads
    assert all(not r["failed"] for r in runs)
    assert {r["plant_actuator"] for r in runs if r["controller"] == "sealed"} == {"ideal_force"}
    band = {b: _mean(runs, "passive", scenario, "accel_band_rms_m_s2", b)
            / _mean(runs, "sealed", scenario, "accel_band_rms_m_s2", b)
            for b in ("0-2Hz", "2-6Hz", "6-20Hz")}  # fmt: skip
    # measured (quick suite): 2-6 Hz 0.63 (C 20) and 0.67 (B 30), 0-2 Hz 0.49 and 0.40
    assert band["2-6Hz"] < 0.75
    assert band["0-2Hz"] < 0.6
    # above the spool's reach the two are the same strut (within 10 %)
    assert 0.9 < band["6-20Hz"] < 1.1
    # what it costs: the softer regulated strut uses more travel (measured 1.27x, 1.22x)
    # and loads the tyre a little more (1.04x, 1.05x)
    travel = _mean(runs, "passive", scenario, "travel_rms_m") / _mean(
        runs, "sealed", scenario, "travel_rms_m"
    )
    tyre = _mean(runs, "passive", scenario, "handling_index") / _mean(
        runs, "sealed", scenario, "handling_index"
    )
    assert 1.1 < travel < 1.5
    assert 1.0 < tyre < 1.1


def test_the_sealed_strut_holds_its_height_and_refuses_a_valve_env():
    from envs.evaluation import run

    tr = run([Sealed(EnvConfig(actuator="ideal_force"))],
             {"actuator": "ideal_force", "road_classes": ("C",)}, [1, 2], 10.0)  # fmt: skip
    assert np.all(tr.command == 0.0)
    # no height hold, yet the mean travel stays within 1 mm of the ride height
    assert np.all(np.abs(np.mean(tr.travel_m[100:], axis=0)) < 1e-3)
    with pytest.raises(ValueError, match="ideal_force"):
        Sealed(EnvConfig(actuator="full_valve"))
