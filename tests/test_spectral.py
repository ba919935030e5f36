"""The H1 estimate against closed forms and the linearised plant; the invariant points."""

import math

import numpy as np
import pytest
import scipy.signal as sps

from suspension.spectral import h1_estimate, h1_two_input, invariant_frequencies_Hz
from suspension.vehicle.quarter_car import QuarterCarParams


def test_h1_recovers_a_known_filter_through_noise():
    rng = np.random.default_rng(0)
    fs = 100.0
    x = rng.normal(size=4000)
    b, a = sps.butter(2, 5.0, fs=fs)
    y = sps.lfilter(b, a, x) + 0.01 * rng.normal(size=x.size)
    est = h1_estimate(x, y, fs)
    _, h = sps.freqz(b, a, worN=est.frequency_Hz, fs=fs)
    sel = (est.frequency_Hz > 0.5) & (est.frequency_Hz < 8.0)
    assert np.all(est.coherence[sel] > 0.9)
    assert np.max(np.abs(np.abs(est.response[sel]) / np.abs(h[sel]) - 1)) < 0.05
    assert est.n_tapers >= 2


def test_two_input_h1_separates_correlated_inputs():
    """``y = H_a x1 + H_b x2 + noise`` with x2 partly x1 filtered (as a controller's current
    follows the road): the two-input estimate recovers both filters within 5 %; a
    single-input H1 of x1 alone is biased by x2's share, far beyond that."""
    rng = np.random.default_rng(1)
    fs, n = 100.0, 20000
    x1 = rng.normal(size=n)
    bc, ac = sps.butter(1, 2.0, fs=fs)
    x2 = 0.7 * sps.lfilter(bc, ac, x1) + rng.normal(size=n)
    ba, aa = sps.butter(2, 5.0, fs=fs)
    bb, ab = sps.cheby1(2, 1.0, 8.0, fs=fs)
    y = sps.lfilter(ba, aa, x1) + 2.0 * sps.lfilter(bb, ab, x2) + 0.02 * rng.normal(size=n)
    est = h1_two_input(x1, x2, y, fs, half_bandwidth_Hz=0.1)
    f = est.frequency_Hz
    sel = (f > 0.5) & (f < 10.0)
    true = [sps.freqz(ba, aa, worN=f, fs=fs)[1], 2.0 * sps.freqz(bb, ab, worN=f, fs=fs)[1]]
    for j in range(2):
        err = np.abs(est.response[sel, j] / true[j][sel] - 1.0)
        assert np.max(err) < 0.05, (j, np.max(err))
    assert np.all(est.trusted(0.95)[sel])
    low = (f > 0.5) & (f < 2.0)  # the inputs are correlated there, and separated
    assert np.all(est.input_coherence[low] > 0.1)
    # the same record as four runs of one experiment: their spectra pooled, the same filters
    # (within 7 %: each run's edges cut the filters' memory, a leakage the whole record has not)
    runs = h1_two_input(*(a.reshape(4, -1) for a in (x1, x2, y)), fs, half_bandwidth_Hz=0.4)
    fr = runs.frequency_Hz
    for j in range(2):
        ref = sps.freqz(*((ba, aa), (bb, ab))[j], worN=fr, fs=fs)[1] * (1.0, 2.0)[j]
        band = (fr > 0.5) & (fr < 10.0)
        assert np.max(np.abs(runs.response[band, j] / ref[band] - 1.0)) < 0.07
    assert runs.n_tapers == 4 * (int(2 * 0.4 * 50) - 1)
    single = h1_estimate(x1, y, fs, half_bandwidth_Hz=0.1)
    assert np.max(np.abs(single.response[sel] / true[0][sel] - 1.0)) > 0.3


def test_two_input_h1_marks_what_it_cannot_separate():
    rng = np.random.default_rng(2)
    x1 = rng.normal(size=2000)
    est = h1_two_input(x1, 3.0 * x1, x1 + rng.normal(size=2000), 100.0)
    assert not np.any(est.resolved) and not np.any(est.trusted(0.0))
    assert np.all(est.response == 0.0) and np.all(est.coherence == 0.0)
    with pytest.raises(ValueError, match="same shape"):
        h1_two_input(np.ones(10), np.ones(10), np.ones(11), 100.0)


