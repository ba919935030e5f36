"""The plant with the reduced valve: compiled right-hand side, outputs, and its RK4 model.

State layout: the full plant's (:class:`~suspension.vehicle.plant.X`, 20 slots), so
that every consumer reads one layout. The reduced model advances the coil
current ``VX.I_SOL``, the spool's position ``VX.X_S`` (:data:`SPOOL`), the
gas volume and the car, and keeps the pilot's stiction state in the
poppet's friction slot (:data:`PILOT_PLAY`); ``X.P_CYL`` holds the strut pressure that goes with
them; the other valve slots are held at whatever they were.

**The valve** (:mod:`~suspension.reduced.valve`) is the full valve's main
stage with everything faster than the spool's travel taken as instantaneous:

- the pilot stage holds ``P2 = p_set(I) - R Q_sp - h``: the set pressure of
  the blocked port (a table identified from the full model), less the
  pilot's droop ``R`` times the oil the moving spool draws through its end
  orifices, ``Q_sp = A_s dx_s/dt``, less the poppet's stiction ``h``, a play
  of +-92 kPa whose centre is a state (:data:`PILOT_PLAY`, updated after
  each step: :func:`pilot_play`);
- the spool is massless (its spring-mass mode is at 370 Hz) and its end
  chambers incompressible: the feedback and pilot orifices, in series, pass
  ``Q_sp``, which is what lets it move;
- the control chamber P3 is incompressible, so the flow the lands pass goes
  through the control orifice; the lands see the supply at its relief
  pressure and P3 at its set value; the inflow is capped by what the pump
  gives less the pilot's flow. On an accumulator circuit the supply line's pressure
  ``VX.P1`` is a state (the accumulator's compliance over what the pump delivers less
  what the lands and the pilot draw, :func:`supply_line_rate`; the unloading valve
  switched after each step) and the inflow is not capped.

At a spool position ``x`` the lands pass ``Q(x)`` (eqs. 1-2, 8 with the
full model's land areas, eqs. 10-12), and the spool's force balance (eq. 21
with its flow force, eqs. 22-24, without the inertia) holds at a pressure
error ``s(x) = (K_s x + F_fls(x)) / A_s + dp_c(Q(x))``: the spring and flow
force over the spool's end area, plus the control orifice's drop. With
``e = p_set(I) - P`` the error of the strut pressure, the spool moves at the
speed its end orifices allow under the force left over,

``E = e - s(x) - R A_s dx_s/dt - h``, ``A_s dx_s/dt = Q_orifices(E)``,

solved in closed form (:func:`spool_speed`: the orifice law with a laminar
core, the spool's Coulomb friction a smooth dead band on ``E``). Crossing
the overlap (``|x| < 0.2 mm``, where ``Q = 0`` and ``s = K_s x / A_s`` is
small) takes 10-50 ms at the errors a road causes; once a land is open,
``s`` grows steeply and the spool regulates within a millisecond.

**The strut pressure** is not a stiff state (its oil column's mode is at
kilohertz) but follows from the cylinder's flow balance in closed form: the
damper passes what the valve and the piston leave,
``Q_d = Q - A_p d(travel)/dt``, and ``P = P_gas + dp_d(Q_d)`` inverts the
orifice law (:func:`damper_pressure_drop`). Neglecting the oil's
compressibility costs the ratio of the oil column's stiffness to the gas
spring's (below 1 %).

**The integrator** is the classical RK4 at 5 ms (:func:`reduced_rollout_one`).
The spool's regulating mode, ``lambda = -d(dx_s/dt)/dx_s`` (analytic, :func:`reduced_rhs`), reaches
1700 1/s on an ISO C road at 20 m/s once a land is open (``h lambda = 8.5``
at 5 ms); RK4 is stable for ``h lambda < 2.78``. Where ``h lambda`` exceeds
:data:`STIFF_THRESHOLD`, the spool's rate is divided by
``1 + (h lambda - STIFF_THRESHOLD) / 2``, which bounds the effective
``h lambda`` by 2: the mode still settles within a step
(it is far faster than anything at the control period), and where the step
resolves it (``h lambda`` below the threshold, always as ``h -> 0``) the
kernel is plain RK4, fourth order. Against the full model on the throughput
benchmark's road the strut pressure is 7.5 % of its range off at its worst
instant at 5 ms (4.9 % at 2.5 ms, 26 % at 10 ms), RMS 1.1 %.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from numba import njit

from suspension._layout import ZeroBasedEnum
from suspension.fluid import orifice_flow, orifice_pressure_drop
from suspension.numerics.kernel_status import (
    MAX_PRESSURE_PA,
    MIN_PRESSURE_PA,
    STATUS_NON_FINITE,
    STATUS_OK,
    STATUS_PRESSURE_RANGE,
    set_status,
)
from suspension.numerics.kernel_template import PARALLEL_LOOP, ROLLOUT_LOOPS, instantiate
from suspension.valve.model import (
    N_VALVE_PARAMS,
    VP,
    VX,
    bulk_modulus,
    metering_area_slopes,
    metering_areas,
)
from suspension.valve.supply import FIXED_PUMP
from suspension.vehicle.corner_physics import (
    car_accelerations,
    car_range_status,
    car_rates,
    strut_force,
    strut_pressure_from_flow,
)
from suspension.vehicle.layout import (
    PP,
    Y,
    is_accumulator,
    next_unloader_state,
    supply_compliance,
    supply_net_flow,
    supply_shaft_power,
)
from suspension.vehicle.plant import X, tyre_force

#: ``h lambda`` of the spool's regulating mode above which its rate is filtered.
STIFF_THRESHOLD = 0.25


class RV(ZeroBasedEnum):
    """Slots of the packed reduced-valve array; the set-pressure table follows them."""

    TAU = 0  #: coil L/R, s
    P_SUPPLY = 1  #: supply pressure at rest (the relief's), Pa
    Q_MAX = 2  #: largest inflow (pump less pilot), m^3/s
    Q_PILOT = 3  #: pilot stage's flow from the supply, m^3/s
    DROOP = 4  #: pilot pressure drop per unit of spool displacement flow, sliding, Pa s/m^3
    DROOP_STUCK = 5  #: the same, poppet stuck (presliding), Pa s/m^3
    PILOT_FRICTION = 6  #: poppet's Coulomb friction over its seat area, Pa
    N_TABLE = 7  #: number of set-pressure table points


N_RV_HEADER = 8

#: Slot of the reduced valve's spool position, m (the full valve's own).
SPOOL = VX.X_S

#: Slot of the pilot's stiction state (the poppet's friction slot): the spool
#: displacement flow at the centre of the play, m^3/s (:func:`spool_speed`).
PILOT_PLAY = VX.Z_P


def pack_reduced_valve(p) -> np.ndarray:
    """Pack a :class:`~suspension.reduced.valve.ReducedValveParams`."""
    n = len(p.table_currents_A)
    a = np.empty(N_RV_HEADER + 2 * n)
    a[RV.TAU] = p.coil_time_constant_s
    a[RV.P_SUPPLY] = p.supply_pressure_Pa
    a[RV.Q_MAX] = p.max_inflow_m3_s
    a[RV.Q_PILOT] = p.pilot_flow_m3_s
    a[RV.DROOP] = p.pilot_droop_Pa_s_m3
    a[RV.DROOP_STUCK] = p.pilot_stuck_droop_Pa_s_m3
    a[RV.PILOT_FRICTION] = p.pilot_friction_Pa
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
def damper_pressure_drop(q_d_m3_s: float, vp: np.ndarray, pp: np.ndarray) -> float:
    """Pressure drop that drives ``q_d_m3_s`` through the damping orifice, Pa."""
    k = pp[PP.CD_DAMPER] * pp[PP.A_DAMPER] * math.sqrt(2.0 / vp[VP.RHO])
    return orifice_pressure_drop(q_d_m3_s, k, pp[PP.DPCR_DAMPER])[0]


@njit(cache=True)
def strut_pressure_and_slope(
    q_valve_m3_s: float, v_gas_m3: float, rate_m_s: float, vp: np.ndarray, pp: np.ndarray
) -> tuple[float, float]:
    """Strut pressure from the cylinder's flow balance (Pa) and ``dP/dQ_valve`` (Pa s/m^3).

    :func:`~suspension.vehicle.corner_physics.strut_pressure_from_flow` with the valve's flow.
    """
    return strut_pressure_from_flow(q_valve_m3_s - pp[PP.A_PISTON] * rate_m_s, v_gas_m3,
                                    vp[VP.RHO], pp)  # fmt: skip


@njit(cache=True)
def strut_pressure(
    q_valve_m3_s: float, v_gas_m3: float, rate_m_s: float, vp: np.ndarray, pp: np.ndarray
) -> float:
    """Strut pressure from the cylinder's flow balance, Pa (module docstring)."""
    return strut_pressure_and_slope(q_valve_m3_s, v_gas_m3, rate_m_s, vp, pp)[0]


