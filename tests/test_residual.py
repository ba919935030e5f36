"""Residual agents (controllers.rl.residual): the base's command plus a learned correction."""

import json

import numpy as np
import pytest
from test_rl import TINY as TRAIN_TINY
from test_rl import train_tiny

from controllers import CONTROLLERS
from controllers.rl import SB3Policy
from controllers.rl import train as rl_train
from controllers.rl.residual import ResidualSpec, ResidualVecEnv
from envs.config import EnvConfig
from envs.observation import N_SENSOR_OBS
from envs.sb3 import SB3VecEnv

TINY = (
    TRAIN_TINY
    + """[residual]
base = "lqg"
scale = 0.5
"""
)

ENV = {"actuator": "reduced_valve", "road_classes": ("C",), "episode_s": 0.3,
       "fade_in_s": 0.1, "sensor_noise": 0.02}  # fmt: skip


@pytest.fixture(scope="module")
def residual_agent(tmp_path_factory):
    return train_tiny(tmp_path_factory.mktemp("residual"), TINY)[1]


@pytest.mark.parametrize("bad, match", [
    ({"base": "my_module:Evil", "scale": 0.5}, "built-in controllers"),
    ({"base": "ppo", "scale": 0.5}, "built-in controllers"),
    ({"base": "lqg", "scale": 0.0}, r"scale must lie in \(0.0, 2.0\]"),
    ({"base": "lqg", "scale": 2.5}, "scale must lie"),
    ({"base": "lqg", "scale": True}, "scale must lie"),
    ({"base": "lqg"}, "exactly base and scale"),
])  # fmt: skip
def test_a_residual_spec_is_checked_where_it_enters(bad, match):
    with pytest.raises(ValueError, match=match):
        ResidualSpec.from_dict(bad)


def test_a_config_with_a_bad_residual_table_is_refused_naming_it(tmp_path):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(TINY.replace('base = "lqg"', 'base = "os:system"'))
    with pytest.raises(ValueError, match=r"bad.toml: \[residual\].*built-in controllers"):
        rl_train.load_config(cfg)


def _drive_base_alone(name: str, steps: int):
    """The base controller driving the cars itself, told of the action it sent (as the
    residual tells it): the reference a zero residual must reproduce."""
    venv = SB3VecEnv(4, **ENV)
    venv.seed(7)
    base = CONTROLLERS[name](venv.config)
    obs, starts = venv.reset(), np.ones(4, dtype=bool)
    out = []
    for _ in range(steps):
        a, _ = base.predict(obs, episode_start=starts)
        base.applied(a)
        obs, r, dones, _ = venv.step(a)
        starts = dones
        out.append((obs.copy(), r.copy(), dones.copy()))
    return out


@pytest.mark.parametrize("name", ["lqg", "skyhook"])
def test_a_zero_residual_drives_the_cars_as_its_base_does_across_episodes(name):
    """Bit for bit, over 100 periods of 0.3 s episodes (each car reset three times): the
    wrapper's episode starts, resets and base actions are the base's own."""
    reference = _drive_base_alone(name, 100)
    cars = SB3VecEnv(4, **ENV)
    cars.seed(7)
    venv = ResidualVecEnv(cars, ResidualSpec(name, 0.5), cars.config)
    obs = venv.reset()
    assert obs.shape == (4, N_SENSOR_OBS + 1)
    ended = 0
    for ref_obs, ref_r, ref_dones in reference:
        obs, r, dones, infos = venv.step(np.zeros((4, 1), dtype=np.float32))
        assert np.array_equal(obs[:, :-1], ref_obs) and np.array_equal(r, ref_r)
        assert np.array_equal(dones, ref_dones)
        for k in np.flatnonzero(dones):
            assert infos[k]["terminal_observation"].shape == (N_SENSOR_OBS + 1,)
        ended += int(dones.sum())
    assert ended >= 4 * 3


def test_the_residual_adds_its_scaled_action_and_the_base_propagates_what_was_sent():
    cars = SB3VecEnv(2, **ENV)
    cars.seed(3)
    venv = ResidualVecEnv(cars, ResidualSpec("lqg", 0.5), cars.config)
    obs = venv.reset()
    base_action = obs[:, -1].astype(float)
    venv.step_async(np.array([[0.4], [-3.0]], dtype=np.float32))  # the second clipped to -1
    sent = np.clip(base_action + 0.5 * np.array([0.4, -1.0]), -1, 1)
    np.testing.assert_allclose(cars._actions.reshape(-1), sent, rtol=1e-6)
    base = venv.step_of.base  # its estimator steps next on what was sent, not on its own
    command = base.action_map.to_command(sent.astype(np.float32), base.rest_command)
    np.testing.assert_allclose(base._u, command - base.model.rest_command, rtol=1e-6)
    venv.step_wait()


def test_a_residual_agent_runs_on_its_base_in_the_benchmark(residual_agent):
    """Its card names the base; at run time the action is the base's plus the scaled policy
    mean, computed here independently of the agent's own predict."""
    from controllers.rl.agent_files import model_file, normalisation_file, read_normalisation
    from controllers.rl.policy import _actor_mean

    card = json.loads((residual_agent / "card.json").read_text())
    assert card["residual"] == {"base": "lqg", "scale": 0.5}
    config = EnvConfig(actuator="full_valve")
    agent = SB3Policy.factory(residual_agent)(config)
    assert agent.observation_size == N_SENSOR_OBS + 1
    base = CONTROLLERS["lqg"](config)
    norm = read_normalisation(normalisation_file(residual_agent))
    assert model_file(residual_agent).is_file()
    rng = np.random.default_rng(0)
    for step in range(3):
        obs = rng.normal(scale=0.3, size=(3, N_SENSOR_OBS)).astype(np.float32)
        starts = np.full(3, step == 0)
        b = base.predict(obs, episode_start=starts)[0].reshape(-1).astype(float)
        x = np.concatenate([obs, b[:, None].astype(np.float32)], axis=1)
        x = np.clip((x - norm["mean"]) / np.sqrt(norm["var"] + norm["epsilon"]),
                    -norm["clip_obs"], norm["clip_obs"]).astype(np.float32)  # fmt: skip
        mean = np.clip(_actor_mean(agent.model, x).reshape(-1), -1, 1)
        want = np.clip(b + 0.5 * mean, -1, 1)
        base.applied(want.astype(np.float32))
        got = agent.predict(obs, episode_start=starts)[0].reshape(-1)
        np.testing.assert_allclose(got, want, rtol=1e-5, atol=1e-6)
    with pytest.raises(ValueError, match="residual on lqg: build it"):
        SB3Policy.load(residual_agent).predict(obs)


def test_a_card_naming_a_base_outside_the_built_in_table_is_refused(residual_agent, tmp_path):
    import shutil

    copy = tmp_path / "agent"
    shutil.copytree(residual_agent, copy)
    card = json.loads((copy / "card.json").read_text())
    card["residual"] = {"base": "os:system", "scale": 0.5}
    (copy / "card.json").write_text(json.dumps(card))
    with pytest.raises(ValueError, match=r"card\.json's residual.*built-in controllers"):
        SB3Policy.load(copy)
