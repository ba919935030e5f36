"""The shipped agents (``controllers/agents``): controllers by name, and their cards tell
the truth: the figures a card states are what the benchmark measures, and they meet the
targets the agents are shipped for (issue 13) against passive and LQR on the same roads."""

import json

import pytest

from benchmarks.ride_comfort import run_suite, suites
from controllers.agents import shipped_agents
from controllers.registry import build, controller_factories
from envs.config import EnvConfig

AGENTS = shipped_agents()
SCENARIOS = ("iso_C_20", "iso_B_30")


def _mean(runs, scenario, controller, key):
    rs = [r for r in runs if r["scenario"] == scenario and r["controller"] == controller]
    return sum(r["metrics"][key] for r in rs) / len(rs)


def test_a_ppo_agent_one_of_sac_or_td3_and_a_preview_agent_are_shipped():
    names = set(AGENTS)
    assert "ppo" in names and ({"sac", "td3"} & names) and any("preview" in n for n in names)
    assert names <= set(controller_factories())  # each a controller by its name


@pytest.fixture(scope="module")
def measured():
    """Passive, LQR and every shipped agent on the benchmark's random roads (full valve);
    agents that read the road ahead are run apart (their env has the preview)."""
    quick = [sc for sc in suites()["quick"] if sc.name in SCENARIOS]
    plain = [n for n in AGENTS if "preview" not in n]
    runs, _ = run_suite(quick, ["passive", "lqr", *plain], "full_valve")
    for n in AGENTS:
        if "preview" in n:
            runs += [r for r in run_suite(quick, ["passive", n], "full_valve")[0]
                     if r["controller"] == n]  # fmt: skip
    return runs


@pytest.mark.parametrize("name", sorted(AGENTS))
@pytest.mark.slow
def test_the_cards_figures_are_what_the_benchmark_measures(name, measured):
    card = json.loads((AGENTS[name] / "card.json").read_text())
    for sc in SCENARIOS:
        stated = card["quick_suite"][sc]["agent"]
        for key in ("ride_index", "handling_index", "travel_rms_m", "command_rms"):
            assert _mean(measured, sc, name, key) == pytest.approx(stated[key], rel=2e-3), (sc, key)


#: The agents shipped as beating the classical controllers (sac is shipped as the
#: off-policy baseline it is: 1.04x and 1.10x passive after 1 M steps, README).
BEAT_CLASSICAL = ("ppo", "ppo_preview")


@pytest.mark.parametrize("name", sorted(AGENTS))
@pytest.mark.slow
def test_every_shipped_agent_keeps_the_car_within_the_travel_and_tyre_constraints(name, measured):
    """No run ends early; RMS travel at most 1.2x and handling index at most 1.1x passive's,
    on class C at 20 m/s and B at 30 m/s."""
    for sc in SCENARIOS:
        mine = [r for r in measured if r["scenario"] == sc and r["controller"] == name]
        assert mine and not any(r["failed"] for r in mine), sc
        passive = {k: _mean(measured, sc, "passive", k) for k in ("handling_index", "travel_rms_m")}
        assert _mean(measured, sc, name, "travel_rms_m") <= 1.2 * passive["travel_rms_m"], sc
        assert _mean(measured, sc, name, "handling_index") <= 1.1 * passive["handling_index"], sc


@pytest.mark.parametrize("name", BEAT_CLASSICAL)
@pytest.mark.slow
def test_the_ppo_agents_beat_passive_and_lqr_within_the_constraints(name, measured):
    """Ride index below passive's and LQR's (LQR's information: the sensors; a preview
    agent's target is 0.6 of passive's), RMS travel at most 1.2x and handling index at most
    1.1x passive's, no run ended early, on class C at 20 m/s and B at 30 m/s."""
    assert name in AGENTS
    for sc in SCENARIOS:
        mine = [r for r in measured if r["scenario"] == sc and r["controller"] == name]
        assert mine and not any(r["failed"] for r in mine), sc
        assert all(r["preview_s"] == (0.5 if "preview" in name else 0.0) for r in mine)
        passive = {k: _mean(measured, sc, "passive", k)
                   for k in ("ride_index", "handling_index", "travel_rms_m")}  # fmt: skip
        ride = _mean(measured, sc, name, "ride_index")
        assert ride < _mean(measured, sc, "lqr", "ride_index"), sc
        assert ride <= (0.6 if "preview" in name else 1.0) * passive["ride_index"], sc
        assert _mean(measured, sc, name, "travel_rms_m") <= 1.2 * passive["travel_rms_m"], sc
        assert _mean(measured, sc, name, "handling_index") <= 1.1 * passive["handling_index"], sc


@pytest.mark.parametrize("name", sorted(AGENTS))
@pytest.mark.slow
def test_every_agent_is_on_or_above_the_design_models_h2_envelope(name, measured):
    """The best a linear full-state controller reaches on the design model over all weights,
    its command in range (with 0.5 s of preview for an agent that reads the road ahead),
    where the envelope reaches the agent's travel."""
    from benchmarks.ride_comfort import h2_fronts
    from controllers.h2 import envelope_at
    from suspension.vehicle.corner import PlantParams

    quick = [sc for sc in suites()["quick"] if sc.name in SCENARIOS]
    fronts = h2_fronts(quick, "full_valve", PlantParams())
    for sc in SCENARIOS:
        plain, ahead = fronts[sc].values()
        front = ahead if "preview" in name else plain
        travel = _mean(measured, sc, name, "travel_rms_m")
        bound = envelope_at(front, travel)
        assert bound is None or _mean(measured, sc, name, "ride_index") >= bound, sc


@pytest.mark.slow
def test_the_best_agent_without_preview_is_at_most_0_9_of_passive(measured):
    plain = [n for n in AGENTS if "preview" not in n]
    for sc in SCENARIOS:
        best = min(_mean(measured, sc, n, "ride_index") for n in plain)
        assert best <= 0.9 * _mean(measured, sc, "passive", "ride_index"), sc


def test_a_preview_agent_in_an_env_without_preview_is_refused_clearly():
    name = next(n for n in AGENTS if "preview" in n)
    policy = build(name, EnvConfig())[1]
    import numpy as np

    with pytest.raises(ValueError, match="preview_s"):
        policy.predict(np.zeros((1, policy.observation_size - 1)))
