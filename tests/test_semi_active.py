"""The actuator contract, proved on a fifth actuator and on a toy one from outside the registry."""

from __future__ import annotations

import importlib
import sys

import numpy as np
import pytest
from test_actuators import check_flags_a_car_that_left_physics, check_rests_at_its_rest_state

from benchmarks import ride_report
from benchmarks.ride_comfort import run_suite, suites
from controllers import CONTROLLERS
from controllers.base import unmet
from envs.config import EnvConfig
from envs.vector import ActiveSuspensionVectorEnv
from suspension.actuators import make_actuator
from suspension.actuators.semi_active import DamperRealiser, SemiActive


def test_the_damper_never_puts_energy_in_and_keeps_its_range():
    """Whatever it is commanded, the damper's power into the suspension is never positive
    (F = -c v_rel, c >= 0) and its damping stays within [c_min, c_max]."""
    env = ActiveSuspensionVectorEnv(16, actuator="semi_active", road_classes=("D",),
                                    speed_range_m_s=(20.0, 20.0), episode_s=3.0)  # fmt: skip
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    model = SemiActive()
    for _ in range(250):
        _, _, _, _, info = env.step(rng.uniform(-1, 1, (16, 1)))
        assert np.all(info["hydraulic_power_W"] <= 1e-12)
        c = info["actuator_state"]
        assert np.all((c >= model.c_min - 1e-9) & (c <= model.c_max + 1e-9))


def test_a_force_demand_becomes_the_nearest_damping():
    r = DamperRealiser(SemiActive().command(None), 1000.0)
    # opposing the motion: c = -F / v_rel, clipped to the range
    np.testing.assert_allclose(r.realise([-500.0, 500.0, -1e5], [0.5, -0.25, 1.0]),
                               [1000.0, 2000.0, 4000.0])  # fmt: skip
    # pushing with the motion, or no motion: the least damping
    np.testing.assert_allclose(r.realise([500.0, 100.0], [0.5, 0.0]), [100.0, 100.0])


@pytest.mark.slow
def test_skyhook_on_the_damper_beats_passive_on_class_c():
    """The clipped-optimal semi-active skyhook against the damper held at its passive
    setting, on the quick suite's ISO C at 20 m/s (3 seeds)."""
    sc = [s for s in suites()["quick"] if s.name == "iso_C_20"]
    runs, _ = run_suite(sc, ["passive", "skyhook"], "semi_active")
    sky = ride_report.stats(runs, "skyhook", "iso_C_20")["mean"]["ride_index"]
    passive = ride_report.stats(runs, "passive", "iso_C_20")["mean"]["ride_index"]
    assert sky < 0.97 * passive


@pytest.mark.parametrize("name", ["lqr", "lqg", "hinf", "preview", "sealed"])
def test_what_cannot_drive_a_damper_refuses_it_naming_both(name):
    with pytest.raises(ValueError, match=f"{name} needs .*'semi_active'.*damping"):
        CONTROLLERS[name](EnvConfig(actuator="semi_active"))


def test_an_agent_trained_on_a_valve_refuses_the_damper():
    from controllers.registry import controller_factories

    why = r"ppo@1 needs to supply power.*'semi_active' \(its command sets damping.*'reduced_valve'"
    with pytest.raises(ValueError, match=why):
        controller_factories()["ppo@1"](EnvConfig(actuator="semi_active"))


TOY = '''
"""A user's actuators, in a module of their own: not in the registry's source."""
from suspension.actuators.base import Capabilities
from suspension.actuators.force_lag import ForceLag
from suspension.actuators.semi_active import SemiActive


class StiffForce(ForceLag):
    name = "toy_force"
    capabilities = Capabilities(commands="force", supplies_power=True, design_model="force")

    def __init__(self):
        super().__init__(bandwidth_Hz=25.0, force_limit_N=2500.0)


class SoftDamper(SemiActive):
    name = "toy_damper"

    def __init__(self):
        super().__init__(c_min_N_s_m=300.0, c_max_N_s_m=2500.0, c_passive_N_s_m=800.0)
'''


@pytest.fixture
def toy(tmp_path, monkeypatch):
    (tmp_path / "my_actuators.py").write_text(TOY)
    monkeypatch.syspath_prepend(str(tmp_path))
    yield importlib.import_module("my_actuators")
    sys.modules.pop("my_actuators", None)


def test_a_toy_actuator_from_a_users_module_passes_the_checks_and_meets_the_controllers(toy):
    for cls in (toy.StiffForce, toy.SoftDamper):
        model = cls()
        check_rests_at_its_rest_state(model)
        check_flags_a_car_that_left_physics(model, "V_BODY", 25.0)
        cfg = dict(actuator=model, episode_s=0.5, fade_in_s=0.5, road_classes=("C",))
        env = ActiveSuspensionVectorEnv(1, **cfg)
        for name in ("passive", "skyhook", "lqr", "lqg"):
            why = unmet(name, CONTROLLERS[name].requires, model)
            if why:  # the damper: no design model, refused by name
                assert model.capabilities.design_model is None
                with pytest.raises(ValueError, match=f"{name} needs .*'{model.name}'"):
                    CONTROLLERS[name](EnvConfig(**cfg))
                continue
            ctrl = CONTROLLERS[name](EnvConfig(**cfg))
            obs, _ = env.reset(seed=2)
            for _ in range(50):
                obs, r, term, _, _ = env.step(ctrl.predict(obs)[0])
                assert np.isfinite(r).all() and not term.any(), (name, model.name)
    # the model-based controller designs on the toy force actuator's own lag
    lqr = CONTROLLERS["lqr"](EnvConfig(actuator=toy.StiffForce()))
    assert make_actuator(lqr.actuator).design_lag_s() == pytest.approx(1 / (2 * np.pi * 25.0))
