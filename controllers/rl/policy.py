"""A trained stable-baselines3 agent as a controller: deterministic, normalisation applied.

A saved agent is a folder written by :mod:`controllers.rl.train`: ``model.zip`` (or
``best_model.zip``, preferred), ``obs_normalisation.npz`` (the VecNormalize
statistics the policy was trained with: mean, variance, clip, epsilon) and
``card.json`` (algorithm, configuration, seed, timesteps, wall time, the env keywords
it was trained on). :class:`SB3Policy` has the controller interface
(:class:`controllers.base.Controller`'s ``predict`` and ``reset``), so the benchmark
runs it beside the classical controllers (``ride_comfort --agent DIR``). The folder is read
as data, never unpickled (:mod:`controllers.rl.agent_files`).

Its actions are computed with one torch thread, whatever the process's setting
(:func:`one_torch_thread`): torch's matrix product gives a batch's last rows different last
bits on one thread and on two (a batch of 5 observations: the fifth action differed,
measured), so an agent's run would otherwise depend on where it ran (a Ray worker runs one
thread, the local process two). On a small policy one thread is also the faster (29 against
82 us for a batch of 5, measured).
"""

from __future__ import annotations

import copy
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from envs.observation import checked_episode_start, checked_observations

from .algos import ALGOS, algo_class  # noqa: F401 (ALGOS: the package's API)


@contextmanager
def one_torch_thread() -> Iterator[None]:
    """A context in which torch computes on one intra-op thread; the count it had after."""
    import torch

    before = torch.get_num_threads()
    if before == 1:
        yield
        return
    torch.set_num_threads(1)
    try:
        yield
    finally:
        torch.set_num_threads(before)


def requirements_of(card: dict, transfer: bool = False) -> tuple[str, ...]:
    """What an agent needs of an actuator: a command that sets what the one it was trained on
    set (its action is a fraction of that command's range: +-1 on a valve is +-0.25 A of
    coil current, on a force actuator it would be +-3.9 kN), unless ``transfer`` (run it
    anyway, on a command of another kind); and one that supplies power if the one it was
    trained on did, transferred or not (a push up or down is not a damping setting)."""
    from suspension.actuators import make_actuator

    caps = make_actuator(card.get("env", {}).get("actuator", "full_valve")).capabilities
    return (("supplies_power",) if caps.supplies_power else ()) + (
        () if transfer else (f"commands_{caps.commands}",))  # fmt: skip


