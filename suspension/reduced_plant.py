"""The plant with the reduced valve: compiled right-hand side and batched RK4 kernel.

State layout: the full plant's (:class:`~suspension.plant.X`, 19 slots), so
that every consumer reads one layout. The reduced model advances the coil
current ``VX.I_SOL``, the pressure error the spool senses (kept in the
spool's slot, :data:`SENSED_ERROR`: at rest the spool's position is that
error over its spring), the gas volume and the car; ``X.P_CYL`` holds the
strut pressure that goes with them; the other valve slots are held at
whatever they were.

The spool senses the pressure error ``p_set(I) - P`` with a lag ``tau_s``
(its travel, and the feedback orifice that feeds its end chamber), and the
valve passes the flow of its static law (:mod:`~suspension.reduced_valve`)
at the sensed error:

``de/dt = (p_set(I) - P - e) / tau_s``, ``Q = Q_static(e)``.

When the flow reverses, the sensed error has to cross the dead band (the
spool its overlap) before the other land opens: a dead time that grows as
the error moves slowly, as in the full valve.

The strut pressure is then not a stiff state (its oil column's mode is at
kilohertz) but follows from the cylinder's flow balance in closed form: the
damper passes what the valve and the piston leave,
``Q_d = Q - A_p d(travel)/dt``, and ``P = P_gas + dp_d(Q_d)`` inverts the
orifice law (:func:`damper_pressure_drop`). Neglecting the oil's
compressibility here costs the ratio of the oil column's stiffness to the
gas spring's (below 1 %). What is left is not stiff: the classical RK4 at
its default 5 ms step resolves the wheel hop (11.7 Hz) with ``omega h = 0.37``
and the spool's lag with ``|lambda| h`` about 1 (RK4's bound is 2.8); against
the same model at 1 ms it is 0.7 % of the strut pressure's range off on 10 s
of ISO C road.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ._layout import ZeroBasedEnum
from .integrator import (
    MAX_PRESSURE_PA,
    MIN_PRESSURE_PA,
    STATUS_CODE,
    STATUS_NON_FINITE,
    STATUS_OK,
    STATUS_PRESSURE_RANGE,
    set_status,
)
from .plant import PP, X, Y, gas_pressure, travel_stop_force, tyre_force
from .valve_model import VP, VX

#: Floor of the strut pressure, Pa (gauge): a vacuum.
P_ROOT_LOW_PA = -0.1e6


class RV(ZeroBasedEnum):
    """Slots of the packed reduced-valve array; the set-pressure table follows them."""

    TAU = 0
    AREA = 1
    DEAD_BAND = 2
    CD = 3
    DP_CR = 4
    Q_MAX = 5
    RHO = 6
    TAU_FLOW = 7
    N_TABLE = 8


N_RV_HEADER = 9

#: Slot of the pressure error the reduced valve's spool senses, Pa (the spool's own slot).
SENSED_ERROR = VX.X_S


def pack_reduced_valve(p) -> np.ndarray:
    """Pack a :class:`~suspension.reduced_valve.ReducedValveParams`."""
    n = len(p.table_currents_A)
    a = np.empty(N_RV_HEADER + 2 * n)
    a[RV.TAU] = p.coil_time_constant_s
    a[RV.AREA] = p.flow_area_m2
    a[RV.DEAD_BAND] = p.dead_band_Pa
    a[RV.CD] = p.discharge_coefficient
    a[RV.DP_CR] = p.transition_pressure_Pa
    a[RV.Q_MAX] = p.max_inflow_m3_s
    a[RV.RHO] = p.density_kg_m3
    a[RV.TAU_FLOW] = p.flow_time_constant_s
    a[RV.N_TABLE] = n
    a[N_RV_HEADER : N_RV_HEADER + n] = p.table_currents_A
    a[N_RV_HEADER + n :] = p.table_set_pressures_Pa
    return a


@njit(cache=True)
def set_pressure(i_A: float, rv: np.ndarray) -> float:
    """Blocked-port pressure at coil current ``i_A``, Pa: linear in the table, flat beyond."""
    n = int(rv[RV.N_TABLE])
    c0 = N_RV_HEADER
    p0 = N_RV_HEADER + n
    if i_A <= rv[c0]:
        return rv[p0]
    if i_A >= rv[c0 + n - 1]:
        return rv[p0 + n - 1]
    lo, hi = 0, n - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if rv[c0 + mid] <= i_A:
            lo = mid
        else:
            hi = mid
    f = (i_A - rv[c0 + lo]) / (rv[c0 + hi] - rv[c0 + lo])
    return rv[p0 + lo] + f * (rv[p0 + hi] - rv[p0 + lo])


@njit(cache=True)
def _orifice_q_g(k: float, dp: float, dp_cr: float) -> tuple[float, float]:
    """Flow and conductance of an orifice (:func:`~suspension.fluid.orifice_flow`).

    ``k = Cd A sqrt(2 / rho)``.
    """
    s = dp * dp + dp_cr * dp_cr
    sq = math.sqrt(math.sqrt(s))
    return k * dp / sq, k * (0.5 * dp * dp + dp_cr * dp_cr) / (s * sq)


@njit(cache=True)
def _valve_flow_and_slope(error_Pa: float, rv: np.ndarray) -> tuple[float, float]:
    d = rv[RV.DEAD_BAND]
    if d > 0.0:
        r = math.sqrt(error_Pa * error_Pa + d * d)
        e = error_Pa - d * error_Pa / r
        de = 1.0 - d * d * d / (r * r * r)
    else:
        e, de = error_Pa, 1.0
    k = rv[RV.CD] * rv[RV.AREA] * math.sqrt(2.0 / rv[RV.RHO])
    q, g = _orifice_q_g(k, e, rv[RV.DP_CR])
    dq = g * de
    if q > 0.0:  # inflow: no more than the pump can give (a smooth minimum)
        r = q / rv[RV.Q_MAX]
        s = 1.0 / math.sqrt(math.sqrt(1.0 + r * r * r * r))
        return q * s, dq * s**5
    return q, dq


@njit(cache=True)
def valve_flow(error_Pa: float, rv: np.ndarray) -> float:
    """Reduced valve's flow into the strut at pressure error ``p_set - p``, m^3/s."""
    return _valve_flow_and_slope(error_Pa, rv)[0]


