"""How fast each registered env id steps: ``python -m benchmarks.env_ids [--json OUT]``.

For a tool that takes only an id (CleanRL, rl-zoo3's ``--env``): ``ActiveSuspension-v0``
(the benchmark's setup, the full valve) and ``ActiveSuspensionTrain-v0`` (the shipped PPO
configuration's training setup, :data:`envs.TRAINING_SETUP`), each as one scalar env
(``gymnasium.make``, env steps per second) and as 64 cars of its vector entry point
(``gymnasium.make_vec``, car-steps per second), under random actions, episodes ending and
resetting inside the runs; the best of :data:`REPEATS` runs of ``seconds`` each (on a
shared machine the fastest run is the one least disturbed). docs/rl.md quotes it.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from benchmarks._cli import parse_args, parser, write_json

REPEATS = 3
N_VECTOR_CARS = 64


def _scalar_rate(env_id: str, seconds: float) -> float:
    import gymnasium as gym

    env = gym.make(env_id)
    env.reset(seed=0)
    env.action_space.seed(0)
    for _ in range(50):  # compiled kernels loaded, first steps done
        env.step(env.action_space.sample())
    best = 0.0
    for _ in range(REPEATS):
        n, t0 = 0, time.perf_counter()
        while time.perf_counter() - t0 < seconds:
            _, _, term, trunc, _ = env.step(env.action_space.sample())
            n += 1
            if term or trunc:
                env.reset()
        best = max(best, n / (time.perf_counter() - t0))
    return best


def _vector_rate(env_id: str, seconds: float) -> float:
    import gymnasium as gym

    venv = gym.make_vec(env_id, num_envs=N_VECTOR_CARS, vectorization_mode="vector_entry_point")
    venv.reset(seed=0)
    rng = np.random.default_rng(0)

    def actions() -> np.ndarray:
        return rng.uniform(-1.0, 1.0, (N_VECTOR_CARS, 1)).astype(np.float32)

    for _ in range(10):
        venv.step(actions())
    best = 0.0
    for _ in range(REPEATS):
        n, t0 = 0, time.perf_counter()
        while time.perf_counter() - t0 < seconds:
            venv.step(actions())
            n += N_VECTOR_CARS
        best = max(best, n / (time.perf_counter() - t0))
    return best


def id_rates(seconds: float = 3.0) -> dict[str, dict[str, float]]:
    """``{id: {"scalar_steps_per_s", "vector64_car_steps_per_s"}}`` for both ids."""
    import envs

    return {env_id: {"scalar_steps_per_s": _scalar_rate(env_id, seconds),
                     "vector64_car_steps_per_s": _vector_rate(env_id, seconds)}
            for env_id in (envs.ENV_ID, envs.TRAIN_ENV_ID)}  # fmt: skip


def main(argv: list[str] | None = None) -> dict:
    args = parse_args(parser(__doc__, "unused"), argv)
    result = id_rates()
    for env_id, r in result.items():
        vector = r["vector64_car_steps_per_s"]
        print(f"{env_id:26s} {r['scalar_steps_per_s']:9.0f} steps/s scalar, "
              f"{vector:9.0f} car-steps/s as {N_VECTOR_CARS} vector cars")  # fmt: skip
    write_json(args.json, result)
    return result


if __name__ == "__main__":
    main()
    sys.exit(0)
