"""The ActiveSuspension environments: checkers, seeding, batching, robustness, copies, SB3."""

import copy
import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest

import envs
from envs.active_suspension import ActiveSuspensionEnv
from envs.config import EnvConfig
from envs.core import REWARD_TERMS, wk_sos
from envs.observation import OBS_SLOT
from envs.sb3 import SB3VecEnv
from envs.vector import ActiveSuspensionVectorEnv
from suspension.actuators import ACTUATORS as REGISTRY
from suspension.vehicle.plant import state_names

FAST = {"actuator": "reduced_valve", "episode_s": 2.0}
ACTUATORS = tuple(REGISTRY)  # every registered actuator goes through the checkers


def make(**kw):
    return gym.make("ActiveSuspension-v0", **(FAST | kw))


@pytest.mark.parametrize("actuator", ACTUATORS)
def test_gymnasium_and_sb3_checkers_pass_without_warnings(actuator):
    from gymnasium.utils.env_checker import check_env as gym_check
    from stable_baselines3.common.env_checker import check_env as sb3_check

    episode = 0.5 if actuator == "full_valve" else 2.0
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gym_check(make(actuator=actuator, episode_s=episode).unwrapped)
        sb3_check(make(actuator=actuator, episode_s=episode, preview_s=0.5,
                       sensor_noise=0.01).unwrapped)  # fmt: skip


def test_make_vec_uses_the_native_vector_env():
    venv = gym.make_vec("ActiveSuspension-v0", num_envs=3,
                        vectorization_mode="vector_entry_point", **FAST)  # fmt: skip
    assert isinstance(venv, ActiveSuspensionVectorEnv)
    obs, _ = venv.reset(seed=0)
    assert obs.shape == (3, venv.single_observation_space.shape[0])


def rollout_scalar(env, seed, actions):
    obs, _ = env.reset(seed=seed)
    rows = [(obs, 0.0, False, False)]
    for a in actions:
        obs, r, te, tr, _ = env.step(a)
        rows.append((obs, r, te, tr))
        if te or tr:
            obs, _ = env.reset()
            rows.append((obs, 0.0, False, False))  # what the vector env returns next
    return rows


@pytest.mark.parametrize("actuator", ACTUATORS)
@pytest.mark.slow
def test_same_seed_same_actions_same_everything_and_sub_env_k_equals_a_scalar_env(actuator):
    rng = np.random.default_rng(5)
    n_envs, seed = 3, 11
    # 2 s episodes (0.5 s on the costly full valve): the run crosses an autoreset
    episode = 0.5 if actuator == "full_valve" else 2.0
    n_steps = round(1.15 * episode / 0.01)
    actions = rng.uniform(-1, 1, (n_steps, n_envs, 1))
    kw = FAST | {"actuator": actuator, "episode_s": episode, "sensor_noise": 0.02,
                 "vehicle_randomisation": 0.1, "preview_s": 0.3}  # fmt: skip
    venv = ActiveSuspensionVectorEnv(n_envs, **kw)
    obs0, _ = venv.reset(seed=seed)
    vec = [obs0]
    vec_r = []
    for a in actions:
        o, r, te, tr, _ = venv.step(a)
        vec.append(o)
        vec_r.append(r)
    vec, vec_r = np.array(vec), np.array(vec_r)
    for k in range(n_envs):
        env = ActiveSuspensionEnv(**kw)
        obs, _ = env.reset(seed=seed + k)
        np.testing.assert_array_equal(obs, vec[0, k])
        pending = False
        for j, a in enumerate(actions[:, k]):
            if pending:
                obs, _ = env.reset()
                r = 0.0
                pending = False
            else:
                obs, r, te, tr, _ = env.step(a)
                pending = te or tr
            np.testing.assert_array_equal(obs, vec[j + 1, k], err_msg=f"env {k} step {j}")
            assert r == vec_r[j, k]
    # the same seed again: the same numbers
    venv2 = ActiveSuspensionVectorEnv(n_envs, **kw)
    np.testing.assert_array_equal(venv2.reset(seed=seed)[0], vec[0])
    for j, a in enumerate(actions[:20]):
        np.testing.assert_array_equal(venv2.step(a)[0], vec[j + 1])


