"""The batched ActiveSuspension engine as a stable-baselines3 ``VecEnv``.

stable-baselines3 trains on its own ``VecEnv`` API, not on Gymnasium's
``VectorEnv``: it wants ``dones`` (terminated or truncated), a list of info
dicts, and a sub-env that ends to be reset at once, with its last
observation in ``infos[i]["terminal_observation"]`` and
``infos[i]["TimeLimit.truncated"]`` set when the time limit ended it. Every
step's info carries the physical signals (:data:`STEP_SIGNALS`) and the reward
terms; the step that ends an episode carries the whole scalar info. This
adapter gives that on top of :class:`~envs.core.SuspensionBatch`, so a PPO run
steps N cars with one batched kernel call, not N Python environments.

Seeding follows stable-baselines3: ``venv.seed(s)`` seeds sub-env ``k`` with
``s + k`` at the next reset.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from .action import checked_actions
from .active_suspension import ACTION_SPACE, observation_space, scalar_info
from .config import EnvConfig
from .core import SuspensionBatch

#: The physical signals every step's info carries (the whole info when an episode ends).
STEP_SIGNALS = ("body_accel_m_s2", "travel_m", "tyre_load_N", "strut_pressure_Pa", "command",
                "accel_wk_m_s2", "hydraulic_power_W", "pump_power_W")  # fmt: skip


def _step_infos(batch: dict, n: int) -> list[dict]:
    """Per car: the physical signals of :data:`STEP_SIGNALS` and the reward terms, as floats."""
    cols = {k: batch[k].tolist() for k in STEP_SIGNALS}
    terms = {t: x.tolist() for t, x in batch["reward_terms"].items()}
    return [{**{k: v[b] for k, v in cols.items()},
             "reward_terms": {t: x[b] for t, x in terms.items()}} for b in range(n)]  # fmt: skip


class SB3VecEnv(VecEnv):
    """``num_envs`` quarter cars as one stable-baselines3 ``VecEnv`` (keywords: EnvConfig)."""

    def __init__(self, num_envs: int = 8, **kwargs: Any) -> None:
        self.config = EnvConfig.from_kwargs(**kwargs)
        self.core = SuspensionBatch(self.config, num_envs)  # num_envs checked there
        self.render_mode = None
        super().__init__(self.core.n_cars, observation_space(self.core.obs_dim), ACTION_SPACE)
        self._actions = np.zeros(self.num_envs)
        self._started = False

    def reset(self) -> np.ndarray:
        seeds = self._seeds
        for k in range(self.num_envs):
            if seeds[k] is not None or not self._started:
                self.core.seed(k, seeds[k])
        self._started = True
        self._reset_seeds()
        self.core.reset_cars(np.arange(self.num_envs))
        return self.core.observations()

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = checked_actions(actions, self.num_envs)

    def step_wait(self):
        if not self._started:
            raise gym.error.ResetNeeded("call reset() before step()")
        c = self.core
        c.step(self._actions)
        obs = c.observations()
        rewards = c.reward.astype(np.float32)
        terminated = c.terminated.copy()
        truncated = c.truncated & ~terminated
        dones = terminated | truncated
        batch_info = c.infos()
        infos = _step_infos(batch_info, self.num_envs)
        ended = np.flatnonzero(dones)
        if ended.size:
            for k in ended:
                infos[k] = scalar_info(batch_info, k)
                infos[k]["terminal_observation"] = obs[k].copy()
                infos[k]["TimeLimit.truncated"] = bool(truncated[k])
            c.reset_cars(ended)
            obs = c.observations()
        return obs, rewards, dones, infos

    def close(self) -> None:
        pass

    # Attribute access as stable-baselines3 expects of a VecEnv of identical sub-envs.
    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        return [getattr(self, attr_name) for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        setattr(self, attr_name, value)

    def env_method(self, method_name: str, *args, indices=None, **kwargs) -> list[Any]:
        return [getattr(self, method_name)(*args, **kwargs) for _ in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]