@njit(cache=True)
def spool_stage(x_m: float, p_set_Pa: float, rv: np.ndarray, vp: np.ndarray):
    """The lands' flow and the spool's balancing pressure error at spool position ``x_m``.

    ``p_set_Pa`` is the set pressure of the coil's current
    (:func:`set_pressure`). Returns ``(q, s, dq_dx, ds_dx, q_in)``: the flow
    into the strut ``Q(x)`` (m^3/s), the pressure error ``s(x)`` at which
    the spool is at rest there (Pa, module docstring), their slopes (m^2/s,
    Pa/m) and the flow drawn through land 1 from the supply (m^3/s). The supply is
    at its rest pressure, the inflow capped by the pump (:func:`spool_stage_at`).
    """
    return spool_stage_at(x_m, p_set_Pa, rv[RV.P_SUPPLY], rv[RV.Q_MAX], vp)


@njit(cache=True, inline="always")
def supplied_spool_stage(y: np.ndarray, x_m: float, p_set_Pa: float, rv: np.ndarray,
                         vp: np.ndarray, pp: np.ndarray):  # fmt: skip
    """:func:`spool_stage` on the car's supply: a pump's at its rest pressure, capped by its
    flow; an accumulator circuit's at the line pressure ``y[VX.P1]``, uncapped (the
    accumulator gives what the lands pass, and its pressure falls)."""
    if is_accumulator(pp):
        return spool_stage_at(x_m, p_set_Pa, y[VX.P1], 0.0, vp)
    return spool_stage_at(x_m, p_set_Pa, rv[RV.P_SUPPLY], rv[RV.Q_MAX], vp)