@njit(cache=True)
def damper_pressure_drop(q_d_m3_s: float, vp: np.ndarray, pp: np.ndarray) -> float:
    """Pressure drop that drives ``q_d_m3_s`` through the damping orifice, Pa.

    The exact inverse of :func:`~suspension.fluid.orifice_flow`: with
    ``k = Cd A sqrt(2/rho)`` and ``D = dp^2``, ``Q = k dp / (D + c^2)^(1/4)``
    gives ``k^4 D^2 - Q^4 D - Q^4 c^2 = 0``, whose positive root is taken.
    """
    k = pp[PP.CD_DAMPER] * pp[PP.A_DAMPER] * math.sqrt(2.0 / vp[VP.RHO])
    c = pp[PP.DPCR_DAMPER]
    q2 = (q_d_m3_s / k) ** 2  # Q^2 / k^2
    q4 = q2 * q2
    d = 0.5 * (q4 + math.sqrt(q4 * q4 + 4.0 * q4 * c * c))
    return math.copysign(math.sqrt(d), q_d_m3_s)


@njit(cache=True)
def strut_pressure(
    q_valve_m3_s: float, v_gas_m3: float, rate_m_s: float, vp: np.ndarray, pp: np.ndarray
) -> float:
    """Strut pressure from the cylinder's flow balance, Pa (module docstring).

    Floored at :data:`P_ROOT_LOW_PA`: a strut extending faster than the valve
    can fill it cavitates rather than pulling a deeper vacuum.
    """
    q_d = q_valve_m3_s - pp[PP.A_PISTON] * rate_m_s
    p = gas_pressure(v_gas_m3, pp) + damper_pressure_drop(q_d, vp, pp)
    return max(p, P_ROOT_LOW_PA)


