"""Run several controllers on the same cars and roads in one batched env, and score them.

The evaluation runner of the house: it drives the env (this layer) with any
:class:`Policy` and cuts each car's own episode for :mod:`suspension.metric_table`.

Car ``c * n_seeds + s`` is driven by controller ``c`` on the road of seed
``s``, so that every controller meets exactly the same roads; one batched
kernel call steps them all. Used by the tuning functions (``controllers.tuning``),
the learning curves (``controllers.rl.curve``) and ``benchmarks.ride_comfort``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from suspension import metric_table
from suspension.metric_table import Segment
from suspension.vehicle.corner import PlantParams

from .core import END_OUT_OF_RANGE, END_STOP_STRIKE
from .vector import ActiveSuspensionVectorEnv


class Policy(Protocol):
    """What :func:`run` drives a car with: a controller of ``controllers`` or an SB3 model.

    ``predict(obs, episode_start=...)`` returns ``(actions, state)`` for a batch of
    observations, as stable-baselines3's policies do; an optional ``reset()`` is called
    before the run.
    """

    def predict(self, observation: np.ndarray, *args, **kwargs) -> tuple[np.ndarray, object]: ...


@dataclass
class Traces:
    """Signals of every car at every control step, shape (n_steps, n_cars) each."""

    time_s: np.ndarray
    body_accel_m_s2: np.ndarray
    accel_wk_sq: np.ndarray  # the env's online Wk-weighted acceleration, squared
    travel_m: np.ndarray
    tyre_load_N: np.ndarray
    power_W: np.ndarray  # the valve's supply draw (a force actuator's F x rate), W
    pump_power_W: np.ndarray
    strut_power_W: np.ndarray
    coil_power_W: np.ndarray
    road_m: np.ndarray
    body_m: np.ndarray
    command: np.ndarray  # the actuator's command (A or N)
    reward: np.ndarray  # the env's reward at each step (its default weights unless told)
    diverged: np.ndarray  # (n_cars,)
    #: control step at which each car's episode ended early (terminated), else n_steps
    ended_at: np.ndarray
    #: why each car's episode ended early ("" if it ran to the end)
    end_reason: list
    #: the env's car (its nominal parameters; the metrics' static tyre load and stops)
    car: PlantParams | None = None
    #: each car's forward speed on its road, m/s (NaN where the road has none), (n_cars,)
    speed_m_s: np.ndarray | None = None

    def episode_returns(self) -> np.ndarray:
        """Each car's return over its own episode, (n_cars,): the rewards up to the step it
        ended on (its termination cost included), none of the episode the autoreset began."""
        steps = np.arange(self.time_s.size)[:, None]
        return np.where(steps < self.ended_at[None, :], self.reward, 0.0).sum(axis=0)


def run(controllers: list[Policy], env_kwargs: dict, seeds: list[int], duration_s: float,
        on_progress=None) -> Traces:  # fmt: skip
    """Drive ``len(controllers) * len(seeds)`` cars for ``duration_s`` (see module docstring).

    ``on_progress`` (optional) is called with the fraction of the run done (0 to 1), about
    a hundred times over it (a progress bar's feed).
    """
    n_c, n_s = len(controllers), len(seeds)
    kw = dict(env_kwargs) | {"episode_s": duration_s}
    env = ActiveSuspensionVectorEnv(n_c * n_s, **kw)
    obs, _ = env.reset(seed=[s for _ in controllers for s in seeds])
    speeds = env.core.road_speed_m_s.copy()  # each car's first episode's (the one scored)
    for c in controllers:
        if callable(getattr(c, "reset", None)):  # optional (controllers.registry)
            c.reset()
    n = env.core.n_steps
    rec = {k: np.empty((n, n_c * n_s)) for k in
           ("a", "wk", "s", "f", "p", "pp", "sp", "cp", "zr", "zb", "i", "r")}  # fmt: skip
    starts = np.ones(n_s, dtype=bool)
    ended_at = np.full(n_c * n_s, n)
    reasons = [""] * (n_c * n_s)
    every = max(n // 100, 1)
    for k in range(n):
        if on_progress is not None and k % every == 0:
            on_progress(k / n)
        actions = np.concatenate(
            [c.predict(obs[j * n_s : (j + 1) * n_s], episode_start=starts)[0]
             for j, c in enumerate(controllers)]
        )  # fmt: skip
        starts[:] = False
        obs, reward, terminated, _, info = env.step(actions)
        rec["r"][k] = reward
        for b in np.flatnonzero(terminated & (ended_at == n)):
            ended_at[b] = k + 1
            reasons[b] = _end_reason(env, info, b)
        rec["a"][k] = info["body_accel_m_s2"]
        rec["wk"][k] = info["accel_wk_m_s2"] ** 2
        rec["s"][k] = info["travel_m"]
        rec["f"][k] = info["tyre_load_N"]
        rec["p"][k] = info["hydraulic_power_W"]
        rec["pp"][k] = info["pump_power_W"]
        rec["sp"][k] = info["strut_power_W"]
        rec["cp"][k] = info["coil_power_W"]
        rec["zr"][k] = env.core.road_ctrl[np.arange(env.num_envs), k + 1, 0]
        rec["zb"][k] = info["body_position_m"]
        rec["i"][k] = info["command"]
    return Traces(
        (np.arange(n) + 1) * env.core.dt, rec["a"], rec["wk"], rec["s"], rec["f"], rec["p"],
        rec["pp"], rec["sp"], rec["cp"], rec["zr"], rec["zb"], rec["i"], rec["r"],
        env.core.sim.failed().copy(), ended_at, reasons, env.core.car, speeds,
    )  # fmt: skip


def merge(parts: list[tuple[list[int], Traces]], n_seeds: int) -> Traces:
    """One :class:`Traces` of runs on the same seeds and duration, cars in controller order.

    ``parts`` holds ``(controller indices, traces)`` of each :func:`run` (its car
    ``j * n_seeds + s`` is controller ``indices[j]`` on seed ``s``); the result's car
    ``c * n_seeds + s`` is controller ``c`` on seed ``s``, as if one run had driven them all.
    """
    t = parts[0][1].time_s
    if any(p.time_s.shape != t.shape or not np.array_equal(p.time_s, t) for _, p in parts):
        raise ValueError("merge: the runs must share their duration and control period")
    where = [(c * n_seeds + s) for ix, _ in parts for c in ix for s in range(n_seeds)]
    order = np.argsort(where)
    if sorted(where) != list(range(len(where))):
        raise ValueError("merge: the parts' controller indices must be 0..n-1, each once")
    cat = {f: np.concatenate([getattr(p, f) for _, p in parts], axis=-1)[..., order]
           for f in ("body_accel_m_s2", "accel_wk_sq", "travel_m", "tyre_load_N", "power_W",
                     "pump_power_W", "strut_power_W", "coil_power_W",
                     "road_m", "body_m", "command", "reward", "diverged", "ended_at",
                     "speed_m_s")}  # fmt: skip
    reasons = [r for _, p in parts for r in p.end_reason]
    return Traces(time_s=t, end_reason=[reasons[k] for k in order], car=parts[0][1].car, **cat)


def _end_reason(env: ActiveSuspensionVectorEnv, info: dict, b: int) -> str:
    """Why car ``b``'s episode was terminated, in words."""
    if info["diverged"][b]:
        why = dict(env.core.sim.failures()).get(int(b), "left the physical range")
        return f"diverged: {why}"
    cause = int(info["end_cause"][b])
    if cause == END_OUT_OF_RANGE:
        v_body = info["body_velocity_m_s"][b]
        v_wheel = v_body - info["travel_rate_m_s"][b]
        return (f"outside the model's range: travel {1e3 * info['travel_m'][b]:.0f} mm, body "
                f"{v_body:+.1f} m/s, wheel {v_wheel:+.1f} m/s")  # fmt: skip
    if cause == END_STOP_STRIKE:
        return (f"bump-stop strike at {abs(info['travel_rate_m_s'][b]):.2f} m/s "
                f"(travel {1e3 * info['travel_m'][b]:.0f} mm)")  # fmt: skip
    return f"tyre off the road for more than {env.config.max_lift_off_s:g} s"


#: A run that ended early is scored only if this much of it is left after the lead-in, s.
MIN_SCORED_S = 2.0


def metrics(tr: Traces, car: int, params: PlantParams, skip_s: float = 1.0) -> dict | None:
    """The ride-comfort report's metrics of one car, after ``skip_s`` of lead-in.

    Only the car's own episode is scored: a car whose episode ended early (a
    bump-stop strike, the tyre off the road, divergence) is scored up to that
    step, never on the samples of the episode that the autoreset started after
    it; None if less than :data:`MIN_SCORED_S` of it is left after the lead-in
    (or, for a whole run, fewer than two samples).
    The metrics are those of :data:`suspension.metric_table.METRICS`, each declared
    there once with its definition (the score, ``ride_index``, ``handling_index`` and
    ``travel_use``, among them).
    """
    dt = tr.time_s[1] - tr.time_s[0]
    k0 = round(skip_s / dt)
    k1 = int(tr.ended_at[car])
    ended_early = k1 < tr.time_s.size
    if k1 - k0 < 2 or (ended_early and (k1 - k0) * dt < MIN_SCORED_S - 1e-9):
        return None
    cut = slice(k0, k1)
    segment = Segment(
        dt_s=dt, body_accel_m_s2=tr.body_accel_m_s2[cut, car], accel_wk_sq=tr.accel_wk_sq[cut, car],
        travel_m=tr.travel_m[cut, car], tyre_load_N=tr.tyre_load_N[cut, car],
        power_W=tr.power_W[cut, car], pump_power_W=tr.pump_power_W[cut, car],
        strut_power_W=tr.strut_power_W[cut, car], coil_power_W=tr.coil_power_W[cut, car],
        command=tr.command[cut, car],
        static_tyre_load_N=params.car.static_tyre_load_N,
        bump_travel_m=params.strut.bump_travel_m, rebound_travel_m=params.strut.rebound_travel_m,
        speed_m_s=_speed(tr, car),
    )  # fmt: skip
    return metric_table.compute(segment)


def _speed(tr: Traces, car: int) -> float | None:
    """Car ``car``'s forward speed, m/s, or None if its road has none."""
    if tr.speed_m_s is None or not np.isfinite(tr.speed_m_s[car]):
        return None
    return float(tr.speed_m_s[car])


def score(controllers: list[Policy], env_kwargs: dict, seeds: list[int],
          duration_s: float) -> list[dict]:  # fmt: skip
    """Mean metrics of each controller over the seeds (the numeric keys of :func:`metrics`).

    A controller with a run that ended early is given the worst score:
    ``ride_index``, ``handling_index`` and ``travel_use`` are ``inf`` for it
    (it never wins a tuning by ending early).
    """
    tr = run(controllers, env_kwargs, seeds, duration_s)
    params = tr.car
    out = []
    for j in range(len(controllers)):
        cars = [j * len(seeds) + s for s in range(len(seeds))]
        if any(tr.ended_at[c] < tr.time_s.size for c in cars):
            out.append({"ride_index": np.inf, "handling_index": np.inf, "travel_use": np.inf,
                        "failed": True})  # fmt: skip
            continue
        ms = [metrics(tr, c, params) for c in cars]
        mean = {}
        for m in metric_table.METRICS:
            if m.kind == "number":
                mean[m.key] = float(np.mean([x[m.key] for x in ms]))
            elif m.kind == "bands":
                mean[m.key] = {b: float(np.mean([x[m.key][b] for x in ms])) for b in ms[0][m.key]}
        out.append(mean)
    return out
