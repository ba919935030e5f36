"""Ride comfort and road holding measures.

* ISO 2631-1 frequency weighting Wk (vertical, seated), with the filter
  parameters of ISO 2631-1:1997 Annex A / ISO 8041: weighted RMS, VDV, crest
  factor, and the comfort label of Annex C.
* Band RMS for the seed paper's bands (below 2 Hz, 2-6 Hz, above).
* Suspension travel, dynamic tyre load, lift-off, hydraulic energy.

Every function refuses NaN or infinite input with a ValueError.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import signal as sps

from suspension import _validate as v

#: Wk parameters (ISO 2631-1:1997 Table A.2): band limits, a-v transition, upward step.
WK_PARAMS = {
    "f1": 0.4,
    "f2": 100.0,
    "f3": 12.5,
    "f4": 12.5,
    "Q4": 0.63,
    "f5": 2.37,
    "Q5": 0.91,
    "f6": 3.35,
    "Q6": 0.91,
}

#: The seed paper's frequency bands, Hz.
SEED_BANDS_HZ = {"0-2Hz": (0.0, 2.0), "2-6Hz": (2.0, 6.0), "6-20Hz": (6.0, 20.0)}


def _wk_analog() -> tuple[np.ndarray, np.ndarray]:
    """Numerator and denominator of Wk(s), highest power first."""
    p = WK_PARAMS
    w1, w2, w3, w4, w5, w6 = (2 * math.pi * p[k] for k in ("f1", "f2", "f3", "f4", "f5", "f6"))
    q1 = q2 = 1 / math.sqrt(2)
    # band limiting: high-pass at f1, low-pass at f2 (2nd-order Butterworth each)
    num = np.polymul([1, 0, 0], [w2**2])
    den = np.polymul([1, w1 / q1, w1**2], [1, w2 / q2, w2**2])
    # acceleration-velocity transition
    num = np.polymul(num, np.array([1, w3]) * (w4**2 / w3))
    den = np.polymul(den, [1, w4 / p["Q4"], w4**2])
    # upward step: (1 + p/(Q5 w5) + (p/w5)^2) / (1 + p/(Q6 w6) + (p/w6)^2) (w5/w6)^2
    num = np.polymul(num, [1, w5 / p["Q5"], w5**2])
    den = np.polymul(den, [1, w6 / p["Q6"], w6**2])
    return num, den


def wk_gain(frequency_Hz: np.ndarray | float) -> np.ndarray | float:
    """|Wk(j 2 pi f)|, the ISO 2631-1 weighting's gain at ``frequency_Hz``."""
    num, den = _wk_analog()
    s = 2j * math.pi * np.asarray(frequency_Hz, dtype=float)
    return np.abs(np.polyval(num, s) / np.polyval(den, s))[()]


def wk_filter(accel_m_s2: np.ndarray, fs_Hz: float) -> np.ndarray:
    """Apply the Wk weighting to an acceleration record.

    The analog Wk of ISO 2631-1 Annex A by the bilinear transform, not prewarped
    (the env's online filter, :func:`envs.core.wk_sos`, is designed the same way);
    at 1 kHz its gain is within 0.12 % of the standard's up to 20 Hz. The sample
    rate must be at least 250 Hz so that the 100 Hz band limit is represented.
    """
    a = v.signal("accel_m_s2", accel_m_s2)
    fs = v.positive("fs_Hz", fs_Hz)
    if fs < 250.0:
        raise ValueError(f"fs_Hz must be >= 250 for the Wk weighting, got {fs_Hz}")
    num, den = _wk_analog()
    z, p, k = sps.tf2zpk(num, den)
    zd, pd, kd = sps.bilinear_zpk(z, p, k, fs)
    sos = sps.zpk2sos(zd, pd, kd)
    return sps.sosfilt(sos, a)


def rms(x: np.ndarray) -> float:
    """Root mean square."""
    a = v.signal("x", x)
    return float(np.sqrt(np.mean(a * a)))


def iso2631_wk_rms(accel_m_s2: np.ndarray, fs_Hz: float) -> float:
    """Frequency-weighted RMS acceleration a_w of ISO 2631-1 (Wk), m/s^2."""
    return rms(wk_filter(accel_m_s2, fs_Hz))


def vdv(accel_m_s2: np.ndarray, fs_Hz: float) -> float:
    """Vibration dose value ``(int a_w^4 dt)^(1/4)``, m/s^1.75 (ISO 2631-1, 6.3.2)."""
    aw = wk_filter(accel_m_s2, fs_Hz)
    return float((np.sum(aw**4) / fs_Hz) ** 0.25)