@njit(cache=True)
def spool_stage_at(x_m: float, p_set_Pa: float, p_supply_Pa: float, q_max_m3_s: float,
                   vp: np.ndarray):  # fmt: skip
    """:func:`spool_stage` with the supply at ``p_supply_Pa`` and the inflow capped at
    ``q_max_m3_s`` (no cap if it is 0)."""
    c_ff, a_s, k_s = vp[VP.SP_FLOW_FORCE], vp[VP.SP_AREA], vp[VP.SP_SPRING]
    f0 = vp[VP.SP_PRELOAD]
    if -vp[VP.SP_OVERLAP2] <= x_m <= vp[VP.SP_OVERLAP]:  # both lands closed: the spring alone
        return 0.0, (k_s * x_m + f0) / a_s, 0.0, k_s / a_s, 0.0
    p3 = p_set_Pa
    dp1 = p_supply_Pa - p3
    a1, a2 = metering_areas(x_m, vp)
    da1, da2 = metering_area_slopes(x_m, vp)
    rho = vp[VP.RHO]
    q_in = dq_in = q_out = dq_out = 0.0
    if x_m > 0.0:  # land 1 open: supply to strut
        u1 = orifice_flow(vp[VP.SP_CD], 1.0, dp1, rho, vp[VP.SP_DP_CR])  # flow per unit area
        q_in, dq_in = u1 * a1, u1 * da1
        if q_in > 0.0 and q_max_m3_s > 0.0:  # no more than the pump can give (smooth minimum)
            r = q_in / q_max_m3_s
            f = 1.0 / math.sqrt(math.sqrt(1.0 + r * r * r * r))
            q_in, dq_in = q_in * f, dq_in * f**5
    else:  # land 2 open: strut to tank
        u2 = orifice_flow(vp[VP.SP_CD], 1.0, p3, rho, vp[VP.SP_DP_CR])
        q_out, dq_out = u2 * a2, u2 * da2
    q = q_in - q_out
    dq = dq_in - dq_out
    droop = (k_s * x_m + f0 + c_ff * (a1 * dp1 - a2 * p3)) / a_s
    d_droop = (k_s + c_ff * (da1 * dp1 - da2 * p3)) / a_s
    k_c = vp[VP.OR_CD] * vp[VP.A_CONTROL] * math.sqrt(2.0 / rho)
    dp_c, dp_c_slope = orifice_pressure_drop(q, k_c, vp[VP.DPCR_CONTROL])
    return q, droop + dp_c, dq, d_droop + dp_c_slope * dq, q_in


