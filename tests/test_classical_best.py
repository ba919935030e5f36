"""The classical controllers at their best, on the benchmark's random roads (full valve).

The targets of the classical-control issue, measured as the main job measures them
(``run_suite`` on the quick suite's ISO 8608 C at 20 m/s and B at 30 m/s, benchmark
seeds): the best controller without preview at most 0.9 of passive's ride index, the
preview controller (0.5 s) at most 0.7, each with RMS travel at most 1.2x and handling
index at most 1.1x passive's; the 2-6 Hz band no worse than passive's for at least one
comfort controller; and every controller's point on or above the design model's H2 front
(the best a linear full-state controller reaches on the design model; with preview for
those that read the road ahead).
"""

import numpy as np
import pytest

from benchmarks.ride_comfort import h2_fronts, run_suite, suites
from controllers.h2 import envelope_at
from suspension.vehicle.corner import PlantParams

pytestmark = pytest.mark.slow  # every test here runs the benchmark's roads

NAMES = ["sealed", "passive", "skyhook", "groundhook", "hybrid", "lqr", "lqg", "hinf", "preview"]
SCENARIOS = ("iso_C_20", "iso_B_30")


@pytest.fixture(scope="module")
def measured():
    suite = [s for s in suites()["quick"] if s.name in SCENARIOS]
    runs, _ = run_suite(suite, NAMES, "full_valve")
    return runs, h2_fronts(suite, "full_valve", PlantParams())


def _mean(runs, sc, name, key, band=None):
    ms = [r["metrics"] for r in runs if r["scenario"] == sc and r["controller"] == name]
    assert ms and all(m is not None for m in ms), (sc, name)
    return float(np.mean([m[key][band] if band else m[key] for m in ms]))


@pytest.mark.parametrize("sc", SCENARIOS)
def test_the_best_classical_controllers_meet_the_targets(measured, sc):
    runs, _ = measured
    assert not any(r["failed"] for r in runs)
    p = {k: _mean(runs, sc, "passive", k) for k in ("ride_index", "travel_rms_m", "handling_index")}

    def ok(name):
        travel = _mean(runs, sc, name, "travel_rms_m")
        handling = _mean(runs, sc, name, "handling_index")
        return travel <= 1.2 * p["travel_rms_m"] and handling <= 1.1 * p["handling_index"]

    blind = [n for n in NAMES if n not in ("sealed", "passive", "preview") and ok(n)]
    best = min(_mean(runs, sc, n, "ride_index") for n in blind)
    assert best <= 0.9 * p["ride_index"]  # measured: lqg 0.853x (C), 0.865x (B)
    assert ok("preview")
    assert _mean(runs, sc, "preview", "ride_index") <= 0.7 * p["ride_index"]  # 0.45x, 0.35x
    band = _mean(runs, sc, "passive", "accel_band_rms_m_s2", "2-6Hz")
    lower = [n for n in ("skyhook", "hybrid", "lqr", "lqg", "hinf", "preview")
             if _mean(runs, sc, n, "accel_band_rms_m_s2", "2-6Hz") <= band]  # fmt: skip
    assert "lqg" in lower  # lqg -4 % and -3 %, preview -58 % and -69 %


@pytest.mark.parametrize("sc", SCENARIOS)
def test_every_point_is_on_or_above_the_h2_envelope(measured, sc):
    runs, fronts = measured
    (_, pts_plain), (ahead, pts_ahead) = fronts[sc].items()
    assert "preview" in ahead

    # the preview envelope lies below the one without preview where both reach
    lo = max(min(pts_plain)[0], min(pts_ahead)[0])
    hi = min(max(pts_plain)[0], max(pts_ahead)[0])
    for t in np.linspace(lo, hi, 5):
        assert envelope_at(pts_ahead, t) < envelope_at(pts_plain, t)
    bounded = 0
    for n in NAMES:
        front = pts_ahead if n == "preview" else pts_plain
        travel, ride = _mean(runs, sc, n, "travel_rms_m"), _mean(runs, sc, n, "ride_index")
        bound = envelope_at(front, travel)
        if bound is not None:  # no bound beyond the envelope's last design
            bounded += 1
            assert ride >= bound, (n, travel, ride, bound)
    assert bounded >= 3


#: hinf at its defaults, as `python -m benchmarks.readme_figures --write` measured them
#: (README, "Classical control at its best"): gamma, and on the quick suite's roads the
#: ride index and RMS travel (m) on the default corner (its pump pressure-compensated since,
#: hinf retuned there; 0.924 and 0.524 at the old defaults on the rig's fixed pump). Before
#: the checked synthesis, gamma was 0.055 on one machine and 0.255 on another, and the ride
#: index 0.976 against 1.089.
HINF_GAMMA = 0.3705
HINF_QUICK = {"iso_C_20": (0.903, 0.0119), "iso_B_30": (0.508, 0.0078)}  # compensated pump


def test_hinf_is_pinned(measured):
    from controllers.hinf import HInfinity

    assert HInfinity().gamma == pytest.approx(HINF_GAMMA, rel=0.01)
    runs, _ = measured
    for sc, (ride, travel) in HINF_QUICK.items():
        assert _mean(runs, sc, "hinf", "ride_index") == pytest.approx(ride, rel=0.01), sc
        assert _mean(runs, sc, "hinf", "travel_rms_m") == pytest.approx(travel, rel=0.02), sc
