"""Right-hand side of the proportional pressure control valve.

The valve is a three-port component: a supply port (chamber P1, fed by
whatever supplies it), a control port (P3, which feeds the load through the
control orifice) and the tank. Its model is a pure function of its state,
its inputs (commanded solenoid current, net flow into the supply chamber,
load pressure) and a flat parameter array; it knows nothing of what is
connected to it. The test rig (``suspension.rig.test_rig``) and the strut close
its ports.

Topology, following the continuity equations (14)-(20) with the corrections
of ``docs/model.md``:

====  ===============================  =======================================
node  chamber                          flows
====  ===============================  =======================================
P1    supply                           in: supply port; out: Q_i (land 1), Q_s
P2    pilot, upstream of the poppet    in: Q_s; out: Q_p (to P5), Q_po (to P6)
P3    control port                     in: Q_i; out: Q_o (land 2), Q_f, Q_c
P4    spool end, outlet feedback       in: Q_f; compressed by +x_s
P5    spool end, pilot side            in: Q_p; expanded by +x_s
P6    downstream of the poppet         in: Q_po; out: Q_r (to tank)
====  ===============================  =======================================

Sign conventions: spool displacement ``x_s > 0`` opens land 1 (supply to
control), ``x_s < 0`` opens land 2 (control to tank); poppet lift ``x_p > 0``
opens the pilot seat. Pressures are gauge (tank = 0 Pa).
"""

from __future__ import annotations

import math
from enum import auto

import numpy as np
from numba import njit

from suspension._layout import ZeroBasedEnum
from suspension.fluid import effective_bulk_modulus, orifice_flow, smooth_abs, smooth_pos
from suspension.valve.geometry import (
    EDGE_ROUNDING_M,
    chamfered_land_area,
    chamfered_land_area_slope,
    poppet_area,
    poppet_area_slope,
    rounded_opening,
    rounded_opening_slope,
)
from suspension.valve.params import ValveParams

#: Reference gap for the transition pressure of the variable orifices (spool
#: lands, poppet seat): their laminar region is that of a 20 um annular gap
#: (hydraulic diameter 40 um). The working openings are 5-100 um.
VARIABLE_ORIFICE_REFERENCE_GAP_M = 20e-6


class VX(ZeroBasedEnum):
    """Slots of the valve state vector."""

    I_SOL = auto()  #: solenoid coil current, A
    X_P = auto()  #: poppet lift, m (0 = on the seat)
    V_P = auto()  #: poppet velocity, m/s
    Z_P = auto()  #: poppet friction bristle deflection, m
    X_S = auto()  #: spool displacement, m (0 = centred)
    V_S = auto()  #: spool velocity, m/s
    Z_S = auto()  #: spool friction bristle deflection, m
    P1 = auto()  #: supply chamber pressure, Pa
    P2 = auto()  #: pilot chamber pressure, Pa
    P3 = auto()  #: control port pressure, Pa
    P4 = auto()  #: spool end chamber pressure, feedback side, Pa
    P5 = auto()  #: spool end chamber pressure, pilot side, Pa
    P6 = auto()  #: pressure downstream of the poppet, Pa


N_VALVE_STATES = len(VX)

#: Units of the valve states, for labelled results.
VALVE_STATE_UNITS = {
    VX.I_SOL: "A",
    VX.X_P: "m",
    VX.V_P: "m/s",
    VX.Z_P: "m",
    VX.X_S: "m",
    VX.V_S: "m/s",
    VX.Z_S: "m",
    **{k: "Pa" for k in (VX.P1, VX.P2, VX.P3, VX.P4, VX.P5, VX.P6)},
}


class QF(ZeroBasedEnum):
    """Slots of the valve's flow vector (all m^3/s, positive in the named direction)."""

    Q_I = auto()  #: land 1, P1 -> P3, eq. (1)
    Q_O = auto()  #: land 2, P3 -> tank, eq. (2)
    Q_PO = auto()  #: poppet seat, P2 -> P6, eq. (3) (departure 4)
    Q_S = auto()  #: supply orifice, P1 -> P2, eq. (4)
    Q_P = auto()  #: pilot orifice, P2 -> P5, eq. (5) (departure 3)
    Q_F = auto()  #: feedback orifice, P3 -> P4, eq. (6)
    Q_R = auto()  #: return orifice, P6 -> tank, eq. (7)
    Q_C = auto()  #: control orifice, P3 -> load, eq. (8)


