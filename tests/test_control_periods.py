"""Every model-based controller designs and drives the car at every control period.

LQR, LQG, the LQ preview and H-infinity, each built for the full valve at 1, 2, 5, 10 and
20 ms (the physics step the largest divisor of the period up to the default 0.4 ms) and
run on the quick suite's ISO 8608 class C road at 20 m/s (seed 1, 10 s) beside passive at
the same period: no run ends early, and each rides better than passive with at most 1.5x
its RMS travel. (A fresh install once failed the Kalman filter's design at 2 ms and
another machine's at 5 ms: ``tests/test_design_numerics.py``.)
"""

import dataclasses
import math

import pytest

from benchmarks.ride_comfort import run_suite, suites

PERIODS_S = (0.001, 0.002, 0.005, 0.01, 0.02)
MODEL_BASED = ["lqr", "lqg", "preview", "hinf"]


@pytest.mark.slow
@pytest.mark.parametrize("dt", PERIODS_S)
def test_the_model_based_controllers_ride_better_than_passive_at_every_period(dt):
    sc = next(s for s in suites()["quick"] if s.name == "iso_C_20")
    h = dt / math.ceil(dt / 0.0004 - 1e-9)
    sc = dataclasses.replace(sc, env=sc.env | {"control_period_s": dt, "physics_step_s": h},
                             seeds=(1,))  # fmt: skip
    runs, _ = run_suite([sc], ["passive", *MODEL_BASED], "full_valve")
    by = {r["controller"]: r for r in runs}
    assert not [n for n, r in by.items() if r["failed"]], dt
    ref = by["passive"]["metrics"]
    for n in MODEL_BASED:
        m = by[n]["metrics"]
        assert m["ride_index"] < ref["ride_index"], (n, dt, m["ride_index"], ref["ride_index"])
        assert m["travel_rms_m"] <= 1.5 * ref["travel_rms_m"], (n, dt)
