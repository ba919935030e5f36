"""Compiled fixed-step stiff integrator for the coupled plant, scalar and batched.

The method is ROS2 (Verwer, Spee, Blom and Hundsdorfer, SIAM J. Sci. Comput.
20(4), 1999), a two-stage Rosenbrock method, L-stable and of order 2:

``W = I - gamma h J``, ``gamma = 1 + 1/sqrt(2)``,
``k1 = W^-1 f(y_n)``, ``k2 = W^-1 (f(y_n + h k1) - 2 k1)``,
``y_{n+1} = y_n + h (3/2 k1 + 1/2 k2)``.

It is linearly implicit: one LU factorisation of W per step with the
analytic Jacobian (:func:`~suspension.plant_jacobian.plant_jacobian`), no
Newton iteration, so a step costs a fixed amount of work. L-stability damps
the valve's microsecond modes at a step a hundred times longer than they are.

One code path serves one car and thousands: :func:`rollout_batch` advances
``B`` cars (each with its own state, inputs, road and parameters) by
``n_substeps`` steps with the inputs held, in parallel over cars; the
scalar rollout is the same function on a batch of one. Work arrays are
allocated once per car per call, never per step.

A step that leaves the physical range (a non-finite number, a pressure
beyond :data:`MAX_PRESSURE_PA` or below :data:`MIN_PRESSURE_PA`, a poppet or
spool past its stops or faster than :data:`MAX_VALVE_SPEED_M_S`), or whose
embedded error estimate is too large, is covered by adaptive sub-steps down
to ``h / MAX_SPLIT`` (:func:`_substep`). If even those fail, that car stops
and its status row records which signal failed and when; the other cars go
on.
"""

from __future__ import annotations

import functools
import math
import os

import numpy as np
from numba import njit, prange

from .fluid import effective_bulk_modulus
from .kernel_status import (  # noqa: F401 (re-exported: the kernel's status API)
    MAX_PRESSURE_PA,
    MIN_PRESSURE_PA,
    STATUS_CODE,
    STATUS_MECHANICAL_RANGE,
    STATUS_NON_FINITE,
    STATUS_OK,
    STATUS_PRESSURE_RANGE,
    STATUS_SIGNAL,
    STATUS_STEP_ERROR,
    STATUS_TIME,
    describe_status,
    empty_status,
    set_status,
)
from .plant import N_INPUTS, U, X, plant_rhs
from .plant_jacobian import jacobian_pattern, plant_jacobian
from .sparse_lu import EliminationPlan, plan_elimination, sparse_lu_factor, sparse_lu_solve
from .valve_model import VP, VX

GAMMA = 1.0 + 1.0 / math.sqrt(2.0)
#: A step that fails is covered by adaptive sub-steps no shorter than 1 / MAX_SPLIT of it.
MAX_SPLIT = 4096


def _step_error_scale() -> np.ndarray:
    """Largest local error estimate of one step that is accepted, per slot."""
    s = np.empty(len(VX) + len(X))
    s[VX.I_SOL] = 1e-3  # A
    s[[VX.X_P, VX.X_S]] = [2e-6, 2e-5]  # m
    s[[VX.V_P, VX.V_S]] = 0.02  # m/s
    s[[VX.Z_P, VX.Z_S]] = 1.0  # bristles: bounded by projection instead
    s[VX.P1 : VX.P6 + 1] = 2e5  # Pa
    s[X.P_CYL] = 2e5
    s[X.V_GAS] = 1e-6  # m^3
    s[[X.Z_BODY, X.Z_WHEEL]] = 1e-3  # m
    s[[X.V_BODY, X.V_WHEEL]] = 1e-2  # m/s
    return s


#: A step whose embedded error estimate exceeds this in a slot is split (see _ros2_step).
STEP_ERROR_SCALE = _step_error_scale()

#: Below this gauge pressure a chamber is aerated (cavitating): its recovery, when the
#: cavity closes, is resolved with steps no longer than CAVITATION_STEP_S.
CAVITATION_PA = -0.02e6
CAVITATION_STEP_S = 5e-5
#: Below this gauge pressure the bulk modulus is checked for a 2-fold change in a step.
LOW_PRESSURE_PA = 1.0e6
#: A poppet or spool this far past a stop has left physics (steel stops: about 0.5 um).
MAX_STOP_PENETRATION_M = 20e-6
#: A poppet or spool faster than this has left physics (their flow-driven speeds: ~0.1 m/s).
MAX_VALVE_SPEED_M_S = 10.0

