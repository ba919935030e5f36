"""Analytic Jacobian of the coupled plant's rhs (:func:`~suspension.vehicle.plant.plant_rhs`).

The valve block comes from :func:`~suspension.valve.jacobian.valve_jacobian`;
the strut and car rows are written here. Both the scipy reference solve and
the compiled fixed-step kernel call this one function.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from suspension.fluid import (
    P_ATM_PA,
    effective_bulk_modulus_and_slope,
    orifice_flow,
    orifice_flow_partials,
    smooth_pos_slope,
)
from suspension.valve.jacobian import stop_force_partials, valve_jacobian
from suspension.valve.model import N_VALVE_STATES, VP, VX, flows
from suspension.valve.supply import RELIEF_SMOOTHING_PA, pump_delivery_slope
from suspension.vehicle.corner_physics import damper_flow, gas_pressure
from suspension.vehicle.layout import PP, supply_compliance, supply_net_flow
from suspension.vehicle.plant import N_PLANT_STATES, U, X, supply_rate_factor


@njit(cache=True)
def plant_jacobian(
    y: np.ndarray, u: np.ndarray, vp: np.ndarray, pp: np.ndarray, J: np.ndarray
) -> None:
    """Fill ``J`` (19 x 19) with ``d plant_rhs / d y`` at ``(y, u)``."""
    for i in range(N_PLANT_STATES):
        for j in range(N_PLANT_STATES):
            J[i, j] = 0.0
    p1 = y[VX.P1]
    relief_slope = pp[PP.RELIEF_GAIN] * smooth_pos_slope(p1 - pp[PP.P_CRACK], RELIEF_SMOOTHING_PA)
    relief_slope -= pump_delivery_slope(p1, pp[PP.Q_PUMP], int(pp[PP.SUPPLY_KIND]),
                                        pp[PP.P_COMP], pp[PP.COMP_BAND])  # fmt: skip
    q_supply = supply_net_flow(p1, pp, y[X.SUPPLY_LOADED])
    travel = y[X.Z_BODY] - y[X.Z_WHEEL]
    rate = y[X.V_BODY] - y[X.V_WHEEL]
    connected = pp[PP.VALVE_CONNECTED] > 0.5
    p_cyl = y[X.P_CYL]
    p_load = p_cyl if connected else y[VX.P3]
    q_c = orifice_flow(
        vp[VP.OR_CD], vp[VP.A_CONTROL], y[VX.P3] - p_load, vp[VP.RHO], vp[VP.DPCR_CONTROL]
    )
    g_c = valve_jacobian(
        y[:N_VALVE_STATES], u[U.CURRENT], q_supply, -relief_slope, p_load, connected, vp, J,
        X.P_CYL if connected else -1,
    )  # fmt: skip
    c_acc, dc_acc = supply_compliance(p1, pp)
    if c_acc > 0.0:  # the P1 row times f(P1) = 1 / (1 + C beta / V_1) (plant_rhs)
        q_i, _, _, q_s, _, _, _, _ = flows(y[:N_VALVE_STATES], p_load, vp)
        beta1, dbeta1 = effective_bulk_modulus_and_slope(p1, vp[VP.BETA], vp[VP.AIR],
                                                         vp[VP.N_AIR])  # fmt: skip
        r_valve = beta1 / vp[VP.V1] * (q_supply - q_i - q_s)
        f, _ = supply_rate_factor(p1, c_acc, vp)
        dg = (dc_acc * beta1 + c_acc * dbeta1) / vp[VP.V1]
        for j in range(N_PLANT_STATES):
            J[VX.P1, j] *= f
        J[VX.P1, VX.P1] -= r_valve * f * f * dg

    a_p = pp[PP.A_PISTON]
    # Cylinder: r = beta_c / V_c * (Q_c - Q_d - A_p rate)
    v_gas = y[X.V_GAS]
    dp_d = p_cyl - gas_pressure(v_gas, pp)
    g_d, _ = orifice_flow_partials(
        pp[PP.CD_DAMPER], pp[PP.A_DAMPER], dp_d, vp[VP.RHO], pp[PP.DPCR_DAMPER]
    )
    vg = max(v_gas, 0.01 * pp[PP.V_ACC])
    dpgas = (
        -pp[PP.N_GAS] * (gas_pressure(v_gas, pp) + P_ATM_PA) / vg
        if v_gas > 0.01 * pp[PP.V_ACC]
        else 0.0
    )
    q_d = damper_flow(p_cyl, v_gas, vp, pp)
    v_cyl = pp[PP.V_CYL] + a_p * travel
    b_oil, db_oil = effective_bulk_modulus_and_slope(p_cyl, vp[VP.BETA], vp[VP.AIR], vp[VP.N_AIR])
    b_c = 1.0 / (1.0 / b_oil + 1.0 / pp[PP.BETA_LINE])  # as cylinder_bulk_modulus
    db_c = (b_c / b_oil) ** 2 * db_oil
    net = q_c - q_d - a_p * rate
    bv = b_c / v_cyl
    J[X.P_CYL, X.P_CYL] = db_c / v_cyl * net + bv * (-g_c - g_d)
    if connected:
        J[X.P_CYL, VX.P3] = bv * g_c
    J[X.P_CYL, X.V_GAS] = bv * g_d * dpgas
    J[X.P_CYL, X.Z_BODY] = -bv * net / v_cyl * a_p
    J[X.P_CYL, X.Z_WHEEL] = bv * net / v_cyl * a_p
    J[X.P_CYL, X.V_BODY] = -bv * a_p
    J[X.P_CYL, X.V_WHEEL] = bv * a_p
    # Sphere: dV_gas/dt = -Q_d
    J[X.V_GAS, X.P_CYL] = -g_d
    J[X.V_GAS, X.V_GAS] = g_d * dpgas
    # Car
    dst_dx, dst_dv = stop_force_partials(
        travel, rate, -pp[PP.BUMP], pp[PP.REBOUND], pp[PP.K_STOP], pp[PP.C_STOP], pp[PP.STOP_FADE]
    )
    m_s, m_u = pp[PP.M_S], pp[PP.M_U]
    f_t = pp[PP.K_T] * (u[U.ROAD] - y[X.Z_WHEEL] + pp[PP.TYRE_PRELOAD]) + pp[PP.C_T] * (
        u[U.ROAD_RATE] - y[X.V_WHEEL]
    )
    in_contact = f_t > 0.0
    J[X.Z_BODY, X.V_BODY] = 1.0
    J[X.V_BODY, X.P_CYL] = a_p / m_s
    J[X.V_BODY, X.Z_BODY] = dst_dx / m_s
    J[X.V_BODY, X.Z_WHEEL] = -dst_dx / m_s
    J[X.V_BODY, X.V_BODY] = dst_dv / m_s
    J[X.V_BODY, X.V_WHEEL] = -dst_dv / m_s
    J[X.Z_WHEEL, X.V_WHEEL] = 1.0
    J[X.V_WHEEL, X.P_CYL] = -a_p / m_u
    J[X.V_WHEEL, X.Z_BODY] = -dst_dx / m_u
    J[X.V_WHEEL, X.Z_WHEEL] = (dst_dx - (pp[PP.K_T] if in_contact else 0.0)) / m_u
    J[X.V_WHEEL, X.V_BODY] = -dst_dv / m_u
    J[X.V_WHEEL, X.V_WHEEL] = (dst_dv - (pp[PP.C_T] if in_contact else 0.0)) / m_u


def sample_plant_states(
    y_rest: np.ndarray, u_rest: np.ndarray, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """A random state and input around rest, covering every contact regime.

    Spool past either land and its stroke, poppet on its seat, open and on its
    stop, travel stops engaged either way, tyre in contact or lifted, current
    over its whole range.
    """
    y = np.array(y_rest, dtype=float)
    y[VX.X_S] = rng.uniform(-1.5e-3, 1.5e-3)
    y[VX.V_S] = rng.normal(0.0, 0.01)
    y[VX.X_P] = rng.uniform(-5e-6, 1e-3)
    y[VX.V_P] = rng.normal(0.0, 0.01)
    y[VX.Z_P] = rng.normal(0.0, 1e-7)
    y[VX.Z_S] = rng.normal(0.0, 1e-7)
    y[VX.P1 : VX.P6 + 1] += rng.uniform(-2e6, 2e6, 6)
    y[X.P_CYL] += rng.uniform(-2e6, 2e6)
    y[X.V_GAS] *= rng.uniform(0.5, 1.5)
    y[X.Z_BODY] = rng.uniform(-0.1, 0.1)
    y[X.V_BODY] = rng.normal(0.0, 0.3)
    y[X.Z_WHEEL] = rng.uniform(-0.05, 0.05)
    y[X.V_WHEEL] = rng.normal(0.0, 0.5)
    u = np.array(u_rest, dtype=float)
    u[U.CURRENT] = rng.uniform(0.0, 0.8)
    u[U.ROAD] = rng.uniform(-0.05, 0.05)
    u[U.ROAD_RATE] = rng.normal(0.0, 0.5)
    return y, u


def jacobian_pattern(
    y_rest: np.ndarray, u_rest: np.ndarray, vp: np.ndarray, pp: np.ndarray, n_samples: int = 3000
) -> np.ndarray:
    """Where the plant's Jacobian can be nonzero: the union over sampled states.

    The pattern is structural (which state drives which rate); sampling
    :func:`sample_plant_states` across every contact regime finds it, and a
    test checks it against fresh samples.
    """
    rng = np.random.default_rng(20261213)
    pattern = np.eye(N_PLANT_STATES, dtype=bool)
    J = np.empty((N_PLANT_STATES, N_PLANT_STATES))
    for _ in range(n_samples):
        y, u = sample_plant_states(y_rest, u_rest, rng)
        plant_jacobian(y, u, vp, pp, J)
        pattern |= J != 0.0
    return pattern
