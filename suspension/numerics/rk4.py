"""A generic compiled RK4 stepper for non-stiff plant variants, scalar and batched.

The stepper knows nothing of the model. It is written once, as templates
that call the model's functions by name, and compiled once per model with that
model's functions bound in (:mod:`~suspension.numerics.kernel_template`: cached on disk,
called directly). The force actuators use it; the reduced valve keeps its own RK4
(:func:`~suspension.reduced.plant.reduced_rollout_one`), faster on the slots it advances (8 of 20).
A model is three ``@njit`` functions:

- ``rhs(y, u, p, dy)``: ``dy <- dy/dt`` at state ``y``, inputs
  ``u = [command, road elevation (m), road rate (m/s), step h (s)]`` and the
  model's packed parameters ``p``, for the slots it declares advanced (the
  others are the model's own to keep: an algebraic value, a hysteresis);
- ``project(y, y_old, u, p)``: applied after every step, ``y_old`` the state
  at its start (an algebraic state set from the command, a bound kept, a
  hysteresis updated by what the step did);
- ``finish(y, u, p) -> (code, slot)``: at the end of every call (outputs
  solved into the state, a range checked); a nonzero code stops the car with
  that status;

and, for :func:`outputs_kernel`, ``outputs(y, u, p, out)``.

The classical fourth-order Runge-Kutta method evaluates at the start, the
middle and the end of a step, so the road is sampled at every half step:
``2 n + 1`` samples from the start to the end of a call of ``n`` steps. A car
whose state stops being finite stops there, with a status row
(:mod:`~suspension.numerics.kernel_status`) naming the slot and the time; the other
cars go on.

The kernels are compiled on first use (:func:`rk4_kernels`), not at import.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable

import numpy as np
from numba import njit

from suspension.numerics.kernel_status import STATUS_NON_FINITE, STATUS_OK, set_status
from suspension.numerics.kernel_template import PARALLEL_LOOP, ROLLOUT_LOOPS, instantiate

N_INPUTS = 4  #: command, road elevation, road rate, step


@njit(cache=True)
def no_projection(y: np.ndarray, y_old: np.ndarray, u: np.ndarray, p: np.ndarray) -> None:
    """The projection of a model that needs none."""


@njit(cache=True)
def no_finish(y: np.ndarray, u: np.ndarray, p: np.ndarray) -> tuple[int, int]:
    """The end-of-call step of a model that needs none."""
    return STATUS_OK, -1


# --- templates: ``rhs``, ``project``, ``finish`` are bound per model ---------------------


def _rollout_one(y, command, road_m, road_rate_m_s, p, h, t0, status) -> None:
    """Advance one car by ``(road_m.size - 1) / 2`` steps; its status row on failure.

    Only the slots of ``ADVANCED`` (bound per model) are stepped and checked;
    the others hold what the model's functions write into them.
    """
    n = y.size
    k1 = np.zeros(n)
    k2 = np.zeros(n)
    k3 = np.zeros(n)
    k4 = np.zeros(n)
    ys = y.copy()
    y_old = y.copy()
    u = np.empty(N_INPUTS)
    u[0] = command
    u[3] = h
    adv = ADVANCED  # noqa: F821 (bound per model: kernel_template)
    for i in adv:
        if not math.isfinite(y[i]):
            set_status(status, STATUS_NON_FINITE, i, t0)
            return
    n_steps = road_m.size // 2
    for k in range(n_steps):
        u[1], u[2] = road_m[2 * k], road_rate_m_s[2 * k]
        rhs(y, u, p, k1)  # noqa: F821
        u[1], u[2] = road_m[2 * k + 1], road_rate_m_s[2 * k + 1]
        for i in adv:
            ys[i] = y[i] + 0.5 * h * k1[i]
        rhs(ys, u, p, k2)  # noqa: F821
        for i in adv:
            ys[i] = y[i] + 0.5 * h * k2[i]
        rhs(ys, u, p, k3)  # noqa: F821
        u[1], u[2] = road_m[2 * k + 2], road_rate_m_s[2 * k + 2]
        for i in adv:
            ys[i] = y[i] + h * k3[i]
        rhs(ys, u, p, k4)  # noqa: F821
        for i in adv:
            y_old[i] = y[i]
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        project(y, y_old, u, p)  # noqa: F821
        for i in range(n):  # the next stages see what the model keeps itself as it now is
            ys[i] = y[i]
        for i in adv:
            if not math.isfinite(y[i]):
                set_status(status, STATUS_NON_FINITE, i, t0 + (k + 1) * h)
                return
    code, slot = finish(y, u, p)  # noqa: F821
    if code != STATUS_OK:
        set_status(status, code, slot, t0 + n_steps * h)


def _outputs_serial(y, command, road_m, road_rate_m_s, p, out) -> None:
    """``outputs(y[b], u, p[b], out[b])`` for every car, on the calling thread."""
    u = np.zeros(N_INPUTS)
    for b in range(y.shape[0]):
        u[0], u[1], u[2] = command[b], road_m[b], road_rate_m_s[b]
        outputs(y[b], u, p[b], out[b])  # noqa: F821


# --- per model -------------------------------------------------------------------------


@functools.cache
def rk4_kernels(tag: str, rhs: Callable, project: Callable, finish: Callable,
                advanced: tuple[int, ...]):  # fmt: skip
    """``(batch, serial)``: the RK4 rollout of one model, threaded and on the calling thread.

    Both ``f(y, command, road_m, road_rate_m_s, p, h, t0, status)`` with ``y``
    (B, n) advanced in place by ``(road_m.shape[1] - 1) / 2`` steps of ``h``
    seconds, ``command`` (B,) held over the call, road samples (B, 2 n + 1) at
    every half step, ``p`` (B, n_p) each car's parameters, ``t0`` (B,) each
    car's time and ``status`` (B, 3). Cars with a nonzero status are skipped.
    ``tag`` names the model (a Python identifier), ``advanced`` the state
    slots RK4 steps (the model's others are its own to write). Compiled (or
    loaded from numba's cache) on the first call.
    """
    bindings = {"rhs": rhs, "project": project, "finish": finish,
                "ADVANCED": np.array(advanced, dtype=np.int64)}  # fmt: skip
    k = instantiate([_rollout_one, *ROLLOUT_LOOPS], bindings, f"rk4_{tag}",
                    parallel=PARALLEL_LOOP)  # fmt: skip
    return k["rollout_batch"], k["rollout_serial"]


@functools.cache
def outputs_kernel(tag: str, outputs: Callable):
    """``f(y, command, road_m, road_rate_m_s, p, out)``: the output map of every car.

    ``outputs(y, u, p, out)`` is the model's compiled output map (same inputs
    ``u`` as its right-hand side); on the calling thread (it is cheap).
    """
    return instantiate([_outputs_serial], {"outputs": outputs}, tag)["outputs_serial"]
