"""Run several controllers on the same cars and roads in one batched env, and score them.

Car ``c * n_seeds + s`` is driven by controller ``c`` on the road of seed
``s``, so that every controller meets exactly the same roads; one batched
kernel call steps them all. Used by the tuning functions and by
``benchmarks.ride_comfort``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from envs.vector import ActiveSuspensionVectorEnv
from suspension.metrics import SEED_BANDS_HZ, band_rms

from .base import Controller


@dataclass
class Traces:
    """Signals of every car at every control step, shape (n_steps, n_cars) each."""

    time_s: np.ndarray
    body_accel_m_s2: np.ndarray
    accel_wk_sq: np.ndarray  # the env's online Wk-weighted acceleration, squared
    travel_m: np.ndarray
    tyre_load_N: np.ndarray
    power_W: np.ndarray
    road_m: np.ndarray
    body_m: np.ndarray
    command: np.ndarray  # the actuator's command (A or N)
    diverged: np.ndarray  # (n_cars,)
    #: control step at which each car's episode ended early (terminated), else n_steps
    ended_at: np.ndarray


def run(controllers: list[Controller], env_kwargs: dict, seeds: list[int],
        duration_s: float) -> Traces:  # fmt: skip
    """Drive ``len(controllers) * len(seeds)`` cars for ``duration_s`` (see module docstring)."""
    n_c, n_s = len(controllers), len(seeds)
    kw = dict(env_kwargs) | {"episode_s": duration_s}
    env = ActiveSuspensionVectorEnv(n_c * n_s, **kw)
    obs, _ = env.reset(seed=[s for _ in controllers for s in seeds])
    for c in controllers:
        c.reset()
    n = env.core.n_steps
    rec = {k: np.empty((n, n_c * n_s)) for k in
           ("a", "wk", "s", "f", "p", "zr", "zb", "i")}  # fmt: skip
    starts = np.ones(n_s, dtype=bool)
    ended_at = np.full(n_c * n_s, n)
    for k in range(n):
        actions = np.concatenate(
            [c.predict(obs[j * n_s : (j + 1) * n_s], episode_start=starts)[0]
             for j, c in enumerate(controllers)]
        )  # fmt: skip
        starts[:] = False
        obs, _, terminated, _, info = env.step(actions)
        ended_at[terminated & (ended_at == n)] = k + 1
        rec["a"][k] = info["body_accel_m_s2"]
        rec["wk"][k] = info["reward_terms"]["comfort"]
        rec["s"][k] = info["travel_m"]
        rec["f"][k] = info["tyre_load_N"]
        rec["p"][k] = info["hydraulic_power_W"]
        rec["zr"][k] = env.core.road_ctrl[np.arange(env.num_envs), k + 1, 0]
        rec["zb"][k] = info["body_position_m"]
        rec["i"][k] = info["command"]
    return Traces(
        (np.arange(n) + 1) * env.core.dt, rec["a"], rec["wk"], rec["s"], rec["f"], rec["p"],
        rec["zr"], rec["zb"], rec["i"], env.core.sim.failed().copy(), ended_at,
    )  # fmt: skip


def metrics(tr: Traces, car: int, static_load_N: float, skip_s: float = 1.0) -> dict:
    """The ride-comfort report's metrics of one car, after ``skip_s`` of lead-in.

    A car whose episode ended early (a bump-stop strike, the tyre off the road)
    is scored up to that step only; :func:`run` records when.
    """
    dt = tr.time_s[1] - tr.time_s[0]
    fs = 1.0 / dt
    k0 = round(skip_s / dt)
    k1 = max(int(tr.ended_at[car]), k0 + 2)
    a = tr.body_accel_m_s2[k0:k1, car]
    s = tr.travel_m[k0:k1, car]
    f = tr.tyre_load_N[k0:k1, car]
    bands = {name: float(band_rms(a, fs, lo, hi)) for name, (lo, hi) in SEED_BANDS_HZ.items()}
    return {
        "accel_rms_m_s2": float(np.sqrt(np.mean(a**2))),
        "accel_wk_rms_m_s2": float(np.sqrt(np.mean(tr.accel_wk_sq[k0:k1, car]))),
        "accel_band_rms_m_s2": bands,
        "travel_rms_m": float(np.sqrt(np.mean(s**2))),
        "travel_max_m": float(np.max(np.abs(s))),
        "tyre_load_rms_ratio": float(np.sqrt(np.mean((f - static_load_N) ** 2)) / static_load_N),
        "energy_J": float(np.sum(tr.power_W[k0:k1, car]) * dt),
    }


def score(controllers: list[Controller], env_kwargs: dict, seeds: list[int],
          duration_s: float) -> list[dict]:  # fmt: skip
    """Mean metrics of each controller over the seeds (the keys of :func:`metrics`)."""
    tr = run(controllers, env_kwargs, seeds, duration_s)
    load = controllers[0].car.car.static_tyre_load_N
    out = []
    for j in range(len(controllers)):
        ms = [metrics(tr, j * len(seeds) + s, load) for s in range(len(seeds))]
        mean = {k: float(np.mean([m[k] for m in ms])) for k in ms[0] if k != "accel_band_rms_m_s2"}
        mean["accel_band_rms_m_s2"] = {
            b: float(np.mean([m["accel_band_rms_m_s2"][b] for m in ms])) for b in SEED_BANDS_HZ
        }
        out.append(mean)
    return out
