"""Agents of other tools go through the benchmark as data: rl-zoo3's run folder, a bare SB3
model file. rl-zoo3 trains one here by its own command (tiny: 512 steps), as a user would
(``--env ActiveSuspensionTrain-v0 --gym-packages envs``); what the benchmark loads must act
as stable-baselines3's own loader (``PPO.load`` and ``VecNormalize.load``, which unpickle)
makes it act, and nothing planted in its files may run."""

import base64
import json
import os
import shutil
import subprocess
import sys
import warnings
import zipfile
from pathlib import Path

import numpy as np
import pytest
from _payloads import payload

from benchmarks import ride_comfort
from controllers import registry
from controllers.rl import SB3Policy
from controllers.rl import foreign_agents as fa
from controllers.rl.agent_files import AgentFileError
from envs import TRAIN_ENV_ID
from envs.config import EnvConfig

ROOT = Path(__file__).resolve().parent.parent
HYPERPARAMETERS = f"""{TRAIN_ENV_ID}:
  n_timesteps: 512
  policy: 'MlpPolicy'
  normalize: true
  n_envs: 2
  n_steps: 128
  batch_size: 128
  n_epochs: 1
  policy_kwargs: "dict(net_arch=[16, 16])"
"""


@pytest.fixture(scope="module")
def zoo_run(tmp_path_factory):
    """An rl-zoo3 run folder, trained by rl-zoo3's own command line."""
    work = tmp_path_factory.mktemp("zoo")
    (work / "hyperparams.yml").write_text(HYPERPARAMETERS)
    env = os.environ | {"PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    done = subprocess.run(
        [sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", TRAIN_ENV_ID,
         "--gym-packages", "envs", "--conf-file", "hyperparams.yml", "-f", "logs",
         "--seed", "3", "--eval-freq", "-1", "--log-interval", "-1", "--device", "cpu"],
        cwd=work, env=env, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    (folder,) = (work / "logs" / "ppo").iterdir()
    return folder


@pytest.fixture
def sentinel(tmp_path):
    path = tmp_path / "payload_ran.txt"
    yield path
    assert not path.exists(), "the payload ran"


def _their_actions(folder: Path, obs: np.ndarray) -> np.ndarray:
    """What rl-zoo3's own loading (stable-baselines3's unpickling loaders) makes the agent do."""
    import gymnasium as gym
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = PPO.load(folder / f"{TRAIN_ENV_ID}.zip", device="cpu")
        stats = VecNormalize.load(str(folder / TRAIN_ENV_ID / "vecnormalize.pkl"),
                                  DummyVecEnv([lambda: gym.make(TRAIN_ENV_ID)]))  # fmt: skip
    return model.predict(stats.normalize_obs(obs), deterministic=True)[0]


def test_an_rl_zoo3_agent_acts_as_its_own_loader_makes_it_act(zoo_run):
    policy = SB3Policy.load(zoo_run)
    assert policy.card["algo"] == "ppo" and policy.card["env"]["actuator"] == "reduced_valve"
    assert policy.card["source"] == {"tool": "rl-zoo3", "env_id": TRAIN_ENV_ID, "seed": 3,
                                     "model": f"{TRAIN_ENV_ID}.zip"}  # fmt: skip
    obs = np.random.default_rng(2).standard_normal((64, policy.observation_size)) * 3
    ours = policy.predict(obs)[0]
    assert np.allclose(ours, np.clip(_their_actions(zoo_run, obs), -1, 1), rtol=0, atol=1e-6)
    assert np.ptp(ours) > 0  # the observations reach the action: a real comparison


@pytest.mark.slow
def test_ride_comfort_scores_an_rl_zoo3_run_folder_and_a_bare_model(zoo_run, tmp_path):
    model = tmp_path / "model.zip"
    shutil.copy(zoo_run / f"{TRAIN_ENV_ID}.zip", model)
    out = ride_comfort.main(["--controllers", "passive", "--agent", str(zoo_run), str(model),
                             "--scenarios", "bump", "--out", str(tmp_path / "run")])  # fmt: skip
    runs = json.loads((out / "results.json").read_text())["runs"]
    names = {r["controller"] for r in runs}
    assert names == {"passive", f"agent:{zoo_run}", f"agent:{model}"}
    for r in runs:
        assert np.isfinite(r["metrics"]["ride_index"]) and r["metrics"]["ride_index"] > 0


def test_a_bare_model_file_is_an_agent_of_the_default_env_without_normalisation(zoo_run):
    policy = SB3Policy.load(zoo_run / f"{TRAIN_ENV_ID}.zip")
    assert policy.card["env"] == {} and policy.card["source"]["env_id"] == "ActiveSuspension-v0"
    assert np.all(policy.obs_mean == 0) and np.allclose(policy.obs_std, 1.0)
    obs = np.random.default_rng(3).standard_normal((8, policy.observation_size))
    assert np.array_equal(policy.normalise(obs), obs.astype(np.float32))


def test_an_agent_trained_on_a_valve_is_refused_on_a_force_actuator(zoo_run):
    with pytest.raises(
        ValueError,
        match=r"'ideal_force' \(its command sets force\).*trained on "
        r"'reduced_valve' \(its command sets pressure.*'transfer:'",
    ):
        registry.build(f"agent:{zoo_run}", EnvConfig(actuator="ideal_force"))
    name, ctrl = registry.build(f"transfer:agent:{zoo_run}", EnvConfig(actuator="ideal_force"))
    assert name.startswith("transfer:") and callable(ctrl.predict)
    registry.build(f"agent:{zoo_run}", EnvConfig(actuator="full_valve"))  # a valve: accepted


def test_a_payload_in_vecnormalize_or_the_policy_class_is_refused_and_never_runs(
    zoo_run, tmp_path, sentinel
):
    evil = tmp_path / "evil"
    shutil.copytree(zoo_run, evil)
    pkl = evil / TRAIN_ENV_ID / "vecnormalize.pkl"
    pkl.write_bytes(payload(sentinel))
    with pytest.raises(AgentFileError, match=r"vecnormalize\.pkl: not read as data.*builtins"):
        SB3Policy.load(evil)
    shutil.copy(zoo_run / TRAIN_ENV_ID / "vecnormalize.pkl", pkl)
    SB3Policy.load(evil)  # restored: loads
    model = evil / f"{TRAIN_ENV_ID}.zip"
    with zipfile.ZipFile(model) as z:
        members = {n: z.read(n) for n in z.namelist()}
    data = json.loads(members["data"])
    data["policy_class"][":serialized:"] = base64.b64encode(payload(sentinel)).decode()
    members["data"] = json.dumps(data).encode()
    with zipfile.ZipFile(model, "w") as z:
        for n, b in members.items():
            z.writestr(n, b)
    with pytest.raises(AgentFileError, match=rf"{TRAIN_ENV_ID}\.zip: not read as data"):
        SB3Policy.load(evil)


def test_rl_zoo3_yaml_is_read_as_data_and_a_python_tag_that_runs_is_refused(tmp_path, sentinel):
    ok = tmp_path / "args.yml"
    ok.write_text("!!python/object/apply:collections.OrderedDict\n- - - env\n    - X\n"
                  "  - - speeds\n    - !!python/tuple [1.0, 2.0]\n")  # fmt: skip
    assert fa.read_zoo_yaml(ok) == {"env": "X", "speeds": (1.0, 2.0)}
    bad = tmp_path / "bad.yml"
    bad.write_text(f"!!python/object/apply:builtins.exec\n- open({str(sentinel)!r}, 'w')\n")
    with pytest.raises(AgentFileError, match=r"bad\.yml: not read as data"):
        fa.read_zoo_yaml(bad)


@pytest.mark.parametrize(
    "edit, match",
    [
        (lambda d: (d / "config.yml").write_text("env_wrapper: sb3_contrib.TimeFeatureWrapper\n"),
         r"config\.yml: trained inside \['env_wrapper'\]"),
        (lambda d: (d / "args.yml").write_text("env: CartPole-v1\n"), r"names env 'CartPole-v1'"),
        (lambda d: (d / "args.yml").write_text("env_kwargs: {actuator: ideal_force}\nalgo: sac\n"),
         r"says algo 'sac'"),
    ],
    ids=["env wrapper", "another env", "another algo"],
)  # fmt: skip
def test_an_rl_zoo3_run_the_benchmark_cannot_reproduce_is_refused_naming_why(
    zoo_run, tmp_path, edit, match
):
    run = tmp_path / "run"
    shutil.copytree(zoo_run, run)
    edit(run / TRAIN_ENV_ID)
    with pytest.raises(AgentFileError, match=match):
        SB3Policy.load(run)


def test_env_kwargs_of_the_run_set_what_the_agent_was_trained_on(zoo_run, tmp_path):
    run = tmp_path / "run"
    shutil.copytree(zoo_run, run)
    args = fa.read_zoo_yaml(run / TRAIN_ENV_ID / "args.yml")
    args["env_kwargs"] = {"actuator": "full_valve", "delta_range": 0.1}
    import yaml

    (run / TRAIN_ENV_ID / "args.yml").write_text(yaml.safe_dump(args))
    policy = SB3Policy.load(run)
    assert policy.card["env"]["actuator"] == "full_valve"
    assert policy.card["env"]["delta_range"] == 0.1
    assert policy.card["env"]["road_classes"] == ["B", "C"]  # the id's own keywords kept


@pytest.mark.slow
def test_the_readmes_cleanrl_policy_runs_through_module_class(tmp_path, monkeypatch):
    """The README's example, as written there: a CleanRL-style actor saved as tensors, its
    actions the actor's on the normalised observation, scored by ride_comfort."""
    import torch
    from torch import nn

    from envs.observation import N_SENSOR_OBS

    readme = (ROOT / "README.md").read_text()
    block = readme.split("<!-- cleanrl_example -->")[1].split("<!-- /cleanrl_example -->")[0]
    code = block.split("```python\n")[1].split("```")[0]
    (tmp_path / "my_cleanrl_agent.py").write_text(code)
    torch.manual_seed(0)
    actor = nn.Sequential(nn.Linear(N_SENSOR_OBS, 64), nn.Tanh(), nn.Linear(64, 64), nn.Tanh(),
                          nn.Linear(64, 1))  # fmt: skip
    with torch.no_grad():  # a gentle policy: +-0.05 of the range, no strike on the bump
        actor[4].weight.mul_(0.1)
        actor[4].bias.zero_()
    rng = np.random.default_rng(4)
    mean, var = rng.standard_normal(N_SENSOR_OBS) * 0.01, rng.uniform(0.5, 2.0, N_SENSOR_OBS)
    torch.save({"actor_mean": actor.state_dict(), "obs_mean": torch.tensor(mean),
                "obs_var": torch.tensor(var)}, tmp_path / "agent.pt")  # fmt: skip
    monkeypatch.setenv("CLEANRL_AGENT", str(tmp_path / "agent.pt"))
    monkeypatch.syspath_prepend(str(tmp_path))
    name, policy = registry.build("my_cleanrl_agent:CleanRLPolicy", EnvConfig())
    obs = rng.standard_normal((16, N_SENSOR_OBS))
    with torch.no_grad():
        expected = actor(torch.as_tensor(np.clip((obs - mean) / np.sqrt(var + 1e-8), -10, 10),
                                         dtype=torch.float32)).numpy()  # fmt: skip
    assert np.allclose(policy.predict(obs)[0], np.clip(expected, -1, 1), atol=1e-6)
    out = ride_comfort.main(["--controllers", "passive", name, "--scenarios", "bump",
                             "--out", str(tmp_path / "run")])  # fmt: skip
    runs = json.loads((out / "results.json").read_text())["runs"]
    assert {r["controller"] for r in runs} == {"passive", name}
    assert not any(r["failed"] for r in runs)
    assert all(np.isfinite(r["metrics"]["ride_index"]) for r in runs)