def test_random_policy_50000_steps_over_mixed_roads_stays_finite_and_in_space():
    n_envs = 50
    venv = ActiveSuspensionVectorEnv(
        n_envs, actuator="reduced_valve", episode_s=2.0, road_classes=("A", "B", "C", "D", "E"),
        speed_range_m_s=(5.0, 40.0), vehicle_randomisation=0.2, sensor_noise=0.05, preview_s=0.5,
    )  # fmt: skip
    space = venv.single_observation_space
    obs, _ = venv.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(1000):
        obs, r, _te, _tr, info = venv.step(rng.uniform(-1.5, 1.5, (n_envs, 1)))
        assert np.all(np.isfinite(obs)) and np.all(np.isfinite(r))
        assert np.all(obs >= space.low) and np.all(obs <= space.high)
        assert not info["diverged"].any()


def test_full_valve_env_runs_a_rough_episode_without_diverging():
    env = make(actuator="full_valve", road_classes=("D",), speed_range_m_s=(15.0, 15.0),
               episode_s=1.5)  # fmt: skip
    env.reset(seed=0)
    for _ in range(150):
        _, r, _te, tr, info = env.step(np.array([-0.14]))
        assert not info["diverged"] and np.isfinite(r)
    assert tr


def test_actions_are_clipped_and_nan_is_refused():
    env = make(action_mode="absolute")
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([5.0]))
    assert info["command"] == pytest.approx(0.8)
    _, _, _, _, info = env.step(np.array([-5.0]))
    assert info["command"] == 0.0
    env = make()  # delta: +-1 is the rest current +- 0.25 A
    env.reset(seed=0)
    rest = env.unwrapped.core.rest_command[0]
    _, _, _, _, info = env.step(np.array([5.0]))
    assert info["command"] == pytest.approx(rest + 0.25)
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([np.nan]))
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([np.inf]))


def test_info_carries_state_signals_and_every_reward_term():
    env = make(reward_weights={"ride": 2.0, "power": 0.0})
    env.reset(seed=1)
    _, r, _, _, info = env.step(np.array([0.3]))
    assert info["state"].shape == (len(state_names()),)
    assert set(info["reward_terms"]) == set(REWARD_TERMS)
    w = env.unwrapped.config.reward_weights
    assert r == pytest.approx(-sum(w[k] * v for k, v in info["reward_terms"].items()))
    assert info["body_accel_m_s2"] == pytest.approx(info["body_accel_m_s2"])
    assert 0 < info["strut_pressure_Pa"] < 2e7


def test_configuration_is_validated():
    with pytest.raises(TypeError, match="not_a_keyword"):
        make(not_a_keyword=1)
    with pytest.raises(ValueError, match="control_period_s"):
        make(control_period_s=0.0105)  # not a multiple of the 2 ms step
    with pytest.raises(ValueError, match="actuator"):
        make(actuator="magic")
    with pytest.raises(TypeError, match="actuator='full_valve'"):
        make(valve_model="full")  # gone: the error names its replacement
    with pytest.raises(ValueError, match="car"):
        make(car=42)
    with pytest.raises(ValueError, match="does not exist"):
        make(car="no/such/car.toml")
    with pytest.raises(ValueError, match="road_classes"):
        make(road_classes=("Z",))
    with pytest.raises(ValueError, match="reward_weights"):
        make(reward_weights={"speed": 1.0})
    with pytest.raises(ValueError, match="sensor_noise"):
        EnvConfig(sensor_noise=-0.1)


def test_a_named_road_every_episode():
    kw = {"height_m": 0.05, "length_m": 0.5, "speed_m_s": 10.0, "start_s": 0.5}
    env = make(road="bump", road_kwargs=kw)
    env.reset(seed=0)
    peak = 0.0
    for _ in range(100):
        _, _, _te, _, info = env.step(np.array([-0.14]))
        peak = max(peak, abs(info["body_accel_m_s2"]))
    assert peak > 1.0  # the bump is felt


