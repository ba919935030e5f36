"""``ActiveSuspension-v0``: one quarter car with an active hydro-pneumatic strut.

The action is the actuator's command normalised to [-1, 1] (-1: the low end
of its range, +1: the high end: for the valves 0 A to the rated 0.8 A, for the
force actuators -F_max to +F_max); out-of-range actions are clipped, a NaN or infinite one raises
ValueError. Observation, reward and termination: :mod:`envs.core`. Keywords
of :func:`gymnasium.make`: :class:`envs.config.EnvConfig`.
"""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium as gym
import numpy as np

from suspension.vehicle.layout import Y

from .action import checked_actions
from .config import EnvConfig
from .core import OBS_CLIP, SuspensionBatch
from .render import draw_quarter_car


def observation_space(obs_dim: int) -> gym.spaces.Box:
    """The normalised observation space: every slot in [-OBS_CLIP, OBS_CLIP]."""
    return gym.spaces.Box(-OBS_CLIP, OBS_CLIP, shape=(obs_dim,), dtype=np.float32)


ACTION_SPACE = gym.spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)


def scalar_info(info: dict, b: int) -> dict[str, Any]:
    """Car ``b``'s entries of a batched info dict."""
    out = {k: (v[b] if not isinstance(v, dict) else {t: float(x[b]) for t, x in v.items()})
           for k, v in info.items()}  # fmt: skip
    for k, v in out.items():
        if isinstance(v, np.generic):
            out[k] = v.item()
    return out


class ActiveSuspensionEnv(gym.Env):
    """One car: :class:`~envs.core.SuspensionBatch` with ``N = 1``."""

    metadata: ClassVar[dict] = {"render_modes": ["rgb_array", "human"], "render_fps": 50}

    def __init__(self, render_mode: str | None = None, **kwargs: Any) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be one of {self.metadata['render_modes']} or None, "
                f"got {render_mode!r}"
            )
        self.config = EnvConfig.from_kwargs(**kwargs)
        self.render_mode = render_mode
        self.core = SuspensionBatch(self.config, 1)
        self.observation_space = observation_space(self.core.obs_dim)
        self.action_space = ACTION_SPACE
        self.metadata = dict(self.metadata, render_fps=round(1.0 / self.config.control_period_s))
        self._kwargs = kwargs
        self._window = None
        self._started = False
        #: step() is refused until reset(), and again once the episode has ended
        self._needs_reset = True

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        ok = isinstance(seed, (int, np.integer)) and not isinstance(seed, bool) and seed >= 0
        if seed is not None and not ok:
            raise ValueError(f"seed must be None or an int >= 0, got {seed!r}")
        super().reset(seed=seed)
        if seed is not None or not self._started:
            self.core.seed(0, seed)
        self._started = True
        self._needs_reset = False
        self.core.reset_cars(np.array([0]))
        info = scalar_info(self.core.infos(), 0)
        info["road"] = self.core.road_info[0]
        return self.core.observations()[0], info

    def step(self, action):
        if self._needs_reset:
            raise gym.error.ResetNeeded(
                "call reset() before step()" if not self._started else
                "the episode has ended (terminated or truncated): call reset() before step()"
            )  # fmt: skip
        a = checked_actions(action, 1)
        self.core.step(a)
        c = self.core
        info = scalar_info(c.infos(), 0)
        if c.sim.failed()[0]:
            info["failure"] = c.sim.failures()[0][1]
        obs = c.observations()[0]
        self._needs_reset = bool(c.terminated[0] or c.truncated[0])
        return obs, float(c.reward[0]), bool(c.terminated[0]), bool(c.truncated[0]), info

    def render(self):
        if self.render_mode is None:
            return None
        img = self.frame()
        if self.render_mode == "rgb_array":
            return img
        import matplotlib.pyplot as plt

        if self._window is None:
            plt.ion()
            fig, ax = plt.subplots(figsize=(4, 3))
            ax.axis("off")
            self._window = (fig, ax.imshow(img))
        fig, im = self._window
        im.set_data(img)
        fig.canvas.draw_idle()
        plt.pause(1.0 / self.metadata["render_fps"])
        return None

    def frame(self, car: int = 0) -> np.ndarray:
        """The quarter car ``car`` of the engine as an HxWx3 uint8 image."""
        c = self.core
        k = min(int(c.step_count[car]), c.n_steps)
        if c.n_preview:
            ahead = np.concatenate([[c.road_ctrl[car, k, 0]], c.road_preview[car, k]])
        else:
            ahead = np.full(2, c.road_ctrl[car, k, 0])
        ahead = np.concatenate([np.full(ahead.size // 2 + 1, ahead[0]), ahead])
        y = c.sim.y[car]
        z_body = y[c.model.slot("Z_BODY")]
        z_wheel = y[c.model.slot("Z_WHEEL")]
        p_rel = (c._out[car, Y.STRUT_PRESSURE] - c.p_static[car]) / 3e6
        return draw_quarter_car(ahead, z_body, z_wheel, p_rel)

    def close(self):
        if self._window is not None:
            import matplotlib.pyplot as plt

            plt.close(self._window[0])
            self._window = None

    # Pickling: rebuild from the configuration and carry the engine's arrays.
    def __getstate__(self):
        return {
            "kwargs": self._kwargs,
            "render_mode": self.render_mode,
            "core": self.core.state_dict(),
            "started": self._started,
            "needs_reset": self._needs_reset,
        }

    def __setstate__(self, state):
        self.__init__(render_mode=state["render_mode"], **state["kwargs"])
        self.core.load_state_dict(state["core"])
        self._started = state["started"]
        self._needs_reset = state.get("needs_reset", not self._started)