N_VALVE_FLOWS = len(QF)


class VP(ZeroBasedEnum):
    """Slots of the packed valve parameter array (SI units)."""

    RHO = auto()
    BETA = auto()
    AIR = auto()
    N_AIR = auto()
    SOL_GAIN = auto()
    SOL_I_DEAD = auto()
    SOL_I_SMOOTH = auto()
    SOL_TAU = auto()
    PO_MASS = auto()
    PO_DAMP = auto()
    PO_SEAT_AREA = auto()
    PO_SEAT_D = auto()
    PO_HALF_ANGLE = auto()
    PO_CD = auto()
    PO_FLOW_FORCE = auto()
    PO_MAX_LIFT = auto()
    PO_DP_CR = auto()
    PO_FR_FC = auto()
    PO_FR_ZSS = auto()
    PO_FR_S0 = auto()
    PO_FR_S1 = auto()
    SP_MASS = auto()
    SP_DAMP = auto()
    SP_SPRING = auto()
    SP_PRELOAD = auto()  #: spring preload at the centred spool, N
    SP_AREA = auto()
    SP_D = auto()
    SP_OVERLAP = auto()  #: land 1's overlap, m
    SP_OVERLAP2 = auto()  #: land 2's overlap, m
    SP_CHAMFER = auto()
    SP_SIN_T1 = auto()  #: sin of land 1's chamfer angle
    SP_SIN_2T1 = auto()  #: sin of twice land 1's chamfer angle
    SP_SIN_T2 = auto()
    SP_SIN_2T2 = auto()
    SP_CD = auto()
    SP_FLOW_FORCE = auto()
    SP_STROKE = auto()
    SP_DP_CR = auto()
    SP_FR_FC = auto()
    SP_FR_ZSS = auto()
    SP_FR_S0 = auto()
    SP_FR_S1 = auto()
    OR_CD = auto()
    A_SUPPLY = auto()
    A_PILOT = auto()
    A_FEEDBACK = auto()
    A_RETURN = auto()
    A_CONTROL = auto()
    DPCR_SUPPLY = auto()
    DPCR_PILOT = auto()
    DPCR_FEEDBACK = auto()
    DPCR_RETURN = auto()
    DPCR_CONTROL = auto()
    V1 = auto()
    V2 = auto()
    V3 = auto()
    V4 = auto()
    V5 = auto()
    V6 = auto()
    K_STOP = auto()
    C_STOP_PO = auto()
    C_STOP_SP = auto()
    STOP_FADE = auto()
    V_EPS = auto()
    #: derived: the spool's end orifices (feedback and pilot) in series, as one orifice:
    #: ``k^2 = 2 (Cd A_eq)^2 / rho`` with ``A_eq = (1/A_f^2 + 1/A_p^2)^(-1/2)``, m^6/(s^2 Pa)
    SP_END_K2 = auto()
    #: derived: their laminar resistance ``sqrt(dp_cr_f + dp_cr_p) / k``, Pa s/m^3
    SP_END_RL = auto()


N_VALVE_PARAMS = len(VP)


