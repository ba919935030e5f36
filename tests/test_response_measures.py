"""Settling, overshoot, dead zone, linearity, hysteresis on signals with known answers."""

import math

import numpy as np
import pytest

from suspension.rig.response_measures import (
    NotSettledError,
    fit_line,
    overshoot_pct,
    settling_time,
    static_measures,
)


def test_settling_time_of_a_first_order_lag_is_tau_ln_50():
    tau, t0 = 0.08, 0.05
    t = np.linspace(0, 2.0, 200_001)
    y = 5e6 * (1 - np.exp(-np.clip(t - t0, 0, None) / tau))
    y[-1] = 5e6  # the final value the criterion refers to
    assert settling_time(t, y, t0) == pytest.approx(tau * math.log(50), rel=1e-4)


def test_overshoot_of_a_second_order_step_matches_the_closed_form():
    zeta, wn = 0.3, 2 * math.pi * 10
    t = np.linspace(0, 3, 300_001)
    wd = wn * math.sqrt(1 - zeta**2)
    y = 1 - np.exp(-zeta * wn * t) * (
        np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * t)
    )
    expected = 100 * math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))
    assert overshoot_pct(y, 0.0) == pytest.approx(expected, rel=1e-4)


def test_a_signal_still_ringing_is_not_called_settled():
    t = np.linspace(0, 1, 10_001)
    y = 5 + 0.5 * np.sin(2 * math.pi * 25 * t)
    with pytest.raises(NotSettledError, match="not settled"):
        settling_time(t, y, 0.0)


def test_measures_refuse_nan():
    t = np.linspace(0, 1, 11)
    y = np.ones(11)
    y[3] = np.nan
    with pytest.raises(ValueError, match="signal contains NaN"):
        settling_time(t, y, 0.0)


def test_static_measures_of_a_known_characteristic():
    # Dead zone 0.05 A at 0.4 MPa, gain 14 MPa/A, falling branch 0.2 MPa higher.
    i = np.linspace(0, 0.7, 701)
    up = np.maximum(0.4e6, 0.4e6 + 14e6 * (i - 0.05))
    down = np.maximum(0.4e6, up + 0.2e6)
    down[-1] = up[-1]
    m = static_measures(i, up, i[::-1], down[::-1])
    assert m.dead_zone_A == pytest.approx(0.05, abs=1e-9)
    assert m.gain_Pa_per_A == pytest.approx(14e6, rel=1e-9)
    assert m.linearity_r2_up == pytest.approx(1.0, abs=1e-12)
    full_scale = up[-1]
    assert m.hysteresis_pct == pytest.approx(0.2e6 / full_scale * 100, rel=1e-3)
    assert m.pressure_at_max_current_Pa == full_scale


def test_linearity_r2_drops_for_a_curved_characteristic():
    x = np.linspace(0, 1, 101)
    assert fit_line(x, 3 * x + 1).r2 == pytest.approx(1.0, abs=1e-12)
    assert fit_line(x, x**3).r2 < 0.9