@njit(cache=True)
def spool_speed(
    error_Pa: float, play_m3_s: float, rv: np.ndarray, vp: np.ndarray
) -> tuple[float, float]:
    """Spool velocity under the unbalanced pressure ``E`` (m/s) and ``dv/dE`` (m/(s Pa)).

    ``E = p_set - P - s(x)`` leaves out the pilot's droop, which depends on
    the spool's own displacement flow ``u = A_s v``: the pilot pressure is
    ``p_set - R u - h(u)`` with the poppet's stiction
    ``h = clamp(K (u - z), -f, f)``, ``K = R_stuck - R`` (the play of
    :mod:`~suspension.reduced.valve`, centred on ``z = play_m3_s``). The
    feedback and pilot orifices in series (one orifice of area
    ``(1/A_f^2 + 1/A_p^2)^(-1/2)``, ``k = Cd A sqrt(2 / rho)``) drop
    ``u |u| / k^2 + r_l u`` (turbulent, in series with the laminar
    resistance ``r_l = sqrt(c) / k`` of the transition pressure ``c`` of
    :func:`~suspension.fluid.orifice_flow`), so

    ``u |u| / k^2 + (r_l + R) u + h(u) = E'``,

    ``E' = E - f_s E / sqrt(E^2 + f_s^2)`` with the spool's own Coulomb
    friction ``f_s = F_c / A_s`` as a smooth dead band. ``h`` is linear on
    each of its three pieces, so each piece is a quadratic solved in closed
    form, ``u = 2 D / (R' + sqrt(R'^2 + 4 |D| / k^2))``, and the left side
    rises with ``u``: the stuck piece's root tells which piece holds.
    """
    a_s = vp[VP.SP_AREA]
    f_s = vp[VP.SP_FR_FC] / a_s
    r = math.sqrt(error_Pa * error_Pa + f_s * f_s)
    e = error_Pa - f_s * error_Pa / r
    de = 1.0 - f_s * f_s * f_s / (r * r * r)
    k2, r_l = vp[VP.SP_END_K2], vp[VP.SP_END_RL]
    droop, stuck, f = rv[RV.DROOP], rv[RV.DROOP_STUCK], rv[RV.PILOT_FRICTION]
    k_play = stuck - droop
    z = play_m3_s
    u, root = _piece_root(e + k_play * z, r_l + stuck, k2)  # stuck: h = K (u - z)
    w = f / k_play
    if u > z + w or u < z - w:  # the poppet slides: h = +-f
        u, root = _piece_root(e - (f if u > z + w else -f), r_l + droop, k2)
    return u / a_s, de / (root * a_s)  # du/dD = 1 / (R' + 2 |u| / k^2) = 1 / root


@njit(cache=True, inline="always")
def _piece_root(d: float, slope: float, k2: float) -> tuple[float, float]:
    """Root ``u`` of ``u |u| / k^2 + slope u = d``, and ``sqrt(slope^2 + 4 |d| / k^2)``."""
    root = math.sqrt(slope * slope + 4.0 * abs(d) / k2)
    return 2.0 * d / (slope + root), root


