"""A generic compiled RK4 stepper for non-stiff plant variants, scalar and batched.

The stepper knows nothing of the model: it takes the model's compiled
functions as first-class functions (``numba.types.FunctionType``), so that one
compiled kernel, cached on disk, serves every model written to the three
signatures below (the reduced valve and the force actuators of
:mod:`suspension.actuators` use it). A model is three ``@njit`` functions:

- ``rhs(y, u, p, dy)``: ``dy <- dy/dt`` at state ``y``, inputs
  ``u = [command, road elevation (m), road rate (m/s), step h (s)]`` and the
  model's packed parameters ``p``; a slot whose rate it leaves at 0 is held
  (a state the model keeps by other means);
- ``project(y, y_old, u, p)``: applied after every step, ``y_old`` the state
  at its start (an algebraic state set from the command, a bound kept, a
  hysteresis updated by what the step did);
- ``finish(y, u, p) -> (code, slot)``: at the end of every call (outputs
  solved into the state, a range checked); a nonzero code stops the car with
  that status.

The classical fourth-order Runge-Kutta method evaluates at the start, the
middle and the end of a step, so the road is sampled at every half step:
``2 n + 1`` samples from the start to the end of a call of ``n`` steps. A car
whose state stops being finite stops there, with a status row
(:mod:`~suspension.kernel_status`) naming the slot and the time; the other
cars go on.

The kernels are compiled on first use (:func:`rk4_kernels`), not at import.
"""

from __future__ import annotations

import functools
import math
import warnings

import numpy as np
from numba import njit, prange, types
from numba.core.errors import NumbaExperimentalFeatureWarning

from .kernel_status import STATUS_CODE, STATUS_NON_FINITE, STATUS_OK, set_status

# First-class function types are what let one kernel serve every model; numba calls the
# feature experimental (it is tested here: against closed forms, batch = scalar), and its
# note is muted where the kernels are compiled.
_VEC = types.float64[::1]
#: Signature of a model's right-hand side: ``rhs(y, u, p, dy)``.
RHS_SIGNATURE = types.void(_VEC, _VEC, _VEC, _VEC)
#: Signature of a model's projection: ``project(y, y_old, u, p)``.
PROJECT_SIGNATURE = types.void(_VEC, _VEC, _VEC, _VEC)
#: Signature of a model's end-of-call step: ``finish(y, u, p) -> (code, slot)``.
FINISH_SIGNATURE = types.UniTuple(types.int64, 2)(_VEC, _VEC, _VEC)

N_INPUTS = 4  #: command, road elevation, road rate, step


@njit(cache=True)
def no_projection(y: np.ndarray, y_old: np.ndarray, u: np.ndarray, p: np.ndarray) -> None:
    """The projection of a model that needs none."""


@njit(cache=True)
def no_finish(y: np.ndarray, u: np.ndarray, p: np.ndarray) -> tuple[int, int]:
    """The end-of-call step of a model that needs none."""
    return STATUS_OK, -1


@njit(cache=True)
def _rk4_one(rhs, project, finish, y, command, road_m, road_rate_m_s, p, h, t0, status) -> None:
    n = y.size
    k1 = np.zeros(n)
    k2 = np.zeros(n)
    k3 = np.zeros(n)
    k4 = np.zeros(n)
    ys = y.copy()
    y_old = np.empty(n)
    u = np.empty(N_INPUTS)
    u[0] = command
    u[3] = h
    for i in range(n):
        if not math.isfinite(y[i]):
            set_status(status, STATUS_NON_FINITE, i, t0)
            return
    n_steps = road_m.size // 2
    for k in range(n_steps):
        u[1], u[2] = road_m[2 * k], road_rate_m_s[2 * k]
        rhs(y, u, p, k1)
        u[1], u[2] = road_m[2 * k + 1], road_rate_m_s[2 * k + 1]
        for i in range(n):
            ys[i] = y[i] + 0.5 * h * k1[i]
        rhs(ys, u, p, k2)
        for i in range(n):
            ys[i] = y[i] + 0.5 * h * k2[i]
        rhs(ys, u, p, k3)
        u[1], u[2] = road_m[2 * k + 2], road_rate_m_s[2 * k + 2]
        for i in range(n):
            ys[i] = y[i] + h * k3[i]
        rhs(ys, u, p, k4)
        for i in range(n):
            y_old[i] = y[i]
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        project(y, y_old, u, p)
        for i in range(n):
            if not math.isfinite(y[i]):
                set_status(status, STATUS_NON_FINITE, i, t0 + (k + 1) * h)
                return
    code, slot = finish(y, u, p)
    if code != STATUS_OK:
        set_status(status, code, slot, t0 + n_steps * h)