def pack_valve_params(params: ValveParams) -> np.ndarray:
    """Flatten :class:`ValveParams` into the array the compiled model reads."""
    p = np.empty(N_VALVE_PARAMS)
    oil, sol, pop, sp, orf, ch, ct = (
        params.oil,
        params.solenoid,
        params.poppet,
        params.spool,
        params.orifices,
        params.chambers,
        params.contact,
    )
    p[VP.RHO] = oil.density_kg_m3
    p[VP.BETA] = oil.bulk_modulus_Pa
    p[VP.AIR] = oil.entrained_air_fraction
    p[VP.N_AIR] = oil.air_polytropic_index
    p[VP.SOL_GAIN] = sol.force_gain_N_A
    p[VP.SOL_I_DEAD] = sol.dead_zone_current_A
    p[VP.SOL_I_SMOOTH] = sol.dead_zone_smoothing_A
    p[VP.SOL_TAU] = sol.time_constant_s
    p[VP.PO_MASS] = pop.mass_kg
    p[VP.PO_DAMP] = pop.damping_N_s_m
    p[VP.PO_SEAT_AREA] = pop.seat_area_m2
    p[VP.PO_SEAT_D] = pop.seat_diameter_m
    p[VP.PO_HALF_ANGLE] = math.radians(pop.half_angle_deg)
    p[VP.PO_CD] = pop.discharge_coefficient
    p[VP.PO_FLOW_FORCE] = pop.flow_force_coefficient
    p[VP.PO_MAX_LIFT] = pop.max_lift_m
    p[VP.PO_DP_CR] = oil.dp_cr(pop.discharge_coefficient, 2.0 * VARIABLE_ORIFICE_REFERENCE_GAP_M)
    _pack_friction(p, VP.PO_FR_FC, pop.friction, pop.mass_kg)
    p[VP.SP_MASS] = sp.mass_kg
    p[VP.SP_DAMP] = sp.damping_N_s_m
    p[VP.SP_SPRING] = sp.spring_N_m
    p[VP.SP_PRELOAD] = sp.spring_preload_N
    p[VP.SP_AREA] = sp.area_m2
    p[VP.SP_D] = sp.diameter_m
    p[VP.SP_OVERLAP] = sp.overlap_m
    p[VP.SP_OVERLAP2] = sp.land2_overlap_m
    p[VP.SP_CHAMFER] = sp.chamfer_m
    for slot, slot2, deg in ((VP.SP_SIN_T1, VP.SP_SIN_2T1, sp.land1_angle_deg),
                             (VP.SP_SIN_T2, VP.SP_SIN_2T2, sp.land2_angle_deg)):  # fmt: skip
        p[slot] = math.sin(math.radians(deg))
        p[slot2] = math.sin(2.0 * math.radians(deg))
    p[VP.SP_CD] = sp.discharge_coefficient
    p[VP.SP_FLOW_FORCE] = sp.flow_force_coefficient
    p[VP.SP_STROKE] = sp.stroke_m
    p[VP.SP_DP_CR] = oil.dp_cr(sp.discharge_coefficient, 2.0 * VARIABLE_ORIFICE_REFERENCE_GAP_M)
    _pack_friction(p, VP.SP_FR_FC, sp.friction, sp.mass_kg)
    cd = orf.discharge_coefficient
    p[VP.OR_CD] = cd
    for area_slot, dpcr_slot, d in (
        (VP.A_SUPPLY, VP.DPCR_SUPPLY, orf.supply_diameter_m),
        (VP.A_PILOT, VP.DPCR_PILOT, orf.pilot_diameter_m),
        (VP.A_FEEDBACK, VP.DPCR_FEEDBACK, orf.feedback_diameter_m),
        (VP.A_RETURN, VP.DPCR_RETURN, orf.return_diameter_m),
        (VP.A_CONTROL, VP.DPCR_CONTROL, orf.control_diameter_m),
    ):
        p[area_slot] = 0.25 * math.pi * d * d
        p[dpcr_slot] = oil.dp_cr(cd, d)
    p[VP.V1] = ch.supply_m3
    p[VP.V2] = ch.pilot_m3
    p[VP.V3] = ch.control_m3
    p[VP.V4] = ch.feedback_end_m3
    p[VP.V5] = ch.pilot_end_m3
    p[VP.V6] = ch.poppet_downstream_m3
    p[VP.K_STOP] = ct.stiffness_N_m
    p[VP.C_STOP_PO] = ct.poppet_damping_N_s_m
    p[VP.C_STOP_SP] = ct.spool_damping_N_s_m
    p[VP.STOP_FADE] = ct.damping_fade_m
    p[VP.V_EPS] = params.friction_velocity_smoothing_m_s
    a_eq = 1.0 / math.sqrt(1.0 / p[VP.A_FEEDBACK] ** 2 + 1.0 / p[VP.A_PILOT] ** 2)
    p[VP.SP_END_K2] = 2.0 * (cd * a_eq) ** 2 / oil.density_kg_m3
    p[VP.SP_END_RL] = math.sqrt((p[VP.DPCR_FEEDBACK] + p[VP.DPCR_PILOT]) / p[VP.SP_END_K2])
    return p


