"""The natively batched ActiveSuspension environment: N cars, one batched kernel call a step.

A :class:`gymnasium.vector.VectorEnv` with Gymnasium's default autoreset
mode (next step): a sub-env that ends returns its last observation with
``terminated`` or ``truncated``; the step after, it is reset and returns its
first observation with reward 0. ``reset(seed=s)`` seeds sub-env ``k`` with
``s + k``, so that it equals a scalar env reset with that seed, step for step.
"""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .action import checked_actions
from .active_suspension import ACTION_SPACE, observation_space
from .config import EnvConfig
from .core import SuspensionBatch


class ActiveSuspensionVectorEnv(VectorEnv):
    """``num_envs`` quarter cars stepped together by the batched kernel."""

    metadata: ClassVar[dict] = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, num_envs: int = 1, render_mode: str | None = None, **kwargs: Any) -> None:
        if render_mode is not None:
            raise ValueError("the vector env does not render; render a scalar env instead")
        self.config = EnvConfig.from_kwargs(**kwargs)
        self.core = SuspensionBatch(self.config, num_envs)  # num_envs checked there
        self.num_envs = self.core.n_cars
        self.single_observation_space = observation_space(self.core.obs_dim)
        self.single_action_space = ACTION_SPACE
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.render_mode = None
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        self._kwargs = kwargs
        self._started = False

    def reset(self, *, seed: int | list[int] | None = None, options: dict | None = None):
        if seed is not None:
            seeds = _seeds(seed, self.num_envs)
            for k, s in enumerate(seeds):
                self.core.seed(k, s)
        elif not self._started:
            for k in range(self.num_envs):
                self.core.seed(k, None)
        self._started = True
        self.core.reset_cars(np.arange(self.num_envs))
        self._autoreset[:] = False
        return self.core.observations(), self.core.infos()

    def step(self, actions):
        if not self._started:
            raise gym.error.ResetNeeded("call reset() before step()")
        a = checked_actions(actions, self.num_envs)
        c = self.core
        c.step(a)
        done_before = np.flatnonzero(self._autoreset)
        if done_before.size:
            c.reset_cars(done_before)
        term = c.terminated.copy()
        trunc = c.truncated.copy()
        term[done_before] = trunc[done_before] = False
        self._autoreset = term | trunc
        return c.observations(), c.reward.copy(), term, trunc, c.infos()

    def __getstate__(self):
        return {"kwargs": self._kwargs, "num_envs": self.num_envs, "core": self.core.state_dict(),
                "autoreset": self._autoreset.copy(), "started": self._started}  # fmt: skip

    def __setstate__(self, state):
        self.__init__(state["num_envs"], **state["kwargs"])
        self.core.load_state_dict(state["core"])
        self._autoreset = state["autoreset"]
        self._started = state["started"]


def _seeds(seed: Any, n: int) -> list[int]:
    """The ``n`` sub-env seeds of ``reset(seed=...)``: an int ``s`` gives ``s, s+1, ...``."""

    def ok(x: Any) -> bool:
        return isinstance(x, (int, np.integer)) and not isinstance(x, bool) and x >= 0

    if ok(seed):
        return [int(seed) + k for k in range(n)]
    if isinstance(seed, (list, tuple, np.ndarray)) and len(seed) == n and all(map(ok, seed)):
        return [int(x) for x in seed]
    raise ValueError(f"seed must be an int >= 0 or a list of {n} such ints, got {seed!r}")


def make_vec(num_envs: int, **kwargs: Any) -> ActiveSuspensionVectorEnv:
    """``gymnasium.make_vec("ActiveSuspension-v0", num_envs, "vector_entry_point", **kwargs)``."""
    return gym.make_vec(
        "ActiveSuspension-v0", num_envs=num_envs, vectorization_mode="vector_entry_point", **kwargs
    )
