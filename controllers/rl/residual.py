"""Residual agents: a policy that learns a correction to a classical controller's command.

Residual policy learning (Johannink et al., ICRA 2019; Silver et al., arXiv:1812.06298):
the action sent to the car is the base controller's plus the agent's, scaled,

    a = clip(a_base + scale * a_agent, -1, 1),

both normalised actions of the env (:mod:`envs.action`), and the agent observes the env's
observation with the base's action appended as one more slot. An agent that outputs 0 drives
the car as its base does, so training starts from the base's ride rather than from an
untrained policy's, and what the agent learns is what the base's linear design leaves on the
road (the valve's amplitude-dependent gain, its dead zone, the stops).

The base is one of the built-in classical controllers (:data:`controllers.CONTROLLERS`, by
name: an agent folder names it as data, and no name outside that table is ever imported),
built for the env's configuration as the benchmark builds it: what an ECU knows, the nominal
car and the sensors. A base whose estimator propagates its own command (lqr, lqg and their
heirs: :attr:`controllers.base.Controller.propagates_command`) is told the command actually
sent (:meth:`~controllers.base.Controller.applied`), so its estimate follows the car.

- :class:`ResidualVecEnv` wraps a stable-baselines3 ``VecEnv`` (training,
  :mod:`controllers.rl.train` with a ``[residual]`` table in its configuration);
- :class:`ResidualAct` composes a trained agent with its base at run time
  (:class:`controllers.rl.policy.SB3Policy` for an agent whose card has ``residual``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from stable_baselines3.common.vec_env import VecEnvWrapper

#: The residual's scale on the agent's action, allowed range (0 would be the base alone; 2
#: lets the agent reverse any base action).
SCALE_RANGE = (0.0, 2.0)


@dataclass(frozen=True)
class ResidualSpec:
    """What a residual agent rides on: the base controller's name and the residual's scale.

    Parameters
    ----------
    base : str
        A built-in classical controller (:data:`controllers.CONTROLLERS`).
    scale : float
        The agent's action is multiplied by this before it is added, in (0, 2].
    """

    base: str
    scale: float

    def __post_init__(self) -> None:
        from controllers import CONTROLLERS

        if not isinstance(self.base, str) or self.base not in CONTROLLERS:
            raise ValueError(f"residual base must be one of the built-in controllers "
                             f"{sorted(CONTROLLERS)}, got {self.base!r}")  # fmt: skip
        lo, hi = SCALE_RANGE
        s = self.scale
        if isinstance(s, bool) or not isinstance(s, (int, float)) or not (lo < s <= hi):
            raise ValueError(f"residual scale must lie in ({lo}, {hi}], got {s!r}")

    @classmethod
    def from_dict(cls, d: dict | None, where: str = "residual") -> ResidualSpec | None:
        """The spec of a configuration's or a card's ``residual`` table (None if absent)."""
        if d is None:
            return None
        if not isinstance(d, dict) or set(d) != {"base", "scale"}:
            raise ValueError(f"{where} must be a table of exactly base and scale, got {d!r}")
        try:
            return cls(d["base"], d["scale"])
        except ValueError as e:
            raise ValueError(f"{where}: {e}") from None

    def as_dict(self) -> dict:
        return {"base": self.base, "scale": self.scale}

    def build_base(self, config):
        """The base controller for an env of ``config`` (an :class:`envs.config.EnvConfig`)."""
        from controllers import CONTROLLERS

        return CONTROLLERS[self.base](config)


class ResidualAct:
    """One period of a residual agent at run time: the base's action, the agent's
    observation (the env's observation, the base's action appended), the sum sent.

    Parameters
    ----------
    spec : ResidualSpec
        The base and the scale.
    base : Controller
        The base, built for the env it runs in.
    """

    def __init__(self, spec: ResidualSpec, base) -> None:
        self.spec, self.base = spec, base

    def base_action(self, observation: np.ndarray, episode_start: np.ndarray) -> np.ndarray:
        """The base's normalised actions (N,) for a batch of the env's observations."""
        a, _ = self.base.predict(np.atleast_2d(observation), episode_start=episode_start)
        return np.asarray(a, dtype=np.float64).reshape(-1)

    @staticmethod
    def agent_observation(observation: np.ndarray, base_action: np.ndarray) -> np.ndarray:
        """The agent's observations (N, d + 1): the env's, the base's action appended."""
        obs = np.atleast_2d(np.asarray(observation, dtype=np.float32))
        return np.concatenate([obs, base_action.reshape(-1, 1).astype(np.float32)], axis=1)

    def act(self, base_action: np.ndarray, agent_action: np.ndarray) -> np.ndarray:
        """The action sent (N,), the base told of it."""
        a = np.clip(np.asarray(agent_action, dtype=np.float64).reshape(-1), -1.0, 1.0)
        sent = np.clip(base_action + self.spec.scale * a, -1.0, 1.0).astype(np.float32)
        self.base.applied(sent)
        return sent

    def reset(self) -> None:
        self.base.reset()


def residual_observation_space(space):
    """The agent's observation space: the env's with one more (unbounded) slot."""
    from gymnasium import spaces

    return spaces.Box(-np.inf, np.inf, (space.shape[0] + 1,), np.float32)


def wrap(venv, spec: ResidualSpec | None, config) -> object:
    """``venv`` as a :class:`ResidualVecEnv` on ``spec`` (``venv`` itself if None)."""
    return venv if spec is None else ResidualVecEnv(venv, spec, config)


class ResidualVecEnv(VecEnvWrapper):
    """A stable-baselines3 ``VecEnv`` whose agent acts as a residual on a base controller
    (module docstring). ``config`` is the wrapped env's configuration (the base is built for
    it). A sub-env that ends is reset by the wrapped env; its base starts afresh there
    (``episode_start``). The ``terminal_observation`` of an ended episode (used to bootstrap
    a truncated episode's value) carries the base action of that episode's last period:
    the base is not stepped on it, since its state already belongs to the next episode's
    first observation."""

    def __init__(self, venv, spec: ResidualSpec, config) -> None:
        super().__init__(venv, observation_space=residual_observation_space(
            venv.observation_space))  # fmt: skip
        self.residual = spec  # (VecEnv's own .spec is a gym EnvSpec)
        self.step_of = ResidualAct(spec, spec.build_base(config))
        self._starts = np.ones(venv.num_envs, dtype=bool)
        self._base_action = np.zeros(venv.num_envs)

    def _observe(self, obs: np.ndarray) -> np.ndarray:
        self._base_action = self.step_of.base_action(obs, self._starts)
        return self.step_of.agent_observation(obs, self._base_action)

    def reset(self) -> np.ndarray:
        self.step_of.reset()
        self._starts = np.ones(self.num_envs, dtype=bool)
        return self._observe(self.venv.reset())

    def step_async(self, actions: np.ndarray) -> None:
        sent = self.step_of.act(self._base_action, actions)
        self.venv.step_async(sent.reshape(-1, 1))

    def step_wait(self):
        obs, rewards, dones, infos = self.venv.step_wait()
        for k in np.flatnonzero(dones):
            last = infos[k].get("terminal_observation")
            if last is not None:
                infos[k]["terminal_observation"] = np.append(
                    last, np.float32(self._base_action[k])).astype(np.float32)  # fmt: skip
        self._starts = np.asarray(dones, dtype=bool).copy()
        return self._observe(obs), rewards, dones, infos
