"""A generic compiled ROS2 stepper for stiff plant variants, scalar and batched.

The method is ROS2 (Verwer, Spee, Blom and Hundsdorfer, SIAM J. Sci. Comput.
20(4), 1999), a two-stage Rosenbrock method, L-stable and of order 2:

``W = I - gamma h J``, ``gamma = 1 + 1/sqrt(2)``,
``k1 = W^-1 f(y_n)``, ``k2 = W^-1 (f(y_n + h k1) - 2 k1)``,
``y_{n+1} = y_n + h (3/2 k1 + 1/2 k2)``.

It is linearly implicit: one LU factorisation of W per step with the model's
analytic Jacobian, no Newton iteration, so a step costs a fixed amount of
work. L-stability damps the fast modes of a stiff model at a step a hundred
times longer than they are.

The stepper knows nothing of the model. It is written once, as templates that
call the model's functions by name, and compiled once per model with them
bound in (:mod:`~suspension.numerics.kernel_template`: cached on disk, called
directly). A model gives

- ``rhs(y, u, p, dy)`` and ``jac(y, u, p, J)`` (``u = [command, road (m),
  road rate (m/s)]``, ``p`` the car's packed parameters);
- ``drive(command, t, p) -> float``: the command the model sees at time ``t`` for
  the command held over the call (the valve driver's dither: a function of time
  the model's right-hand side does not see), taken at each step's midpoint as the
  road is;
- ``project(y, u, p)``: applied after every step (a bound the exact solution
  keeps, say);
- ``check(y, p) -> (code, slot)``: is the state inside physics
  (:mod:`~suspension.numerics.kernel_status` codes);
- ``step_check(y, y_old, h, p) -> (code, slot)``: must this step be split for
  a reason of the model's own (:data:`~suspension.numerics.kernel_status.STATUS_STEP_ERROR`
  to split);

and, as constant arrays, the largest accepted local error estimate per slot
(``error_scale``) and the step matrix's elimination plan on the Jacobian's
fixed sparsity pattern (:mod:`~suspension.numerics.sparse_lu`). A step that
leaves physics, fails the model's step check or its embedded error estimate
(second order against the linearly implicit Euler ``y + h k1``) is covered by
adaptive sub-steps down to ``h / MAX_SPLIT``. If even those fail, that car stops and its status row
records which slot failed and when; the other cars go on. Work arrays are
allocated once per car per call, never per step.

The kernels are compiled on first use (:func:`ros2_kernels`), not at import.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable

import numpy as np
from numba import njit

from suspension.numerics.kernel_status import (
    STATUS_NON_FINITE,
    STATUS_OK,
    STATUS_STEP_ERROR,
    set_status,
)
from suspension.numerics.kernel_template import PARALLEL_LOOP, ROLLOUT_LOOPS, instantiate
from suspension.numerics.sparse_lu import sparse_lu_factor, sparse_lu_solve

GAMMA = 1.0 + 1.0 / math.sqrt(2.0)
#: A step that fails is covered by adaptive sub-steps no shorter than 1 / MAX_SPLIT of it.
MAX_SPLIT = 4096
#: How the step matrix was factored (0: singular).
FACTOR_FAILED, FACTOR_SPARSE, FACTOR_DENSE = 0, 1, 2
N_INPUTS = 3  #: command, road elevation, road rate


@njit(cache=True)
def lu_factor(a: np.ndarray, piv: np.ndarray) -> bool:
    """In-place LU factorisation with partial pivoting; False if singular."""
    n = a.shape[0]
    for k in range(n):
        p = k
        big = abs(a[k, k])
        for i in range(k + 1, n):
            if abs(a[i, k]) > big:
                big = abs(a[i, k])
                p = i
        piv[k] = p
        if big == 0.0:
            return False
        if p != k:
            for j in range(n):
                t = a[k, j]
                a[k, j] = a[p, j]
                a[p, j] = t
        inv = 1.0 / a[k, k]
        for i in range(k + 1, n):
            a[i, k] *= inv
            f = a[i, k]
            if f != 0.0:
                for j in range(k + 1, n):
                    a[i, j] -= f * a[k, j]
    return True


@njit(cache=True)
def lu_solve(lu: np.ndarray, piv: np.ndarray, b: np.ndarray) -> None:
    """Solve ``A x = b`` in place in ``b`` from :func:`lu_factor`'s result."""
    n = lu.shape[0]
    for k in range(n):
        p = piv[k]
        if p != k:
            t = b[k]
            b[k] = b[p]
            b[p] = t
    for i in range(n):
        s = b[i]
        for j in range(i):
            s -= lu[i, j] * b[j]
        b[i] = s
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= lu[i, j] * b[j]
        b[i] = s / lu[i, i]


