"""Flow areas of eqs. (10)-(13), with departure 7 of docs/model.md."""

import math

import numpy as np
import pytest

from suspension.valve.geometry import land_area, poppet_area

D = 10e-3
THETA = math.radians(50.0)
CHAMFER = 0.1e-3


def test_land_closed_in_the_overlap():
    for s in (-0.2e-3, -1e-9, 0.0):
        assert land_area(s, D, THETA, CHAMFER) == 0.0


def test_land_area_is_continuous_at_both_zone_edges():
    # departure 7: measured from the end of the overlap, continuous at s = 0 and s = x.
    eps = 1e-12
    assert land_area(eps, D, THETA, CHAMFER) == pytest.approx(0.0, abs=1e-13)
    below = land_area(CHAMFER - eps, D, THETA, CHAMFER)
    above = land_area(CHAMFER + eps, D, THETA, CHAMFER)
    assert above == pytest.approx(below, rel=1e-9)


def test_land_area_slopes_are_chamfer_then_full_circumference():
    h = 1e-9
    s0 = 1e-6
    slope_chamfer = (land_area(s0 + h, D, THETA, CHAMFER) - land_area(s0, D, THETA, CHAMFER)) / h
    assert slope_chamfer == pytest.approx(math.pi * D * math.sin(THETA), rel=1e-3)
    s1 = 0.5e-3
    slope_open = (land_area(s1 + h, D, THETA, CHAMFER) - land_area(s1, D, THETA, CHAMFER)) / h
    assert slope_open == pytest.approx(math.pi * D, rel=1e-6)


def test_land_area_is_positive_and_increasing_when_open():
    s = np.linspace(1e-7, 0.8e-3, 400)
    a = np.array([land_area(x, D, THETA, CHAMFER) for x in s])
    assert np.all(a > 0) and np.all(np.diff(a) > 0)


def test_poppet_area_matches_the_cone_frustum():
    # Eq. (13): the lateral area of the frustum between seat and cone.
    alpha, dp, x = math.radians(20.0), 2.5e-3, 30e-6
    h = x * math.sin(alpha)  # gap normal to the cone
    d_mean = dp - h * math.cos(alpha)  # diameter at the gap's middle
    assert poppet_area(x, dp, alpha) == pytest.approx(math.pi * d_mean * h, rel=1e-12)
    assert poppet_area(0.0, dp, alpha) == 0.0
    assert poppet_area(-1e-6, dp, alpha) == 0.0


def test_rounded_opening_is_c1_and_exact_outside_its_corner():
    from suspension.valve.geometry import rounded_opening, rounded_opening_slope

    eps = 1e-6
    assert rounded_opening(-1e-7, eps) == 0.0 and rounded_opening(0.0, eps) == 0.0
    assert rounded_opening(5e-6, eps) == pytest.approx(5e-6 - 0.5e-6, rel=1e-12)
    for s0 in (0.0, eps):  # value and slope continuous at both corners of the ramp
        lo, hi = s0 - 1e-12, s0 + 1e-12
        assert rounded_opening(hi, eps) - rounded_opening(lo, eps) < 3e-12
        assert abs(rounded_opening_slope(hi, eps) - rounded_opening_slope(lo, eps)) < 1e-5
    s = np.linspace(-2e-6, 3e-6, 501)
    fd = np.gradient([rounded_opening(x, eps) for x in s], s)
    slope = np.array([rounded_opening_slope(x, eps) for x in s])
    assert np.max(np.abs(fd - slope)) < 0.02
