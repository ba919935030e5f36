"""An agent folder read as data: nothing in it is unpickled, imported or run.

stable-baselines3's ``load`` unpickles the ``":serialized:"`` entries of a ``model.zip``
(cloudpickle: any code), and ``VecNormalize.load`` is a plain pickle, so loading an agent
folder that way runs whatever its author put there. Here a folder is read as data:

- ``card.json``: JSON, its algorithm one of :data:`~controllers.rl.algos.ALGOS`;
- ``obs_normalisation.npz``: plain arrays (``allow_pickle=False``), finite, with a
  non-negative variance and a positive ``epsilon`` and ``clip_obs``;
- ``model.zip``: only two members, the ``policy_kwargs`` entry of its ``data`` (plain JSON,
  keys and types from :data:`POLICY_KWARGS`; a serialized one is refused) and
  ``policy.pth`` (tensors only: ``torch.load(weights_only=True)``); the policy is rebuilt
  from the algorithm's own ``MlpPolicy`` class for the observation size the normalisation
  gives, and the weights must fit it exactly.

The shipped agents (:mod:`controllers.agents`) carry the SHA-256 of each of their files in
``controllers/agents/manifest.json``, checked at load. Every refusal is an
:class:`AgentFileError` (a ValueError) that names the file.
"""

from __future__ import annotations

import hashlib
import io
import json
import warnings
import zipfile
from pathlib import Path

import numpy as np

from controllers.agents import manifest_path, read_manifest

from .algos import ALGOS, algo_class

#: The policy keyword arguments an agent may declare, with their JSON types.
POLICY_KWARGS = {
    "net_arch": (list, dict),
    "log_std_init": (int, float),
    "use_sde": (bool,),
    "n_critics": (int,),
    "share_features_extractor": (bool,),
    "ortho_init": (bool,),
    "squash_output": (bool,),
    "full_std": (bool,),
    "use_expln": (bool,),
}
#: The files of an agent folder (the model: ``best_model.zip`` preferred, else ``model.zip``).
CARD, NORMALISATION, MODELS = "card.json", "obs_normalisation.npz", ("best_model.zip", "model.zip")
#: The observation statistics ``best_model.zip`` was evaluated with (a training run's folder;
#: ``obs_normalisation.npz`` holds the run's final ones, which belong to ``model.zip``).
BEST_NORMALISATION = "best_obs_normalisation.npz"


class AgentFileError(ValueError):
    """An agent file that is refused; the message names it."""


def sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def model_file(folder: Path) -> Path:
    """The folder's model zip (``best_model.zip`` if there, else ``model.zip``)."""
    for name in MODELS:
        if (folder / name).is_file():
            return folder / name
    raise AgentFileError(f"agent folder {folder} holds no {' or '.join(MODELS)}")


def normalisation_file(folder: Path) -> Path:
    """The observation statistics of the model :func:`model_file` loads: for
    ``best_model.zip`` those it was evaluated with (:data:`BEST_NORMALISATION`) where the
    run saved them, else ``obs_normalisation.npz`` (a run before 2026-12-22 saved only its
    final statistics, which its best model was not evaluated with)."""
    folder = Path(folder)
    best = folder / BEST_NORMALISATION
    if model_file(folder).name == MODELS[0] and best.is_file():
        return best
    return folder / NORMALISATION


def read_card(path: Path) -> dict:
    """``card.json`` as a dict, its ``algo`` checked."""
    try:
        card = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise AgentFileError(f"{path}: not a readable JSON card ({e})") from e
    if not isinstance(card, dict) or card.get("algo") not in ALGOS:
        got = card.get("algo") if isinstance(card, dict) else type(card).__name__
        raise AgentFileError(f"{path}: 'algo' must be one of {ALGOS}, got {got!r}")
    return card