class SB3Policy:
    """A saved agent with the controller interface (module docstring).

    ``model`` is the agent's stable-baselines3 policy (its ``predict`` is used).
    """

    #: whether it holds a heavier car's ride height (``Controller.levels_payload``): the
    #: shipped agents were trained on the nominal car and do not (tests/test_levelling.py)
    levels_payload = False

    def __init__(self, model, obs_mean: np.ndarray, obs_var: np.ndarray, clip_obs: float,
                 epsilon: float, card: dict) -> None:  # fmt: skip
        self.model = model
        self.obs_mean = np.asarray(obs_mean, dtype=float)
        self.obs_std = np.sqrt(np.asarray(obs_var, dtype=float) + epsilon)
        self.clip_obs = float(clip_obs)
        self.card = card
        self.name = card.get("name", "agent")
        from .residual import ResidualSpec

        #: the base controller and scale of a residual agent (:mod:`~controllers.rl.residual`),
        #: or None; its base is built for each env (:meth:`adapt_to`)
        self.residual = ResidualSpec.from_dict(
            card.get("residual"), f"agent {self.name}: card.json's residual"
        )
        self._residual = None

    @classmethod
    def load(cls, path: str | Path) -> SB3Policy:
        """Load the agent saved in folder ``path`` as data (:mod:`~controllers.rl.agent_files`:
        nothing in it is unpickled or run; a shipped agent's files must match the manifest's
        hashes); :class:`~controllers.rl.agent_files.AgentFileError` naming the file refused."""
        from . import agent_files as af
        from . import foreign_agents as fa

        folder = Path(path)
        if folder.is_file() and folder.suffix == ".zip":  # a bare stable-baselines3 model
            return cls._built(*fa.read_model_file(folder))
        if not folder.is_dir():
            raise af.AgentFileError(
                f"agent path {folder} is neither a folder (of controllers.rl.train or rl-zoo3) "
                "nor a model .zip"
            )
        if fa.zoo_run(folder) is not None and not (folder / af.CARD).is_file():
            return cls._built(*fa.read_zoo_run(folder))
        if af.shipped_key(folder) is not None:
            af.check_shipped(folder)
        missing = [n for n in (af.CARD, af.NORMALISATION) if not (folder / n).is_file()]
        if missing:
            raise af.AgentFileError(f"agent folder {folder} lacks {missing}")
        card = af.read_card(folder / af.CARD)
        norm = af.read_normalisation(af.normalisation_file(folder))
        return cls._built(card, norm, af.model_file(folder))

    @classmethod
    def _built(cls, card: dict, norm: dict, model_path: Path) -> SB3Policy:
        """The agent of a card, its observation statistics and its model zip (read as data)."""
        from . import agent_files as af

        kwargs, state = af.read_model(model_path)
        policy = af.build_policy(model_path, card["algo"], norm["mean"].size, norm["clip_obs"],
                                 kwargs, state)  # fmt: skip
        return cls(policy, norm["mean"], norm["var"], norm["clip_obs"], norm["epsilon"], card)

    @property
    def preview(self) -> tuple[float, int] | None:
        """``(preview_s, preview_points)`` the agent was trained with, or None: a benchmark
        gives the env this preview (:func:`benchmarks.ride_comfort.run_suite`)."""
        p = float(self.card.get("preview_s", 0.0) or 0.0)
        return (p, int(self.card.get("env", {}).get("preview_points", 5))) if p > 0 else None

    @property
    def observation_size(self) -> int:
        """The observation's length the agent reads: the sensors, then its preview."""
        return int(self.obs_mean.size)

    @classmethod
    def factory(cls, path: str | Path, transfer: bool = False):
        """A controller factory (:mod:`controllers.registry`): the agent, checked against the
        env's configuration: the actuator's command must set what the one it was trained on
        set (:func:`requirements_of`; ``transfer`` runs it on another kind, a name's
        ``transfer:`` prefix), its preview, if the env has one, must be the agent's (an
        agent without preview reads the sensor slots of an env with one)."""
        policy = cls.load(path)
        requires = requirements_of(policy.card, transfer)
        power = tuple(r for r in requires if not r.startswith("commands_"))

        def build(config):
            from controllers.base import unmet
            from envs.observation import N_SENSOR_OBS
            from suspension.actuators import make_actuator

            if config.full_state:
                raise ValueError("agents are trained without full_state")
            why = unmet(policy.name, requires, config.actuator)
            if why:
                trained = make_actuator(policy.card.get("env", {}).get("actuator", "full_valve"))
                mode = policy.card.get("action_mode", "delta")
                raise ValueError(
                    f"{why}: agent {path} was trained on {trained.name!r} (its command sets "
                    f"{trained.capabilities.commands}, {mode} actions in [-1, 1] of its range)"
                    + ("; prefix its name with 'transfer:' to run it there anyway"
                       if not unmet(policy.name, power, config.actuator) else "")
                )  # fmt: skip
            want = policy.preview
            have = (config.preview_s, config.preview_points) if config.preview_s > 0 else None
            if want is not None and have is not None and have != want:
                raise ValueError(
                    f"agent {path} was trained with preview_s={want[0]}, preview_points="
                    f"{want[1]}; this env has preview_s={have[0]}, preview_points={have[1]}"
                )
            expected = N_SENSOR_OBS + (want[1] if want else 0) + (policy.residual is not None)
            if expected != policy.observation_size:
                raise ValueError(
                    f"agent {path} was trained on {policy.observation_size} observations, its "
                    f"card implies {expected}: the card does not belong to the model"
                )
            if config.action_mode != policy.card.get("action_mode", "delta"):
                raise ValueError(f"agent {path} acts in {policy.card.get('action_mode')} mode, "
                                 f"this env in {config.action_mode}")  # fmt: skip
            own = copy.copy(policy)  # its own base and scaling per env; the weights shared
            own.adapt_to(config)
            return own

        build.requires = requires
        return build

    def adapt_to(self, config) -> None:
        """Scale actions and the action-normalised observations between the agent's delta
        range and the env's (an agent trained at +-0.1 A acts in a +-0.25 A env as it
        learned to: the same currents)."""
        from envs.action import ActionMap
        from suspension.actuators import make_actuator

        actuator = make_actuator(config.actuator)
        design = config.design_params
        command, default = actuator.command(design), actuator.default_delta(design)
        env_map = ActionMap.for_command(command, config.action_mode, config.delta_range, default)
        mode = self.card.get("action_mode", "delta")
        own = ActionMap.for_command(command, mode, self.card.get("env", {}).get("delta_range"),
                                    default)  # fmt: skip
        self._ratio = own.delta / env_map.delta if config.action_mode == "delta" else 1.0
        if self.residual is not None:
            from .residual import ResidualAct

            self._residual = ResidualAct(self.residual, self.residual.build_base(config))

    def reset(self) -> None:
        """A feed-forward policy keeps no state; a residual agent's base forgets its own."""
        if self._residual is not None:
            self._residual.reset()

    def normalise(self, observation: np.ndarray) -> np.ndarray:
        return np.clip((observation - self.obs_mean) / self.obs_std, -self.clip_obs,
                       self.clip_obs).astype(np.float32)  # fmt: skip

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        """Actions for observations (scalar or batched), deterministically by default."""
        res = self._residual
        if res is None and self.residual is not None:
            raise ValueError(f"agent {self.name} is a residual on {self.residual.base}: build it "
                             "for an env (its factory) before predict")  # fmt: skip
        # the env's slots it reads (a residual agent's last slot is its base's action)
        k = self.observation_size - (res is not None)
        if np.shape(observation)[-1:] < (k,) and np.ndim(observation) in (1, 2):
            raise ValueError(
                f"agent {self.name} reads {k} observations, got {np.shape(observation)[-1]}"
                + (f": give the env preview_s={self.preview[0]}" if self.preview else "")
            )
        obs2, single = checked_observations(observation, k, f"agent {self.name}")
        starts = checked_episode_start(episode_start, obs2.shape[0], f"agent {self.name}")
        obs = obs2[:, :k]  # an env with preview or full state: the slots this agent reads
        r = getattr(self, "_ratio", 1.0)
        if res is not None:
            base = res.base_action(obs2[:, : res.base.observation_slots], starts)
            obs = res.agent_observation(obs, base / r)
        if r != 1.0:  # the env's action units to the agent's, and back
            from envs.observation import OBS_SLOT

            obs = obs.copy()
            obs[..., [OBS_SLOT["actuator_state"], OBS_SLOT["last_action"]]] /= r
        with one_torch_thread():  # the same bits wherever it runs (module docstring)
            x = self.normalise(obs)
            if deterministic and _is_actor_critic(self.model):
                action = _actor_mean(self.model, x)
            else:
                action, _ = self.model.predict(x, deterministic=deterministic)
        action = np.clip(action, -1.0, 1.0).reshape(-1)
        if res is not None:
            out = res.act(base, action * r)
        else:
            out = np.clip(action * r, -1.0, 1.0).astype(np.float32)
        out = out.reshape(-1, 1)
        return (out[0] if single else out), state


def _is_actor_critic(model) -> bool:
    from stable_baselines3.common.policies import ActorCriticPolicy

    return isinstance(model, ActorCriticPolicy) and not model.squash_output


def _actor_mean(model, obs: np.ndarray) -> np.ndarray:
    """An actor-critic policy's deterministic action, its Gaussian's mean (as its ``predict``
    gives it, bit for bit: tests/test_agent_files.py), without the distribution objects
    ``predict`` builds each call (48 against 267 us for a batch of 3, measured): a
    benchmark steps every member of a set each control period."""
    import torch

    batch = np.atleast_2d(obs)
    with torch.no_grad():
        features = model.extract_features(torch.as_tensor(batch), model.pi_features_extractor)
        mean = model.action_net(model.mlp_extractor.forward_actor(features)).numpy()
    return mean[0] if np.ndim(obs) == 1 else mean
