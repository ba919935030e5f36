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
TRAIN_ENV_ID = "ActiveSuspensionTrain-v0"
#: The shipped PPO configuration's ``[env]`` (``controllers/rl/configs/ppo.toml``; a test
#: holds the two equal).
TRAINING_SETUP = {"actuator": "reduced_valve", "road_classes": ("B", "C"),
                  "speed_range_m_s": (10.0, 30.0), "vehicle_randomisation": 0.05,
                  "payload_randomisation": 0.15, "sensor_noise": 0.02}  # fmt: skip

for _id, _kwargs in ((ENV_ID, {}), (TRAIN_ENV_ID, TRAINING_SETUP)):
    if _id not in registry:
        register(
            id=_id,
            entry_point="envs.active_suspension:ActiveSuspensionEnv",
            vector_entry_point="envs.vector:ActiveSuspensionVectorEnv",
            disable_env_checker=False,
            kwargs=dict(_kwargs),
        )

__all__ = ["ENV_ID", "TRAINING_SETUP", "TRAIN_ENV_ID", "EnvConfig"]
