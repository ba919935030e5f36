"""The training command and a saved agent as a controller, end to end on a tiny run."""

import json

import numpy as np
import pytest

from benchmarks import ride_comfort
from controllers.rl import SB3Policy
from controllers.rl import train as rl_train
from envs.config import EnvConfig
from envs.observation import N_SENSOR_OBS

TINY = """version = 1
algo = "ppo"
n_envs = 8
[env]
actuator = "reduced_valve"
road_classes = ["C"]
episode_s = 2.0
[eval]
n_envs = 2
seed = 1000
every_steps = 512
[hyperparameters]
n_steps = 64
batch_size = 256
n_epochs = 2
"""


def train_tiny(folder, config_text: str):
    """A 1024-step PPO run of ``config_text`` in ``folder``: ``(config file, agent folder)``."""
    cfg = folder / "tiny.toml"
    cfg.write_text(config_text)
    out = folder / "agent"
    rl_train.main(["--algo", "ppo", "--config", str(cfg), "--timesteps", "1024", "--seed", "3",
                   "--out", str(out), "--torch-threads", "1"])  # fmt: skip
    return cfg, out


@pytest.fixture(scope="module")
def agent(tmp_path_factory):
    folder = tmp_path_factory.mktemp("rl")
    return folder, *train_tiny(folder, TINY)


def test_training_writes_a_model_its_normalisation_and_a_card(agent):
    _, _, out = agent
    for f in ("model.zip", "best_model.zip", "obs_normalisation.npz", "card.json",
              "monitor.monitor.csv"):  # fmt: skip
        assert (out / f).exists(), f
    assert not list(out.glob("*.pkl"))  # nothing a later load would have to unpickle
    card = json.loads((out / "card.json").read_text())
    assert card["algo"] == "ppo" and card["seed"] == 3 and card["timesteps"] >= 1024
    assert card["action_mode"] == "delta" and card["wall_time_s"] > 0


def test_resume_continues_the_count_and_writes_the_next_curve_segment(agent, tmp_path):
    import shutil

    _, cfg, out = agent
    copy = tmp_path / "agent"
    shutil.copytree(out, copy)
    before = json.loads((copy / "card.json").read_text())["timesteps"]
    with pytest.raises(SystemExit):  # a trained folder is not overwritten
        rl_train.main(["--algo", "ppo", "--config", str(cfg), "--out", str(copy)])
    rl_train.main(["--algo", "ppo", "--config", str(cfg), "--timesteps", "2048", "--out",
                   str(copy), "--resume", "--torch-threads", "1"])  # fmt: skip
    card = json.loads((copy / "card.json").read_text())
    assert card["timesteps"] >= before + 2048 and card["resumed_from_timesteps"] == before
    assert (copy / "monitor.monitor.csv").exists() and (copy / "monitor_1.monitor.csv").exists()
    # the curve joins: one step axis over both segments, ending where the run ended
    from controllers.rl import curve

    ep = curve.training_episodes(copy)  # 8 cars, 2 s episodes: the second segment's 8
    first = len(curve.training_episodes(out))
    assert len(ep) >= first + 8 and np.all(np.diff(ep[:, 0]) > 0)
    assert np.all(ep[first:, 0] > before) and np.all(ep[first:, 0] <= card["timesteps"])
    steps, _ = curve.evaluations(copy)  # both segments' evaluations, in order
    assert steps.size > curve.evaluations(out)[0].size and np.all(np.diff(steps) > 0)
    assert (
        card["best_eval_return"] >= json.loads((out / "card.json").read_text())["best_eval_return"]
    )  # the best so far is kept, not replaced by a worse resumed one
    assert curve.main([str(copy)]).exists()


def _eval_return(policy, seed: int = 1000) -> float:
    """The tiny config's evaluation: its 2 cars on the eval roads ``seed``, ``seed + 1``
    (the training env's keywords), deterministic, the mean return of one episode each."""
    from envs.sb3 import SB3VecEnv

    env = SB3VecEnv(2, actuator="reduced_valve", road_classes=("C",), episode_s=2.0)
    env.seed(seed)
    obs, ret, done = env.reset(), np.zeros(2), np.zeros(2, dtype=bool)
    while not done.all():
        obs, r, d, _ = env.step(policy.predict(obs, deterministic=True)[0])
        ret += np.where(done, 0.0, r)
        done |= d
    return float(ret.mean())


