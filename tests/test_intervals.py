"""The interquartile mean and the stratified bootstrap interval of a set of agents
(benchmarks/intervals.py), against closed forms and by simulation: the interval covers the
true IQM about as often as it says, it narrows as 1/sqrt(seeds), and stratifying by road
takes the roads' own differences out of it."""

import numpy as np
import pytest

from benchmarks.intervals import iqm, stratified_interval


def test_iqm_is_the_mean_of_the_middle_half():
    assert iqm(np.arange(1, 9)) == pytest.approx(4.5)  # (3 + 4 + 5 + 6) / 4
    assert iqm([10.0, 1.0, 2.0, 3.0, -50.0]) == pytest.approx(2.0)  # 1 cut at each end of 5
    x = np.random.default_rng(0).standard_normal(400)
    xs = np.sort(x)
    assert iqm(x) == pytest.approx(xs[100:300].mean())
    # one wild seed moves the mean, not the IQM
    assert abs(iqm(np.r_[x[:39], 1e6]) - iqm(x[:40])) < 0.2


def test_the_interval_covers_the_true_iqm_as_often_as_it_says():
    """300 sets of 10 seeds on 3 roads of different difficulty, each seed's score on a road
    the road's mean plus normal noise (sd 0.05): the population's IQM over the roads pooled
    is computed from a million draws; the 95 % interval holds it 85-99 % of the time (88 %
    measured: a percentile bootstrap of 10 seeds runs short of its nominal level, as known)."""
    rng = np.random.default_rng(1)
    roads = np.array([0.7, 0.8, 0.9])
    truth = iqm(roads + 0.05 * rng.standard_normal((1_000_000 // 3, 3)))
    hits = 0
    for k in range(300):
        s = roads + 0.05 * rng.standard_normal((10, 3))
        ci = stratified_interval(s, n_resamples=500, seed=k)
        assert ci.low <= ci.iqm <= ci.high
        hits += ci.low <= truth <= ci.high
    assert 0.85 <= hits / 300 <= 0.99


def test_the_interval_narrows_as_one_over_the_root_of_the_seeds():
    rng = np.random.default_rng(2)
    width = {}
    for n in (5, 20):
        w = [
            (lambda c: c.high - c.low)(stratified_interval(rng.normal(0.8, 0.05, (n, 3)), seed=j))
            for j in range(40)
        ]
        width[n] = np.mean(w)
    assert width[5] / width[20] == pytest.approx(2.0, rel=0.3)


def test_stratified_by_road_the_roads_differences_are_no_uncertainty():
    """Every seed scores the same on a road, the roads differ: the seeds agree, so the
    interval is the IQM itself (an unstratified bootstrap would mix the roads and widen it)."""
    s = np.tile([0.6, 0.8, 1.1], (5, 1))
    ci = stratified_interval(s)
    assert ci.low == ci.high == pytest.approx(iqm(s))
    assert ci.per_seed == pytest.approx((s[0].mean(),) * 5)


def test_one_seed_has_no_interval_and_bad_input_is_refused():
    ci = stratified_interval([[0.8, 0.9]])
    assert ci.low == ci.iqm == ci.high == pytest.approx(0.85)
    assert ci.cell() == "0.850 [0.850, 0.850]"
    for bad, match in (([0.8, 0.9], "matrix"), ([[0.8, np.nan]], "finite"),
                       (np.zeros((0, 3)), "matrix")):  # fmt: skip
        with pytest.raises(ValueError, match=match):
            stratified_interval(bad)
    with pytest.raises(ValueError, match="confidence"):
        stratified_interval([[1.0], [2.0]], confidence=1.5)
    with pytest.raises(ValueError, match="empty"):
        iqm([])
