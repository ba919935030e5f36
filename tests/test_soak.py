"""A short soak: random actions on the roughest roads end runs, never silently run away."""

from benchmarks.soak import soak


def test_random_actions_on_classes_g_and_h_give_no_nan_and_no_unflagged_runaway():
    """Before the kernels checked the car's range, this very soak gave 999 unflagged
    run-away car-steps (travel to 1.9e64 m, |reward| to 3e133) and 70 NaN values."""
    counts = soak(64 * 1000, 64, "reduced_valve", seed=0, road_classes=("G", "H"),
                  speed_range_m_s=(25.0, 40.0))  # fmt: skip
    assert counts["non_finite"] == 0
    assert counts["unflagged_runaways"] == 0
    assert counts["diverged"] > 50  # it does reach the cars that used to run away unflagged
    assert counts["max_abs_reward"] < 1e6
