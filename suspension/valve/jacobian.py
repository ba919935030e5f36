"""Analytic Jacobian of the valve's right-hand side (:func:`~suspension.valve.model.valve_rhs`).

Written term by term from the same building blocks as the right-hand side
(each block's derivative lives beside the block), and checked against
finite differences in ``tests/test_jacobian.py``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from suspension.fluid import (
    effective_bulk_modulus_and_slope,
    orifice_flow_partials,
    smooth_abs,
    smooth_pos_slope,
)
from suspension.valve.model import (
    N_VALVE_STATES,
    VP,
    VX,
    flows_through,
    metering_area_slopes,
    metering_areas,
    poppet_flow_area,
    poppet_flow_area_slope,
    volumes,
)


@njit(cache=True)
def stop_force_partials(
    x: float, v: float, lower: float, upper: float, k: float, c: float, fade: float
) -> tuple[float, float]:
    """``(dF/dx, dF/dv)`` of :func:`~suspension.valve.model.stop_force`."""
    if x < lower:
        d = lower - x
        return -(k - c * v * fade / (d + fade) ** 2), -c * d / (d + fade)
    if x > upper:
        d = x - upper
        return -k - c * v * fade / (d + fade) ** 2, -c * d / (d + fade)
    return 0.0, 0.0


@njit(cache=True)
def lugre_partials(v: float, z: float, fc: float, zss: float, s0: float, s1: float, v_eps: float):
    """Partials of :func:`~suspension.valve.model.lugre_friction`:
    ``(d(dz)/dv, d(dz)/dz, dF/dv, dF/dz)``."""
    if fc <= 0.0:
        return 0.0, 0.0, 0.0, 0.0
    sa = smooth_abs(v, v_eps)
    ddz_dv = 1.0 - (v / sa) * z / zss
    ddz_dz = -sa / zss
    return ddz_dv, ddz_dz, s1 * ddz_dv, s0 + s1 * ddz_dz


@njit(cache=True)
def valve_jacobian(
    x: np.ndarray,
    i_cmd_A: float,
    q_supply_m3_s: float,
    dq_supply_dp1: float,
    p_load_Pa: float,
    load_connected: bool,
    prm: np.ndarray,
    J: np.ndarray,
    load_col: int,
) -> float:
    """Fill ``J[:13, :13]`` with ``d valve_rhs / d x``; return the load-side partials.

    Parameters
    ----------
    x, i_cmd_A, q_supply_m3_s, p_load_Pa, prm
        As for :func:`~suspension.valve.model.valve_rhs`.
    dq_supply_dp1 : float
        Derivative of the supply inflow with respect to P1 (the relief valve's slope).
    load_connected : bool
        False if ``p_load_Pa`` is P3 itself (ports blocked): then Q_c is identically zero.
    J : ndarray, shape (>= 13, >= 13)
        Output; the valve block is zeroed and written.
    load_col : int
        Column of the load pressure in ``J`` (its entry in P3's row is
        written), or -1 if the load pressure is not a state.

    Returns
    -------
    float
        ``dQ_c/dP3 = -dQ_c/dp_load``, the control orifice's conductance, for the
        load's rows.
    """
    for i in range(N_VALVE_STATES):
        for j in range(N_VALVE_STATES):
            J[i, j] = 0.0
    rho = prm[VP.RHO]
    p1, p2, p3, p4, p5, p6 = x[VX.P1], x[VX.P2], x[VX.P3], x[VX.P4], x[VX.P5], x[VX.P6]
    xs, vs, xp, vp = x[VX.X_S], x[VX.V_S], x[VX.X_P], x[VX.V_P]
    a1, a2 = metering_areas(xs, prm)
    da1, da2 = metering_area_slopes(xs, prm)
    apo = poppet_flow_area(xp, prm)
    q_i, q_o, q_po, q_s, q_p, q_f, q_r, q_c = flows_through(x, p_load_Pa, prm, a1, a2, apo)
    vol = volumes(x, prm)
    dapo = poppet_flow_area_slope(xp, prm)
    cd = prm[VP.OR_CD]
    g_i, a_i = orifice_flow_partials(prm[VP.SP_CD], a1, p1 - p3, rho, prm[VP.SP_DP_CR])
    g_o, a_o = orifice_flow_partials(prm[VP.SP_CD], a2, p3, rho, prm[VP.SP_DP_CR])
    g_po, a_po = orifice_flow_partials(prm[VP.PO_CD], apo, p2 - p6, rho, prm[VP.PO_DP_CR])
    g_s, _ = orifice_flow_partials(cd, prm[VP.A_SUPPLY], p1 - p2, rho, prm[VP.DPCR_SUPPLY])
    g_p, _ = orifice_flow_partials(cd, prm[VP.A_PILOT], p2 - p5, rho, prm[VP.DPCR_PILOT])
    g_f, _ = orifice_flow_partials(cd, prm[VP.A_FEEDBACK], p3 - p4, rho, prm[VP.DPCR_FEEDBACK])
    g_r, _ = orifice_flow_partials(cd, prm[VP.A_RETURN], p6, rho, prm[VP.DPCR_RETURN])
    if load_connected:
        g_c, _ = orifice_flow_partials(
            cd, prm[VP.A_CONTROL], p3 - p_load_Pa, rho, prm[VP.DPCR_CONTROL]
        )
    else:
        g_c = 0.0

    # Solenoid
    J[VX.I_SOL, VX.I_SOL] = -1.0 / prm[VP.SOL_TAU]
    dfsol = prm[VP.SOL_GAIN] * smooth_pos_slope(
        x[VX.I_SOL] - prm[VP.SOL_I_DEAD], prm[VP.SOL_I_SMOOTH]
    )

    # Poppet
    m_p = prm[VP.PO_MASS]
    dp_po = p2 - p6
    seat = prm[VP.PO_SEAT_AREA]
    ff_p = prm[VP.PO_FLOW_FORCE]
    ddz_dv, ddz_dz, dfr_dv, dfr_dz = lugre_partials(
        vp, x[VX.Z_P], prm[VP.PO_FR_FC], prm[VP.PO_FR_ZSS], prm[VP.PO_FR_S0],
        prm[VP.PO_FR_S1], prm[VP.V_EPS],
    )  # fmt: skip
    dst_dx, dst_dv = stop_force_partials(
        xp, vp, 0.0, prm[VP.PO_MAX_LIFT], prm[VP.K_STOP], prm[VP.C_STOP_PO], prm[VP.STOP_FADE]
    )
    J[VX.X_P, VX.V_P] = 1.0
    J[VX.V_P, VX.I_SOL] = -dfsol / m_p
    J[VX.V_P, VX.P2] = (seat - ff_p * apo) / m_p
    J[VX.V_P, VX.P6] = -(seat - ff_p * apo) / m_p
    J[VX.V_P, VX.X_P] = (-ff_p * dapo * dp_po + dst_dx) / m_p
    J[VX.V_P, VX.V_P] = (-prm[VP.PO_DAMP] - dfr_dv + dst_dv) / m_p
    J[VX.V_P, VX.Z_P] = -dfr_dz / m_p
    J[VX.Z_P, VX.V_P] = ddz_dv
    J[VX.Z_P, VX.Z_P] = ddz_dz

    # Spool
    m_s = prm[VP.SP_MASS]
    a_sp = prm[VP.SP_AREA]
    ff_s = prm[VP.SP_FLOW_FORCE]
    ddz_dv, ddz_dz, dfr_dv, dfr_dz = lugre_partials(
        vs, x[VX.Z_S], prm[VP.SP_FR_FC], prm[VP.SP_FR_ZSS], prm[VP.SP_FR_S0],
        prm[VP.SP_FR_S1], prm[VP.V_EPS],
    )  # fmt: skip
    stroke = prm[VP.SP_STROKE]
    dst_dx, dst_dv = stop_force_partials(
        xs, vs, -stroke, stroke, prm[VP.K_STOP], prm[VP.C_STOP_SP], prm[VP.STOP_FADE]
    )
    J[VX.X_S, VX.V_S] = 1.0
    J[VX.V_S, VX.P5] = a_sp / m_s
    J[VX.V_S, VX.P4] = -a_sp / m_s
    J[VX.V_S, VX.P1] = -ff_s * a1 / m_s
    J[VX.V_S, VX.P3] = ff_s * (a1 + a2) / m_s
    J[VX.V_S, VX.X_S] = (-prm[VP.SP_SPRING] - ff_s * (da1 * (p1 - p3) - da2 * p3) + dst_dx) / m_s
    J[VX.V_S, VX.V_S] = (-prm[VP.SP_DAMP] - dfr_dv + dst_dv) / m_s
    J[VX.V_S, VX.Z_S] = -dfr_dz / m_s
    J[VX.Z_S, VX.V_S] = ddz_dv
    J[VX.Z_S, VX.Z_S] = ddz_dz

    # Chambers: r_k = beta_k / V_k * net_k
    av = seat * vp
    sv = a_sp * vs
    nets = (
        q_supply_m3_s - q_i - q_s,
        q_s - q_p - q_po - av,
        q_i - q_o - q_f - q_c,
        q_f + sv,
        q_p - sv,
        q_po - q_r + av,
    )
    slots = (VX.P1, VX.P2, VX.P3, VX.P4, VX.P5, VX.P6)
    beta_oil, air, n_air = prm[VP.BETA], prm[VP.AIR], prm[VP.N_AIR]
    beta1, s1 = effective_bulk_modulus_and_slope(p1, beta_oil, air, n_air)
    beta2, s2 = effective_bulk_modulus_and_slope(p2, beta_oil, air, n_air)
    beta3, s3 = effective_bulk_modulus_and_slope(p3, beta_oil, air, n_air)
    beta4, s4 = effective_bulk_modulus_and_slope(p4, beta_oil, air, n_air)
    beta5, s5 = effective_bulk_modulus_and_slope(p5, beta_oil, air, n_air)
    beta6, s6 = effective_bulk_modulus_and_slope(p6, beta_oil, air, n_air)
    bv = (
        beta1 / vol[0], beta2 / vol[1], beta3 / vol[2], beta4 / vol[3], beta5 / vol[4],
        beta6 / vol[5],
    )  # fmt: skip
    slopes = (s1, s2, s3, s4, s5, s6)
    for k in range(6):
        # d(beta/V)/dP_k * net_k
        J[slots[k], slots[k]] += slopes[k] / vol[k] * nets[k]
    # d(beta/V)/dx through the swept volumes
    J[VX.P2, VX.X_P] += -bv[1] * nets[1] / vol[1] * seat
    J[VX.P6, VX.X_P] += bv[5] * nets[5] / vol[5] * seat
    J[VX.P4, VX.X_S] += bv[3] * nets[3] / vol[3] * a_sp
    J[VX.P5, VX.X_S] += -bv[4] * nets[4] / vol[4] * a_sp
    # beta/V * d(net)/dx
    b1, b2, b3, b4, b5, b6 = bv[0], bv[1], bv[2], bv[3], bv[4], bv[5]
    J[VX.P1, VX.P1] += b1 * (dq_supply_dp1 - g_i - g_s)
    J[VX.P1, VX.P2] += b1 * g_s
    J[VX.P1, VX.P3] += b1 * g_i
    J[VX.P1, VX.X_S] += -b1 * a_i * da1
    J[VX.P2, VX.P1] += b2 * g_s
    J[VX.P2, VX.P2] += -b2 * (g_s + g_p + g_po)
    J[VX.P2, VX.P5] += b2 * g_p
    J[VX.P2, VX.P6] += b2 * g_po
    J[VX.P2, VX.X_P] += -b2 * a_po * dapo
    J[VX.P2, VX.V_P] += -b2 * seat
    J[VX.P3, VX.P1] += b3 * g_i
    J[VX.P3, VX.P3] += -b3 * (g_i + g_o + g_f + g_c)
    J[VX.P3, VX.P4] += b3 * g_f
    J[VX.P3, VX.X_S] += b3 * (a_i * da1 - a_o * da2)
    J[VX.P4, VX.P3] += b4 * g_f
    J[VX.P4, VX.P4] += -b4 * g_f
    J[VX.P4, VX.V_S] += b4 * a_sp
    J[VX.P5, VX.P2] += b5 * g_p
    J[VX.P5, VX.P5] += -b5 * g_p
    J[VX.P5, VX.V_S] += -b5 * a_sp
    J[VX.P6, VX.P2] += b6 * g_po
    J[VX.P6, VX.P6] += -b6 * (g_po + g_r)
    J[VX.P6, VX.X_P] += b6 * a_po * dapo
    J[VX.P6, VX.V_P] += b6 * seat
    if load_col >= 0:
        # through -Q_c: dQ_c/dp_load = -g_c
        J[VX.P3, load_col] = b3 * g_c
    return g_c