@njit(cache=True)
def reduced_rhs(
    y: np.ndarray, i_cmd_A: float, road_m: float, road_rate_m_s: float,
    rv: np.ndarray, vp: np.ndarray, pp: np.ndarray, dy: np.ndarray,
) -> None:  # fmt: skip
    """Rates of the reduced plant's states; writes the solved strut pressure into ``y``.

    Only ``dy[VX.I_SOL]``, ``dy[X.V_GAS]`` and the car's four are meaningful;
    the rest are zero.
    """
    for i in range(dy.size):
        dy[i] = 0.0
    travel = y[X.Z_BODY] - y[X.Z_WHEEL]
    rate = y[X.V_BODY] - y[X.V_WHEEL]
    q = valve_flow(y[SENSED_ERROR], rv)
    p = strut_pressure(q, y[X.V_GAS], rate, vp, pp)
    y[X.P_CYL] = p
    dy[VX.I_SOL] = (i_cmd_A - y[VX.I_SOL]) / rv[RV.TAU]
    dy[SENSED_ERROR] = (set_pressure(y[VX.I_SOL], rv) - p - y[SENSED_ERROR]) / rv[RV.TAU_FLOW]
    dy[X.V_GAS] = -(q - pp[PP.A_PISTON] * rate)
    f_strut = pp[PP.A_PISTON] * p + travel_stop_force(travel, rate, pp)
    f_tyre = tyre_force(y, road_m, road_rate_m_s, pp)
    dy[X.Z_BODY] = y[X.V_BODY]
    dy[X.V_BODY] = f_strut / pp[PP.M_S] - pp[PP.G]
    dy[X.Z_WHEEL] = y[X.V_WHEEL]
    dy[X.V_WHEEL] = (f_tyre - f_strut) / pp[PP.M_U] - pp[PP.G]


_ADVANCED = np.array(
    [VX.I_SOL, SENSED_ERROR, X.V_GAS, X.Z_BODY, X.V_BODY, X.Z_WHEEL, X.V_WHEEL], dtype=np.int64
)


@njit(cache=True)
def _rk4_one(
    y: np.ndarray, current_A: float, road_m: np.ndarray, road_rate_m_s: np.ndarray,
    rv: np.ndarray, vp: np.ndarray, pp: np.ndarray, h: float, t0: float, status: np.ndarray,
) -> None:  # fmt: skip
    n = y.size
    k1 = np.empty(n)
    k2 = np.empty(n)
    k3 = np.empty(n)
    k4 = np.empty(n)
    ys = np.empty(n)
    n_steps = (road_m.size - 1) // 2
    for i in _ADVANCED:  # handed a state already outside the physical range?
        if not math.isfinite(y[i]):
            set_status(status, STATUS_NON_FINITE, i, t0)
            return
    for k in range(n_steps):
        z0, zm, z1 = road_m[2 * k], road_m[2 * k + 1], road_m[2 * k + 2]
        r0, rm, r1 = road_rate_m_s[2 * k], road_rate_m_s[2 * k + 1], road_rate_m_s[2 * k + 2]
        reduced_rhs(y, current_A, z0, r0, rv, vp, pp, k1)
        for i in range(n):
            ys[i] = y[i] + 0.5 * h * k1[i]
        reduced_rhs(ys, current_A, zm, rm, rv, vp, pp, k2)
        for i in range(n):
            ys[i] = y[i] + 0.5 * h * k2[i]
        reduced_rhs(ys, current_A, zm, rm, rv, vp, pp, k3)
        for i in range(n):
            ys[i] = y[i] + h * k3[i]
        reduced_rhs(ys, current_A, z1, r1, rv, vp, pp, k4)
        for i in _ADVANCED:
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        q = valve_flow(y[SENSED_ERROR], rv)
        y[X.P_CYL] = strut_pressure(q, y[X.V_GAS], y[X.V_BODY] - y[X.V_WHEEL], vp, pp)
        bad = -1
        code = STATUS_OK
        for i in _ADVANCED:
            if not math.isfinite(y[i]):
                bad = i
                code = STATUS_NON_FINITE
                break
        if code == STATUS_OK and not (MIN_PRESSURE_PA <= y[X.P_CYL] <= MAX_PRESSURE_PA):
            bad = X.P_CYL
            code = STATUS_PRESSURE_RANGE
        if code != STATUS_OK:
            set_status(status, code, bad, t0 + (k + 1) * h)
            return


