"""Controllers: their interface, their physics, and that they do what they are for."""

import gymnasium as gym
import numpy as np
import pytest

import envs  # noqa: F401
from controllers import LQR, Groundhook, Hybrid, Passive, Skyhook
from controllers.base import Sensors
from envs.config import EnvConfig
from envs.evaluation import score
from envs.observation import N_SENSOR_OBS
from suspension.actuators import ACTUATORS
from suspension.actuators.valve_force_map import ValveForceMap
from suspension.reduced.valve import ReducedValveParams
from suspension.vehicle.corner import PlantParams

REDUCED_C = {"actuator": "reduced_valve", "road_classes": ("C",), "speed_range_m_s": (20.0, 20.0)}


@pytest.fixture(scope="module")
def cfg():
    return EnvConfig()


def test_sb3_evaluate_policy_runs_a_classical_controller():
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.monitor import Monitor

    env = Monitor(gym.make("ActiveSuspension-v0", **REDUCED_C, episode_s=1.0))
    cfg = EnvConfig(**REDUCED_C, episode_s=1.0)
    mean, std = evaluate_policy(Skyhook(cfg), env, n_eval_episodes=2)
    assert np.isfinite(mean) and mean < 0 and np.isfinite(std)


def test_valve_map_inverts_the_static_characteristic(cfg):
    vm = Passive(cfg).realiser
    assert isinstance(vm, ValveForceMap)
    rv = ReducedValveParams.from_full(PlantParams())
    assert vm.realise(0.0, 0.0) == pytest.approx(vm.rest_command)
    for f in (-800.0, 300.0, 1500.0):
        i = vm.realise(f, 0.0)
        assert rv.set_pressure_Pa(i) == pytest.approx(vm.p_static_Pa + f / vm.area_m2, rel=1e-9)
    low = rv.rising_table()[0][0]
    assert vm.realise(-1e6, 0.0) == pytest.approx(low)  # saturates, never extrapolates


def test_a_force_actuator_takes_the_force_demand_itself_within_its_limit():
    c = Passive(EnvConfig(actuator="force_lag"))
    lim = c.command.high
    assert c.command.low == -lim and c.command.unit == "N"
    np.testing.assert_allclose(c.realiser.realise([-500.0, 1200.0], 0.0), [-500.0, 1200.0])
    assert c.realiser.realise(10 * lim, 0.0) == lim
    # the default limit: what the valve can deliver at the strut about rest
    car = PlantParams()
    p0 = car.static_pressure_Pa
    up = car.supply.relief_cracking_pressure_Pa - p0
    assert lim == pytest.approx(car.strut.piston_area_m2 * min(up, p0))


@pytest.mark.parametrize("actuator", sorted(ACTUATORS))
def test_every_controller_runs_on_every_actuator_or_refuses_it_by_name(actuator):
    """A controller needing what the actuator lacks (a design model, the sealed plant)
    refuses it with a message naming both; every other one drives it."""
    from controllers import CONTROLLERS
    from controllers.base import unmet

    kw = {"actuator": actuator, "episode_s": 0.3, "fade_in_s": 0.3, "road_classes": ("C",)}
    env = gym.make("ActiveSuspension-v0", **kw)
    for name, make in CONTROLLERS.items():
        why = unmet(name, make.requires, actuator, getattr(make, "runs_on_actuator", None))
        if why:
            with pytest.raises(ValueError, match=f"{name} needs .* the actuator '{actuator}'"):
                make(EnvConfig(**kw))
            if hasattr(make, "runs_on_actuator"):  # sealed: it says where it runs
                assert make.runs_on_actuator in why
            continue
        ctrl = make(EnvConfig(**kw))
        run_env = env
        if getattr(ctrl, "preview", None):  # it reads the road ahead: an env that gives it
            pkw = kw | {"preview_s": ctrl.preview[0], "preview_points": ctrl.preview[1]}
            ctrl, run_env = make(EnvConfig(**pkw)), gym.make("ActiveSuspension-v0", **pkw)
        obs, _ = run_env.reset(seed=1)
        for _ in range(30):
            action, _ = ctrl.predict(obs)
            assert action.shape == (1,) and np.all(np.abs(action) <= 1.0), name
            obs, r, te, _, info = run_env.step(action)
            assert np.isfinite(r) and not info["diverged"] and not te, (name, actuator)