def _pack_friction(p: np.ndarray, first: int, friction, mass_kg: float) -> None:
    """Write F_c, z_ss, sigma0, sigma1 into four consecutive slots from ``first``."""
    p[first] = friction.coulomb_force_N
    p[first + 1] = friction.presliding_displacement_m
    p[first + 2] = friction.stiffness_N_m
    p[first + 3] = friction.damping_N_s_m(mass_kg)


@njit(cache=True)
def bulk_modulus(p_Pa: float, prm: np.ndarray) -> float:
    """Effective bulk modulus of the valve's oil at gauge pressure ``p_Pa``, Pa."""
    return effective_bulk_modulus(p_Pa, prm[VP.BETA], prm[VP.AIR], prm[VP.N_AIR])


@njit(cache=True)
def solenoid_force(i_A: float, prm: np.ndarray) -> float:
    """Force of the solenoid's pin on the poppet (closing), N.

    ``F = k_i * max(i - i_dead, 0)``, the corner smoothed over
    ``SOL_I_SMOOTH``: the magnetic force less the armature return-spring
    preload; the pin only pushes.
    """
    return prm[VP.SOL_GAIN] * smooth_pos(i_A - prm[VP.SOL_I_DEAD], prm[VP.SOL_I_SMOOTH])


@njit(cache=True)
def stop_force(
    x: float, v: float, lower: float, upper: float, k: float, c: float, fade: float
) -> float:
    """Penalty force of a pair of end stops at ``lower`` and ``upper``, N.

    Linear spring on the penetration plus a damper faded in over the first
    ``fade`` metres of penetration, so that the force is continuous at first
    contact. Zero between the stops.
    """
    if x < lower:
        d = lower - x
        return k * d - c * v * d / (d + fade)
    if x > upper:
        d = x - upper
        return -k * d - c * v * d / (d + fade)
    return 0.0


@njit(cache=True)
def lugre_friction(v: float, z: float, fc: float, zss: float, s0: float, s1: float, v_eps: float):
    """LuGre friction without Stribeck effect: bristle rate and force.

    ``dz/dt = v - |v| z / z_ss``, ``F = sigma0 z + sigma1 dz/dt`` (opposing
    motion). Returns ``(dz/dt, F)``; ``F`` is zero for ``F_c = 0``.
    """
    if fc <= 0.0:
        return 0.0, 0.0
    dz = v - smooth_abs(v, v_eps) * z / zss
    return dz, s0 * z + s1 * dz


@njit(cache=True)
def metering_areas(xs: float, prm: np.ndarray) -> tuple[float, float]:
    """Flow areas of land 1 (supply to control) and land 2 (control to tank), m^2.

    :func:`~suspension.valve.geometry.land_area` of the opening past the
    overlap, its corner rounded over ``EDGE_ROUNDING_M``.
    """
    ov1, ov2, d, ch = prm[VP.SP_OVERLAP], prm[VP.SP_OVERLAP2], prm[VP.SP_D], prm[VP.SP_CHAMFER]
    s1 = rounded_opening(xs - ov1, EDGE_ROUNDING_M)
    s2 = rounded_opening(-xs - ov2, EDGE_ROUNDING_M)
    return (
        chamfered_land_area(s1, d, prm[VP.SP_SIN_T1], prm[VP.SP_SIN_2T1], ch),
        chamfered_land_area(s2, d, prm[VP.SP_SIN_T2], prm[VP.SP_SIN_2T2], ch),
    )


