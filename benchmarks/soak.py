"""Soak: random actions on every road class, speed, car spread and noise, counting garbage.

Run: ``python -m benchmarks.soak [--steps 1e7] [--cars 256] [--actuator reduced_valve]
[--json OUT]``. The vector env is driven with uniformly random actions on ISO 8608
classes A-H at 5-40 m/s, with the car randomised (+-20 %) and sensor noise (5 %),
episodes of 5 s with Gymnasium's autoreset. After every step it counts:

- NaN or infinite values in the observation, the reward or the info signals;
- *unflagged runaways*: a car whose travel is beyond a stop by more than
  :data:`~suspension.vehicle.plant.MAX_STOP_OVERTRAVEL_M`, whose body speed exceeds
  :data:`~suspension.vehicle.plant.MAX_CAR_SPEED_M_S`, or whose reward exceeds
  1e6 in magnitude, with neither ``terminated`` nor ``diverged`` set.

Both must be zero. It also reports how episodes ended (truncated, terminated,
diverged) and the largest per-step |reward| seen.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from envs.vector import ActiveSuspensionVectorEnv
from suspension.actuators import ACTUATORS
from suspension.vehicle.plant import MAX_CAR_SPEED_M_S, MAX_STOP_OVERTRAVEL_M

SOAK_ENV = {
    "road_classes": ("A", "B", "C", "D", "E", "F", "G", "H"),
    "speed_range_m_s": (5.0, 40.0),
    "vehicle_randomisation": 0.2,
    "sensor_noise": 0.05,
    "episode_s": 5.0,
}
REWARD_RUNAWAY = 1e6


def soak(n_steps: int, n_cars: int, actuator: str, seed: int = 0, **env_kwargs) -> dict:
    """Drive ``n_cars`` cars for at least ``n_steps`` env steps in all; the counts.

    ``env_kwargs`` override :data:`SOAK_ENV`.
    """
    env = ActiveSuspensionVectorEnv(n_cars, actuator=actuator, **(SOAK_ENV | env_kwargs))
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)
    bump = env.config.car.strut.bump_travel_m + MAX_STOP_OVERTRAVEL_M
    rebound = env.config.car.strut.rebound_travel_m + MAX_STOP_OVERTRAVEL_M
    counts = {"steps": 0, "non_finite": 0, "unflagged_runaways": 0, "terminated": 0,
              "diverged": 0, "truncated": 0, "max_abs_reward": 0.0,
              "max_abs_travel_m": 0.0}  # fmt: skip
    signals = ("body_accel_m_s2", "travel_m", "tyre_load_N", "strut_pressure_Pa",
               "body_velocity_m_s", "command")  # fmt: skip
    t0 = time.perf_counter()
    n_iter = -(-n_steps // n_cars)
    for _ in range(n_iter):
        a = rng.uniform(-1.0, 1.0, (n_cars, 1)).astype(np.float32)
        obs, reward, term, trunc, info = env.step(a)
        bad = ~np.all(np.isfinite(obs), axis=1) | ~np.isfinite(reward)
        for k in signals:
            bad |= ~np.isfinite(info[k])
        flagged = term | info["diverged"]
        travel = info["travel_m"]
        runaway = ((travel < -bump) | (travel > rebound)
                   | (np.abs(info["body_velocity_m_s"]) > MAX_CAR_SPEED_M_S)
                   | (np.abs(reward) > REWARD_RUNAWAY))  # fmt: skip
        counts["non_finite"] += int(np.sum(bad))
        counts["unflagged_runaways"] += int(np.sum(runaway & ~flagged))
        counts["terminated"] += int(np.sum(term & ~info["diverged"]))
        counts["diverged"] += int(np.sum(term & info["diverged"]))
        counts["truncated"] += int(np.sum(trunc))
        counts["max_abs_reward"] = max(counts["max_abs_reward"], float(np.max(np.abs(reward))))
        fin = np.isfinite(travel)
        if fin.any():
            counts["max_abs_travel_m"] = max(counts["max_abs_travel_m"],
                                             float(np.max(np.abs(travel[fin]))))  # fmt: skip
        counts["steps"] += n_cars
    counts["seconds"] = time.perf_counter() - t0
    counts["steps_per_s"] = counts["steps"] / counts["seconds"]
    return counts


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--steps", type=float, default=1e7, help="env steps in all (default 1e7)")
    ap.add_argument("--cars", type=int, default=256, help="cars per batch (default 256)")
    ap.add_argument("--actuator", default="reduced_valve", help=f"one of {sorted(ACTUATORS)}")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", type=Path, default=None, help="write the counts here")
    args = ap.parse_args(argv)
    if not (np.isfinite(args.steps) and args.steps >= 1):
        ap.error(f"--steps must be a number >= 1, got {args.steps}")
    if args.cars < 1:
        ap.error(f"--cars must be >= 1, got {args.cars}")
    if args.actuator not in ACTUATORS:
        ap.error(f"--actuator must be one of {sorted(ACTUATORS)}, got {args.actuator!r}")
    counts = soak(int(args.steps), args.cars, args.actuator, args.seed) | {
        "actuator": args.actuator,
        "env": SOAK_ENV,
        "cars": args.cars,
        "seed": args.seed,
    }
    print(json.dumps(counts, indent=1, default=list))
    if args.json:
        args.json.write_text(json.dumps(counts, indent=1, default=list))
    ok = counts["non_finite"] == 0 and counts["unflagged_runaways"] == 0
    print("soak: " + ("PASS" if ok else "FAIL"), file=sys.stderr)
    return counts


if __name__ == "__main__":
    main()