def test_the_best_model_is_the_best_on_the_same_roads_with_its_own_statistics(agent, tmp_path):
    """Every evaluation runs on the same roads, and the best model is loaded with the
    observation statistics it was evaluated with: the best model and
    ``best_obs_normalisation.npz`` score ``best_eval_return`` again on the evaluation roads.
    Here the best is the second evaluation, which (before) ran on the next roads the eval
    env drew, with statistics that the final ones (``obs_normalisation.npz``, paired with
    the best model before) had moved on from on a longer run."""
    import shutil

    from controllers.rl.agent_files import BEST_NORMALISATION, NORMALISATION, normalisation_file

    _, _, out = agent
    card = json.loads((out / "card.json").read_text())
    with np.load(out / "evaluations.npz") as ev:
        assert np.argmax(ev["results"].mean(axis=1)) > 0  # the best is not the first
    assert normalisation_file(out) == out / BEST_NORMALISATION
    best = _eval_return(SB3Policy.load(out))
    assert best == pytest.approx(card["best_eval_return"], rel=1e-5)
    assert best != pytest.approx(_eval_return(SB3Policy.load(out), seed=1002), rel=1e-3)
    final = tmp_path / "final_only"  # the last model belongs with the final statistics
    final.mkdir()
    for f in ("model.zip", NORMALISATION, "card.json"):
        shutil.copy(out / f, final / f)
    assert normalisation_file(final) == final / NORMALISATION


def test_a_saved_agent_is_a_deterministic_controller(agent):
    _, _, out = agent
    policy = SB3Policy.load(out)
    obs = np.random.default_rng(0).normal(size=(5, N_SENSOR_OBS)).astype(np.float32)
    a1, _ = policy.predict(obs)
    a2, _ = policy.predict(obs, deterministic=True)
    assert a1.shape == (5, 1) and np.array_equal(a1, a2) and np.all(np.abs(a1) <= 1)
    # in an env with preview it reads the sensor slots, which come first
    in_preview_env = SB3Policy.factory(out)(EnvConfig(preview_s=0.5))
    wider = np.concatenate([obs, np.full((5, 5), 3.0, dtype=np.float32)], axis=1)
    assert np.array_equal(in_preview_env.predict(wider)[0], a1)
    with pytest.raises(ValueError, match="reads 9 observations"):
        policy.predict(obs[:, :8])
    with pytest.raises(ValueError, match="lacks"):
        SB3Policy.load(out / "checkpoints")


def test_ride_comfort_runs_a_saved_agent(agent):
    folder, _, out = agent
    res = folder / "report"
    ride_comfort.main(["--controllers", "passive", "--agent", str(out), "--scenarios", "bump",
                       "--actuator", "reduced_valve", "--out", str(res)])  # fmt: skip
    data = json.loads((res / "results.json").read_text())
    runs = [r for r in data["runs"] if r["controller"] == f"agent:{out}"]
    assert len(runs) == 1 and runs[0]["metrics"]["ride_index"] > 0


def test_an_agent_acts_in_its_own_current_units_whatever_the_envs_delta_range(agent, tmp_path):
    """Trained at +-0.1 A, run in the default +-0.25 A env: actions and the action-normalised
    observations are rescaled, so the agent commands the currents it learned to."""
    import shutil

    from envs.observation import OBS_SLOT

    _, _, out = agent
    copy = tmp_path / "agent"
    shutil.copytree(out, copy)
    card = json.loads((copy / "card.json").read_text())
    card["env"]["delta_range"] = 0.1
    (copy / "card.json").write_text(json.dumps(card))
    adapted = SB3Policy.factory(copy)(EnvConfig(actuator="reduced_valve"))
    raw = SB3Policy.load(copy)
    obs = np.random.default_rng(1).normal(size=(4, N_SENSOR_OBS)).astype(np.float32)
    seen = obs.copy()
    seen[:, [OBS_SLOT["actuator_state"], OBS_SLOT["last_action"]]] /= 0.4
    np.testing.assert_allclose(adapted.predict(obs)[0], 0.4 * raw.predict(seen)[0], rtol=1e-6)


