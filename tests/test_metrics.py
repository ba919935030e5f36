"""Ride metrics against published values and closed forms."""

import math

import numpy as np
import pytest

from suspension.metrics import (
    band_rms,
    comfort_label,
    crest_factor,
    dynamic_tyre_load_ratio,
    energy,
    iso2631_wk_rms,
    lift_off_fraction,
    rms,
    seed_band_rms,
    travel_peak,
    travel_rms,
    vdv,
    wk_gain,
)

#: ISO 2631-1:1997 Table 3, Wk weighting factors (x 1000), at one-third-octave centres.
ISO2631_WK_TABLE = {
    0.5: 418, 0.63: 459, 0.8: 477, 1.0: 482, 1.25: 484, 1.6: 494, 2.0: 531, 2.5: 631,
    3.15: 804, 4.0: 967, 5.0: 1039, 6.3: 1054, 8.0: 1036, 10.0: 988, 12.5: 902,
    16.0: 768, 20.0: 636, 25.0: 513, 31.5: 405, 40.0: 314,
}  # fmt: skip


@pytest.mark.parametrize(("f", "w"), sorted(ISO2631_WK_TABLE.items()))
def test_wk_gain_matches_the_published_table(f, w):
    # Table values are for the nominal band centres and rounded to 3 digits.
    assert wk_gain(f) == pytest.approx(w / 1000, rel=0.012)


@pytest.mark.parametrize("f", [0.5, 0.8, 1.25, 2.0, 4.0, 6.3, 10.0, 16.0, 25.0, 40.0])
def test_weighted_rms_of_a_sine_matches_the_weighting(f):
    fs = 1000.0
    t = np.arange(0, 40.0, 1 / fs)
    a = 1.3 * np.sin(2 * np.pi * f * t)
    assert iso2631_wk_rms(a, fs) == pytest.approx(wk_gain(f) * rms(a), rel=0.03)


def test_band_rms_separates_tones_in_different_bands():
    fs = 200.0
    t = np.arange(0, 20.0, 1 / fs)
    x = 1.0 * np.sin(2 * np.pi * 1.0 * t) + 0.5 * np.sin(2 * np.pi * 4.0 * t) + 0.2
    assert band_rms(x, fs, 0.0, 2.0) == pytest.approx(math.sqrt(0.5 + 0.04), rel=1e-9)
    assert band_rms(x, fs, 0.1, 2.0) == pytest.approx(1 / math.sqrt(2), rel=1e-9)
    assert band_rms(x, fs, 2.0, 6.0) == pytest.approx(0.5 / math.sqrt(2), rel=1e-9)
    assert band_rms(x, fs, 6.0, 20.0) < 1e-12
    bands = seed_band_rms(x, fs)
    assert set(bands) == {"0-2Hz", "2-6Hz", "6-20Hz"}


def test_vdv_and_crest_factor_of_a_sine():
    fs, f, amp, dur = 1000.0, 5.0, 2.0, 30.0
    t = np.arange(0, dur, 1 / fs)
    a = amp * np.sin(2 * np.pi * f * t)
    aw_amp = amp * wk_gain(f)
    # int (A sin)^4 dt = 3/8 A^4 T; the filter's start-up transient is short
    assert vdv(a, fs) == pytest.approx(aw_amp * (3 * dur / 8) ** 0.25, rel=0.02)
    # the peak includes the weighting filter's start-up overshoot, about 3 %
    assert crest_factor(a, fs) == pytest.approx(math.sqrt(2), rel=0.04)


def test_comfort_labels_follow_iso2631_annex_c():
    assert comfort_label(0.2) == "not uncomfortable"
    assert comfort_label(0.5) == "a little uncomfortable"
    assert comfort_label(0.8) == "fairly uncomfortable"
    assert comfort_label(1.2) == "uncomfortable"
    assert comfort_label(2.0) == "very uncomfortable"
    assert comfort_label(3.0) == "extremely uncomfortable"
    with pytest.raises(ValueError, match="aw_rms_m_s2"):
        comfort_label(-1.0)


def test_travel_tyre_and_energy_measures():
    travel = np.array([0.0, 0.01, -0.02, 0.01])
    assert travel_peak(travel) == 0.02
    assert travel_rms(travel) == pytest.approx(np.std(travel))
    load = np.array([4000.0, 5000.0, 0.0, 3000.0])
    assert dynamic_tyre_load_ratio(load, 4000.0) == pytest.approx(
        math.sqrt((0 + 1e6 + 16e6 + 1e6) / 4) / 4000.0
    )
    assert lift_off_fraction(load) == 0.25
    assert energy(np.full(101, 50.0), 100.0) == pytest.approx(50.0)


@pytest.mark.parametrize(
    "fn",
    [
        lambda x: iso2631_wk_rms(x, 1000.0),
        lambda x: band_rms(x, 1000.0, 0.0, 2.0),
        lambda x: vdv(x, 1000.0),
        lambda x: travel_rms(x),
        lambda x: dynamic_tyre_load_ratio(x, 1.0),
        lambda x: energy(x, 1000.0),
    ],
)
def test_metrics_refuse_nan(fn):
    x = np.ones(1000)
    x[10] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        fn(x)


def test_band_rms_refuses_bad_bands():
    with pytest.raises(ValueError, match="f_hi_Hz must exceed f_lo_Hz"):
        band_rms(np.ones(10), 100.0, 5.0, 2.0)
    with pytest.raises(ValueError, match="fs_Hz must be >= 250"):
        iso2631_wk_rms(np.ones(100), 100.0)


def test_the_online_wk_filter_at_the_control_rate_has_its_documented_gain_error():
    """Both Wk filters are the bilinear transform without prewarping; the docstrings say so."""
    import scipy.signal as sps

    from envs.core import wk_sos
    from suspension.metrics import wk_gain

    f = np.array([1.0, 4.0, 10.0, 16.0, 20.0])
    _, h = sps.sosfreqz(wk_sos(100.0), worN=2 * np.pi * f / 100.0)
    err = np.abs(h) / wk_gain(f) - 1.0
    assert np.all(np.abs(err[:3]) < 0.012)
    assert err[3] == pytest.approx(-0.069, abs=0.003)
    assert err[4] == pytest.approx(-0.128, abs=0.003)
    from suspension.metrics import wk_filter

    fs = 1000.0
    t = np.arange(0, 20.0, 1 / fs)
    for fk in (1.0, 10.0, 20.0):  # the offline filter: tones through it, after its transient
        y = wk_filter(np.sin(2 * np.pi * fk * t), fs)[t >= 10.0]
        assert np.sqrt(2 * np.mean(y**2)) / wk_gain(fk) == pytest.approx(1.0, abs=0.002)
