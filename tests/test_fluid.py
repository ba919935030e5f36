"""The orifice law and the compressibility rule (docs/model.md, departure 1)."""

import math

import numpy as np
import pytest

from suspension.fluid import (
    P_ATM_PA,
    effective_bulk_modulus,
    orifice_flow,
    smooth_pos,
    transition_pressure,
)

RHO = 880.0
CD = 0.7
AREA = 7.07e-8
DP_CR = 1.5e3


@pytest.mark.parametrize("dp", [1e5, 1e6, 5e6, 1e7])
def test_orifice_turbulent_limit_matches_square_root_law_on_both_sides(dp):
    # departure 1: Q = Cd A sign(dp) sqrt(2 |dp| / rho); the regularisation is
    # (1 + (dp_cr/dp)^2)^(-1/4) away from it.
    expected = CD * AREA * math.sqrt(2.0 * dp / RHO)
    rel = 0.26 * (DP_CR / dp) ** 2  # first-order size of the laminar correction
    assert orifice_flow(CD, AREA, dp, RHO, DP_CR) == pytest.approx(expected, rel=rel)
    assert orifice_flow(CD, AREA, -dp, RHO, DP_CR) == pytest.approx(-expected, rel=rel)


def test_orifice_is_odd_real_and_monotone_through_zero():
    dp = np.linspace(-2e4, 2e4, 2001)
    q = np.array([orifice_flow(CD, AREA, x, RHO, DP_CR) for x in dp])
    assert np.all(np.isfinite(q))
    np.testing.assert_allclose(q, -q[::-1], rtol=0, atol=1e-20)
    assert np.all(np.diff(q) > 0)
    assert orifice_flow(CD, AREA, 0.0, RHO, DP_CR) == 0.0


def test_orifice_slope_at_zero_is_finite_and_laminar():
    # Below dp_cr the law is linear: dQ/ddp -> Cd A sqrt(2/rho) / sqrt(dp_cr).
    h = 1e-3
    slope = (orifice_flow(CD, AREA, h, RHO, DP_CR) - orifice_flow(CD, AREA, -h, RHO, DP_CR)) / (
        2 * h
    )
    assert slope == pytest.approx(CD * AREA * math.sqrt(2.0 / RHO) / math.sqrt(DP_CR), rel=1e-6)


def test_transition_pressure_is_the_critical_reynolds_number():
    d, nu, re = 0.3e-3, 32e-6, 12.0
    dp = transition_pressure(CD, d, RHO, nu, re)
    velocity = CD * math.sqrt(2.0 * dp / RHO)
    assert velocity * d / nu == pytest.approx(re, rel=1e-12)


def test_bulk_modulus_without_air_is_the_oils():
    assert effective_bulk_modulus(5e6, 1.8e9, 0.0, 1.4) == 1.8e9


def test_bulk_modulus_with_air_against_the_gas_law():
    # Closed form at a pressure where the smoothing floor is inactive.
    beta, a, n, p = 1.8e9, 0.01, 1.0, 1e6
    p_abs = p + P_ATM_PA
    theta = a * P_ATM_PA / p_abs
    expected = beta * (1 + theta) / (1 + theta * beta / (n * p_abs))
    # (the smooth floor shifts p_abs by eps^2 / (4 p_abs) = 0.2 Pa: 2e-7 relative)
    assert effective_bulk_modulus(p, beta, a, n) == pytest.approx(expected, rel=1e-6)


def test_bulk_modulus_vanishes_towards_zero_absolute_pressure():
    # The rule for pressures below tank: no chamber can be pulled below vacuum.
    values = [effective_bulk_modulus(p, 1.8e9, 0.002, 1.4) for p in (5e6, 0.0, -0.09e6, -0.2e6)]
    assert values[0] > 1.5e9
    assert values[0] > values[1] > values[2] > values[3] > 0.0
    assert values[3] < 1e-3 * values[0]


def test_smooth_pos_is_within_half_eps_of_max():
    x = np.linspace(-1, 1, 101)
    s = np.array([smooth_pos(v, 1e-2) for v in x])
    assert np.max(np.abs(s - np.maximum(x, 0))) <= 0.5e-2 + 1e-15


def test_bulk_modulus_and_slope_together_equal_them_apart():
    from suspension.fluid import (
        effective_bulk_modulus,
        effective_bulk_modulus_and_slope,
        effective_bulk_modulus_slope,
    )

    for p in (-0.1e6, -0.05e6, 0.0, 3e4, 1e6, 5e6, 2e7):
        for air in (0.0, 0.002, 0.02):
            b, s = effective_bulk_modulus_and_slope(p, 1.8e9, air, 1.4)
            assert b == effective_bulk_modulus(p, 1.8e9, air, 1.4)
            assert s == pytest.approx(effective_bulk_modulus_slope(p, 1.8e9, air, 1.4), rel=1e-12)
