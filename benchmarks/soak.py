"""Soak: random actions on every road class, speed, car spread and noise, counting garbage.

Run: ``python -m benchmarks.soak [--steps 1e7] [--cars 256] [--actuator reduced_valve]
[--json OUT]``. The vector env is driven with uniformly random actions on ISO 8608
classes A-H at 5-40 m/s, with the car randomised (+-20 %) and sensor noise (5 %),
episodes of 5 s with Gymnasium's autoreset. After every step it counts:

- NaN or infinite values in the observation, the reward or the info signals;
- *unflagged runaways*: a car past a physical limit with neither ``terminated`` nor
  ``diverged`` set. The limits are physical and stated here, not taken from the env or
  the kernel (whose own divergence checks sit at 10 cm and 20 m/s, where no car is):
  travel more than :data:`PAST_STOP_LIMIT_M` past a stop (a rubber stop is solid by
  then), the body faster than :data:`BODY_SPEED_LIMIT_M_S` (launched), the wheel faster
  than :data:`WHEEL_SPEED_LIMIT_M_S`, or a step's |reward| above 1e6.

Both must be zero. It also reports how episodes ended (truncated; terminated, by cause:
``info["end_cause"]``; diverged) and the largest per-step |reward|, travel and speeds seen
on steps that were not flagged.

Then (``--no-diagnosis`` leaves it out) it says why episodes diverge on the roughest roads,
ISO 8608 G and H at 40 m/s (:func:`divergence_causes`): the same roads driven with random
actions, with the rest command held (no controller at all), and with random actions at
half the physics step; and the road's own RMS vertical rate at the tyre. If the car
diverges as often with no controller and with half the step, the cause is the road (a
point-contact tyre fed road rates no tyre follows), not the controller or the integrator.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from envs.core import END_CAUSES
from envs.vector import ActiveSuspensionVectorEnv
from suspension.actuators import ACTUATORS
from suspension.outputs import check_output_args, write_text_atomic

SOAK_ENV = {
    "road_classes": ("A", "B", "C", "D", "E", "F", "G", "H"),
    "speed_range_m_s": (5.0, 40.0),
    "vehicle_randomisation": 0.2,
    "payload_randomisation": 0.2,  # the sprung mass, drawn on its own since issue 24
    "sensor_noise": 0.05,
    "episode_s": 5.0,
}
#: Physical limits, whatever the env or the kernel check: travel past a stop, m (the
#: stop's 2e5 N/m rubber would carry 1.4 times the corner's load more); body speed, m/s (a
#: body launched, falling from 0.46 m); wheel speed, m/s (on ISO 8608 classes A-D at up to
#: 30 m/s a wheel stays below 2 m/s); a step's reward.
PAST_STOP_LIMIT_M = 0.03
BODY_SPEED_LIMIT_M_S = 3.0
WHEEL_SPEED_LIMIT_M_S = 5.0
REWARD_RUNAWAY = 1e6
#: The most steps and cars a soak takes (1e10 steps: about two days at the reduced valve's
#: rate here; more is a typing error).
MAX_STEPS = 1e10
MAX_CARS = 65536
#: The roughest roads of the soak, where episodes diverge: ISO 8608 classes and speed, m/s.
ROUGHEST = {"road_classes": ("G", "H"), "speed_range_m_s": (40.0, 40.0)}


def excursions(info: dict, bump_m: np.ndarray,
               rebound_m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """Each car's travel past its nearer stop (m, negative inside), |body speed| and |wheel
    speed| (m/s), from the step's signals."""
    travel = info["travel_m"]
    v_body = info["body_velocity_m_s"]
    v_wheel = v_body - info["travel_rate_m_s"]
    return np.maximum(-bump_m - travel, travel - rebound_m), np.abs(v_body), np.abs(v_wheel)


def runaways(info: dict, reward: np.ndarray, bump_m: np.ndarray,
             rebound_m: np.ndarray) -> np.ndarray:  # fmt: skip
    """Which cars are past a physical limit (module docstring), flagged or not."""
    past, v_body, v_wheel = excursions(info, bump_m, rebound_m)
    with np.errstate(invalid="ignore"):
        return ((past > PAST_STOP_LIMIT_M) | (v_body > BODY_SPEED_LIMIT_M_S)
                | (v_wheel > WHEEL_SPEED_LIMIT_M_S)
                | (np.abs(reward) > REWARD_RUNAWAY))  # fmt: skip


