"""The shipped agents (``controllers/agents``): ``ppo`` and ``ppo_preview`` are sets of
training seeds (each member a controller, ``ppo@3``), ``sac`` one agent. Their cards tell
the truth: the figures a card states are what the benchmark measures, its learning curve
holds the best evaluation it states, and the sets' figures over their seeds (IQM and its
stratified bootstrap interval, :mod:`benchmarks.intervals`) are what the README claims."""

import json

import numpy as np
import pytest

from benchmarks.ride_comfort import run_suite, suites
from benchmarks.set_report import set_interval
from controllers.agents import shipped_agents, shipped_sets
from controllers.registry import build, controller_factories, every_named_controller
from envs.config import EnvConfig

AGENTS = shipped_agents()
SETS = shipped_sets()
SCENARIOS = ("iso_C_20", "iso_B_30")


def _mean(runs, scenario, controller, key):
    rs = [r for r in runs if r["scenario"] == scenario and r["controller"] == controller]
    return sum(r["metrics"][key] for r in rs) / len(rs)


def test_ppo_and_ppo_preview_are_sets_of_five_seeds_and_sac_one_agent():
    assert {"ppo", "ppo_preview"} <= set(SETS)
    for name in ("ppo", "ppo_preview"):
        assert sorted(SETS[name]) == [f"{name}@{k}" for k in range(1, 6)]
    assert "sac" in AGENTS and "sac" not in SETS
    assert set(AGENTS) <= set(controller_factories())  # each member a controller by its name
    assert {"ppo", "ppo_preview", "sac"} <= set(every_named_controller())


@pytest.mark.parametrize("name", sorted(AGENTS))
def test_each_agent_ships_its_learning_curve_holding_its_best_evaluation(name):
    folder = AGENTS[name]
    card = json.loads((folder / "card.json").read_text())
    if not (folder / "curve.json").exists():
        assert name == "sac"  # shipped before the sets carried their curves
        return
    curve = json.loads((folder / "curve.json").read_text())
    steps = np.array(curve["timesteps"])
    assert steps.size >= 10 and np.all(np.diff(steps) > 0)
    assert steps[-1] <= card["timesteps"]
    assert max(curve["eval_return_mean"]) == pytest.approx(card["best_eval_return"], abs=1e-3)


@pytest.fixture(scope="module")
def measured():
    """Passive, LQR and every shipped agent on the benchmark's random roads (full valve);
    agents that read the road ahead are run apart (their env has the preview)."""
    quick = [sc for sc in suites()["quick"] if sc.name in SCENARIOS]
    plain = [n for n in AGENTS if "preview" not in n]
    runs, _ = run_suite(quick, ["passive", "lqr", *plain], "full_valve")
    ahead = [n for n in AGENTS if "preview" in n]
    runs += [r for r in run_suite(quick, ["passive", *ahead], "full_valve")[0]
             if r["controller"] in ahead]  # fmt: skip
    return runs


@pytest.mark.parametrize("name", sorted(AGENTS))
@pytest.mark.slow
def test_the_cards_figures_are_what_the_benchmark_measures(name, measured):
    card = json.loads((AGENTS[name] / "card.json").read_text())
    for sc in SCENARIOS:
        stated = card["quick_suite"][sc]["agent"]
        for key in ("ride_index", "handling_index", "travel_rms_m", "command_rms"):
            assert _mean(measured, sc, name, key) == pytest.approx(stated[key], rel=2e-3), (sc, key)


@pytest.mark.slow
def test_no_agent_run_ends_early_and_each_set_keeps_travel_and_tyre_load(measured):
    """No run of any shipped agent ends early; each set's IQM of RMS travel over passive's at
    most 1.2 and of handling index at most 1.1, on class C at 20 m/s and B at 30 m/s (a
    member may exceed them: the set is the result)."""
    for sc in SCENARIOS:
        for name in AGENTS:
            mine = [r for r in measured if r["scenario"] == sc and r["controller"] == name]
            assert mine and not any(r["failed"] for r in mine), (sc, name)
        for name, members in SETS.items():
            travel = set_interval(measured, list(members), sc, "travel_rms_m")
            tyre = set_interval(measured, list(members), sc, "handling_index")
            assert travel.iqm <= 1.2 and tyre.iqm <= 1.1, (sc, name)


@pytest.mark.slow
def test_the_sets_ride_figures_over_their_seeds_are_the_readmes(measured):
    """``ppo`` beats passive over its seeds on both roads (IQM below 1; on class C the whole
    interval), ``ppo_preview`` rides at most 0.6x passive's; neither set beats LQR without
    preview's information (README: retrained without the true car's trim and with the pump's
    power priced, the agents lost the lead the single seed-1 agent had)."""
    ppo = {sc: set_interval(measured, list(SETS["ppo"]), sc) for sc in SCENARIOS}
    ahead = {sc: set_interval(measured, list(SETS["ppo_preview"]), sc) for sc in SCENARIOS}
    assert ppo["iso_C_20"].high < 1.0 and ppo["iso_B_30"].iqm < 1.0
    for sc in SCENARIOS:
        assert ahead[sc].high <= 0.6, sc
        lqr = _mean(measured, sc, "lqr", "ride_index") / _mean(measured, sc, "passive",
                                                               "ride_index")  # fmt: skip
        assert ppo[sc].iqm > lqr, sc  # the claim that it does not: checked, not assumed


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


def test_a_preview_agent_in_an_env_without_preview_is_refused_clearly():
    name = next(n for n in AGENTS if "preview" in n)
    policy = build(name, EnvConfig())[1]

    with pytest.raises(ValueError, match="preview_s"):
        policy.predict(np.zeros((1, policy.observation_size - 1)))