@njit(cache=True)
def metering_area_slopes(xs: float, prm: np.ndarray) -> tuple[float, float]:
    """``d/dx_s`` of :func:`metering_areas`, m."""
    ov1, ov2, d, ch = prm[VP.SP_OVERLAP], prm[VP.SP_OVERLAP2], prm[VP.SP_D], prm[VP.SP_CHAMFER]
    r1, r2 = xs - ov1, -xs - ov2
    s1 = rounded_opening(r1, EDGE_ROUNDING_M)
    s2 = rounded_opening(r2, EDGE_ROUNDING_M)
    return (
        chamfered_land_area_slope(s1, d, prm[VP.SP_SIN_T1], prm[VP.SP_SIN_2T1], ch)
        * rounded_opening_slope(r1, EDGE_ROUNDING_M),
        -chamfered_land_area_slope(s2, d, prm[VP.SP_SIN_T2], prm[VP.SP_SIN_2T2], ch)
        * rounded_opening_slope(r2, EDGE_ROUNDING_M),
    )


@njit(cache=True)
def poppet_flow_area(xp: float, prm: np.ndarray) -> float:
    """Flow area of the poppet seat at lift ``xp``, m^2 (eq. 13, corner rounded)."""
    return poppet_area(
        rounded_opening(xp, EDGE_ROUNDING_M), prm[VP.PO_SEAT_D], prm[VP.PO_HALF_ANGLE]
    )


@njit(cache=True)
def poppet_flow_area_slope(xp: float, prm: np.ndarray) -> float:
    """``d/dx_p`` of :func:`poppet_flow_area`, m."""
    s = rounded_opening(xp, EDGE_ROUNDING_M)
    return poppet_area_slope(s, prm[VP.PO_SEAT_D], prm[VP.PO_HALF_ANGLE]) * rounded_opening_slope(
        xp, EDGE_ROUNDING_M
    )


@njit(cache=True)
def flows(x: np.ndarray, p_load_Pa: float, prm: np.ndarray):
    """The valve's orifice flows, m^3/s, as a tuple in the order of :class:`QF`.

    Eqs. (1)-(9) with departures 1, 3 and 4 of docs/model.md: the sign multiplies the root;
    the pilot orifice feeds the spool end chamber P5; the poppet discharges
    into P6, not to tank. A tuple, so that the hot loop allocates nothing.
    """
    a1, a2 = metering_areas(x[VX.X_S], prm)
    return flows_through(x, p_load_Pa, prm, a1, a2, poppet_flow_area(x[VX.X_P], prm))


@njit(cache=True)
def flows_through(
    x: np.ndarray, p_load_Pa: float, prm: np.ndarray, a1: float, a2: float, apo: float
):
    """:func:`flows` with the variable areas already known (the hot loop needs them too)."""
    rho = prm[VP.RHO]
    p1 = x[VX.P1]
    p2 = x[VX.P2]
    p3 = x[VX.P3]
    p4 = x[VX.P4]
    p5 = x[VX.P5]
    p6 = x[VX.P6]
    cd = prm[VP.OR_CD]
    return (
        orifice_flow(prm[VP.SP_CD], a1, p1 - p3, rho, prm[VP.SP_DP_CR]),
        orifice_flow(prm[VP.SP_CD], a2, p3, rho, prm[VP.SP_DP_CR]),
        orifice_flow(prm[VP.PO_CD], apo, p2 - p6, rho, prm[VP.PO_DP_CR]),
        orifice_flow(cd, prm[VP.A_SUPPLY], p1 - p2, rho, prm[VP.DPCR_SUPPLY]),
        orifice_flow(cd, prm[VP.A_PILOT], p2 - p5, rho, prm[VP.DPCR_PILOT]),
        orifice_flow(cd, prm[VP.A_FEEDBACK], p3 - p4, rho, prm[VP.DPCR_FEEDBACK]),
        orifice_flow(cd, prm[VP.A_RETURN], p6, rho, prm[VP.DPCR_RETURN]),
        orifice_flow(cd, prm[VP.A_CONTROL], p3 - p_load_Pa, rho, prm[VP.DPCR_CONTROL]),
    )