def _sensors(v_body=0.0, rate=0.0):
    one = np.array([0.0])
    return Sensors(one, one, np.array([rate]), one, one, np.array([v_body]), one, one)


def test_skyhook_and_groundhook_push_the_right_way(cfg):
    plant = cfg
    sky = Skyhook(plant, height_hold=False)
    rest = sky.realiser.rest_command
    start = np.array([True])
    assert sky.act(_sensors(v_body=0.2), start)[0] < rest  # body rising: less strut force
    assert sky.act(_sensors(v_body=-0.2), start)[0] > rest
    ground = Groundhook(plant, height_hold=False)
    # wheel moving up (v_wheel = v_body - rate > 0): the damper to ground pulls the wheel down,
    # so the strut pushes harder
    assert ground.act(_sensors(v_body=0.0, rate=-0.2), start)[0] > rest
    hyb = Hybrid(plant, alpha=1.0, height_hold=False)
    np.testing.assert_allclose(hyb.act(_sensors(0.1), start), sky.act(_sensors(0.1), start))


def test_bad_gains_are_refused(cfg):
    with pytest.raises(ValueError, match="c_sky_N_s_m"):
        Skyhook(cfg, c_sky_N_s_m=-1.0)
    with pytest.raises(ValueError, match="alpha"):
        Hybrid(cfg, alpha=1.5)
    with pytest.raises(ValueError, match="current_ref_A"):
        LQR(cfg, current_ref_A=0.0)


@pytest.mark.parametrize("actuator", ["full_valve", "force_lag", "ideal_force"])
def test_lqr_closed_loop_is_stable_and_its_design_model_has_the_car_modes(actuator):
    lqr = LQR(EnvConfig(actuator=actuator))
    assert np.all(np.real(lqr.closed_loop_poles) < 0)
    f = np.abs(np.linalg.eigvals(lqr.model.A)) / (2 * np.pi)
    # a body mode near 1 Hz and a wheel hop near sqrt(k_t / m_u) / 2 pi = 11 Hz
    assert np.any((f > 0.7) & (f < 1.5))
    car = PlantParams().car
    assert np.any(np.abs(f - np.sqrt(car.tyre_stiffness_N_m / car.unsprung_mass_kg) / (2 * np.pi))
                  < 1.5)  # fmt: skip


def test_predict_takes_single_and_batched_observations(cfg):
    c = Passive(cfg)
    obs = np.zeros(N_SENSOR_OBS, dtype=np.float32)
    a, state = c.predict(obs)
    assert a.shape == (1,) and state is None
    a, _ = c.predict(np.zeros((5, N_SENSOR_OBS)), episode_start=np.ones(5, dtype=bool))
    assert a.shape == (5, 1)
    want = c.action_map.to_action(c.realiser.rest_command, c.rest_command)
    np.testing.assert_allclose(a, want, atol=1e-6)
    assert abs(want) < 1e-4  # delta actions: passive at rest is (nearly) action 0


def test_skyhook_and_lqr_lower_the_0_2_hz_band_on_the_reduced_car():
    cfg = EnvConfig(**REDUCED_C)
    res = score([Passive(cfg), Skyhook(cfg), LQR(cfg)], REDUCED_C, [7, 8], 6.0)
    p, sky, lqr = (r["accel_band_rms_m_s2"]["0-2Hz"] for r in res)
    assert sky < 0.85 * p and lqr < 0.85 * p


def test_an_installed_packages_entry_point_names_a_controller(monkeypatch):
    from importlib.metadata import EntryPoint

    from controllers import registry
    from controllers.classical import Skyhook

    ep = EntryPoint(name="their_skyhook", value="controllers.classical:Skyhook",
                    group=registry.ENTRY_POINT_GROUP)  # fmt: skip
    monkeypatch.setattr(
        registry, "entry_points", lambda group: [ep] if group == registry.ENTRY_POINT_GROUP else []
    )
    assert "their_skyhook" in registry.controller_factories()
    name, ctrl = registry.build("their_skyhook", EnvConfig())
    assert name == "their_skyhook" and isinstance(ctrl, Skyhook)
    name, ctrl = registry.build("controllers.classical:Hybrid", EnvConfig())
    assert type(ctrl).__name__ == "Hybrid"
    with pytest.raises(ValueError, match="without a predict"):
        registry.build("copy:copy", EnvConfig())  # returns the config itself
