"""Agents trained by other tools, read as data: an rl-zoo3 output folder, a bare SB3 model.

``ride_comfort --agent PATH`` takes, besides a folder of :mod:`controllers.rl.train`:

- **an rl-zoo3 run folder** (``logs/ppo/ActiveSuspensionTrain-v0_1``, what
  ``python -m rl_zoo3.train --env ID --gym-packages envs`` writes): its ``<ID>.zip`` (the
  final model, what rl-zoo3's ``enjoy`` loads by default), ``<ID>/vecnormalize.pkl`` if it
  normalised, and ``<ID>/args.yml`` and ``<ID>/config.yml`` (the env id, its keywords,
  the hyperparameters);
- **a stable-baselines3 model file** (``model.zip``): an agent trained on
  ``ActiveSuspension-v0`` at its defaults (the full valve) without observation
  normalisation, unless a ``vecnormalize.pkl`` lies beside it.

Nothing in them is run. ``vecnormalize.pkl`` is a pickle (loading it the usual way runs
any code its author put there): it is read by :class:`DataUnpickler`, which resolves no
name but numpy's array and dtype constructors; VecNormalize, its running statistics and
the spaces become inert :class:`Record` objects holding their attributes, and any other
name refuses the file. The YAML files carry Python tags (``!!python/object/apply:
collections.OrderedDict``): read by :class:`DataYamlLoader`, which builds those two tags
(an ordered dict, a tuple) as data and refuses every other Python tag. The model zip is
read as :func:`~controllers.rl.agent_files.read_model` reads ours (``policy.pth`` as
tensors, ``policy_kwargs`` as plain JSON); its algorithm is named by its ``policy_class``
entry, read by the same unpickler (a name, never imported).

What the agent was trained on (the actuator, the action mode and range, the preview) is
the env id's registered keywords (:mod:`envs`) updated by rl-zoo3's ``env_kwargs``; an id
that is not this testbed's, or an rl-zoo3 env wrapper the benchmark cannot put around its
env (``env_wrapper``, ``frame_stack``), is refused naming the file.
"""

from __future__ import annotations

import base64
import binascii
import io
import json
import pickle
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from .agent_files import AgentFileError, read_model

#: The model zip's ``policy_class`` (module, name) of each algorithm (PPO's is A2C's too:
#: both act through the same actor-critic policy).
POLICY_CLASSES = {
    ("stable_baselines3.common.policies", "ActorCriticPolicy"): "ppo",
    ("stable_baselines3.sac.policies", "SACPolicy"): "sac",
    ("stable_baselines3.td3.policies", "TD3Policy"): "td3",
}
#: The first layer of each algorithm's actor (its input size is the observation's).
FIRST_LAYERS = (
    "mlp_extractor.policy_net.0.weight",
    "actor.latent_pi.0.weight",
    "actor.mu.0.weight",
)
#: numpy's constructors of arrays, dtypes and scalars: the only names a data pickle may run.
_NUMPY = {
    (f"{pkg}.{mod}", name)
    for pkg in ("numpy.core", "numpy._core")
    for mod, name in (
        ("multiarray", "_reconstruct"),
        ("multiarray", "scalar"),
        ("numeric", "_frombuffer"),
    )
} | {("numpy", "ndarray"), ("numpy", "dtype")}
#: Names that become inert :class:`Record` objects (the objects VecNormalize pickles).
_RECORDS = {
    ("stable_baselines3.common.vec_env.vec_normalize", "VecNormalize"),
    ("stable_baselines3.common.running_mean_std", "RunningMeanStd"),
    ("gymnasium.spaces.box", "Box"),
    ("gymnasium.spaces.discrete", "Discrete"),
    ("gymnasium.spaces.dict", "Dict"),
    ("numpy.random._pickle", "__generator_ctor"),
    ("numpy.random._pickle", "__bit_generator_ctor"),
    ("numpy.random._pickle", "__randomstate_ctor"),
    ("numpy.random._pcg64", "PCG64"),
    ("numpy.random._mt19937", "MT19937"),
    ("numpy.random.bit_generator", "__pyx_unpickle_SeedSequence"),
    ("numpy.random.bit_generator", "SeedSequence"),
    ("collections", "OrderedDict"),
    ("collections", "deque"),
}
#: The env wrappers of rl-zoo3 hyperparameters that change what the policy sees or does.
ZOO_WRAPPERS = ("env_wrapper", "frame_stack", "vec_env_wrapper")


