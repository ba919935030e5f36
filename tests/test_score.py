"""The score: its reference re-measured, its closed forms, its refusals."""

import math

import numpy as np
import pytest

from suspension.score import REFERENCE_BAND_RMS_M_S2, handling_index, ride_index, travel_use


def test_the_reference_is_passive_on_class_c_at_20_m_s_and_scores_one():
    """Re-measure the constants as their comment says they were measured.

    This pins a calibration (the references are passive's own figures on this road), it
    proves nothing about the physics: it fails if the model, the road or the metrics move.
    """
    from controllers import Passive
    from envs.config import EnvConfig
    from envs.evaluation import metrics, run

    env = {"actuator": "full_valve", "road_classes": ("C",), "speed_range_m_s": (20.0, 20.0)}
    cfg = EnvConfig.from_kwargs(**env, episode_s=10.0)
    seeds = list(range(1, 9))
    tr = run([Passive(cfg)], env, seeds, 10.0)
    ms = [metrics(tr, s, cfg.car) for s in range(len(seeds))]
    for band, ref in REFERENCE_BAND_RMS_M_S2.items():
        mean = np.mean([m["accel_band_rms_m_s2"][band] for m in ms])
        assert mean == pytest.approx(ref, rel=5e-4)
    assert np.mean([m["ride_index"] for m in ms]) == pytest.approx(1.0, abs=0.01)


def test_ride_index_is_the_root_mean_square_of_the_band_ratios():
    ref = REFERENCE_BAND_RMS_M_S2
    assert ride_index(dict(ref)) == pytest.approx(1.0)
    doubled = {"0-2Hz": 2 * ref["0-2Hz"], "2-6Hz": ref["2-6Hz"], "6-20Hz": 99.0}
    assert ride_index(doubled) == pytest.approx(math.sqrt((4 + 1) / 2))
    assert ride_index({"0-2Hz": 0.0, "2-6Hz": 0.0}) == 0.0


def test_handling_index_and_travel_use_are_ratios():
    assert handling_index(800.0, 4000.0) == pytest.approx(0.2)
    assert travel_use(0.014, 0.07, 0.08) == pytest.approx(0.2)  # the nearer stop counts


@pytest.mark.parametrize(
    ("call", "name"),
    [
        (lambda: ride_index({"0-2Hz": 0.3}), "band_rms_m_s2"),
        (lambda: ride_index({"0-2Hz": float("nan"), "2-6Hz": 0.5}), "band_rms_m_s2['0-2Hz']"),
        (lambda: ride_index({"0-2Hz": -1.0, "2-6Hz": 0.5}), "band_rms_m_s2['0-2Hz']"),
        (lambda: handling_index(1.0, 0.0), "static_load_N"),
        (lambda: handling_index(-1.0, 4000.0), "tyre_load_rms_N"),
        (lambda: travel_use(0.01, 0.0, 0.08), "bump_travel_m"),
        (lambda: travel_use(float("inf"), 0.07, 0.08), "travel_rms_m"),
    ],
)
def test_bad_input_is_refused_naming_the_parameter(call, name):
    with pytest.raises(ValueError, match=name.replace("[", r"\[").replace("]", r"\]")):
        call()
