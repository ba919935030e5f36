"""A result over training seeds: interquartile mean and a stratified bootstrap interval.

An RL agent's figure is a distribution over the seeds it was trained with, not one run's
number (Agarwal et al., "Deep reinforcement learning at the edge of the statistical
precipice", NeurIPS 2021: the method of their ``rliable`` library, which does not import
here: its dependency ``arch`` fails against pandas 3). For a set of agents, the scores are
a matrix: a row per training seed, a column per road (a scenario's road seed, or a
scenario and road seed when several scenarios are pooled), each the agent's ride index
over passive's on the same road.

- :func:`iqm`: the interquartile mean of every score, the mean of the middle half
  (``scipy.stats.trim_mean`` cutting a quarter at each end, as ``rliable``): robust to one
  failed seed, less noisy than the median.
- :func:`stratified_interval`: its 95 % percentile bootstrap interval, stratified by road
  (each road a stratum, its training seeds resampled with replacement within it,
  ``rliable``'s stratified bootstrap), by ``scipy.stats.bootstrap`` with one sample per
  road (scipy resamples each sample on its own). The interval is over the training seeds:
  what another set of seeds would give on these roads.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats

#: The interval's confidence and the bootstrap's resamples (rliable's default is 2 000).
CONFIDENCE = 0.95
N_RESAMPLES = 2000


def iqm(scores, axis: int | None = None) -> float | np.ndarray:
    """The interquartile mean of ``scores`` (all of them, or along ``axis``)."""
    x = np.asarray(scores, dtype=float)
    if x.size == 0:
        raise ValueError("iqm: scores is empty")
    if not np.all(np.isfinite(x)):
        raise ValueError("iqm: scores must be finite")
    if axis is None:
        return float(stats.trim_mean(x.ravel(), 0.25))
    return stats.trim_mean(x, 0.25, axis=axis)


@dataclass(frozen=True)
class SetInterval:
    """A set's IQM with its interval, and each training seed's mean over the roads."""

    iqm: float
    low: float
    high: float
    per_seed: tuple[float, ...]

    def cell(self, fmt: str = ".3f") -> str:
        """``0.812 [0.790, 0.840]``."""
        return f"{self.iqm:{fmt}} [{self.low:{fmt}}, {self.high:{fmt}}]"


def stratified_interval(scores, confidence: float = CONFIDENCE,
                        n_resamples: int = N_RESAMPLES, seed: int = 0) -> SetInterval:  # fmt: skip
    """IQM of ``scores`` (training seeds x roads) and its stratified bootstrap interval
    (module docstring); one training seed gives its IQM as both ends (no interval)."""
    s = np.asarray(scores, dtype=float)
    if s.ndim != 2 or 0 in s.shape:
        raise ValueError(f"scores must be a (training seeds, roads) matrix, got shape {s.shape}")
    if not np.all(np.isfinite(s)):
        raise ValueError("scores must be finite")
    if not 0.5 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0.5, 1), got {confidence}")
    if n_resamples < 100:
        raise ValueError(f"n_resamples must be >= 100, got {n_resamples}")
    centre = float(iqm(s))
    per_seed = tuple(float(x) for x in s.mean(axis=1))
    if s.shape[0] == 1:
        return SetInterval(centre, centre, centre, per_seed)

    def statistic(*columns, axis=-1):
        return stats.trim_mean(np.concatenate(columns, axis=axis), 0.25, axis=axis)

    res = stats.bootstrap(tuple(s.T), statistic, n_resamples=n_resamples, vectorized=True,
                          paired=False, confidence_level=confidence, method="percentile",
                          rng=np.random.default_rng(seed))  # fmt: skip
    low, high = float(res.confidence_interval.low), float(res.confidence_interval.high)
    if not (np.isfinite(low) and np.isfinite(high)):  # every resample equal: no spread
        low = high = centre
    return SetInterval(centre, min(low, centre), max(high, centre), per_seed)