@njit(cache=True)
def pilot_play(play_m3_s: float, draw_m3_s: float, rv: np.ndarray) -> float:
    """The pilot's play centre after the spool drew ``draw_m3_s`` (its mean over a step).

    The play operator of :func:`spool_speed`: the centre moves only when the
    draw leaves the band ``|u - z| <= f / (R_stuck - R)`` (the poppet slides),
    so that the draw stays on its edge. Held through a step, updated after it.
    """
    w = rv[RV.PILOT_FRICTION] / (rv[RV.DROOP_STUCK] - rv[RV.DROOP])
    if draw_m3_s > play_m3_s + w:
        return draw_m3_s - w
    if draw_m3_s < play_m3_s - w:
        return draw_m3_s + w
    return play_m3_s


@njit(cache=True)
def reduced_rhs(
    y: np.ndarray, i_cmd_A: float, road_m: float, road_rate_m_s: float,
    rv: np.ndarray, vp: np.ndarray, pp: np.ndarray, h_stiff_s: float, dy: np.ndarray,
) -> float:  # fmt: skip
    """Rates of the reduced plant's states; writes the solved strut pressure into ``y``.

    Writes only the rates of :data:`ADVANCED` (``VX.I_SOL``, ``SPOOL``,
    ``X.V_GAS`` and the car's four); the other slots of ``dy`` are left as
    they were. ``h_stiff_s`` is the step whose
    stability the spool's rate is filtered for (module docstring; 0: none).
    Returns the spool's regulating rate ``lambda``, 1/s.
    """
    travel = y[X.Z_BODY] - y[X.Z_WHEEL]
    rate = y[X.V_BODY] - y[X.V_WHEEL]
    x = y[SPOOL]
    p_set = set_pressure(y[VX.I_SOL], rv)
    q, s, dq, ds, q_in = supplied_spool_stage(y, x, p_set, rv, vp, pp)
    p, dp_dq = strut_pressure_and_slope(q, y[X.V_GAS], rate, vp, pp)
    y[X.P_CYL] = p
    v, dv = spool_speed(p_set - p - s, y[PILOT_PLAY], rv, vp)
    lam = dv * (dp_dq * dq + ds)  # -d(dx/dt)/dx: the error falls as the spool opens
    excess = h_stiff_s * lam - STIFF_THRESHOLD
    if excess > 0.0:
        v /= 1.0 + 0.5 * excess
    stroke = vp[VP.SP_STROKE]
    if (x >= stroke and v > 0.0) or (x <= -stroke and v < 0.0):
        v = 0.0  # on its end stop
    dy[VX.I_SOL] = (i_cmd_A - y[VX.I_SOL]) / rv[RV.TAU]
    dy[SPOOL] = v
    dy[X.V_GAS] = -(q - pp[PP.A_PISTON] * rate)
    dy[VX.P1] = supply_line_rate(y, q_in, rv, vp, pp)
    f_strut = strut_force(p, travel, rate, pp)
    f_tyre = tyre_force(y, road_m, road_rate_m_s, pp)
    car_rates(y, f_strut, f_tyre, pp, X.Z_BODY, X.V_BODY, X.Z_WHEEL, X.V_WHEEL, dy)
    return lam


@njit(cache=True, inline="always")
def supply_line_rate(y: np.ndarray, q_in_m3_s: float, rv: np.ndarray, vp: np.ndarray,
                     pp: np.ndarray) -> float:  # fmt: skip
    """``dP1/dt`` of an accumulator circuit's line (Pa/s); 0 for a pump, held at its rest.

    What the pump delivers (while loaded) less the relief's spill, the lands' inflow and
    the pilot's flow, over the accumulator's compliance and the supply chamber's.
    """
    if not is_accumulator(pp):
        return 0.0
    p1 = y[VX.P1]
    net = supply_net_flow(p1, pp, y[X.SUPPLY_LOADED]) - max(q_in_m3_s, 0.0) - rv[RV.Q_PILOT]
    c_acc = supply_compliance(p1, pp)[0]
    return net / (c_acc + vp[VP.V1] / bulk_modulus(p1, vp))


#: Slots the reduced plant advances (the others hold their values; the supply line's
#: pressure moves only on an accumulator circuit).
ADVANCED = np.array(
    [VX.I_SOL, SPOOL, X.V_GAS, X.Z_BODY, X.V_BODY, X.Z_WHEEL, X.V_WHEEL, VX.P1], dtype=np.int64
)