def soak(n_steps: int, n_cars: int, actuator: str, seed: int = 0, policy: str = "random",
         **env_kwargs) -> dict:  # fmt: skip
    """Drive ``n_cars`` cars for at least ``n_steps`` env steps in all; the counts.

    ``env_kwargs`` override :data:`SOAK_ENV`; ``policy`` is ``"random"`` (uniform actions)
    or ``"rest"`` (the rest command held: action 0 in delta mode).
    """
    env = ActiveSuspensionVectorEnv(n_cars, actuator=actuator, **(SOAK_ENV | env_kwargs))
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)
    counts = {"steps": 0, "non_finite": 0, "unflagged_runaways": 0, "episodes": 0,
              "truncated": 0, "ended": {c: 0 for c in END_CAUSES[1:]}, "max_abs_reward": 0.0,
              "unflagged_max": {"past_stop_m": 0.0, "body_speed_m_s": 0.0,
                                "wheel_speed_m_s": 0.0}}  # fmt: skip
    signals = ("body_accel_m_s2", "travel_m", "tyre_load_N", "strut_pressure_Pa",
               "body_velocity_m_s", "command")  # fmt: skip
    road_sq, road_n = 0.0, 0
    t0 = time.perf_counter()
    zero = np.zeros((n_cars, 1), np.float32)
    for _ in range(-(-n_steps // n_cars)):
        a = rng.uniform(-1.0, 1.0, (n_cars, 1)).astype(np.float32) if policy == "random" else zero
        obs, reward, term, trunc, info = env.step(a)
        bad = ~np.all(np.isfinite(obs), axis=1) | ~np.isfinite(reward)
        for k in signals:
            bad |= ~np.isfinite(info[k])
        flagged = term | info["diverged"]
        over = runaways(info, reward, env.core.bump_m, env.core.rebound_m)
        counts["non_finite"] += int(np.sum(bad))
        counts["unflagged_runaways"] += int(np.sum(over & ~flagged))
        for b in np.flatnonzero(term):
            counts["ended"][END_CAUSES[int(info["end_cause"][b])]] += 1
        counts["truncated"] += int(np.sum(trunc & ~term))
        counts["max_abs_reward"] = max(counts["max_abs_reward"], float(np.max(np.abs(reward))))
        ok = ~flagged & np.isfinite(info["travel_m"])
        if ok.any():
            _update_max(counts["unflagged_max"], info, env, ok)
        k = np.minimum(env.core.step_count, env.core.n_steps)
        rate = env.core.road_ctrl[np.arange(n_cars), k, 1]
        road_sq += float(np.sum(rate**2))
        road_n += n_cars
        counts["steps"] += n_cars
    counts["episodes"] = counts["truncated"] + sum(counts["ended"].values())
    counts["diverged_fraction"] = counts["ended"]["diverged"] / max(counts["episodes"], 1)
    counts["road_rate_rms_m_s"] = math.sqrt(road_sq / max(road_n, 1))
    counts["seconds"] = time.perf_counter() - t0
    counts["steps_per_s"] = counts["steps"] / counts["seconds"]
    return counts


def _update_max(m: dict, info: dict, env, ok: np.ndarray) -> None:
    past, v_body, v_wheel = excursions(info, env.core.bump_m, env.core.rebound_m)
    m["past_stop_m"] = max(m["past_stop_m"], float(np.max(past[ok])))
    m["body_speed_m_s"] = max(m["body_speed_m_s"], float(np.max(v_body[ok])))
    m["wheel_speed_m_s"] = max(m["wheel_speed_m_s"], float(np.max(v_wheel[ok])))


def divergence_causes(actuator: str, n_cars: int = 64, n_steps: int = 64 * 1500,
                      seed: int = 0) -> dict:  # fmt: skip
    """Why episodes diverge on :data:`ROUGHEST`'s roads (module docstring): the diverged
    fraction of episodes with random actions, with the rest command held, and with random
    actions at half the physics step; the road's RMS rate; and the verdict."""
    from suspension.simulator import BatchSimulator

    h = BatchSimulator(actuator, 1).physics_step_s
    runs = {
        "random actions": soak(n_steps, n_cars, actuator, seed, **ROUGHEST),
        "rest command held (no controller)": soak(n_steps, n_cars, actuator, seed, "rest",
                                                  **ROUGHEST),
        f"random actions, half the physics step ({h / 2:.3g} s)": soak(
            n_steps, n_cars, actuator, seed, physics_step_s=h / 2, **ROUGHEST),
    }  # fmt: skip
    fractions = {k: (r["diverged_fraction"], r["episodes"]) for k, r in runs.items()}
    (p0, n0), (p_rest, n_rest), (p_half, n_half) = fractions.values()

    def two_se(p: float, n: int) -> float:  # two standard errors of a difference from p0
        return 2 * math.sqrt(p0 * (1 - p0) / max(n0, 1) + p * (1 - p) / max(n, 1))

    controller = abs(p_rest - p0) > two_se(p_rest, n_rest)
    integrator = p0 - p_half > two_se(p_half, n_half)  # an integration error falls with h
    road = runs["random actions"]["road_rate_rms_m_s"]
    if not controller and not integrator:
        cause = (f"the road: the cars diverge as often with no controller (within two standard "
                 f"errors), and more often, not less, at half the physics step, which resolves "
                 f"more of the road's short wavelengths (an integration error would shrink); "
                 f"the road's RMS vertical rate at the tyre is {road:.1f} m/s, beyond the "
                 f"{WHEEL_SPEED_LIMIT_M_S:g} m/s a wheel follows: a point-contact tyre, which "
                 "envelopes no short wavelength as a real one does, is driven outside the "
                 "model's range on ISO 8608 G-H at 40 m/s, whatever the controller")  # fmt: skip
    else:
        what = "controller" if controller else "physics step"
        cause = (f"the {'controller' if controller else 'integrator'}: the fraction changes "
                 f"with the {what} (see the fractions)")  # fmt: skip
    return {"roads": ROUGHEST, "actuator": actuator,
            "diverged_fraction": {k: p for k, (p, _) in fractions.items()},
            "episodes": {k: n for k, (_, n) in fractions.items()},
            "ended": {k: r["ended"] for k, r in runs.items()},
            "road_rate_rms_m_s": road, "cause": cause}  # fmt: skip


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--steps", type=float, default=1e7, help="env steps in all (default 1e7)")
    ap.add_argument("--cars", type=int, default=256, help="cars per batch (default 256)")
    ap.add_argument("--actuator", default="reduced_valve", help=f"one of {sorted(ACTUATORS)}")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", type=Path, default=None, help="write the counts here")
    ap.add_argument("--no-diagnosis", action="store_true",
                    help="leave out the G/H divergence diagnosis")  # fmt: skip
    args = check_output_args(ap, ap.parse_args(argv))
    if not (np.isfinite(args.steps) and 1 <= args.steps <= MAX_STEPS):
        ap.error(f"--steps must be a number in [1, {MAX_STEPS:.0e}], got {args.steps}")
    if not 1 <= args.cars <= MAX_CARS:
        ap.error(f"--cars must be in [1, {MAX_CARS}], got {args.cars}")
    if args.seed < 0:
        ap.error(f"--seed must be >= 0, got {args.seed}")
    if args.actuator not in ACTUATORS:
        ap.error(f"--actuator must be one of {sorted(ACTUATORS)}, got {args.actuator!r}")
    counts = soak(int(args.steps), args.cars, args.actuator, args.seed) | {
        "actuator": args.actuator,
        "env": SOAK_ENV,
        "cars": args.cars,
        "seed": args.seed,
        "limits": {"past_stop_m": PAST_STOP_LIMIT_M, "body_speed_m_s": BODY_SPEED_LIMIT_M_S,
                   "wheel_speed_m_s": WHEEL_SPEED_LIMIT_M_S, "reward": REWARD_RUNAWAY},
    }  # fmt: skip
    if not args.no_diagnosis:
        counts["roughest_roads"] = divergence_causes(args.actuator, seed=args.seed)
    print(json.dumps(counts, indent=1, default=list))
    if args.json:
        write_text_atomic(args.json, json.dumps(counts, indent=1, default=list))
    ok = counts["non_finite"] == 0 and counts["unflagged_runaways"] == 0
    print("soak: " + ("PASS" if ok else "FAIL"), file=sys.stderr)
    return counts


if __name__ == "__main__":
    main()