def read_normalisation(path: Path) -> dict:
    """The observation statistics: ``mean``, ``var`` (same shape, finite, >= 0), ``clip_obs``
    and ``epsilon`` (finite, > 0) and, if saved, ``count``."""
    try:
        with np.load(path, allow_pickle=False) as z:
            d = {k: np.asarray(z[k], dtype=float) for k in z.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as e:
        raise AgentFileError(f"{path}: not a readable array file ({e})") from e
    missing = [k for k in ("mean", "var", "clip_obs", "epsilon") if k not in d]
    if missing:
        raise AgentFileError(f"{path}: lacks {missing}")
    mean, var = d["mean"], d["var"]
    if mean.ndim != 1 or mean.size == 0 or var.shape != mean.shape:
        raise AgentFileError(f"{path}: mean and var must be one vector of one length, got shapes "
                             f"{mean.shape} and {var.shape}")  # fmt: skip
    if not (np.all(np.isfinite(mean)) and np.all(np.isfinite(var))) or np.any(var < 0):
        raise AgentFileError(f"{path}: mean must be finite and var finite and >= 0")
    for k in ("clip_obs", "epsilon"):
        if d[k].size != 1 or not (np.isfinite(d[k]).all() and float(d[k]) > 0):
            raise AgentFileError(f"{path}: {k} must be one finite value > 0, got {d[k]!r}")
    out = {"mean": mean, "var": var, "clip_obs": float(d["clip_obs"]),
           "epsilon": float(d["epsilon"])}  # fmt: skip
    if "count" in d:
        out["count"] = float(d["count"])
    return out


def _plain_kwargs(path: Path, data: dict) -> dict:
    kw = data.get("policy_kwargs", {})
    if isinstance(kw, dict) and ":serialized:" in kw:
        raise AgentFileError(f"{path}: its policy_kwargs are a pickled object, which is never "
                             "loaded; declare them as plain values")  # fmt: skip
    if not isinstance(kw, dict):
        raise AgentFileError(f"{path}: policy_kwargs must be a JSON object, got {kw!r}")
    for k, v in kw.items():
        if k not in POLICY_KWARGS or not isinstance(v, POLICY_KWARGS[k]):
            raise AgentFileError(f"{path}: policy_kwargs[{k!r}] = {v!r} is not one of the plain "
                                 f"settings {sorted(POLICY_KWARGS)}")  # fmt: skip
    arch = kw.get("net_arch", [])
    sizes = arch if isinstance(arch, list) else [x for v in arch.values() for x in v]
    if not all(isinstance(x, int) and not isinstance(x, bool) and 0 < x <= 4096 for x in sizes):
        raise AgentFileError(f"{path}: net_arch must hold layer sizes 1-4096, got {arch!r}")
    return kw


def read_model(path: Path) -> tuple[dict, dict]:
    """``(policy_kwargs, state_dict)`` from a model zip, read as data (module docstring)."""
    import torch

    try:
        with zipfile.ZipFile(path) as z:
            names = set(z.namelist())
            if "policy.pth" not in names or "data" not in names:
                raise AgentFileError(f"{path}: a stable-baselines3 model zip holds 'data' and "
                                     f"'policy.pth'; this one holds {sorted(names)}")  # fmt: skip
            data = json.loads(z.read("data"))
            weights = z.read("policy.pth")
    except (OSError, zipfile.BadZipFile, json.JSONDecodeError, UnicodeDecodeError,
            EOFError) as e:  # fmt: skip
        raise AgentFileError(f"{path}: not a readable model zip ({e})") from e
    if not isinstance(data, dict):
        raise AgentFileError(f"{path}: its 'data' is not a JSON object")
    kwargs = _plain_kwargs(path, data)
    try:
        with warnings.catch_warnings():  # torch warns on any pickle protocol but its own
            warnings.simplefilter("ignore", UserWarning)
            state = torch.load(io.BytesIO(weights), map_location="cpu", weights_only=True)
    except Exception as e:  # an unpickling refusal, a truncated file: all are refusals
        raise AgentFileError(f"{path}: policy.pth is not a file of tensors ({type(e).__name__}: "
                             f"{' '.join(str(e).split())[:200]})") from e  # fmt: skip
    if not isinstance(state, dict) or not all(isinstance(v, torch.Tensor) for v in state.values()):
        raise AgentFileError(f"{path}: policy.pth must hold a dict of tensors")
    if not all(torch.isfinite(v).all() for v in state.values() if v.is_floating_point()):
        raise AgentFileError(f"{path}: policy.pth holds weights that are not finite")
    return kwargs, state


def build_policy(path: Path, algo: str, n_obs: int, clip_obs: float, kwargs: dict, state: dict):
    """The algorithm's ``MlpPolicy`` for ``n_obs`` observations in +-``clip_obs`` and one
    action in [-1, 1], with ``state`` loaded exactly; in evaluation mode."""
    import torch
    from gymnasium import spaces

    cls = algo_class(algo).policy_aliases["MlpPolicy"]
    obs_space = spaces.Box(-clip_obs, clip_obs, (n_obs,), np.float32)
    act_space = spaces.Box(-1.0, 1.0, (1,), np.float32)
    try:
        policy = cls(obs_space, act_space, lambda _: 0.0, **kwargs)
        policy.load_state_dict(state, strict=True)
    except (RuntimeError, TypeError, ValueError) as e:
        raise AgentFileError(
            f"{path}: its weights are not those of a {algo} MlpPolicy reading {n_obs} "
            f"observations (the normalisation's size) with {kwargs}: "
            f"{' '.join(str(e).split())[:300]}"
        ) from e
    policy.set_training_mode(False)
    policy.to(torch.device("cpu"))
    return policy


def shipped_key(folder: Path) -> str | None:
    """The manifest's key of a folder inside ``controllers/agents`` (``sac``, a set's member
    ``ppo/seed_1``), or None if it lies outside."""
    import controllers.agents as agents

    home, f = agents.AGENTS_DIR.resolve(), Path(folder).resolve()
    return f.relative_to(home).as_posix() if home in f.parents else None


def check_shipped(folder: Path) -> None:
    """A folder under ``controllers/agents`` must be in the manifest with every file's hash."""
    entry = read_manifest().get(shipped_key(folder) or "")
    if entry is None:
        raise AgentFileError(f"{folder}: not a shipped agent (no entry in {manifest_path()}); "
                             "ship it with python -m benchmarks.ship_agent")  # fmt: skip
    for name, digest in entry.items():
        f = folder / name
        if not f.is_file() or sha256(f) != digest:
            raise AgentFileError(f"{f}: its SHA-256 is not the one {manifest_path().name} "
                                 "records for the shipped agent")  # fmt: skip


def manifest_entry(folder: Path) -> dict[str, str]:
    """The hashes of an agent folder's files, for the manifest."""
    return {p.name: sha256(p) for p in sorted(folder.iterdir()) if p.is_file()}
