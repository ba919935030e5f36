"""Gymnasium environments of the quarter-car active-suspension testbed.

``import envs`` registers ``ActiveSuspension-v0``, with a scalar entry point
(:class:`~envs.active_suspension.ActiveSuspensionEnv`) and a native vector
entry point (:class:`~envs.vector.ActiveSuspensionVectorEnv`), so that both
``gymnasium.make("ActiveSuspension-v0")`` and
``gymnasium.make_vec("ActiveSuspension-v0", num_envs=N,
vectorization_mode="vector_entry_point")`` work. stable-baselines3 users:
:class:`~envs.sb3.SB3VecEnv`.
"""

from gymnasium.envs.registration import register, registry

from .config import EnvConfig

ENV_ID = "ActiveSuspension-v0"

if ENV_ID not in registry:
    register(
        id=ENV_ID,
        entry_point="envs.active_suspension:ActiveSuspensionEnv",
        vector_entry_point="envs.vector:ActiveSuspensionVectorEnv",
        disable_env_checker=False,
    )

__all__ = ["ENV_ID", "EnvConfig"]
