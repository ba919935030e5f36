"""Roads: ISO 8608 spectra, reproducibility, events, the registry."""

import numpy as np
import pytest
from scipy import signal as sps

from suspension.road import (
    ROADS,
    Bump,
    Pothole,
    RandomRoad,
    SineSweep,
    Sinusoid,
    Step,
    iso8608,
    iso8608_class_bounds,
    make_road,
)


@pytest.mark.parametrize("road_class", list("ABCDE"))
def test_iso8608_psd_falls_in_its_class_band(road_class):
    dx = 0.05
    z = iso8608(road_class, 5000.0, dx, seed=7)
    n, gd = sps.welch(z, fs=1.0 / dx, nperseg=2**14)
    band = (n >= 0.03) & (n <= 2.0)
    gd0_est = np.median(gd[band] * (n[band] / 0.1) ** 2)
    lo, hi = iso8608_class_bounds(road_class)
    assert lo < gd0_est < hi
    # and the waviness is the standard's w = 2
    slope = np.polyfit(np.log(n[band]), np.log(gd[band]), 1)[0]
    assert slope == pytest.approx(-2.0, abs=0.1)


def test_iso8608_is_reproducible_by_seed():
    a = iso8608("C", 200.0, 0.1, seed=3)
    b = iso8608("C", 200.0, 0.1, seed=3)
    c = iso8608("C", 200.0, 0.1, seed=4)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)
    assert a.shape == (2000,)


def test_iso8608_variance_is_the_integral_of_its_psd():
    # sum of Gd(n) dn over the band = variance (Parseval), for one realisation exactly
    length, dx = 1000.0, 0.05
    z = iso8608("B", length, dx, seed=0)
    n = np.fft.rfftfreq(round(length / dx), dx)
    band = (n >= 0.011) & (n <= 2.83)
    expected = np.sum(64e-6 * (n[band] / 0.1) ** -2) / length
    assert np.var(z) == pytest.approx(expected, rel=1e-9)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"road_class": "Z"}, "road_class must be one of"),
        ({"dx_m": 0.0}, "dx_m must be > 0"),
        ({"dx_m": -0.1}, "dx_m must be > 0"),
        ({"length_m": -5.0}, "length_m must be > 0"),
    ],
)
def test_iso8608_refuses_bad_input(kwargs, match):
    args = {"road_class": "C", "length_m": 100.0, "dx_m": 0.1, "seed": 0} | kwargs
    with pytest.raises(ValueError, match=match):
        iso8608(**args)


def test_non_positive_speed_is_refused():
    with pytest.raises(ValueError, match="speed_m_s must be > 0"):
        RandomRoad("C", speed_m_s=0.0, length_m=100.0)
    with pytest.raises(ValueError, match="speed_m_s must be > 0"):
        Bump(speed_m_s=-1.0)


ROAD_CASES = [
    RandomRoad("D", 15.0, 200.0, 0.05, 2),
    Bump(0.05, 0.5, 10.0, 0.2),
    Pothole(depth_m=0.04, length_m=0.6, speed_m_s=8.0, start_s=0.1),
    Step(0.03, 0.1, 5.0, 0.3),
    Sinusoid(0.01, 5.0, 10.0),
    SineSweep(0.005, 0.5, 20.0, 5.0),
]


@pytest.mark.parametrize("road", ROAD_CASES, ids=lambda r: type(r).__name__)
def test_road_rate_is_the_derivative_of_its_elevation(road):
    t = np.linspace(0.05, 4.0, 4001)
    h = 1e-6
    fd = (road.elevation(t + h) - road.elevation(t - h)) / (2 * h)
    scale = np.max(np.abs(fd)) + 1e-12
    assert np.max(np.abs(road.rate(t) - fd)) < 1e-4 * scale


def test_event_shapes():
    b = Bump(0.05, 0.5, 10.0, 0.2)
    assert b.elevation(0.2 + 0.025) == pytest.approx(0.05)
    assert b.elevation(0.1) == 0.0 and b.elevation(0.3) == 0.0
    assert Pothole(depth_m=0.04, length_m=0.5, speed_m_s=10.0, start_s=0.2).elevation(
        0.225
    ) == pytest.approx(-0.04)
    s = Step(0.03, 0.1, 5.0, 0.3)
    assert s.elevation(0.0) == 0.0 and s.elevation(1.0) == pytest.approx(0.03)
    sw = SineSweep(0.005, 0.5, 20.0, 10.0)
    assert sw.frequency_at(0.0) == pytest.approx(0.5)
    assert sw.frequency_at(10.0) == pytest.approx(20.0)
    assert Sinusoid.at_frequency(0.01, 4.0, 20.0).frequency_Hz == pytest.approx(4.0)


def test_registry_rejects_unknown_names_and_keywords():
    assert set(ROADS) >= {"iso8608", "bump", "pothole", "step", "sinusoid", "sine_sweep"}
    with pytest.raises(ValueError, match="unknown road 'cobbles'; roads are bump, flat"):
        make_road("cobbles")
    with pytest.raises(TypeError, match=r"unknown keyword\(s\) \['hieght_m'\]"):
        make_road("bump", hieght_m=0.1)
    assert make_road("bump", height_m=0.1).height_m == 0.1
