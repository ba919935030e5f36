"""The full valve plant's functions for the generic ROS2 stepper, and rollouts of it.

The compiled ROS2 stepper (:mod:`~suspension.numerics.ros2`) knows nothing of
the valve; this module gives it the valve plant (:mod:`~suspension.vehicle.plant`,
19 states): its right-hand side and analytic Jacobian
(:func:`~suspension.vehicle.plant_jacobian.plant_jacobian`) on one packed
parameter array per car (the valve's, then the plant's:
:func:`pack_full_params`), the current driver's output (the command and its dither:
:func:`full_drive`), the LuGre bristle bound as the projection, the
physical range of pressures, bodies and speeds as the state check, the
cavitation rules as the step check, the largest accepted local error per slot
(:data:`STEP_ERROR_SCALE`) and the step matrix's elimination plan on the
Jacobian's sparsity pattern (:func:`step_matrix_plan`, computed on first use
and kept on disk). :func:`rollout_batch` drives ``B`` cars with them.
"""

from __future__ import annotations

import functools
import json
import math

import numpy as np
from numba import njit

from suspension import cache_dir
from suspension._artefacts import DamagedArtefactError, discard, read_sealed, write_sealed
from suspension.fluid import effective_bulk_modulus
from suspension.numerics.kernel_status import (  # noqa: F401 (re-exported: the kernel's status API)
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
)
from suspension.numerics.ros2 import GAMMA, lu_factor, lu_solve, ros2_kernels  # noqa: F401 (re-exported)
from suspension.numerics.sparse_lu import EliminationPlan, plan_elimination
from suspension.valve.driver import driver_current
from suspension.valve.model import N_VALVE_PARAMS, VP, VX
from suspension.vehicle.corner_physics import car_range_status
from suspension.vehicle.layout import PP, next_unloader_state
from suspension.vehicle.plant import X, plant_rhs
from suspension.vehicle.plant_jacobian import jacobian_pattern, plant_jacobian
from suspension.vehicle.plant_model import Plant

NV = N_VALVE_PARAMS  #: the valve's share of a packed parameter array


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
    s[X.SUPPLY_LOADED] = 1.0  # switched by the projection, never integrated
    return s


#: A step whose embedded error estimate exceeds this in a slot is split
#: (:mod:`~suspension.numerics.ros2`).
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


@functools.lru_cache(maxsize=1)
def step_matrix_plan() -> EliminationPlan:
    """The elimination plan of ``I - gamma h J`` on the plant's Jacobian pattern.

    The pattern is found at the plant's static equilibrium (a Newton solve and
    a second of work), so it is computed on first use, not at import, and kept
    on disk beside numba's cache (:func:`suspension.cache_dir`, keyed by the
    sources; sealed with a digest and rebuilt if damaged: :mod:`suspension._artefacts`).
    The stepper takes it as an argument.
    """
    path = cache_dir("plans", __name__) / "full_valve_step_matrix.json"
    try:  # sealed with a digest (suspension._artefacts): a damaged file is rebuilt
        d = json.loads(read_sealed(path))
        return EliminationPlan(*(np.array(d[k], dtype=np.int64) for k in EliminationPlan._fields))
    except FileNotFoundError:
        pass
    except (DamagedArtefactError, ValueError, KeyError, TypeError, OSError) as e:
        discard(path, f"the step matrix's sparsity plan {path} is unreadable ({e})")
    plant = Plant()
    eq = plant.equilibrium()
    plan = plan_elimination(jacobian_pattern(eq.state, eq.inputs, plant.vp, plant.pp))
    fields = {k: np.asarray(v).tolist() for k, v in plan._asdict().items()}
    write_sealed(path, json.dumps(fields).encode())
    return plan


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
def full_rhs(y: np.ndarray, u: np.ndarray, p: np.ndarray, dy: np.ndarray) -> None:
    """:func:`~suspension.vehicle.plant.plant_rhs` on a packed array (:func:`pack_full_params`)."""
    plant_rhs(y, u, p[:NV], p[NV:], dy)


