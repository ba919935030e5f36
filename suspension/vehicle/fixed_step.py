"""Fixed-step rollouts of the plant with the compiled ROS2 kernel.

:func:`rollout` drives one car over a road and returns its states at every
control period; it raises :class:`SimulationDivergedError` if the state leaves
the physical range. The batched kernel itself is
:func:`~suspension.vehicle.integrator.rollout_batch`.
"""

from __future__ import annotations

import numpy as np

from suspension import _validate as v
from suspension.road import Flat, Road
from suspension.vehicle.integrator import (
    describe_status,
    empty_status,
    rollout_batch,
    step_matrix_plan,
)
from suspension.vehicle.plant import N_PLANT_STATES, state_names
from suspension.vehicle.plant_model import Plant

#: Physics step of the full model's kernel: the largest within 1 % of the
#: reference on 10 s of an ISO C road at 20 m/s (benchmarks/throughput.py:
#: 0.7 % at 4e-4 s, 1.4 % at 5e-4 s), steps that fail their error estimate
#: being covered by shorter ones.
DEFAULT_PHYSICS_STEP_S = 4e-4


class SimulationDivergedError(RuntimeError):
    """The state left the physical range; the message says which signal and when."""


def substeps(control_period_s: float, physics_step_s: float) -> int:
    """Number of physics steps per control period; ValueError unless it divides exactly."""
    v.positive("control_period_s", control_period_s)
    v.positive("physics_step_s", physics_step_s)
    n = round(control_period_s / physics_step_s)
    if n < 1 or abs(n * physics_step_s - control_period_s) > 1e-9 * control_period_s:
        raise ValueError(
            f"control_period_s ({control_period_s}) must be a whole multiple of "
            f"physics_step_s ({physics_step_s})"
        )
    return n


def road_samples(road: Road, t0_s: float, h: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Road elevation and rate at the midpoints of ``n`` steps of ``h`` from ``t0_s``."""
    t = t0_s + (np.arange(n) + 0.5) * h
    z = np.asarray(road.elevation(t), dtype=float) * np.ones(n)
    dz = np.asarray(road.rate(t), dtype=float) * np.ones(n)
    return z, dz


def rollout(
    plant: Plant,
    road: Road | None,
    duration_s: float,
    *,
    current_A: float | None = None,
    control_period_s: float = 2e-3,
    physics_step_s: float = DEFAULT_PHYSICS_STEP_S,
    y0: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Roll one car out for ``duration_s``; return ``(times, states)`` per control period.

    Raises
    ------
    SimulationDivergedError
        If the state leaves the physical range (which signal, at what time).
    """
    road = road if road is not None else Flat()
    if current_A is not None:  # every input checked before the equilibrium's Newton solve
        plant.params.valve.solenoid.check_current("current_A", current_A)
    n_sub = substeps(control_period_s, physics_step_s)
    h = control_period_s / n_sub
    n_periods = round(v.positive("duration_s", duration_s) / control_period_s)
    if y0 is not None:
        y0 = np.asarray(y0, dtype=float)
        if y0.shape != (N_PLANT_STATES,):
            raise ValueError(
                f"y0 must be {N_PLANT_STATES} values (the plant state), got shape {y0.shape}"
            )
        if not np.all(np.isfinite(y0)):
            bad = [state_names()[i] for i in np.flatnonzero(~np.isfinite(y0))]
            raise ValueError(f"y0 must be finite; not finite: {bad}")
    eq = plant.equilibrium()
    i = eq.current_A if current_A is None else current_A
    y = (eq.state if y0 is None else y0).copy()[None, :]
    status = empty_status(1)
    out = np.empty((n_periods, N_PLANT_STATES))
    vp, pp = plant.vp[None, :], plant.pp[None, :]
    cur = np.array([i])
    plan = tuple(step_matrix_plan())
    for k in range(n_periods):
        t0 = k * control_period_s
        z, dz = road_samples(road, t0, h, n_sub)
        rollout_batch(y, cur, z[None, :], dz[None, :], vp, pp, h, np.array([t0]), status, plan)
        if status[0, 0] != 0:
            raise SimulationDivergedError(describe_status(status[0], state_names()))
        out[k] = y[0]
    return (np.arange(1, n_periods + 1) * control_period_s, out)
