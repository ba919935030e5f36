"""Frequency-response estimates from records: the H1 estimator with its coherence.

Used by the ride-comfort report's transmissibility from the road sweep, and by
the tests that hold it against the linearised plant.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from suspension import _validate as v
from suspension.vehicle.quarter_car import QuarterCarParams


@dataclass(frozen=True)
class FrequencyResponseEstimate:
    """An H1 estimate ``H(f) = S_xy / S_xx`` with its coherence ``|S_xy|^2 / (S_xx S_yy)``."""

    frequency_Hz: np.ndarray
    response: np.ndarray  # complex, output unit per input unit
    coherence: np.ndarray  # in [0, 1]
    n_tapers: int

    def trusted(self, min_coherence: float = 0.9) -> np.ndarray:
        """Mask of the frequencies whose coherence is at least ``min_coherence``."""
        return self.coherence >= v.in_range("min_coherence", min_coherence, 0.0, 1.0)


def h1_estimate(
    x: np.ndarray, y: np.ndarray, fs_Hz: float, half_bandwidth_Hz: float = 0.15
) -> FrequencyResponseEstimate:
    """H1 frequency response from input ``x`` to output ``y``, multitaper over the whole record.

    Each of ``K = 2 N W - 1`` Slepian (DPSS) tapers of time-half-bandwidth
    ``N W = T half_bandwidth_Hz`` spans the whole record (``T`` long), and the
    cross- and auto-spectra are averaged over them (Thomson 1982): the record
    is used to its last sample (Welch's fixed hop drops the tail: for a sweep,
    its highest frequencies), a system's ringing stays inside the record that
    caused it, and the ``K`` estimates give the coherence. Record a sweep from
    rest to rest (a quiet tail after it) for an estimate free of leakage.

    Parameters
    ----------
    x, y : ndarray
        Input and output records, same length, finite.
    fs_Hz : float
        Sample rate, Hz.
    half_bandwidth_Hz : float
        Half-bandwidth ``W`` of the tapers, Hz: the estimate is smoothed over
        ``+-W``; ``N W`` must lie in [1.5, 20] (2 to 39 tapers).

    Returns
    -------
    FrequencyResponseEstimate
        On the record's own frequency grid (spacing ``1 / T``).
    """
    from scipy.signal.windows import dpss

    xa = v.signal("x", x)
    ya = v.signal("y", y)
    if xa.shape != ya.shape:
        raise ValueError(f"x and y must have the same length, got {xa.size} and {ya.size}")
    fs = v.positive("fs_Hz", fs_Hz)
    duration = xa.size / fs
    w = v.in_range("half_bandwidth_Hz", half_bandwidth_Hz, 1.5 / duration, 20.0 / duration)
    nw = w * duration
    k = max(2, int(2 * nw) - 1)
    tapers = dpss(xa.size, nw, k)
    fx = np.fft.rfft(tapers * (xa - xa.mean()), axis=1)
    fy = np.fft.rfft(tapers * (ya - ya.mean()), axis=1)
    sxx = np.sum(np.abs(fx) ** 2, axis=0)
    syy = np.sum(np.abs(fy) ** 2, axis=0)
    sxy = np.sum(np.conj(fx) * fy, axis=0)
    both = (sxx > 0) & (syy > 0)
    h = np.where(sxx > 0, sxy / np.where(sxx > 0, sxx, 1.0), 0.0)
    coh = np.where(both, np.abs(sxy) ** 2 / np.where(both, sxx * syy, 1.0), 0.0)
    f = np.fft.rfftfreq(xa.size, 1.0 / fs)
    return FrequencyResponseEstimate(f, h, np.clip(coh, 0.0, 1.0), k)


def invariant_frequencies_Hz(car: QuarterCarParams) -> dict[str, float]:
    """The quarter car's invariant points (Hedrick and Butsuen 1990), Hz.

    Whatever force acts between body and wheel, the body acceleration's
    response to the road is fixed at the wheel's hop frequency with the body
    held, ``sqrt(k_t / m_u)``, and the travel's and the tyre load's at the
    frequency of the whole corner on its tyre, ``sqrt(k_t / (m_s + m_u))``
    (tyre damping neglected).
    """
    kt, ms, mu = car.tyre_stiffness_N_m, car.sprung_mass_kg, car.unsprung_mass_kg
    wheel = math.sqrt(kt / mu) / (2 * math.pi)
    corner = math.sqrt(kt / (ms + mu)) / (2 * math.pi)
    return {"body_accel": wheel, "travel": corner, "tyre_load": corner}