@njit(cache=True)
def valve_flows(x: np.ndarray, p_load_Pa: float, prm: np.ndarray, q: np.ndarray) -> None:
    """Fill ``q`` (slots :class:`QF`) with :func:`flows`."""
    f = flows(x, p_load_Pa, prm)
    for k in range(N_VALVE_FLOWS):
        q[k] = f[k]


@njit(cache=True)
def volumes(x: np.ndarray, prm: np.ndarray):
    """Volumes of chambers 1-6 at this state, m^3, as a tuple.

    Chamber 2 grows and chamber 6 shrinks by the seat area times the poppet
    lift (departure 6 of docs/model.md: the seat area, not the flow area A_po); chamber 4
    shrinks and chamber 5 grows by the spool area times its displacement.
    """
    a_seat = prm[VP.PO_SEAT_AREA]
    a_sp = prm[VP.SP_AREA]
    return (
        prm[VP.V1],
        prm[VP.V2] + a_seat * x[VX.X_P],
        prm[VP.V3],
        prm[VP.V4] - a_sp * x[VX.X_S],
        prm[VP.V5] + a_sp * x[VX.X_S],
        prm[VP.V6] - a_seat * x[VX.X_P],
    )


@njit(cache=True)
def chamber_volumes(x: np.ndarray, prm: np.ndarray, vol: np.ndarray) -> None:
    """Fill ``vol[0:6]`` with :func:`volumes`."""
    v = volumes(x, prm)
    for k in range(6):
        vol[k] = v[k]