# --- templates: the model's functions and arrays, and these, are bound per model -------
# (rhs, jac, project, check, step_check, ERROR_SCALE and the plan L_PTR, L_ROWS, U_PTR,
# U_COLS: kernel_template.instantiate)


def _assemble_step_matrix(y, u, h, p, w) -> None:
    n = y.size
    jac(y, u, p, w)  # noqa: F821
    gh = GAMMA * h
    for i in range(n):
        for j in range(n):
            w[i, j] = -gh * w[i, j]
        w[i, i] += 1.0


def _factor_step_matrix(y, u, h, p, w, piv) -> int:
    """``w <- LU(I - gamma h J(y, u))``; return how (:data:`FACTOR_SPARSE`, ...).

    The sparse no-pivot elimination (:mod:`~suspension.numerics.sparse_lu`) first; if a
    pivot is small, the dense factorisation with partial pivoting. The code is
    negative if a diagonal entry of ``gamma h J`` exceeds one (a growth the
    step cannot resolve).
    """
    assemble_step_matrix(y, u, h, p, w)  # noqa: F821
    # A state growing faster than the step resolves (gamma h J_ii > 1: a cavitated
    # chamber being refilled, its bulk modulus rising with its pressure) would be
    # damped away by an L-stable step; flag it (negative code) so that it is split.
    sign = 1
    for i in range(y.size):
        if w[i, i] < 0.0:
            sign = -1
            break
    if sparse_lu_factor(w, L_PTR, L_ROWS, U_PTR, U_COLS):  # noqa: F821
        return sign * FACTOR_SPARSE
    assemble_step_matrix(y, u, h, p, w)  # noqa: F821
    return sign * FACTOR_DENSE if lu_factor(w, piv) else FACTOR_FAILED


def _step_matrix_solve(w, piv, how, b) -> None:
    """Solve with the step matrix factored by :func:`_factor_step_matrix`, in place."""
    if abs(how) == FACTOR_SPARSE:
        sparse_lu_solve(w, L_PTR, L_ROWS, U_PTR, U_COLS, b)  # noqa: F821
    else:
        lu_solve(w, piv, b)


def _ros2_advance(y, u, h, p, w, piv, how, k1, k2, tmp) -> None:
    """Advance ``y`` in place by one ROS2 step with the factored matrix ``w``."""
    n = y.size
    rhs(y, u, p, k1)  # noqa: F821
    step_matrix_solve(w, piv, how, k1)  # noqa: F821
    for i in range(n):
        tmp[i] = y[i] + h * k1[i]
    rhs(tmp, u, p, k2)  # noqa: F821
    for i in range(n):
        k2[i] -= 2.0 * k1[i]
    step_matrix_solve(w, piv, how, k2)  # noqa: F821
    for i in range(n):
        y[i] += h * (1.5 * k1[i] + 0.5 * k2[i])


def _ros2_step(y, y_old, u, h, p, w, piv, how, k1, k2, tmp) -> tuple[int, int]:
    """One ROS2 step, projected; the verdict of the model's checks and the error estimate."""
    if how == FACTOR_FAILED:
        return STATUS_NON_FINITE, -1
    ros2_advance(y, u, h, p, w, piv, how, k1, k2, tmp)  # noqa: F821
    project(y, u, p)  # noqa: F821
    code, sig = check(y, p)  # noqa: F821
    if code != STATUS_OK:
        return code, sig
    if how < 0:
        return STATUS_STEP_ERROR, -1
    code, sig = step_check(y, y_old, h, p)  # noqa: F821
    if code != STATUS_OK:
        return code, sig
    for i in range(y.size):  # y_new - (y_old + h k1) = h (k1 + k2) / 2
        if abs(0.5 * h * (k1[i] + k2[i])) > ERROR_SCALE[i]:  # noqa: F821
            return STATUS_STEP_ERROR, i
    return STATUS_OK, -1


