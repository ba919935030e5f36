"""Every tuned default is a converged optimum of the tuning criterion.

At each controller's defaults, every parameter is moved one finest step either way
(a factor :data:`controllers.tuning.FINEST_STEP`, clipped to its named limit) and
the criterion (:func:`controllers.tuning.objectives`: the ride index, or the handling
index for groundhook and both for hybrid, on the tuning roads, penalised beyond the
travel and tyre-load margin) measured for all of them in one batch: no neighbour
may be better. A parameter that rests on a bound must rest on one the code names.
"""

import pytest

from controllers import tuning

STEP = tuning.FINEST_STEP


@pytest.mark.parametrize("name", list(tuning.specs()))
@pytest.mark.slow
def test_the_defaults_are_a_converged_optimum(name):
    make, start, key = tuning.specs()[name]
    limits = tuning.LIMITS.get(name, {})
    cands, moves = [start], []
    for p, v in start.items():
        lim = limits.get(p)
        for f in (1 / STEP, STEP):
            x = v * f if lim is None else min(max(v * f, lim.low), lim.high)
            if x != v:
                cands.append(start | {p: x})
                moves.append((p, x))
        if lim is not None and v in (lim.low, lim.high):
            assert lim.why, (name, p)
    values = tuning.objectives([make(**c) for c in cands], key)
    assert values[0] < float("inf"), f"{name}'s defaults end a run early or fail"
    better = [(m, round(val, 4)) for m, val in zip(moves, values[1:], strict=True)
              if val < values[0] - 1e-3]  # fmt: skip
    assert not better, f"{name} at {start} ({values[0]:.4f}) is beaten by {better}"
