"""The calibrated valve on the paper's rig reproduces the paper's figures (issue 2).

One parameter set, both experiments: the bands are those the issue sets
around the paper's values.
"""

import pytest

from suspension.rig.experiments import static_characteristic, step_response


@pytest.fixture(scope="module")
def static(rig):
    return static_characteristic(rig, peak_current_A=0.7, ramp_time_s=60.0)


@pytest.fixture(scope="module")
def step(rig, static):
    return step_response(rig, static.current_for_pressure(5e6))


def test_static_characteristic_matches_fig10(static):
    m = static.measures
    assert 0.03 <= m.dead_zone_A <= 0.07  # paper: below 0.05 A
    assert m.pressure_at_max_current_Pa == pytest.approx(9.8e6, rel=0.03)
    assert m.linearity_r2 >= 0.995
    assert 1.0 <= m.hysteresis_pct <= 4.5


def test_step_response_matches_fig5(step):
    assert 0.279 <= step.settling_time_s <= 0.341  # paper: 310 ms, 325 ms measured
    assert 4.9e6 <= step.final_pressure_Pa <= 5.1e6


def test_hysteresis_comes_from_friction_not_from_the_ramp(rig, static):
    """Halving the ramp rate must leave the hysteresis nearly unchanged."""
    slow = static_characteristic(rig, peak_current_A=0.7, ramp_time_s=120.0)
    assert slow.measures.hysteresis_pct == pytest.approx(static.measures.hysteresis_pct, abs=0.3)