def test_a_small_sweep_agrees_with_the_linearised_plant():
    """0.2 mm keeps the spool inside its overlap, where the linearisation at rest holds.

    The sweep (0.3-20 Hz over 20 s, then 2 s at rest) drives the full valve at its
    static current; its H1 estimate is within 5 % of the linearisation from 0.5 to
    15 Hz wherever the coherence is at least 0.9, with at least 10 points below 2 Hz.
    """
    from benchmarks.frequency_response import SWEEP_KW, SWEEP_TAIL_S, sweep_response
    from suspension.vehicle.layout import Y
    from suspension.vehicle.linearize import linearize
    from suspension.vehicle.plant_model import Plant

    assert SWEEP_KW["f_start_Hz"] < 0.5 and SWEEP_KW["f_end_Hz"] > 15.0 and SWEEP_TAIL_S >= 2.0
    est = sweep_response(2e-4)
    f = est.frequency_Hz
    sel = (f >= 0.5) & (f <= 15.0) & est.trusted(0.9)
    assert np.sum(sel & (f < 2.0)) >= 10
    assert np.sum(sel) >= 0.95 * np.sum((f >= 0.5) & (f <= 15.0))
    lin = linearize(Plant())
    g = lin.road_transmissibility(f[sel], Y.BODY_ACCEL) / (2j * np.pi * f[sel]) ** 2
    err = np.abs(est.response[sel]) / np.abs(g) - 1.0
    assert np.max(np.abs(err)) < 0.05


def _linear_quarter_car(car, c_N_s_m, k_N_m, f_Hz):
    """Closed-form z_body/z_road and travel/z_road of the linear 2-DOF car (no tyre damping)."""
    ms, mu, kt = car.sprung_mass_kg, car.unsprung_mass_kg, car.tyre_stiffness_N_m
    s = 2j * np.pi * f_Hz
    z = c_N_s_m * s + k_N_m
    det = (ms * s**2 + z) * (mu * s**2 + z + kt) - z**2
    zb = z * kt / det
    zu = (ms * s**2 + z) * kt / det
    return zb, zb - zu


def test_the_invariant_points_hold_for_any_suspension():
    car = QuarterCarParams()
    inv = invariant_frequencies_Hz(car)
    assert inv["body_accel"] == pytest.approx(
        math.sqrt(car.tyre_stiffness_N_m / car.unsprung_mass_kg) / (2 * math.pi)
    )
    body, travel = [], []
    for c, k in ((500.0, 2e4), (3000.0, 2e4), (8000.0, 4e4)):
        b, _ = _linear_quarter_car(car, c, k, inv["body_accel"])
        _, t = _linear_quarter_car(car, c, k, inv["travel"])
        body.append(abs(b))
        travel.append(abs(t))
    assert np.ptp(body) < 1e-9 * max(body)
    assert np.ptp(travel) < 1e-9 * max(travel)
    # and away from it the suspension does matter
    b1, _ = _linear_quarter_car(car, 500.0, 2e4, 0.8 * inv["body_accel"])
    b2, _ = _linear_quarter_car(car, 8000.0, 2e4, 0.8 * inv["body_accel"])
    assert abs(abs(b1) - abs(b2)) > 0.01 * abs(b1)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"x": np.ones(3), "y": np.ones(4), "fs_Hz": 100.0}, "same length"),
        ({"x": [1.0, np.nan, 2.0], "y": np.ones(3), "fs_Hz": 100.0}, "x"),
        ({"x": np.ones(100), "y": np.ones(100), "fs_Hz": -1.0}, "fs_Hz"),
        (
            {"x": np.ones(100), "y": np.ones(100), "fs_Hz": 100.0, "half_bandwidth_Hz": 100.0},
            "half_bandwidth_Hz",
        ),
    ],
)
def test_bad_input_is_refused(kwargs, name):
    with pytest.raises(ValueError, match=name):
        h1_estimate(**kwargs)