_PRESSURE_SLOTS = np.array([VX.P1, VX.P2, VX.P3, VX.P4, VX.P5, VX.P6, X.P_CYL], dtype=np.int64)

#: How the step matrix was factored (0: singular).
FACTOR_FAILED, FACTOR_SPARSE, FACTOR_DENSE = 0, 1, 2


@functools.lru_cache(maxsize=1)
def step_matrix_plan() -> EliminationPlan:
    """The elimination plan of ``I - gamma h J`` on the plant's Jacobian pattern.

    The pattern is found at the plant's static equilibrium (a Newton solve and
    a second of work), so it is computed on first use, not at import, and kept
    on disk beside numba's cache (:func:`suspension.cache_dir`, keyed by the
    sources). The kernels take it as an argument (:data:`Plan`).
    """
    from . import cache_dir

    path = cache_dir("plans") / "full_valve_step_matrix.npz"
    if path.exists():
        with np.load(path) as d:
            return EliminationPlan(*(d[k].astype(np.int64) for k in EliminationPlan._fields))
    from .plant_model import Plant

    plant = Plant()
    eq = plant.equilibrium()
    plan = plan_elimination(jacobian_pattern(eq.state, eq.inputs, plant.vp, plant.pp))
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f"{path.stem}.{os.getpid()}.tmp.npz")
    np.savez(tmp, **plan._asdict())
    tmp.replace(path)  # atomic: parallel processes never read half a file
    return plan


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


@njit(cache=True)
def _assemble_step_matrix(
    y: np.ndarray, u: np.ndarray, h: float, vp: np.ndarray, pp: np.ndarray, w: np.ndarray
) -> None:
    n = y.size
    plant_jacobian(y, u, vp, pp, w)
    gh = GAMMA * h
    for i in range(n):
        for j in range(n):
            w[i, j] = -gh * w[i, j]
        w[i, i] += 1.0


@njit(cache=True)
def factor_step_matrix(
    y: np.ndarray,
    u: np.ndarray,
    h: float,
    vp: np.ndarray,
    pp: np.ndarray,
    w: np.ndarray,
    piv: np.ndarray,
    plan: tuple,
) -> int:
    """``w <- LU(I - gamma h J(y, u))``; return how (:data:`FACTOR_SPARSE`, ...).

    The sparse no-pivot elimination (:mod:`~suspension.sparse_lu`) first; if a
    pivot is small, the dense factorisation with partial pivoting. The code is
    negative if a diagonal entry of ``gamma h J`` exceeds one (a growth the
    step cannot resolve).
    """  # fmt: skip
    _assemble_step_matrix(y, u, h, vp, pp, w)
    # A state growing faster than the step resolves (gamma h J_ii > 1: a cavitated
    # chamber being refilled, its bulk modulus rising with its pressure) would be
    # damped away by an L-stable step; flag it (negative code) so that it is split.
    sign = 1
    for i in range(y.size):
        if w[i, i] < 0.0:
            sign = -1
            break
    if sparse_lu_factor(w, plan[0], plan[1], plan[2], plan[3]):
        return sign * FACTOR_SPARSE
    _assemble_step_matrix(y, u, h, vp, pp, w)
    return sign * FACTOR_DENSE if lu_factor(w, piv) else FACTOR_FAILED


@njit(cache=True)
def step_matrix_solve(w: np.ndarray, piv: np.ndarray, how: int, b: np.ndarray, plan: tuple) -> None:
    """Solve with the step matrix factored by :func:`factor_step_matrix`, in place."""
    if abs(how) == FACTOR_SPARSE:
        sparse_lu_solve(w, plan[0], plan[1], plan[2], plan[3], b)
    else:
        lu_solve(w, piv, b)


@njit(cache=True)
def ros2_advance(
    y: np.ndarray,
    u: np.ndarray,
    h: float,
    vp: np.ndarray,
    pp: np.ndarray,
    w: np.ndarray,
    piv: np.ndarray,
    how: int,
    k1: np.ndarray,
    k2: np.ndarray,
    tmp: np.ndarray,
    plan: tuple,
) -> None:
    """Advance ``y`` in place by one ROS2 step with the factored matrix ``w``.

    ``w`` is factored from this step's Jacobian (:func:`factor_step_matrix`).
    """
    n = y.size
    plant_rhs(y, u, vp, pp, k1)
    step_matrix_solve(w, piv, how, k1, plan)
    for i in range(n):
        tmp[i] = y[i] + h * k1[i]
    plant_rhs(tmp, u, vp, pp, k2)
    for i in range(n):
        k2[i] -= 2.0 * k1[i]
    step_matrix_solve(w, piv, how, k2, plan)
    for i in range(n):
        y[i] += h * (1.5 * k1[i] + 0.5 * k2[i])