def crest_factor(accel_m_s2: np.ndarray, fs_Hz: float) -> float:
    """Peak over RMS of the weighted acceleration (ISO 2631-1, 6.2.1)."""
    aw = wk_filter(accel_m_s2, fs_Hz)
    r = rms(aw)
    if r == 0.0:
        raise ValueError("crest_factor: the weighted acceleration is identically zero")
    return float(np.max(np.abs(aw)) / r)


#: Comfort reactions of ISO 2631-1 Annex C, by a_w upper limit (m/s^2). The
#: standard's ranges overlap; each label here holds up to the next one's
#: geometric middle.
COMFORT_LABELS = (
    (0.315, "not uncomfortable"),
    (0.63, "a little uncomfortable"),
    (1.0, "fairly uncomfortable"),
    (1.6, "uncomfortable"),
    (2.5, "very uncomfortable"),
    (math.inf, "extremely uncomfortable"),
)


def comfort_label(aw_rms_m_s2: float) -> str:
    """ISO 2631-1 Annex C comfort reaction for a weighted RMS acceleration."""
    a = v.non_negative("aw_rms_m_s2", aw_rms_m_s2)
    for upper, label in COMFORT_LABELS:
        if a < upper:
            return label
    raise AssertionError("unreachable")


def band_rms(signal: np.ndarray, fs_Hz: float, f_lo_Hz: float, f_hi_Hz: float) -> float:
    """RMS of the part of ``signal`` between ``f_lo_Hz`` (inclusive) and ``f_hi_Hz``.

    From the record's discrete Fourier transform by Parseval's theorem:
    an ideal band-pass, exact for tones on the frequency grid. The mean is
    excluded unless ``f_lo_Hz`` is 0.
    """
    x = v.signal("signal", signal)
    fs = v.positive("fs_Hz", fs_Hz)
    lo = v.non_negative("f_lo_Hz", f_lo_Hz)
    hi = v.positive("f_hi_Hz", f_hi_Hz)
    if hi <= lo:
        raise ValueError(f"f_hi_Hz must exceed f_lo_Hz ({lo}), got {hi}")
    if hi > 0.5 * fs:
        raise ValueError(
            f"f_hi_Hz must be at most the Nyquist frequency ({0.5 * fs:g} Hz at fs_Hz = {fs:g}), "
            f"got {hi}"
        )
    n = x.size
    spec = np.fft.rfft(x)
    f = np.fft.rfftfreq(n, 1.0 / fs)
    power = np.abs(spec) ** 2 / n**2
    power[1:] *= 2.0  # one-sided
    if n % 2 == 0:
        power[-1] /= 2.0  # the Nyquist bin is not doubled
    sel = (f >= lo) & (f < hi)
    if lo > 0:
        sel &= f > 0
    return float(np.sqrt(np.sum(power[sel])))


def seed_band_rms(signal: np.ndarray, fs_Hz: float) -> dict[str, float]:
    """Band RMS in each of the seed paper's bands (:data:`SEED_BANDS_HZ`)."""
    return {k: band_rms(signal, fs_Hz, lo, hi) for k, (lo, hi) in SEED_BANDS_HZ.items()}


def travel_rms(travel_m: np.ndarray) -> float:
    """RMS suspension travel about its mean, m."""
    x = v.signal("travel_m", travel_m)
    return rms(x - x.mean())


def travel_peak(travel_m: np.ndarray) -> float:
    """Largest absolute suspension travel from the static position, m."""
    return float(np.max(np.abs(v.signal("travel_m", travel_m))))


def dynamic_tyre_load_ratio(tyre_load_N: np.ndarray, static_load_N: float) -> float:
    """RMS of the tyre load's deviation from static, over the static load."""
    f = v.signal("tyre_load_N", tyre_load_N)
    s = v.positive("static_load_N", static_load_N)
    return rms(f - s) / s


def lift_off_fraction(tyre_load_N: np.ndarray, threshold_N: float = 0.0) -> float:
    """Fraction of samples with the tyre off the road (load at or below ``threshold_N``)."""
    f = v.signal("tyre_load_N", tyre_load_N)
    return float(np.mean(f <= threshold_N))


def energy(power_W: np.ndarray, fs_Hz: float) -> float:
    """Energy of a sampled power signal (trapezoidal), J."""
    p = v.signal("power_W", power_W)
    fs = v.positive("fs_Hz", fs_Hz)
    return float(np.trapezoid(p, dx=1.0 / fs))