def test_resume_reads_the_run_as_data_and_runs_no_payload(agent, tmp_path, capsys):
    """A payload planted in the run's model zip (a data entry stable-baselines3's load
    would unpickle) and a vecnormalize.pkl beside it: the resumed run never runs them; a
    payload in the weights is refused, naming the file (tests/test_agent_files.py)."""
    from _payloads import poisoned

    _, cfg, out = agent
    sentinel = tmp_path / "payload_ran.txt"
    evil = poisoned(out, tmp_path / "evil", sentinel, "data")
    (evil / "vecnormalize.pkl").write_bytes(__import__("_payloads").payload(sentinel))
    before = json.loads((evil / "card.json").read_text())["timesteps"]
    rl_train.main(["--algo", "ppo", "--config", str(cfg), "--timesteps", "512", "--out",
                   str(evil), "--resume", "--torch-threads", "1"])  # fmt: skip
    assert not sentinel.exists()
    assert json.loads((evil / "card.json").read_text())["timesteps"] >= before + 512
    bad = poisoned(out, tmp_path / "bad", sentinel, "weights")
    with pytest.raises(SystemExit):
        rl_train.main(["--algo", "ppo", "--config", str(cfg), "--timesteps", "512", "--out",
                       str(bad), "--resume", "--torch-threads", "1"])  # fmt: skip
    assert "bad/model.zip: policy.pth is not a file of tensors" in capsys.readouterr().err
    assert not sentinel.exists()


def test_resume_continues_from_the_saved_weights(agent, tmp_path):
    """The resumed model starts from the run's weights: after set_parameters they equal
    the saved policy's (read as data)."""
    import shutil

    from stable_baselines3 import PPO

    from controllers.rl.agent_files import read_model

    _, _, out = agent
    copy = tmp_path / "agent"
    shutil.copytree(out, copy)
    _, saved = read_model(copy / "model.zip")
    from envs.sb3 import SB3VecEnv

    model = PPO("MlpPolicy", SB3VecEnv(2, actuator="reduced_valve"), device="cpu",
                n_steps=64, batch_size=64)  # fmt: skip
    model.set_parameters(str(copy / "model.zip"), exact_match=True, device="cpu")
    now = model.policy.state_dict()
    assert all(np.array_equal(now[k].numpy(), v.numpy()) for k, v in saved.items())


# --- several training seeds on the execution seam (suspension/execution.py) ----------------


def _same_agent(a, b) -> bool:
    """The two folders' agents are the same bit for bit: every policy tensor, the
    optimiser's state, the observation statistics."""
    import io
    import zipfile

    import torch

    za, zb = zipfile.ZipFile(a / "model.zip"), zipfile.ZipFile(b / "model.zip")
    pa, pb = (torch.load(io.BytesIO(z.read("policy.pth")), weights_only=True) for z in (za, zb))
    na, nb = np.load(a / "obs_normalisation.npz"), np.load(b / "obs_normalisation.npz")
    return (pa.keys() == pb.keys() and all(torch.equal(pa[k], pb[k]) for k in pa)
            and za.read("policy.optimizer.pth") == zb.read("policy.optimizer.pth")
            and all(np.array_equal(na[k], nb[k]) for k in na.files))  # fmt: skip


def test_seeds_name_ranges_and_lists_and_bad_ones_are_refused():
    assert rl_train.parse_seeds("1-5") == [1, 2, 3, 4, 5]
    assert rl_train.parse_seeds("3,1-2,3") == [3, 1, 2]
    for bad, word in (("5-1", "a <= b"), ("x", "not a seed"), (",", "names no seed"),
                      ("-1", "not a seed")):  # fmt: skip
        with pytest.raises(ValueError, match=word):
            rl_train.parse_seeds(bad)


@pytest.fixture(scope="module")
def pool_seeds(agent):
    folder, cfg, _ = agent
    out = folder / "seeds_pool"
    rl_train.main(["--algo", "ppo", "--config", str(cfg), "--timesteps", "1024", "--seeds", "3-4",
                   "--workers", "2", "--out", str(out)])  # fmt: skip
    return out