@njit(cache=True)
def bound_bristles(y: np.ndarray, vp: np.ndarray) -> None:
    """Keep the LuGre bristle states within ``|z| <= z_ss``, in place.

    The exact solution of ``dz/dt = v - |v| z / z_ss`` never leaves that
    bound (Canudas de Wit et al. 1995, property 1); a step of finite length
    across a velocity reversal can, and a bristle pushed past it holds the
    body with many times the Coulomb force (the pilot poppet then sticks to
    its seat and the strut pressure runs to the relief). Projecting back onto
    the bound is the exact solution's own property, not a fudge.
    """
    zp = vp[VP.PO_FR_ZSS]
    zs = vp[VP.SP_FR_ZSS]
    y[VX.Z_P] = min(max(y[VX.Z_P], -zp), zp)
    y[VX.Z_S] = min(max(y[VX.Z_S], -zs), zs)


@njit(cache=True)
def _check_state(y: np.ndarray, vp: np.ndarray) -> tuple[int, int]:
    """``(status code, offending slot)`` of a state: finite, pressures and valve bodies in range."""
    for i in range(y.size):
        if not math.isfinite(y[i]):
            return STATUS_NON_FINITE, i
    for s in _PRESSURE_SLOTS:
        if y[s] > MAX_PRESSURE_PA or y[s] < MIN_PRESSURE_PA:
            return STATUS_PRESSURE_RANGE, s
    # The stops let a body sink micrometres into them; more means a step blew up.
    if not -MAX_STOP_PENETRATION_M <= y[VX.X_P] <= vp[VP.PO_MAX_LIFT] + MAX_STOP_PENETRATION_M:
        return STATUS_MECHANICAL_RANGE, VX.X_P
    stroke = vp[VP.SP_STROKE] + MAX_STOP_PENETRATION_M
    if not -stroke <= y[VX.X_S] <= stroke:
        return STATUS_MECHANICAL_RANGE, VX.X_S
    if abs(y[VX.V_P]) > MAX_VALVE_SPEED_M_S:
        return STATUS_MECHANICAL_RANGE, VX.V_P
    if abs(y[VX.V_S]) > MAX_VALVE_SPEED_M_S:
        return STATUS_MECHANICAL_RANGE, VX.V_S
    return STATUS_OK, -1


@njit(cache=True)
def _ros2_step(y, y_old, u, h, vp, pp, w, piv, how, k1, k2, tmp, plan) -> tuple[int, int]:
    """One ROS2 step with the bristle bound; return :func:`_check_state`'s verdict.

    A step whose embedded error estimate (the second-order result against the
    first-order linearly implicit Euler ``y + h k1``) exceeds
    :data:`STEP_ERROR_SCALE` in any slot is reported as
    :data:`STATUS_STEP_ERROR`, so that the caller splits it.
    """
    if how == FACTOR_FAILED:
        return STATUS_NON_FINITE, -1
    ros2_advance(y, u, h, vp, pp, w, piv, how, k1, k2, tmp, plan)
    bound_bristles(y, vp)
    code, sig = _check_state(y, vp)
    if code != STATUS_OK:
        return code, sig
    if how < 0:
        return STATUS_STEP_ERROR, -1
    # Near vacuum the oil's bulk modulus (entrained air) changes by decades over
    # a small pressure change: a cavity closing inside one step is missed by the
    # linearisation at its start. Split any step over which it changes 2-fold.
    for s in _PRESSURE_SLOTS:
        lo = min(y[s], y_old[s])
        if lo < CAVITATION_PA and h > CAVITATION_STEP_S:
            return STATUS_STEP_ERROR, s  # an aerated chamber: resolve its recovery
        if lo < LOW_PRESSURE_PA:
            b_new = effective_bulk_modulus(y[s], vp[VP.BETA], vp[VP.AIR], vp[VP.N_AIR])
            b_old = effective_bulk_modulus(y_old[s], vp[VP.BETA], vp[VP.AIR], vp[VP.N_AIR])
            if b_new > 2.0 * b_old or b_old > 2.0 * b_new:
                return STATUS_STEP_ERROR, s
    for i in range(y.size):  # y_new - (y_old + h k1) = h (k1 + k2) / 2
        if abs(0.5 * h * (k1[i] + k2[i])) > STEP_ERROR_SCALE[i]:
            return STATUS_STEP_ERROR, i
    return STATUS_OK, -1