class Record:
    """An object a data pickle named (VecNormalize, a space, a generator): inert, holding
    the arguments it was built with (``args``) and the state it was given (``state``)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        self.name = ""
        self.args, self.kwargs, self.state = args, kwargs, {}

    def __setstate__(self, state: Any) -> None:
        self.state = state if isinstance(state, dict) else {"state": state}

    def get(self, key: str, default: Any = None) -> Any:
        return self.state.get(key, default)


def _record_class(module: str, name: str) -> type:
    return type(name, (Record,), {"__module__": "controllers.rl.foreign_agents.records",
                                  "qualname": f"{module}.{name}"})  # fmt: skip


class DataUnpickler(pickle.Unpickler):
    """A pickle read as data (module docstring): numpy's constructors resolve, the known
    objects become :class:`Record` stand-ins, any other name is an
    :class:`pickle.UnpicklingError` that names it."""

    def find_class(self, module: str, name: str) -> Any:
        if (module, name) in _NUMPY:
            return super().find_class(module, name)
        if (module, name) in _RECORDS or (module, name) in POLICY_CLASSES:
            return _record_class(module, name)
        raise pickle.UnpicklingError(
            f"it names {module}.{name}, which a data file may not (only numpy arrays and "
            "VecNormalize's statistics)"
        )


def read_pickle(path: Path, blob: bytes | None = None) -> Any:
    """The data of a pickle file (or of ``blob``, naming ``path``), via :class:`DataUnpickler`;
    :class:`AgentFileError` naming ``path`` if it names anything else or is damaged."""
    try:
        raw = Path(path).read_bytes() if blob is None else blob
        return DataUnpickler(io.BytesIO(raw)).load()
    except (OSError, pickle.UnpicklingError, EOFError, ValueError, TypeError, AttributeError,
            IndexError, KeyError) as e:  # fmt: skip
        raise AgentFileError(f"{path}: not read as data ({type(e).__name__}: "
                             f"{' '.join(str(e).split())[:200]})") from e  # fmt: skip


def read_vecnormalize(path: Path) -> dict:
    """A ``vecnormalize.pkl``'s observation statistics in the form of
    :func:`~controllers.rl.agent_files.read_normalisation` (``mean``, ``var``,
    ``clip_obs``, ``epsilon``, ``count``); with ``norm_obs`` off, the identity (mean 0,
    variance ``1 - epsilon``, no clip within any observation's reach)."""
    vn = read_pickle(path)
    if type(vn).__name__ != "VecNormalize":
        raise AgentFileError(f"{path}: holds a {type(vn).__name__}, not a VecNormalize")
    if vn.get("norm_obs_keys"):
        raise AgentFileError(f"{path}: normalises a dict observation; this env's is one vector")
    epsilon = float(vn.get("epsilon", 1e-8))
    rms = vn.get("obs_rms")
    if not isinstance(rms, Record):
        raise AgentFileError(f"{path}: holds no observation statistics (obs_rms)")
    mean = np.asarray(rms.get("mean"), dtype=float)
    var = np.asarray(rms.get("var"), dtype=float)
    if mean.ndim != 1 or mean.size == 0 or var.shape != mean.shape:
        raise AgentFileError(f"{path}: obs_rms mean and var must be one vector of one length")
    if not (np.all(np.isfinite(mean)) and np.all(np.isfinite(var))) or np.any(var < 0):
        raise AgentFileError(f"{path}: obs_rms mean must be finite and var finite and >= 0")
    clip = float(vn.get("clip_obs", 10.0))
    if not (np.isfinite(clip) and clip > 0 and np.isfinite(epsilon) and epsilon > 0):
        raise AgentFileError(f"{path}: clip_obs and epsilon must be finite and > 0")
    if not vn.get("norm_obs", True):
        mean, var, clip = np.zeros_like(mean), np.full_like(var, 1.0 - epsilon), 1e30
    return {"mean": mean, "var": var, "clip_obs": clip, "epsilon": epsilon,
            "count": float(np.asarray(rms.get("count", 0.0)))}  # fmt: skip


def model_algo(path: Path) -> str:
    """The algorithm a stable-baselines3 model zip was trained with, from its ``policy_class``
    (:data:`POLICY_CLASSES`; read as a name)."""
    try:
        with zipfile.ZipFile(path) as z:
            entry = json.loads(z.read("data")).get("policy_class", {})
        blob = base64.b64decode(entry[":serialized:"], validate=True)
    except (OSError, KeyError, TypeError, AttributeError, zipfile.BadZipFile, binascii.Error,
            json.JSONDecodeError, UnicodeDecodeError) as e:  # fmt: skip
        raise AgentFileError(f"{path}: names no policy_class ({type(e).__name__}: {e})") from e
    named = getattr(read_pickle(path, blob), "qualname", None)
    for (mod, name), algo in POLICY_CLASSES.items():
        if named == f"{mod}.{name}":
            return algo
    raise AgentFileError(f"{path}: its policy_class is not one of {sorted(POLICY_CLASSES)}")


# --- rl-zoo3's YAML -----------------------------------------------------------------------


def _yaml_loader():
    import yaml

    class DataYamlLoader(yaml.SafeLoader):
        """YAML with rl-zoo3's two Python tags built as data (an ordered dict from its pairs,
        a tuple); any other Python tag is refused by SafeLoader."""

    def ordered(loader, node):
        pairs = loader.construct_sequence(node.value[0], deep=True) if node.value else []
        return {k: v for k, v in pairs}

    DataYamlLoader.add_constructor(
        "tag:yaml.org,2002:python/object/apply:collections.OrderedDict", ordered
    )
    DataYamlLoader.add_constructor(
        "tag:yaml.org,2002:python/tuple",
        lambda loader, node: tuple(loader.construct_sequence(node, deep=True)),
    )
    return DataYamlLoader


def read_zoo_yaml(path: Path) -> dict:
    """An rl-zoo3 ``args.yml`` or ``config.yml`` as a dict (:class:`DataYamlLoader`)."""
    import yaml

    try:
        out = yaml.load(Path(path).read_text(), Loader=_yaml_loader())  # data: _yaml_loader
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as e:
        raise AgentFileError(f"{path}: not read as data ({type(e).__name__}: "
                             f"{' '.join(str(e).split())[:200]})") from e  # fmt: skip
    if not isinstance(out, dict):
        raise AgentFileError(f"{path}: not a mapping")
    return out


def _env_setup(path: Path, env_id: str, env_kwargs: dict | None) -> dict:
    """The env keywords an agent was trained with: ``env_id``'s registered ones updated
    by ``env_kwargs``; refused naming ``path`` if the id is not this testbed's."""
    import gymnasium as gym

    import envs

    ids = (envs.ENV_ID, envs.TRAIN_ENV_ID)
    if env_id not in ids:
        raise AgentFileError(f"{path}: trained on env {env_id!r}; this testbed scores agents "
                             f"of its own ids {ids}")  # fmt: skip
    if env_kwargs is not None and not isinstance(env_kwargs, dict):
        raise AgentFileError(f"{path}: env_kwargs must be a mapping, got {env_kwargs!r}")
    return dict(gym.spec(env_id).kwargs) | dict(env_kwargs or {})


def _card(name: str, algo: str, setup: dict, source: dict) -> dict:
    """A card (:mod:`controllers.rl.agent_files`' fields) for an agent of another tool."""
    env = {k: (list(v) if isinstance(v, tuple) else v) for k, v in setup.items()}
    return {"name": name, "algo": algo, "env": env,
            "action_mode": env.get("action_mode", "delta"),
            "preview_s": float(env.get("preview_s", 0.0) or 0.0), "source": source}  # fmt: skip


def zoo_run(folder: Path) -> tuple[str, Path] | None:
    """``(env_id, model_zip)`` if ``folder`` is an rl-zoo3 run folder, else None."""
    for args in sorted(Path(folder).glob("*/args.yml")):
        env_id = args.parent.name
        model = folder / f"{env_id}.zip"
        if model.is_file():
            return env_id, model
    return None


def read_zoo_run(folder: Path) -> tuple[dict, dict, Path]:
    """``(card, normalisation, model_zip)`` of an rl-zoo3 run folder (module docstring)."""
    env_id, model = zoo_run(folder)
    stats = folder / env_id
    args = read_zoo_yaml(stats / "args.yml")
    config = read_zoo_yaml(stats / "config.yml") if (stats / "config.yml").is_file() else {}
    wrappers = [k for k in ZOO_WRAPPERS if config.get(k)]
    if wrappers:
        raise AgentFileError(f"{stats / 'config.yml'}: trained inside {wrappers} "
                             f"({[config[k] for k in wrappers]}), which the benchmark does not "
                             "put around its env")  # fmt: skip
    if args.get("env", env_id) != env_id:
        raise AgentFileError(f"{stats / 'args.yml'}: names env {args.get('env')!r}, its folder "
                             f"{env_id!r}")  # fmt: skip
    setup = _env_setup(stats / "args.yml", env_id, args.get("env_kwargs"))
    algo = model_algo(model)
    if args.get("algo") not in (None, algo) and not (algo == "ppo" and args["algo"] == "a2c"):
        raise AgentFileError(f"{stats / 'args.yml'}: says algo {args['algo']!r}, its model "
                             f"{model.name} is a {algo} policy")  # fmt: skip
    card = _card(folder.name, algo, setup,
                 {"tool": "rl-zoo3", "env_id": env_id, "seed": args.get("seed"),
                  "model": model.name})  # fmt: skip
    norm = _normalisation_or_identity(stats / "vecnormalize.pkl", model)
    return card, norm, model


def read_model_file(path: Path) -> tuple[dict, dict, Path]:
    """``(card, normalisation, model_zip)`` of a bare stable-baselines3 model file: trained on
    ``ActiveSuspension-v0`` at its defaults, normalised by a ``vecnormalize.pkl`` beside it
    if there is one (module docstring)."""
    import envs

    algo = model_algo(path)
    setup = _env_setup(path, envs.ENV_ID, None)
    card = _card(path.stem, algo, setup, {"tool": "stable-baselines3", "env_id": envs.ENV_ID,
                                          "model": path.name})  # fmt: skip
    return card, _normalisation_or_identity(path.parent / "vecnormalize.pkl", path), path


def _normalisation_or_identity(pkl: Path, model: Path) -> dict:
    """``pkl``'s statistics, or the identity for as many observations as the model reads."""
    if pkl.is_file():
        return read_vecnormalize(pkl)
    _, state = read_model(model)
    first = next((state[k] for k in FIRST_LAYERS if k in state), None)
    if first is None or first.ndim != 2:
        raise AgentFileError(f"{model}: its first layer's weights are not found")
    n = int(first.shape[1])
    return {"mean": np.zeros(n), "var": np.full(n, 1.0 - 1e-8), "clip_obs": 1e30,
            "epsilon": 1e-8}  # fmt: skip