def test_termination_on_a_hard_bump_stop_strike():
    kw = {"height_m": 0.1, "speed_m_s": 20.0, "start_s": 0.3, "rise_length_m": 0.05}
    env = make(road="step", road_kwargs=kw, fade_in_s=0.0)
    env.reset(seed=0)
    for _ in range(200):
        _, _, te, _tr, info = env.step(np.array([-1.0]))
        if te:
            break
    assert te and info["travel_m"] <= -0.07


def test_pickle_and_deepcopy_continue_identically():
    env = make(sensor_noise=0.01).unwrapped
    env.reset(seed=3)
    for _ in range(10):
        env.step(np.array([0.1]))
    for copier in (lambda e: pickle.loads(pickle.dumps(e)), copy.deepcopy):
        clone = copier(env)
        for _ in range(5):
            a, b = env.step(np.array([0.2]))[0], clone.step(np.array([0.2]))[0]
            np.testing.assert_array_equal(a, b)
    venv = ActiveSuspensionVectorEnv(2, **FAST)
    venv.reset(seed=0)
    twin = pickle.loads(pickle.dumps(venv))
    np.testing.assert_array_equal(venv.step(np.zeros((2, 1)))[0], twin.step(np.zeros((2, 1)))[0])


def test_render_rgb_array():
    env = make(render_mode="rgb_array", preview_s=0.5)
    env.reset(seed=0)
    img = env.render()
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3
    assert len(np.unique(img.reshape(-1, 3), axis=0)) >= 4  # sky, road, wheel, body, strut
    with pytest.raises(ValueError, match="render_mode"):
        ActiveSuspensionEnv(render_mode="ascii", **FAST)


def test_online_wk_filter_matches_the_weighting_gain():
    from scipy.signal import sosfreqz

    from suspension.metrics import wk_gain

    sos = wk_sos(100.0)
    f = np.array([1.0, 4.0, 8.0])
    _, h = sosfreqz(sos, worN=f, fs=100.0)
    np.testing.assert_allclose(np.abs(h), wk_gain(f), rtol=0.05)


def test_sb3_adapter_resets_ended_envs_and_reports_terminal_observations():
    venv = SB3VecEnv(4, actuator="reduced_valve", episode_s=0.1, fade_in_s=0.1)
    venv.seed(7)
    obs = venv.reset()
    for _k in range(10):
        obs, _r, dones, infos = venv.step(np.zeros((4, 1)))
    assert dones.all()
    for info in infos:
        assert info["TimeLimit.truncated"]
        assert info["terminal_observation"].shape == obs[0].shape


def test_ppo_trains_saves_reloads_and_runs_on_the_batched_reduced_env(tmp_path):
    from stable_baselines3 import PPO

    venv = SB3VecEnv(16, actuator="reduced_valve", episode_s=2.0)
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=256, n_epochs=2, seed=0, verbose=0)
    model.learn(2048)
    model.save(tmp_path / "ppo")
    loaded = PPO.load(tmp_path / "ppo")
    obs = venv.reset()
    actions, _ = loaded.predict(obs, deterministic=True)
    assert actions.shape == (16, 1)
    np.testing.assert_array_equal(actions, model.predict(obs, deterministic=True)[0])


def test_full_state_of_the_reduced_env_keeps_its_valve_states_unsaturated():
    """The spool position and the pilot's play centre are scaled to their own ranges."""
    from envs.core import N_SENSOR_OBS, OBS_CLIP
    from suspension.reduced.plant import PILOT_PLAY, SPOOL

    env = ActiveSuspensionEnv(actuator="reduced_valve", full_state=True, road_classes=("D",),
                              speed_range_m_s=(20.0, 20.0), episode_s=2.0)  # fmt: skip
    obs, _ = env.reset(seed=3)
    cols = {name: [] for name in ("spool", "play")}
    rng = np.random.default_rng(0)
    for _ in range(150):
        obs, *_ = env.step(rng.uniform(-0.2, 0.2, size=1).astype(np.float32))
        cols["spool"].append(obs[N_SENSOR_OBS + SPOOL])
        cols["play"].append(obs[N_SENSOR_OBS + PILOT_PLAY])
    for name, c in cols.items():
        c = np.abs(np.array(c))
        assert 0.01 < c.max() < OBS_CLIP, name  # it moves, and is not clipped