@njit(cache=True)
def valve_rhs(
    x: np.ndarray,
    i_cmd_A: float,
    q_supply_m3_s: float,
    p_load_Pa: float,
    prm: np.ndarray,
    dx: np.ndarray,
) -> float:
    """Time derivative of the valve state; returns the flow into the load.

    Parameters
    ----------
    x : ndarray, shape (N_VALVE_STATES,)
        Valve state, slots :class:`VX`.
    i_cmd_A : float
        Commanded solenoid current, A.
    q_supply_m3_s : float
        Net flow into the supply chamber P1 from outside the valve, m^3/s.
    p_load_Pa : float
        Pressure downstream of the control orifice (the paper's P7), Pa.
    prm : ndarray
        Packed parameters (:func:`pack_valve_params`).
    dx : ndarray, shape (N_VALVE_STATES,)
        Output: the time derivative of ``x``.

    Returns
    -------
    float
        Flow through the control orifice into the load, m^3/s (eq. 8).

    Notes
    -----
    Solenoid: ``di/dt = (i_cmd - i) / tau`` (the coil's L/R lag), force as
    :func:`solenoid_force`.

    Poppet, eq. (25) with departure 8 of docs/model.md (the solenoid closes, the pilot
    pressure opens; C_p here is the poppet's damping) and item 4 (the poppet
    sees ``P2 - P6``, on its seat area):
    ``m_p a_p = A_seat (P2 - P6) - F_flp - F_sol - c_p v_p - F_fr + F_stop``
    with the flow force ``F_flp = 2 cos(delta) C_po C_v A_po (P2 - P6)``,
    eqs. (26)-(27), acting to close.

    Spool, eq. (21) with departure 5 of docs/model.md (the driving force is the pilot
    pressure against the outlet pressure on the spool's end area):
    ``m_s a_s = A_spool (P5 - P4) - K_s x_s - F_0 - F_fls - c_s v_s - F_fr + F_stop``
    (``F_0`` the spring's preload, 0 for the seed valve)
    with the flow force of eqs. (22)-(24), acting to close the open land.

    Chambers, eqs. (14)-(19) with departure 2 of docs/model.md (Q_o leaves P3) and 6:
    ``dP_k/dt = beta(P_k) / V_k (sum of inflows - dV_k/dt)``. The bulk modulus
    falls towards zero absolute pressure (:func:`bulk_modulus`): the rule for
    pressures below tank.
    """
    a1, a2 = metering_areas(x[VX.X_S], prm)
    apo = poppet_flow_area(x[VX.X_P], prm)
    q_i, q_o, q_po, q_s, q_p, q_f, q_r, q_c = flows_through(x, p_load_Pa, prm, a1, a2, apo)
    vol = volumes(x, prm)

    # Solenoid
    i_sol = x[VX.I_SOL]
    dx[VX.I_SOL] = (i_cmd_A - i_sol) / prm[VP.SOL_TAU]
    f_sol = solenoid_force(i_sol, prm)

    # Poppet
    xp = x[VX.X_P]
    vp = x[VX.V_P]
    dp_po = x[VX.P2] - x[VX.P6]
    dz_p, f_fr_p = lugre_friction(
        vp,
        x[VX.Z_P],
        prm[VP.PO_FR_FC],
        prm[VP.PO_FR_ZSS],
        prm[VP.PO_FR_S0],
        prm[VP.PO_FR_S1],
        prm[VP.V_EPS],
    )
    f_stop_p = stop_force(
        xp, vp, 0.0, prm[VP.PO_MAX_LIFT], prm[VP.K_STOP], prm[VP.C_STOP_PO], prm[VP.STOP_FADE]
    )
    f_po = (
        prm[VP.PO_SEAT_AREA] * dp_po
        - prm[VP.PO_FLOW_FORCE] * apo * dp_po
        - f_sol
        - prm[VP.PO_DAMP] * vp
        - f_fr_p
        + f_stop_p
    )
    dx[VX.X_P] = vp
    dx[VX.V_P] = f_po / prm[VP.PO_MASS]
    dx[VX.Z_P] = dz_p

    # Spool
    xs = x[VX.X_S]
    vs = x[VX.V_S]
    f_flow_s = prm[VP.SP_FLOW_FORCE] * (a1 * (x[VX.P1] - x[VX.P3]) - a2 * x[VX.P3])
    dz_s, f_fr_s = lugre_friction(
        vs,
        x[VX.Z_S],
        prm[VP.SP_FR_FC],
        prm[VP.SP_FR_ZSS],
        prm[VP.SP_FR_S0],
        prm[VP.SP_FR_S1],
        prm[VP.V_EPS],
    )
    stroke = prm[VP.SP_STROKE]
    f_stop_s = stop_force(
        xs, vs, -stroke, stroke, prm[VP.K_STOP], prm[VP.C_STOP_SP], prm[VP.STOP_FADE]
    )
    f_sp = (
        prm[VP.SP_AREA] * (x[VX.P5] - x[VX.P4])
        - prm[VP.SP_SPRING] * xs
        - prm[VP.SP_PRELOAD]
        - f_flow_s
        - prm[VP.SP_DAMP] * vs
        - f_fr_s
        + f_stop_s
    )
    dx[VX.X_S] = vs
    dx[VX.V_S] = f_sp / prm[VP.SP_MASS]
    dx[VX.Z_S] = dz_s

    # Chambers, eqs. (14)-(19)
    a_seat_v = prm[VP.PO_SEAT_AREA] * vp
    a_sp_v = prm[VP.SP_AREA] * vs
    net1 = q_supply_m3_s - q_i - q_s
    net2 = q_s - q_p - q_po - a_seat_v
    net3 = q_i - q_o - q_f - q_c
    net4 = q_f + a_sp_v
    net5 = q_p - a_sp_v
    net6 = q_po - q_r + a_seat_v
    dx[VX.P1] = bulk_modulus(x[VX.P1], prm) / vol[0] * net1
    dx[VX.P2] = bulk_modulus(x[VX.P2], prm) / vol[1] * net2
    dx[VX.P3] = bulk_modulus(x[VX.P3], prm) / vol[2] * net3
    dx[VX.P4] = bulk_modulus(x[VX.P4], prm) / vol[3] * net4
    dx[VX.P5] = bulk_modulus(x[VX.P5], prm) / vol[4] * net5
    dx[VX.P6] = bulk_modulus(x[VX.P6], prm) / vol[5] * net6
    return q_c
