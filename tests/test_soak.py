"""A short soak: random actions on the roughest roads end runs, never silently run away."""

import numpy as np
import pytest

from benchmarks.soak import (
    BODY_SPEED_LIMIT_M_S,
    PAST_STOP_LIMIT_M,
    WHEEL_SPEED_LIMIT_M_S,
    divergence_causes,
    runaways,
    soak,
)


def test_random_actions_on_classes_g_and_h_give_no_nan_and_no_unflagged_runaway():
    """Before the kernels checked the car's range, this very soak gave 999 unflagged
    run-away car-steps (travel to 1.9e64 m, |reward| to 3e133) and 70 NaN values; with the
    physical limits, before the env ended episodes outside the model's range, it gave
    thousands of car-steps of bodies at 3-20 m/s and travel 3-10 cm past a stop."""
    counts = soak(64 * 1000, 64, "reduced_valve", seed=0, road_classes=("G", "H"),
                  speed_range_m_s=(25.0, 40.0))  # fmt: skip
    assert counts["non_finite"] == 0
    assert counts["unflagged_runaways"] == 0
    assert counts["ended"]["outside the model's range"] > 50  # the limits are reached
    assert counts["ended"]["diverged"] > 10
    assert counts["max_abs_reward"] < 1e6
    m = counts["unflagged_max"]
    assert m["past_stop_m"] <= PAST_STOP_LIMIT_M and m["body_speed_m_s"] <= BODY_SPEED_LIMIT_M_S
    assert m["wheel_speed_m_s"] <= WHEEL_SPEED_LIMIT_M_S


def test_the_soak_counts_a_car_past_each_physical_limit():
    """The soak's test can fail: each limit, just crossed, is a runaway; just inside, none."""
    stop = np.array([0.07])
    ok = {"travel_m": np.array([0.0]), "body_velocity_m_s": np.array([0.0]),
          "travel_rate_m_s": np.array([0.0])}  # fmt: skip
    assert not runaways(ok, np.zeros(1), stop, stop).any()
    for key, value in (("travel_m", -0.07 - PAST_STOP_LIMIT_M - 1e-3),
                       ("travel_m", 0.07 + PAST_STOP_LIMIT_M + 1e-3),
                       ("body_velocity_m_s", BODY_SPEED_LIMIT_M_S + 0.1),
                       ("travel_rate_m_s", WHEEL_SPEED_LIMIT_M_S + 0.1)):  # fmt: skip
        assert runaways(ok | {key: np.array([value])}, np.zeros(1), stop, stop).all(), key
    assert runaways(ok, np.array([2e6]), stop, stop).all()


@pytest.mark.slow
def test_the_roughest_roads_diverge_because_of_the_road_not_the_controller():
    """With the rest command held the cars diverge as often as with random actions; at half
    the physics step more often, not less: not an integration error."""
    d = divergence_causes("reduced_valve", n_cars=64, n_steps=64 * 400)
    frac = list(d["diverged_fraction"].values())
    assert frac[0] > 0.03
    assert abs(frac[1] - frac[0]) < 0.05
    assert frac[2] >= frac[0] - 0.02
    assert d["cause"].startswith("the road")
    assert d["road_rate_rms_m_s"] > WHEEL_SPEED_LIMIT_M_S