def test_a_car_file_reaches_the_env_and_the_fleet_is_drawn_around_it(tmp_path):
    import dataclasses

    from suspension.vehicle.car_file import load_car, save_car
    from suspension.vehicle.corner import PlantParams

    default = PlantParams()
    heavy = dataclasses.replace(default, car=dataclasses.replace(default.car, sprung_mass_kg=480.0))
    path = tmp_path / "heavy.json"
    save_car(heavy, path)
    assert load_car(path) == heavy
    toml = tmp_path / "heavy.toml"
    toml.write_text("[car]\nsprung_mass_kg = 480.0\n")
    assert load_car(toml) == heavy
    for bad, match in (("[car]\nmass = 1.0\n", "unknown field"), ("[wing]\n", "unknown table")):
        toml.write_text(bad)
        with pytest.raises(ValueError, match=match):
            load_car(toml)
    # gymnasium.make, the vector env and the SB3 adapter all take it
    env = make(actuator="ideal_force", car=str(path))
    env.reset(seed=0)
    assert env.unwrapped.core.p_static[0] == pytest.approx(heavy.static_pressure_Pa)
    venv = ActiveSuspensionVectorEnv(40, actuator="ideal_force", car=heavy,
                                     payload_randomisation=0.1)  # fmt: skip
    venv.reset(seed=0)
    g, m_u = heavy.car.gravity_m_s2, heavy.car.unsprung_mass_kg
    masses = venv.core.f_static / g - m_u  # the drawn cars' own static tyre loads
    assert 0.9 * 480 <= masses.min() < masses.max() <= 1.1 * 480
    assert abs(np.mean(masses) - 480.0) < 15.0  # around the car given, not the default 400 kg
    # no free trim: every drawn car is observed about the design car's static pressure
    assert np.all(venv.core.p_static == heavy.static_pressure_Pa)
    sb3 = SB3VecEnv(2, actuator="force_lag", car=str(path))
    sb3.reset()
    assert sb3.core.p_static[0] == pytest.approx(heavy.static_pressure_Pa)


@pytest.mark.parametrize("actuator", ACTUATORS)
def test_the_action_spans_each_actuators_command_range(actuator):
    from suspension.actuators import make_actuator
    from suspension.vehicle.corner import PlantParams

    model = make_actuator(actuator)
    cmd = model.command(PlantParams())
    env = make(actuator=actuator, episode_s=0.5, action_mode="absolute")
    env.reset(seed=0)
    for a, want in ((1.0, cmd.high), (-1.0, cmd.low), (0.0, 0.5 * (cmd.low + cmd.high))):
        _, _, _, _, info = env.step(np.array([a]))
        assert info["command"] == pytest.approx(want)
    env = make(actuator=actuator, episode_s=0.5)  # delta: 0 is the rest command
    env.reset(seed=0)
    rest = env.unwrapped.core.rest_command[0]
    delta = model.default_delta(PlantParams())  # 0.25 A on a valve, half the span elsewhere
    assert delta == (0.25 if cmd.unit == "A" else 0.5 * (cmd.high - cmd.low))
    obs0 = env.unwrapped.core.observations()[0]
    assert obs0[OBS_SLOT["actuator_state"]] == pytest.approx(0.0, abs=1e-6)  # at rest
    for a, want in ((1.0, min(rest + delta, cmd.high)), (-1.0, max(rest - delta, cmd.low)),
                    (0.0, rest)):  # fmt: skip
        _, _, _, _, info = env.step(np.array([a]))
        assert info["command"] == pytest.approx(want)


def test_step_is_refused_before_reset_and_after_the_end():
    env = ActiveSuspensionEnv(actuator="reduced_valve", episode_s=0.05, fade_in_s=0.0)
    with pytest.raises(gym.error.ResetNeeded, match="call reset"):
        env.step(np.array([0.0]))  # was a ZeroDivisionError
    env.reset(seed=1)
    truncated = False
    while not truncated:
        *_, truncated, _ = env.step(np.array([0.0]))
    assert env.core.step_count == 5
    with pytest.raises(gym.error.ResetNeeded, match="episode has ended"):
        env.step(np.array([0.0]))  # the clock ran on past the end before
    env.reset()
    env.step(0.0)  # a scalar is one car's action
    venv = ActiveSuspensionVectorEnv(2, **FAST)
    with pytest.raises(gym.error.ResetNeeded):
        venv.step(np.zeros((2, 1)))