#: Offsets of the valve's, the plant's and the reduced valve's parts of a packed array.
NV, NP = N_VALVE_PARAMS, len(PP)


def pack_reduced_params(vp: np.ndarray, pp: np.ndarray, rv: np.ndarray) -> np.ndarray:
    """One packed array per car for the RK4 stepper: the valve's, plant's, reduced valve's."""
    return np.ascontiguousarray(np.concatenate([vp, pp, rv]))


@njit(cache=True)
def reduced_model_unpack(p: np.ndarray):
    """``(rv, vp, pp)``: views of a packed row (:func:`pack_reduced_params`)."""
    return p[NV + NP :], p[:NV], p[NV : NV + NP]


_P_CYL = int(X.P_CYL)  # plain ints for numba's status row
_Z_BODY, _V_BODY, _Z_WHEEL, _V_WHEEL, _V_GAS = (int(X.Z_BODY), int(X.V_BODY), int(X.Z_WHEEL),
                                               int(X.V_WHEEL), int(X.V_GAS))  # fmt: skip


@njit(cache=True)
def reduced_rollout_one(
    y: np.ndarray, current_A: float, road_m: np.ndarray, road_rate_m_s: np.ndarray,
    p: np.ndarray, h: float, t0: float, status: np.ndarray,
) -> None:  # fmt: skip
    """Advance one car of the reduced plant by ``(road_m.size - 1) / 2`` RK4 steps.

    The reduced valve's own RK4: the classical method on the slots of
    :data:`ADVANCED` with the spool's rate filtered for the step (module
    docstring), the pilot's play updated after each step (:func:`pilot_play`),
    the strut pressure solved at every step's start and checked for its
    range. It runs faster than the generic RK4 stepper
    (:mod:`~suspension.numerics.rk4`) on the same functions (scalar inputs,
    stages over the advanced slots only; README), which is why this model
    keeps its own; the loops over cars are the shared ones
    (:mod:`~suspension.numerics.kernel_template`).
    """
    rv, vp, pp = reduced_model_unpack(p)
    n = y.size
    k1 = np.zeros(n)
    k2 = np.zeros(n)
    k3 = np.zeros(n)
    k4 = np.zeros(n)
    ys = y.copy()  # the slots not advanced keep their values
    n_steps = (road_m.size - 1) // 2
    for i in ADVANCED:  # handed a state already outside the physical range?
        if not math.isfinite(y[i]):
            set_status(status, STATUS_NON_FINITE, i, t0)
            return
    for k in range(n_steps):
        z0, zm, z1 = road_m[2 * k], road_m[2 * k + 1], road_m[2 * k + 2]
        r0, rm, r1 = road_rate_m_s[2 * k], road_rate_m_s[2 * k + 1], road_rate_m_s[2 * k + 2]
        reduced_rhs(y, current_A, z0, r0, rv, vp, pp, h, k1)  # also solves y's strut pressure
        if k > 0 and not (MIN_PRESSURE_PA <= y[X.P_CYL] <= MAX_PRESSURE_PA):
            set_status(status, STATUS_PRESSURE_RANGE, _P_CYL, t0 + k * h)
            return
        for i in ADVANCED:
            ys[i] = y[i] + 0.5 * h * k1[i]
        reduced_rhs(ys, current_A, zm, rm, rv, vp, pp, h, k2)
        for i in ADVANCED:
            ys[i] = y[i] + 0.5 * h * k2[i]
        reduced_rhs(ys, current_A, zm, rm, rv, vp, pp, h, k3)
        for i in ADVANCED:
            ys[i] = y[i] + h * k3[i]
        reduced_rhs(ys, current_A, z1, r1, rv, vp, pp, h, k4)
        x_old = y[SPOOL]
        for i in ADVANCED:
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        y[PILOT_PLAY] = pilot_play(y[PILOT_PLAY], vp[VP.SP_AREA] * (y[SPOOL] - x_old) / h, rv)
        ys[PILOT_PLAY] = y[PILOT_PLAY]  # the next step's stages see the play as it now is
        y[X.SUPPLY_LOADED] = next_unloader_state(y[X.SUPPLY_LOADED], y[VX.P1], pp)
        ys[X.SUPPLY_LOADED] = y[X.SUPPLY_LOADED]
        for i in ADVANCED:
            if not math.isfinite(y[i]):
                set_status(status, STATUS_NON_FINITE, i, t0 + (k + 1) * h)
                return
    q = supplied_spool_stage(y, y[SPOOL], set_pressure(y[VX.I_SOL], rv), rv, vp, pp)[0]
    y[X.P_CYL] = strut_pressure(q, y[X.V_GAS], y[X.V_BODY] - y[X.V_WHEEL], vp, pp)
    if not (MIN_PRESSURE_PA <= y[X.P_CYL] <= MAX_PRESSURE_PA):
        set_status(status, STATUS_PRESSURE_RANGE, _P_CYL, t0 + n_steps * h)
        return
    code, slot = car_range_status(y, _Z_BODY, _V_BODY, _Z_WHEEL, _V_WHEEL, _V_GAS, pp)
    if code != STATUS_OK:
        set_status(status, code, slot, t0 + n_steps * h)