def _substep(y, u, h, p, w, piv, k1, k2, tmp, y_try) -> tuple[int, int]:
    """Cover one step of ``h`` with adaptive shorter ROS2 steps; the verdict of the last.

    A sub-step that fails is halved, down to ``h / MAX_SPLIT``, where only a
    state outside physics (not a large error estimate) fails it.
    """
    n = y.size
    h_min = h / MAX_SPLIT
    left = h
    dt = 0.5 * h
    code, sig = STATUS_OK, -1
    while left > 1e-3 * h_min:
        dt = min(dt, left)
        for i in range(n):
            y_try[i] = y[i]
        how = factor_step_matrix(y, u, dt, p, w, piv)  # noqa: F821
        code, sig = ros2_step(y, y_try, u, dt, p, w, piv, how, k1, k2, tmp)  # noqa: F821
        if code == STATUS_STEP_ERROR and dt <= h_min * (1.0 + 1e-9):
            code = STATUS_OK
        if code == STATUS_OK:
            left -= dt
            dt *= 2.0
        elif dt > h_min * (1.0 + 1e-9):
            for i in range(n):
                y[i] = y_try[i]
            dt *= 0.5
        else:
            return code, sig
    return code, sig


def _rollout_one(y, command, road_m, road_rate_m_s, p, h, t0, status) -> None:
    """Advance one car by ``road_m.size`` steps; its status row on failure."""
    n = y.size
    w = np.empty((n, n))
    piv = np.empty(n, dtype=np.int64)
    k1 = np.empty(n)
    k2 = np.empty(n)
    tmp = np.empty(n)
    y_start = np.empty(n)
    u = np.empty(N_INPUTS)
    code, sig = check(y, p)  # noqa: F821
    if code != STATUS_OK:  # handed a state already outside the physical range
        set_status(status, code, sig, t0)
        return
    for k in range(road_m.size):
        u[0] = drive(command, t0 + (k + 0.5) * h, p)  # noqa: F821
        u[1] = road_m[k]
        u[2] = road_rate_m_s[k]
        # A fresh Jacobian every step: reusing it (a W-method) is unstable for the
        # valve, the friction bristles' stiffness changing with velocity.
        how = factor_step_matrix(y, u, h, p, w, piv)  # noqa: F821
        for i in range(n):
            y_start[i] = y[i]
        code, sig = ros2_step(y, y_start, u, h, p, w, piv, how, k1, k2, tmp)  # noqa: F821
        if code != STATUS_OK:
            # The step left physics or its error estimate is too large (a poppet
            # striking its seat inside the step, say): cover it with shorter
            # steps, halved on failure and doubled on success, each with its
            # own Jacobian, down to h / MAX_SPLIT.
            for i in range(n):
                y[i] = y_start[i]
            code, sig = substep(y, u, h, p, w, piv, k1, k2, tmp, y_start)  # noqa: F821
        if code != STATUS_OK:
            set_status(status, code, sig, t0 + (k + 1) * h)
            return


_TEMPLATES = [
    _assemble_step_matrix, _factor_step_matrix, _step_matrix_solve, _ros2_advance, _ros2_step,
    _substep, _rollout_one, *ROLLOUT_LOOPS,
]  # fmt: skip


@functools.cache
def ros2_kernels(tag: str, rhs: Callable, jac: Callable, drive: Callable, project: Callable,
                 check: Callable, step_check: Callable, error_scale: tuple,
                 plan: tuple):  # fmt: skip
    """``(batch, serial)``: the ROS2 rollout of one model, threaded and on the calling thread.

    Both ``f(y, command, road_m, road_rate_m_s, p, h, t0, status)`` with ``y``
    (B, n) advanced in place by ``road_m.shape[1]`` steps of ``h`` seconds (the
    road at each step's midpoint), ``command`` (B,) held (through ``drive``), ``p`` (B, n_p),
    ``t0`` (B,) each car's time and ``status`` (B, 3). Cars with a nonzero
    status are skipped. ``tag`` names the model (a Python identifier);
    ``error_scale`` and the four index arrays of ``plan`` are given as tuples
    (hashable: the kernels are cached per model). Compiled (or loaded from
    numba's cache) on the first call.
    """
    bindings = {
        "rhs": rhs, "jac": jac, "drive": drive, "project": project, "check": check,
        "step_check": step_check,
        "ERROR_SCALE": np.array(error_scale, dtype=float),
    }  # fmt: skip
    for name, idx in zip(("L_PTR", "L_ROWS", "U_PTR", "U_COLS"), plan, strict=True):
        bindings[name] = np.array(idx, dtype=np.int64)
    k = instantiate(_TEMPLATES, bindings, tag, parallel=PARALLEL_LOOP)
    return k["rollout_batch"], k["rollout_serial"]