@pytest.mark.slow
def test_training_seeds_on_a_pool_give_each_seeds_own_agent(agent, pool_seeds, capsys):
    _, cfg, single = agent
    record = json.loads((pool_seeds / "seeds.json").read_text())
    assert record["seeds"] == [3, 4] and not record["failed"]
    assert [m["folder"] for m in record["members"]] == ["seed_3", "seed_4"]
    assert _same_agent(pool_seeds / "seed_3", single)  # the --seed 3 run, in this process
    assert not _same_agent(pool_seeds / "seed_4", single)
    with pytest.raises(SystemExit):  # a trained seed is not overwritten
        rl_train.main(["--algo", "ppo", "--config", str(cfg), "--seeds", "4-5", "--out",
                       str(pool_seeds)])  # fmt: skip
    assert "seed_4 holds a trained model" in capsys.readouterr().err
    with pytest.raises(SystemExit):  # --backend spreads seeds: without --seeds it is a mistake
        rl_train.main(["--algo", "ppo", "--config", str(cfg), "--backend", "ray", "--out",
                       str(pool_seeds / "x")])  # fmt: skip
    assert "give --seeds" in capsys.readouterr().err


@pytest.mark.slow
def test_training_seeds_on_ray_give_the_same_agents_as_the_local_runs(agent, pool_seeds,
                                                                      ray_cluster):  # fmt: skip
    folder, cfg, _ = agent
    out = folder / "seeds_ray"
    rl_train.main(["--algo", "ppo", "--config", str(cfg), "--timesteps", "1024", "--seeds", "3-4",
                   "--backend", "ray", "--out", str(out)])  # fmt: skip
    assert json.loads((out / "seeds.json").read_text())["backend"] == "ray"
    for k in (3, 4):
        assert _same_agent(out / f"seed_{k}", pool_seeds / f"seed_{k}")


# --- a hyperparameter search on Ray Tune (controllers/rl/search.py) -------------------------


def test_a_search_space_is_checked_where_it_enters(tmp_path):
    from controllers.rl import search

    cases = {
        "learning_rate = { loguniform = [1e-3, 1e-4] }": "low < high",
        "learning_rate = { loguniform = [0.0, 1e-4] }": "low > 0",
        "learning_rat = { uniform = [0.1, 0.2] }": "not a hyperparameter of ppo",
        "n_epochs = { gaussian = [3, 1] }": "must be { loguniform",
        "n_epochs = { randint = [3] }": "takes 2 numbers",
        "x = 1": "not a hyperparameter",
    }
    for text, word in cases.items():
        (tmp_path / "s.toml").write_text(f"[space]\n{text}\n")
        with pytest.raises(ValueError, match=word):
            search.load_space(tmp_path / "s.toml", "ppo")
    (tmp_path / "s.toml").write_text("[other]\n")
    with pytest.raises(ValueError, match=r"needs a \[space\] table"):
        search.load_space(tmp_path / "s.toml", "ppo")
    shipped = search.load_space(rl_train.CONFIG_DIR / "ppo_search.toml", "ppo")
    assert shipped["learning_rate"] == ("loguniform", [1e-4, 1e-3])


@pytest.mark.slow
def test_a_search_on_ray_tune_ranks_whole_training_runs_of_the_drawn_hyperparameters(
    agent, tmp_path, ray_cluster
):
    from controllers.rl import search

    _, cfg, _ = agent
    space = tmp_path / "space.toml"
    space.write_text("[space]\nlearning_rate = { loguniform = [1e-4, 1e-2] }\n"
                     "n_epochs = { randint = [1, 4] }\n")  # fmt: skip
    out = tmp_path / "search"
    record = search.main(["--algo", "ppo", "--config", str(cfg), "--space", str(space),
                          "--trials", "2", "--timesteps", "1024", "--seed", "3",
                          "--out", str(out)])  # fmt: skip
    trials = record["trials"]
    assert len(trials) == 2 and all(t["error"] is None for t in trials)
    assert json.loads((out / "search.json").read_text())["trials"] == trials
    returns = [t["best_eval_return"] for t in trials]
    assert returns == sorted(returns, reverse=True)  # the best first
    lrs = [t["hyperparameters"]["learning_rate"] for t in trials]
    assert lrs[0] != lrs[1] and all(1e-4 <= x <= 1e-2 for x in lrs)
    assert all(t["hyperparameters"]["n_epochs"] in (1, 2, 3) for t in trials)
    # a trial is the training run of the configuration with its drawn hyperparameters
    best = trials[0]
    card = json.loads((out / best["folder"] / "card.json").read_text())
    assert card["config"]["hyperparameters"]["learning_rate"] == lrs[0]
    base = rl_train.load_config(cfg)
    base["hyperparameters"] |= best["hyperparameters"]
    rl_train.train("ppo", base, 1024, 3, tmp_path / "again", torch_threads=1)
    assert _same_agent(out / best["folder"], tmp_path / "again")