@njit(cache=True, parallel=True)
def reduced_rollout_batch(
    y: np.ndarray, current_A: np.ndarray, road_m: np.ndarray, road_rate_m_s: np.ndarray,
    rv: np.ndarray, vp: np.ndarray, pp: np.ndarray, h: float, t0: np.ndarray, status: np.ndarray,
) -> None:  # fmt: skip
    """Advance ``B`` cars of the reduced plant in place by ``(road_m.shape[1] - 1) / 2`` RK4 steps.

    As :func:`~suspension.integrator.rollout_batch`, except that the road is
    sampled at every half step (``2 n + 1`` samples from the start to the end
    of the call), as RK4 evaluates at the start, middle and end of a step,
    and ``rv`` (B, n_rv) holds each car's reduced valve.
    """
    for b in prange(y.shape[0]):
        if status[b, STATUS_CODE] != STATUS_OK:
            continue
        _rk4_one(
            y[b], current_A[b], road_m[b], road_rate_m_s[b], rv[b], vp[b], pp[b], h, t0[b],
            status[b],
        )  # fmt: skip


@njit(cache=True)
def reduced_rollout_serial(
    y: np.ndarray, current_A: np.ndarray, road_m: np.ndarray, road_rate_m_s: np.ndarray,
    rv: np.ndarray, vp: np.ndarray, pp: np.ndarray, h: float, t0: np.ndarray, status: np.ndarray,
) -> None:  # fmt: skip
    """:func:`reduced_rollout_batch` on the calling thread (for one car or a few)."""
    for b in range(y.shape[0]):
        if status[b, STATUS_CODE] != STATUS_OK:
            continue
        _rk4_one(
            y[b], current_A[b], road_m[b], road_rate_m_s[b], rv[b], vp[b], pp[b], h, t0[b],
            status[b],
        )  # fmt: skip


@njit(cache=True)
def reduced_outputs(
    y: np.ndarray, road_m: float, road_rate_m_s: float, rv: np.ndarray,
    vp: np.ndarray, pp: np.ndarray, out: np.ndarray,
) -> None:  # fmt: skip
    """Fill ``out`` (slots :class:`~suspension.plant.Y`) for the reduced plant.

    Hydraulic power is the pump's delivery at the strut's pressure,
    ``P max(Q, 0)`` (the supply pressure is not modelled); supply pressure
    is reported as the set pressure.
    """
    travel = y[X.Z_BODY] - y[X.Z_WHEEL]
    rate = y[X.V_BODY] - y[X.V_WHEEL]
    q = valve_flow(y[SENSED_ERROR], rv)
    p = strut_pressure(q, y[X.V_GAS], rate, vp, pp)
    f_strut = pp[PP.A_PISTON] * p + travel_stop_force(travel, rate, pp)
    p_set = set_pressure(y[VX.I_SOL], rv)
    out[Y.BODY_ACCEL] = f_strut / pp[PP.M_S] - pp[PP.G]
    out[Y.TRAVEL] = travel
    out[Y.TRAVEL_RATE] = rate
    out[Y.TYRE_LOAD] = tyre_force(y, road_m, road_rate_m_s, pp)
    out[Y.STRUT_PRESSURE] = p
    out[Y.HYDRAULIC_POWER] = p * max(q, 0.0)
    out[Y.VALVE_FLOW] = q
    out[Y.SUPPLY_PRESSURE] = p_set
    out[Y.BODY_VELOCITY] = y[X.V_BODY]