_FT_RHS = types.FunctionType(RHS_SIGNATURE)
_FT_PROJECT = types.FunctionType(PROJECT_SIGNATURE)
_FT_FINISH = types.FunctionType(FINISH_SIGNATURE)
_MAT = types.float64[:, ::1]
_ROLLOUT_SIGNATURE = types.void(
    _FT_RHS, _FT_PROJECT, _FT_FINISH, _MAT, _VEC, _MAT, _MAT, _MAT, types.float64, _VEC, _MAT
)


@functools.lru_cache(maxsize=1)
def rk4_kernels():
    """Compile (or load) the kernels of :func:`_rk4_kernels` (numba's feature note muted)."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", category=NumbaExperimentalFeatureWarning)
        return _rk4_kernels()


def _rk4_kernels():
    """``(batch, serial)``: the RK4 rollout over cars, threaded and on the calling thread.

    Both ``f(rhs, project, finish, y, command, road_m, road_rate_m_s, p, h, t0, status)``
    with ``y`` (B, n) advanced in place by ``(road_m.shape[1] - 1) / 2`` steps
    of ``h`` seconds, ``command`` (B,) held over the call, road samples (B,
    2 n + 1) at every half step, ``p`` (B, n_p) each car's parameters, ``t0``
    (B,) each car's time and ``status`` (B, 3). Cars with a nonzero status are
    skipped. Compiled (or loaded from numba's cache) on the first call.
    """

    @njit(_ROLLOUT_SIGNATURE, cache=True, parallel=True)
    def rk4_rollout_batch(rhs, project, finish, y, command, road_m, road_rate_m_s, p, h, t0,
                          status):  # fmt: skip
        for b in prange(y.shape[0]):
            if status[b, STATUS_CODE] == STATUS_OK:
                _rk4_one(rhs, project, finish, y[b], command[b], road_m[b], road_rate_m_s[b],
                         p[b], h, t0[b], status[b])  # fmt: skip

    @njit(_ROLLOUT_SIGNATURE, cache=True)
    def rk4_rollout_serial(rhs, project, finish, y, command, road_m, road_rate_m_s, p, h, t0,
                           status):  # fmt: skip
        for b in range(y.shape[0]):
            if status[b, STATUS_CODE] == STATUS_OK:
                _rk4_one(rhs, project, finish, y[b], command[b], road_m[b], road_rate_m_s[b],
                         p[b], h, t0[b], status[b])  # fmt: skip

    return rk4_rollout_batch, rk4_rollout_serial


_OUT_SIGNATURE = types.void(_VEC, _VEC, _VEC, _VEC)
_OUTPUTS_SIGNATURE = types.void(
    types.FunctionType(_OUT_SIGNATURE), _MAT, _VEC, _VEC, _VEC, _MAT, _MAT
)


@functools.lru_cache(maxsize=1)
def outputs_kernel():
    """Compile (or load) :func:`_outputs_kernel`, numba's experimental-feature note muted."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", category=NumbaExperimentalFeatureWarning)
        return _outputs_kernel()


def _outputs_kernel():
    """``f(outputs, y, command, road_m, road_rate_m_s, p, out)``: the output map of every car.

    ``outputs(y, u, p, out)`` is the model's compiled output map (same inputs
    ``u`` as its right-hand side); on the calling thread (it is cheap).
    """

    @njit(_OUTPUTS_SIGNATURE, cache=True)
    def outputs_batch(outputs, y, command, road_m, road_rate_m_s, p, out):
        u = np.zeros(N_INPUTS)
        for b in range(y.shape[0]):
            u[0], u[1], u[2] = command[b], road_m[b], road_rate_m_s[b]
            outputs(y[b], u, p[b], out[b])

    return outputs_batch
