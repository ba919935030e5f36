"""An agent folder is data: loading it by any path runs nothing planted in it.

A harmless payload (a pickle that writes a file when unpickled, ``tests/_payloads.py``)
is planted in a copy of the shipped ``ppo`` agent: stable-baselines3's own ``PPO.load``
runs it (the hole is real); ``SB3Policy.load``, ``agent:PATH``, ``ride_comfort --agent``
and a folder dropped into ``controllers/agents`` do not. (``train --resume`` is in
``tests/test_rl.py``.) Each damaged or foreign file is refused, naming it; the loaded
agent acts exactly as stable-baselines3's loader makes it act.
"""

import json
import shutil
import warnings
import zipfile

import numpy as np
import pytest
from _payloads import poisoned

import controllers.agents as agents_pkg
from benchmarks import ride_comfort
from controllers import registry
from controllers.rl import SB3Policy
from controllers.rl import agent_files as af
from envs.config import EnvConfig

SHIPPED = agents_pkg.AGENTS_DIR / "ppo" / "seed_1"  # a member of the shipped set


@pytest.fixture
def sentinel(tmp_path):
    path = tmp_path / "payload_ran.txt"
    yield path
    assert not path.exists(), "the payload ran"


def test_stable_baselines3s_own_load_runs_the_payload(tmp_path):
    """The test's payload is live: the loader this project no longer uses runs it."""
    from stable_baselines3 import PPO

    ran = tmp_path / "ran.txt"
    evil = poisoned(SHIPPED, tmp_path / "evil", ran, "data")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        PPO.load(evil / "model.zip", device="cpu")
    assert ran.read_text() == "the payload ran"


def test_the_agent_loads_as_data_and_acts_as_stable_baselines3_makes_it(tmp_path, sentinel):
    from stable_baselines3 import PPO

    evil = poisoned(SHIPPED, tmp_path / "evil", sentinel, "data")
    policy = SB3Policy.load(evil)  # the planted entry is never read
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        reference = PPO.load(SHIPPED / "model.zip", device="cpu")
    obs = np.random.default_rng(1).standard_normal((64, policy.observation_size)) * 3
    ours, _ = policy.model.predict(policy.normalise(obs), deterministic=True)
    theirs, _ = reference.predict(policy.normalise(obs), deterministic=True)
    assert np.allclose(ours, theirs, rtol=0, atol=1e-6)  # the same weights (threads may round)
    # the controller's deterministic fast path (the Gaussian's mean, no distribution objects)
    # is stable-baselines3's predict bit for bit, batched or one observation, on one thread
    from controllers.rl.policy import one_torch_thread

    for n in (1, 3, 64):
        with one_torch_thread():
            theirs = np.clip(reference.predict(policy.normalise(obs[:n]), deterministic=True)[0],
                             -1, 1)  # fmt: skip
        assert np.array_equal(policy.predict(obs[:n])[0], theirs), n
    with one_torch_thread():
        one = reference.predict(policy.normalise(obs[0]), deterministic=True)[0]
    assert policy.predict(obs[0])[0].shape == one.shape == (1,)
    assert np.array_equal(policy.predict(obs[0])[0], np.clip(one, -1, 1))


@pytest.mark.parametrize("where", ["weights", "kwargs"])
def test_a_payload_where_the_loader_reads_is_refused_naming_the_file(tmp_path, sentinel, where):
    evil = poisoned(SHIPPED, tmp_path / "evil", sentinel, where)
    with pytest.raises(af.AgentFileError, match=r"evil/model\.zip"):
        SB3Policy.load(evil)
    with pytest.raises(ValueError, match=r"evil/model\.zip"):
        registry.build(f"agent:{evil}", EnvConfig())


@pytest.mark.slow
def test_ride_comfort_with_a_planted_agent_runs_no_payload(tmp_path, sentinel):
    evil = poisoned(SHIPPED, tmp_path / "evil", sentinel, "data")
    (evil / "vecnormalize.pkl").write_bytes((tmp_path / "evil" / "card.json").read_bytes())
    out = ride_comfort.main(["--controllers", "passive", "--agent", str(evil), "--scenarios",
                             "bump", "--out", str(tmp_path / "run")])  # fmt: skip
    runs = json.loads((out / "results.json").read_text())["runs"]
    assert {r["controller"] for r in runs} == {"passive", f"agent:{evil}"}
    bad = poisoned(SHIPPED, tmp_path / "bad", sentinel, "weights")
    with pytest.raises(SystemExit):
        ride_comfort.main(["--agent", str(bad), "--scenarios", "bump",
                           "--out", str(tmp_path / "run2")])  # fmt: skip


