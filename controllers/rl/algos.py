"""The RL algorithms an agent may be trained with, by name (stable-baselines3's)."""

from __future__ import annotations

ALGOS = ("ppo", "sac", "td3")


def algo_class(name: str):
    """The stable-baselines3 class of algorithm ``name`` (imports stable-baselines3)."""
    import stable_baselines3 as sb3

    classes = {"ppo": sb3.PPO, "sac": sb3.SAC, "td3": sb3.TD3}
    if name not in classes:
        raise ValueError(f"algo must be one of {ALGOS}, got {name!r}")
    return classes[name]