def test_an_agents_actions_do_not_depend_on_torchs_thread_count(agent):
    """Torch's product gives a batch's last rows other last bits on two threads than on one
    (a batch of 5, measured); the policy computes on one thread whatever the process's."""
    import torch

    _, _, out = agent
    policy = SB3Policy.load(out)
    before = torch.get_num_threads()
    try:
        for n in (1, 5, 7, 13):
            obs = np.random.default_rng(n).normal(size=(n, N_SENSOR_OBS)).astype(np.float32)
            torch.set_num_threads(2)
            a2 = policy.predict(obs)[0]
            assert torch.get_num_threads() == 2  # the process's setting is given back
            torch.set_num_threads(1)
            assert np.array_equal(policy.predict(obs)[0], a2), n
    finally:
        torch.set_num_threads(before)


def test_an_agent_is_refused_on_a_command_of_another_kind_unless_transferred(agent, capsys):
    """Trained on a valve (its +-1 a range of coil current), an agent is refused on a force
    actuator, the message naming both; ``transfer:`` runs it there; a damper, which cannot
    push, refuses it even so; a shipped agent's name and a benchmark's refusal agree."""
    from controllers.registry import resolve

    folder, _, out = agent
    _, plain = resolve(f"agent:{out}")
    refusal = r"needs a command that sets pressure; the actuator 'ideal_force' .* 'reduced_valve'"
    with pytest.raises(ValueError, match=refusal):
        plain(EnvConfig(actuator="ideal_force"))
    plain(EnvConfig(actuator="full_valve"))  # another valve: the same command, no refusal
    _, moved = resolve(f"transfer:agent:{out}")
    obs = np.random.default_rng(2).normal(size=(3, N_SENSOR_OBS)).astype(np.float32)
    a, _ = moved(EnvConfig(actuator="ideal_force")).predict(obs)
    assert a.shape == (3, 1) and np.all(np.abs(a) <= 1)
    with pytest.raises(ValueError, match="needs to supply power"):
        moved(EnvConfig(actuator="semi_active"))
    with pytest.raises(ValueError, match="transfer: prefixes an agent"):
        resolve("transfer:lqr")
    with pytest.raises(SystemExit):  # named, on no actuator it can drive: the run is refused
        ride_comfort.main(["--controllers", "ppo@1", "--actuator", "ideal_force", "--scenarios",
                           "bump", "--out", str(folder / "never")])  # fmt: skip
    assert "ppo@1 needs a command that sets pressure" in capsys.readouterr().err
    res = folder / "refused"
    ride_comfort.main(["--controllers", "passive", "ppo@1", "transfer:ppo@1", "--scenarios", "bump",
                       "--actuator", "ideal_force,full_valve", "--out", str(res)])  # fmt: skip
    data = json.loads((res / "results.json").read_text())
    assert "a command that sets pressure" in data["config"]["not_run"]["ideal_force"]["ppo@1"]
    ran = {(r["controller"], r["actuator"]) for r in data["runs"]}
    assert ran == {("passive", "ideal_force"), ("transfer:ppo@1", "ideal_force"),
                   ("passive", "full_valve"), ("ppo@1", "full_valve"),
                   ("transfer:ppo@1", "full_valve")}  # fmt: skip


@pytest.mark.parametrize("config", sorted(p.name for p in rl_train.CONFIG_DIR.glob("*.toml")
                                          if "search" not in p.name))  # fmt: skip
def test_every_config_evaluates_on_the_nominal_car_without_noise(config):
    """The evaluations that pick ``best_model.zip`` run on the [env] section updated by the
    [eval] one: whatever the training randomises (cars, payloads, noise), the evaluation
    must not, or the best model is the luckiest draw (a v3 draft evaluated on +-15 %
    payloads, where a heavy car's strike decided the pick)."""
    import tomllib

    from controllers.rl.train import _env_kwargs
    from envs.config import EnvConfig

    cfg = tomllib.loads((rl_train.CONFIG_DIR / config).read_text())
    ev = EnvConfig.from_kwargs(**(_env_kwargs(cfg["env"]) | _env_kwargs(cfg["eval"])))
    assert ev.vehicle_randomisation == 0.0 and ev.payload_randomisation == 0.0
    assert ev.sensor_noise == 0.0 and ev.actuator == "full_valve"