@njit(cache=True)
def _substep(y, u, h, vp, pp, w, piv, k1, k2, tmp, y_try, plan) -> tuple[int, int]:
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
        how = factor_step_matrix(y, u, dt, vp, pp, w, piv, plan)
        code, sig = _ros2_step(y, y_try, u, dt, vp, pp, w, piv, how, k1, k2, tmp, plan)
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


@njit(cache=True)
def _rollout_one(
    y: np.ndarray,
    current_A: float,
    road_m: np.ndarray,
    road_rate_m_s: np.ndarray,
    vp: np.ndarray,
    pp: np.ndarray,
    h: float,
    t0: float,
    status: np.ndarray,
    plan: tuple,
) -> None:
    n = y.size
    w = np.empty((n, n))
    piv = np.empty(n, dtype=np.int64)
    k1 = np.empty(n)
    k2 = np.empty(n)
    tmp = np.empty(n)
    y_start = np.empty(n)
    u = np.empty(N_INPUTS)
    u[U.CURRENT] = current_A
    code, sig = _check_state(y, vp)
    if code != STATUS_OK:  # handed a state already outside the physical range
        set_status(status, code, sig, t0)
        return
    for k in range(road_m.size):
        u[U.ROAD] = road_m[k]
        u[U.ROAD_RATE] = road_rate_m_s[k]
        # A fresh Jacobian every step: reusing it (a W-method) is unstable here,
        # the friction bristles' stiffness changing with velocity.
        how = factor_step_matrix(y, u, h, vp, pp, w, piv, plan)
        for i in range(n):
            y_start[i] = y[i]
        code, sig = _ros2_step(y, y_start, u, h, vp, pp, w, piv, how, k1, k2, tmp, plan)
        if code != STATUS_OK:
            # The step left physics or its error estimate is too large (a poppet
            # striking its seat inside the step, say): cover it with shorter
            # steps, halved on failure and doubled on success, each with its
            # own Jacobian, down to h / MAX_SPLIT.
            for i in range(n):
                y[i] = y_start[i]
            code, sig = _substep(y, u, h, vp, pp, w, piv, k1, k2, tmp, y_start, plan)
        if code != STATUS_OK:
            set_status(status, code, sig, t0 + (k + 1) * h)
            return


@njit(cache=True, parallel=True)
def rollout_batch(
    y: np.ndarray,
    current_A: np.ndarray,
    road_m: np.ndarray,
    road_rate_m_s: np.ndarray,
    vp: np.ndarray,
    pp: np.ndarray,
    h: float,
    t0: np.ndarray,
    status: np.ndarray,
    plan: tuple,
) -> None:
    """Advance ``B`` cars in place by ``road_m.shape[1]`` steps of ``h`` seconds each.

    Parameters
    ----------
    y : ndarray, shape (B, 19)
        States, advanced in place.
    current_A : ndarray, shape (B,)
        Commanded current of each car, held over the call.
    road_m, road_rate_m_s : ndarray, shape (B, n_substeps)
        Road elevation and rate under each car at each step's midpoint.
    vp, pp : ndarray, shape (B, n_valve_params), (B, n_plant_params)
        Packed parameters of each car.
    h : float
        Physics step, s.
    t0 : ndarray, shape (B,)
        Time of each car at the start of the call, s (for the status report).
    status : ndarray, shape (B, 3)
        Per car ``[code, signal index, time]``; cars with a nonzero code are
        skipped, and a car that leaves the physical range gets one.
    plan : tuple of four int64 arrays
        The step matrix's elimination plan, :func:`step_matrix_plan`.
    """
    for b in prange(y.shape[0]):
        if status[b, STATUS_CODE] != STATUS_OK:
            continue
        _rollout_one(
            y[b], current_A[b], road_m[b], road_rate_m_s[b], vp[b], pp[b], h, t0[b], status[b], plan
        )


@njit(cache=True)
def rollout_serial(
    y: np.ndarray,
    current_A: np.ndarray,
    road_m: np.ndarray,
    road_rate_m_s: np.ndarray,
    vp: np.ndarray,
    pp: np.ndarray,
    h: float,
    t0: np.ndarray,
    status: np.ndarray,
    plan: tuple,
) -> None:
    """:func:`rollout_batch` on the calling thread: the same per-car code, no thread start-up.

    For one car or a few, where waking the thread pool (about 5 us a call)
    would cost more than the work.
    """
    for b in range(y.shape[0]):
        if status[b, STATUS_CODE] != STATUS_OK:
            continue
        _rollout_one(
            y[b], current_A[b], road_m[b], road_rate_m_s[b], vp[b], pp[b], h, t0[b], status[b], plan
        )