def test_a_folder_dropped_into_the_agents_folder_is_no_controller(tmp_path, sentinel, monkeypatch):
    home = tmp_path / "agents"
    home.mkdir()
    shutil.copytree(agents_pkg.AGENTS_DIR / "sac", home / "sac")
    poisoned(SHIPPED, home / "evil", sentinel, "data")
    shutil.copy(agents_pkg.AGENTS_DIR / "manifest.json", home / "manifest.json")
    monkeypatch.setattr(agents_pkg, "AGENTS_DIR", home)
    listed = agents_pkg.shipped_agents()
    assert "sac" in listed and "evil" not in listed  # only what the manifest lists
    assert "evil" not in registry.controller_factories()
    with pytest.raises(af.AgentFileError, match=r"agents/evil: not a shipped agent"):
        SB3Policy.load(home / "evil")
    SB3Policy.load(home / "sac")  # the manifest's hashes hold for the copy
    # a shipped agent whose model was swapped: its hash no longer matches
    shutil.copy(home / "evil" / "model.zip", home / "sac" / "model.zip")
    with pytest.raises(af.AgentFileError, match=r"sac/model\.zip: its SHA-256"):
        SB3Policy.load(home / "sac")


def _copy(tmp_path):
    dst = tmp_path / "agent"
    shutil.copytree(SHIPPED, dst)
    return dst


@pytest.mark.parametrize(
    "damage, file",
    [
        (lambda d: (d / "model.zip").write_bytes((d / "model.zip").read_bytes()[:5000]),
         "model.zip"),
        (lambda d: (d / "card.json").write_text('{"algo": "sac"}'), "model.zip"),
        (lambda d: (d / "card.json").write_text("{not json"), "card.json"),
        (lambda d: np.savez(d / "obs_normalisation.npz", mean=np.zeros(11), var=np.ones(11),
                            clip_obs=10.0, epsilon=1e-8), "model.zip"),
        (lambda d: np.savez(d / "obs_normalisation.npz", mean=np.zeros(9),
                            var=np.full(9, np.nan), clip_obs=10.0, epsilon=1e-8),
         "obs_normalisation.npz"),
        (lambda d: np.savez(d / "obs_normalisation.npz", mean=np.zeros(9), var=-np.ones(9),
                            clip_obs=10.0, epsilon=1e-8), "obs_normalisation.npz"),
        (lambda d: np.savez(d / "obs_normalisation.npz", mean=np.zeros(9), var=np.ones(9),
                            epsilon=1e-8), "obs_normalisation.npz"),
        (lambda d: (d / "model.zip").unlink(), "model.zip"),
    ],
    ids=["truncated zip", "card says sac", "card not json", "11 observations",
         "nan variance", "negative variance", "no clip", "no model"],
)  # fmt: skip
def test_a_damaged_or_foreign_file_is_refused_naming_it(tmp_path, damage, file):
    d = _copy(tmp_path)
    damage(d)
    with pytest.raises(af.AgentFileError, match=file.replace(".", r"\.")):
        SB3Policy.load(d)


def test_the_shipped_manifest_holds_every_shipped_file():
    manifest = af.read_manifest()
    sets = agents_pkg.shipped_sets()
    folders = {af.shipped_key(f) for f in agents_pkg.shipped_agents().values()}
    assert set(manifest) == folders | set(sets)  # every agent folder, and each set's own
    assert {"ppo", "ppo_preview"} <= set(sets) and "sac" in folders
    for name, files in manifest.items():
        folder = agents_pkg.AGENTS_DIR / name
        assert set(files) == {p.name for p in folder.iterdir() if p.is_file()}
        assert all(af.sha256(folder / f) == h for f, h in files.items())
    with zipfile.ZipFile(SHIPPED / "model.zip") as z:
        assert "policy.pth" in z.namelist()