@njit(cache=True)
def full_jacobian(y: np.ndarray, u: np.ndarray, p: np.ndarray, jac: np.ndarray) -> None:
    """:func:`~suspension.vehicle.plant_jacobian.plant_jacobian` on a packed array."""
    plant_jacobian(y, u, p[:NV], p[NV:], jac)


@njit(cache=True)
def full_drive(command_A: float, t_s: float, p: np.ndarray) -> float:
    """The driver's current at time ``t_s`` for the command ``command_A``: the command plus
    the actuator's dither (:func:`~suspension.valve.driver.driver_current`), A."""
    return driver_current(command_A, t_s, p[NV + PP.DITHER_A], p[NV + PP.DITHER_HZ],
                          p[NV + PP.DRIVE_MAX_A])  # fmt: skip


@njit(cache=True)
def full_project(y: np.ndarray, u: np.ndarray, p: np.ndarray) -> None:
    """The projection after a step: :func:`bound_bristles`, then the supply's unloading valve
    switched on the step's end pressure (:func:`~suspension.vehicle.layout.next_unloader_state`)."""
    bound_bristles(y, p[:NV])
    y[X.SUPPLY_LOADED] = next_unloader_state(y[X.SUPPLY_LOADED], y[VX.P1], p[NV:])


@njit(cache=True)
def full_check(y: np.ndarray, p: np.ndarray) -> tuple[int, int]:
    """The state check: :func:`_check_state`, then the car's (:func:`car_out_of_range`)."""
    code, slot = _check_state(y, p[:NV])
    if code != STATUS_OK:
        return code, slot
    return car_range_status(y, X.Z_BODY, X.V_BODY, X.Z_WHEEL, X.V_WHEEL, X.V_GAS, p[NV:])


@njit(cache=True)
def full_step_check(y: np.ndarray, y_old: np.ndarray, h: float, p: np.ndarray) -> tuple[int, int]:
    """Split a step across which a chamber cavitates or its bulk modulus changes 2-fold."""
    vp = p[:NV]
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
    return STATUS_OK, -1


def pack_full_params(vp: np.ndarray, pp: np.ndarray) -> np.ndarray:
    """One packed array per car: the valve's (:func:`~suspension.valve.model.pack_valve_params`),
    then the plant's; ``vp`` and ``pp`` are (n,) or (B, n)."""
    return np.ascontiguousarray(np.concatenate([vp, pp], axis=-1))


def full_valve_kernels(plan: tuple | None = None) -> tuple:
    """``(batch, serial)``: the ROS2 rollouts compiled for the full valve plant.

    :func:`~suspension.numerics.ros2.ros2_kernels` with this module's functions, error
    scale and the step matrix's plan (:func:`step_matrix_plan` unless given).
    """
    plan = step_matrix_plan() if plan is None else plan
    return ros2_kernels("ros2_full_valve", full_rhs, full_jacobian, full_drive, full_project,
                        full_check, full_step_check, tuple(STEP_ERROR_SCALE),
                        tuple(tuple(int(i) for i in a) for a in plan))  # fmt: skip


def rollout_batch(y, current_A, road_m, road_rate_m_s, vp, pp, h, t0, status, plan=None,
                  serial: bool = False) -> None:  # fmt: skip
    """Advance ``B`` cars in place by ``road_m.shape[1]`` steps of ``h`` seconds each.

    Parameters
    ----------
    y : ndarray, shape (B, 20)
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
    plan : tuple of four int64 arrays, optional
        The step matrix's elimination plan; default :func:`step_matrix_plan`.
    serial : bool
        On the calling thread (else over numba's threads).
    """
    batch, one_thread = full_valve_kernels(plan)
    kernel = one_thread if serial else batch
    kernel(y, current_A, road_m, road_rate_m_s, pack_full_params(vp, pp), h, t0, status)


def rollout_serial(y, current_A, road_m, road_rate_m_s, vp, pp, h, t0, status, plan=None):
    """:func:`rollout_batch` on the calling thread."""
    rollout_batch(y, current_A, road_m, road_rate_m_s, vp, pp, h, t0, status, plan, serial=True)
