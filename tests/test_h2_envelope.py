"""The report's bound is one: the H2 envelope over weights, its command inside the range.

Random weight sets off the envelope's grid are designed and predicted on the same road: none
beats the envelope at its own travel by more than the grid's resolution (a few per cent),
no point of the envelope needs more command than the range allows, and it claims nothing
beyond its last design.
"""

from __future__ import annotations

import numpy as np
import pytest

from benchmarks.ride_comfort import envelope_command_limit
from controllers.design_choice import design_model_for
from controllers.estimation import road_velocity_intensity
from controllers.h2 import ScoreWeights, ShapedDesign, cached_envelope, envelope_at
from controllers.lqg import DESIGN_REGULATION
from suspension.actuators import make_actuator
from suspension.vehicle.corner import PlantParams

DT = 0.01
#: How much a design off the grid may undercut the envelope (its grid's resolution).
GRID_RESOLUTION = 0.03


@pytest.fixture(scope="module")
def envelope():
    car = PlantParams()
    model = design_model_for(make_actuator("full_valve"), car, DT, DESIGN_REGULATION)
    q = road_velocity_intensity("C", 20.0)
    limit = envelope_command_limit("full_valve", car)
    return model, q, limit, cached_envelope(model, DT, q, limit)


def test_no_envelope_point_needs_more_command_than_the_range(envelope):
    _, _, limit, env = envelope
    assert limit == pytest.approx(0.125)  # half the valve's +-0.25 A delta range
    assert len(env) >= 10
    assert all(p["command_rms"] <= limit for p in env)
    travel = [p["travel_rms_m"] for p in env]
    ride = [p["ride_index"] for p in env]
    assert travel == sorted(travel) and ride == sorted(ride, reverse=True)  # a Pareto set
    pts = [(t, r) for t, r in zip(travel, ride, strict=True)]
    assert (
        envelope_at(pts, travel[-1] * 1.01) is None and envelope_at(pts, travel[0] * 0.99) is None
    )


@pytest.mark.slow
def test_no_weight_set_beats_the_envelope_at_its_travel(envelope):
    model, q, limit, env = envelope
    pts = [(p["travel_rms_m"], p["ride_index"]) for p in env]
    rng = np.random.default_rng(7)
    worst, tried = 0.0, 0
    for _ in range(60):
        w = ScoreWeights(
            travel_ref_m=float(np.exp(rng.uniform(np.log(1.5e-3), np.log(0.3)))),
            command_ref=float(np.exp(rng.uniform(np.log(0.02), np.log(1.0)))),
            tyre_ref_N=float(np.exp(rng.uniform(np.log(5e2), np.log(5e4)))),
            height_ref_m_s=float(np.exp(rng.uniform(np.log(0.02), np.log(1.0)))),
            band_2_6_weight=float(np.exp(rng.uniform(np.log(0.4), np.log(2.5)))),
        )
        try:
            p = ShapedDesign(model, w, DT).predicted(q)
        except (RuntimeError, ValueError):
            continue
        bound = envelope_at(pts, p["travel_rms_m"])
        if p["command_rms"] > limit or bound is None:
            continue
        tried += 1
        worst = max(worst, 1.0 - p["ride_index"] / bound)
    assert tried >= 10, tried
    assert worst <= GRID_RESOLUTION, f"a design {100 * worst:.1f} % below the envelope"
