"""Frequency-response estimates from records: the H1 estimator with its coherence, for one
input and for two (:func:`h1_two_input`: the road and the current together).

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
    xa = v.signal("x", x)
    ya = v.signal("y", y)
    if xa.shape != ya.shape:
        raise ValueError(f"x and y must have the same length, got {xa.size} and {ya.size}")
    f, k, (fx, fy) = _tapered_spectra([xa, ya], fs_Hz, half_bandwidth_Hz)
    sxx = np.sum(np.abs(fx) ** 2, axis=0)
    syy = np.sum(np.abs(fy) ** 2, axis=0)
    sxy = np.sum(np.conj(fx) * fy, axis=0)
    both = (sxx > 0) & (syy > 0)
    h = np.where(sxx > 0, sxy / np.where(sxx > 0, sxx, 1.0), 0.0)
    coh = np.where(both, np.abs(sxy) ** 2 / np.where(both, sxx * syy, 1.0), 0.0)
    return FrequencyResponseEstimate(f, h, np.clip(coh, 0.0, 1.0), k)


@dataclass(frozen=True)
class TwoInputEstimate:
    """A two-input H1 estimate: ``Y = H_1 X_1 + H_2 X_2 + N`` with ``H = S_xx^-1 S_xy``.

    ``response`` is (n_f, 2): the gain from each input with the other's contribution taken
    out (what a single-input H1 cannot do when both inputs drive the output);
    ``coherence`` the multiple coherence ``S_yx S_xx^-1 S_xy / S_yy`` (the share of the
    output's power at that frequency that the two inputs explain linearly);
    ``input_coherence`` the ordinary coherence between the two inputs (near 1: they cannot
    be told apart there); ``resolved``: frequencies where both inputs carry power and are
    not too coherent to separate (elsewhere response and coherence are 0).
    """

    frequency_Hz: np.ndarray
    response: np.ndarray
    coherence: np.ndarray
    input_coherence: np.ndarray
    resolved: np.ndarray
    n_tapers: int

    def trusted(self, min_coherence: float = 0.8) -> np.ndarray:
        """Resolved frequencies whose multiple coherence is at least ``min_coherence``."""
        return self.resolved & (
            self.coherence >= v.in_range("min_coherence", min_coherence, 0.0, 1.0)
        )


#: Above this coherence between the two inputs, :func:`h1_two_input` does not separate them.
MAX_INPUT_COHERENCE = 0.99


def _tapered_spectra(records: list[np.ndarray], fs_Hz: float, half_bandwidth_Hz: float):
    """The multitaper spectra of records of one length (:func:`h1_estimate`): ``(f, K,
    [(K, n_f) per record])``; a record of shape (R, n), R runs of one experiment, gives
    (R, K, n_f)."""
    from scipy.signal.windows import dpss

    n = records[0].shape[-1]
    duration = n / v.positive("fs_Hz", fs_Hz)
    w = v.in_range("half_bandwidth_Hz", half_bandwidth_Hz, 1.5 / duration, 20.0 / duration)
    nw = w * duration
    k = max(2, int(2 * nw) - 1)
    tapers = dpss(n, nw, k)
    spectra = [np.fft.rfft(tapers * (r - r.mean(axis=-1, keepdims=True))[..., None, :], axis=-1)
               .reshape((*r.shape[:-1], k, -1)) for r in records]  # fmt: skip
    return np.fft.rfftfreq(n, 1.0 / fs_Hz), k, spectra


def _runs(name: str, x) -> np.ndarray:
    """A record (n,) as one run, or (R, n) runs, each :func:`~suspension._validate.signal`."""
    a = np.asarray(x, dtype=float)
    if a.ndim == 2:
        return np.stack([v.signal(f"{name}[{i}]", r) for i, r in enumerate(a)])
    return v.signal(name, a)[None, :]


def h1_two_input(
    x1: np.ndarray, x2: np.ndarray, y: np.ndarray, fs_Hz: float, half_bandwidth_Hz: float = 0.15
) -> TwoInputEstimate:
    """Two-input H1 frequency responses from ``x1`` and ``x2`` to ``y``, multitaper.

    The cross-spectral matrices are averaged over the Slepian tapers as in
    :func:`h1_estimate` (Bendat and Piersol, *Random Data*, 4th ed., ch. 7: multiple-input
    systems): ``S_xx`` (2 x 2), ``S_xy`` (2,), ``H = S_xx^-1 S_xy``. Unbiased by the other
    input when the inputs are partly correlated, as a road and a controller's current are.

    Parameters
    ----------
    x1, x2, y : ndarray
        Input and output records, one length, finite: (n,), or (R, n) for R runs of one
        experiment (their spectra pooled, as more tapers).
    fs_Hz : float
        Sample rate, Hz.
    half_bandwidth_Hz : float
        Half-bandwidth of the tapers, Hz (:func:`h1_estimate`).
    """
    recs = [_runs(name, r) for name, r in (("x1", x1), ("x2", x2), ("y", y))]
    if not recs[0].shape == recs[1].shape == recs[2].shape:
        raise ValueError("x1, x2 and y must have the same shape, got "
                         f"{recs[0].shape}, {recs[1].shape} and {recs[2].shape}")  # fmt: skip
    f, k, spectra = _tapered_spectra(recs, fs_Hz, half_bandwidth_Hz)
    f1, f2, fy = (a.reshape(-1, f.size) for a in spectra)  # runs and tapers pooled
    s11 = np.sum(np.abs(f1) ** 2, axis=0)
    s22 = np.sum(np.abs(f2) ** 2, axis=0)
    s12 = np.sum(np.conj(f1) * f2, axis=0)
    s1y = np.sum(np.conj(f1) * fy, axis=0)
    s2y = np.sum(np.conj(f2) * fy, axis=0)
    syy = np.sum(np.abs(fy) ** 2, axis=0)
    power = (s11 > 0) & (s22 > 0)
    c12 = np.where(power, np.abs(s12) ** 2 / np.where(power, s11 * s22, 1.0), 1.0)
    resolved = power & (c12 <= MAX_INPUT_COHERENCE) & (syy > 0)
    det = np.where(resolved, s11 * s22 - np.abs(s12) ** 2, 1.0)
    h1 = np.where(resolved, (s22 * s1y - s12 * s2y) / det, 0.0)
    h2 = np.where(resolved, (s11 * s2y - np.conj(s12) * s1y) / det, 0.0)
    explained = np.real(np.conj(s1y) * h1 + np.conj(s2y) * h2)
    coh = np.where(resolved, explained / np.where(resolved, syy, 1.0), 0.0)
    return TwoInputEstimate(f, np.stack([h1, h2], axis=1), np.clip(coh, 0.0, 1.0),
                            np.clip(c12, 0.0, 1.0), resolved, k * recs[0].shape[0])  # fmt: skip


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