@pytest.mark.parametrize(
    "action, n, match",
    [
        (np.zeros((1, 2)), 2, r"shape \(2,\) or \(2, 1\), got \(1, 2\)"),
        (np.zeros(3), 2, r"got \(3,\)"),
        (np.array(["0.1"]), 1, "real numbers"),
        (np.array([0.1 + 0.2j]), 1, "real numbers"),
        (np.array([True]), 1, "real numbers"),
    ],
    ids=["(1, 2) for 2 cars", "3 for 2 cars", "string", "complex", "bool"],
)
def test_actions_of_the_wrong_shape_or_type_are_refused(action, n, match):
    env = ActiveSuspensionEnv(**FAST) if n == 1 else ActiveSuspensionVectorEnv(n, **FAST)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=match):
        env.step(action)


def test_a_sensor_delay_holds_every_reading_back_but_the_last_action():
    from envs.observation import N_SENSOR_OBS, OBS_SLOT

    kw = dict(road_classes=("C",), speed_range_m_s=(20.0, 20.0), sensor_noise=0.02,
              episode_s=1.0)  # fmt: skip
    plain = ActiveSuspensionVectorEnv(2, actuator="ideal_force", **kw)
    late = ActiveSuspensionVectorEnv(2, actuator="ideal_force", sensor_delay_s=0.02, **kw)
    seen_plain = [plain.reset(seed=[3, 4])[0]]
    seen_late = [late.reset(seed=[3, 4])[0]]
    rng = np.random.default_rng(0)
    for _ in range(20):
        a = rng.uniform(-1, 1, (2, 1)).astype(np.float32)
        seen_plain.append(plain.step(a)[0])
        seen_late.append(late.step(a)[0])
    sensors = [j for j in range(N_SENSOR_OBS) if j != OBS_SLOT["last_action"]]
    for k in range(2, 21):  # two control periods late, the same physics underneath
        np.testing.assert_array_equal(seen_late[k][:, sensors], seen_plain[k - 2][:, sensors])
        np.testing.assert_array_equal(seen_late[k][:, OBS_SLOT["last_action"]],
                                      seen_plain[k][:, OBS_SLOT["last_action"]])  # fmt: skip
    np.testing.assert_array_equal(seen_late[1][:, sensors], seen_plain[0][:, sensors])  # rest
    with pytest.raises(ValueError, match="sensor_delay_s"):
        ActiveSuspensionVectorEnv(1, sensor_delay_s=0.015)


def test_the_training_setup_has_an_id_of_its_own_for_tools_that_take_only_an_id():
    """``ActiveSuspensionTrain-v0`` is the shipped PPO config's [env], scalar and vector;
    ``ActiveSuspension-v0`` the benchmark's full valve; keywords still override."""
    import tomllib

    from controllers.rl.train import CONFIG_DIR

    shipped = tomllib.loads((CONFIG_DIR / "ppo.toml").read_text())["env"]
    assert {k: list(v) if isinstance(v, tuple) else v
            for k, v in envs.TRAINING_SETUP.items()} == shipped  # fmt: skip
    train = gym.make(envs.TRAIN_ENV_ID).unwrapped.config
    assert train.actuator == "reduced_valve" and tuple(train.road_classes) == ("B", "C")
    assert train.vehicle_randomisation == 0.05 and train.sensor_noise == 0.02
    vec = gym.make_vec(envs.TRAIN_ENV_ID, num_envs=2, vectorization_mode="vector_entry_point")
    assert vec.unwrapped.config.actuator == "reduced_valve"
    assert gym.make(envs.ENV_ID).unwrapped.config.actuator == "full_valve"
    assert gym.make(envs.TRAIN_ENV_ID, actuator="full_valve").unwrapped.config.actuator == (
        "full_valve"
    )