@functools.cache
def reduced_kernels():
    """``(batch, serial)``: :func:`reduced_rollout_one` over cars (the shared loops)."""
    k = instantiate(ROLLOUT_LOOPS, {"rollout_one": reduced_rollout_one}, "reduced_valve",
                    parallel=PARALLEL_LOOP)  # fmt: skip
    return k["rollout_batch"], k["rollout_serial"]


@njit(cache=True)
def reduced_outputs(
    y: np.ndarray, road_m: float, road_rate_m_s: float, rv: np.ndarray,
    vp: np.ndarray, pp: np.ndarray, out: np.ndarray,
) -> None:  # fmt: skip
    """Fill ``out`` (slots :class:`~suspension.vehicle.layout.Y`) for the reduced plant.

    Hydraulic power is what the valve draws from the supply at its
    pressure, ``P1 (Q_in + Q_pilot)``, as the full model's; the supply
    pressure is its value at rest (the relief's; the reduced model does not
    follow its sag when the pump saturates).
    """
    travel = y[X.Z_BODY] - y[X.Z_WHEEL]
    rate = y[X.V_BODY] - y[X.V_WHEEL]
    q, _, _, _, q_in = supplied_spool_stage(y, y[SPOOL], set_pressure(y[VX.I_SOL], rv), rv,
                                            vp, pp)  # fmt: skip
    p = strut_pressure(q, y[X.V_GAS], rate, vp, pp)
    p1 = y[VX.P1] if is_accumulator(pp) else rv[RV.P_SUPPLY]
    f_strut = strut_force(p, travel, rate, pp)
    out[Y.BODY_ACCEL] = car_accelerations(f_strut, 0.0, pp)[0]
    out[Y.TRAVEL] = travel
    out[Y.TRAVEL_RATE] = rate
    out[Y.TYRE_LOAD] = tyre_force(y, road_m, road_rate_m_s, pp)
    out[Y.STRUT_PRESSURE] = p
    out[Y.HYDRAULIC_POWER] = p1 * (max(q_in, 0.0) + rv[RV.Q_PILOT])
    out[Y.VALVE_FLOW] = q
    out[Y.SUPPLY_PRESSURE] = p1
    out[Y.BODY_VELOCITY] = y[X.V_BODY]
    out[Y.ACTUATOR_STATE] = y[VX.I_SOL]
    # the pump delivers at the supply pressure: all its flow (fixed), what the valve draws
    # (compensated), or its whole flow while the unloading valve is shut (accumulator)
    if is_accumulator(pp):
        out[Y.PUMP_POWER] = supply_shaft_power(p1, pp, y[X.SUPPLY_LOADED])
    else:
        delivery = (
            pp[PP.Q_PUMP] if pp[PP.SUPPLY_KIND] == FIXED_PUMP else max(q_in, 0.0) + rv[RV.Q_PILOT]
        )
        out[Y.PUMP_POWER] = rv[RV.P_SUPPLY] * delivery / pp[PP.PUMP_EFF]
    out[Y.STRUT_POWER] = p * q
    out[Y.COIL_POWER] = y[VX.I_SOL] * y[VX.I_SOL] * pp[PP.COIL_R]
