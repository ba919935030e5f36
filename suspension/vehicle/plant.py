"""The full valve's plant: valve + hydro-pneumatic strut + quarter car.

One state vector with named slots (:class:`X`), one right-hand side and one
output map, pure compiled functions of ``(state, inputs, parameters)``. The
valve's right-hand side is the same function the test rig uses
(:func:`suspension.valve.model.valve_rhs`); here its control port feeds the
strut's cylinder instead of the rig's throttle. The shared physics is in
:mod:`~suspension.vehicle.corner_physics`, the output and parameter layouts in
:mod:`~suspension.vehicle.layout`, the corner's parameters in
:mod:`~suspension.vehicle.corner`.

Inputs (:class:`U`): the commanded solenoid current (A), the road elevation
under the tyre (m) and its rate (m/s).

Positions ``z_s`` (body) and ``z_u`` (wheel) are measured upwards from the
static equilibrium on a level road, so the suspension travel
``z_s - z_u`` is zero at rest, positive in rebound (extension).
"""

from __future__ import annotations

from enum import IntEnum, auto

import numpy as np
from numba import njit

from suspension._layout import ZeroBasedEnum
from suspension.valve.model import N_VALVE_STATES, VP, VX, bulk_modulus, flows, valve_rhs
from suspension.valve.steady_state import valve_state_scale
from suspension.vehicle.corner_physics import (
    car_accelerations,
    car_rates,
    cylinder_bulk_modulus,
    damper_flow,
    strut_force,
    tyre_contact_force,
)
from suspension.vehicle.layout import (
    PP,
    Y,
    supply_compliance,
    supply_net_flow,
    supply_shaft_power,
)


class X(IntEnum):
    """Slots of the plant state after the valve's (:class:`~suspension.valve.model.VX`)."""

    P_CYL = N_VALVE_STATES  #: strut cylinder pressure (the seed's P7), Pa
    V_GAS = N_VALVE_STATES + 1  #: gas volume in the sphere, m^3
    Z_BODY = N_VALVE_STATES + 2  #: body position z_s, m
    V_BODY = N_VALVE_STATES + 3  #: body velocity, m/s
    Z_WHEEL = N_VALVE_STATES + 4  #: wheel position z_u, m
    V_WHEEL = N_VALVE_STATES + 5  #: wheel velocity, m/s
    #: the supply's unloading valve: 1 while the pump charges the accumulator, 0 while it
    #: is unloaded (the accumulator circuit's; constant for the other supplies): switched
    #: after each step (:func:`~suspension.vehicle.layout.next_unloader_state`), its rate 0
    SUPPLY_LOADED = N_VALVE_STATES + 6


N_PLANT_STATES = N_VALVE_STATES + len(X)

#: Slices of the plant state.
VALVE_SLICE = slice(0, N_VALVE_STATES)
STRUT_SLICE = slice(X.P_CYL, X.V_GAS + 1)
CAR_SLICE = slice(X.Z_BODY, X.V_WHEEL + 1)

PLANT_STATE_UNITS = {
    "P_CYL": "Pa",
    "V_GAS": "m^3",
    "Z_BODY": "m",
    "V_BODY": "m/s",
    "Z_WHEEL": "m",
    "V_WHEEL": "m/s",
    "SUPPLY_LOADED": "- (1 loaded, 0 unloaded)",
}


class U(ZeroBasedEnum):
    """Slots of the plant input."""

    CURRENT = auto()  #: commanded solenoid current, A
    ROAD = auto()  #: road elevation under the tyre, m
    ROAD_RATE = auto()  #: its rate of change, m/s


N_INPUTS = len(U)


@njit(cache=True, inline="always")
def tyre_force(y: np.ndarray, road_m: float, road_rate_m_s: float, pp: np.ndarray) -> float:
    """:func:`tyre_contact_force` of a state in the plant's layout (:class:`X`), N."""
    return tyre_contact_force(y[X.Z_WHEEL], y[X.V_WHEEL], road_m, road_rate_m_s, pp)


@njit(cache=True, inline="always")
def supply_rate_factor(p1_Pa: float, c_acc_m3_Pa: float, vp: np.ndarray) -> tuple[float, float]:
    """``f = 1 / (1 + C beta(P1) / V_1)`` and ``g = C beta / V_1``: the share of the supply
    chamber's rate that an accumulator of compliance ``C`` leaves (:func:`plant_rhs`)."""
    g = c_acc_m3_Pa * bulk_modulus(p1_Pa, vp) / vp[VP.V1]
    return 1.0 / (1.0 + g), g


@njit(cache=True)
def plant_rhs(y: np.ndarray, u: np.ndarray, vp: np.ndarray, pp: np.ndarray, dy: np.ndarray) -> None:
    """Time derivative of the plant state.

    Valve: :func:`~suspension.valve.model.valve_rhs`, fed by pump and relief
    (eq. 14) and loaded by the cylinder pressure (eq. 8).

    Cylinder (eq. 20 with the strut in place of the throttle):
    ``dP_cyl/dt = beta / V_cyl (Q_c - Q_d - A_p d(travel)/dt)``, with
    ``V_cyl = V_0 + A_p travel``. Sphere: ``dV_gas/dt = -Q_d``.

    Car: ``m_s a_s = A_p P_cyl + F_stop - m_s g`` and
    ``m_u a_u = F_tyre - A_p P_cyl - F_stop - m_u g``.

    Supply: an accumulator on the supply line adds its gas's compliance ``C`` to the
    supply chamber's ``V_1 / beta``, so that ``dP1/dt`` is the valve's times
    ``1 / (1 + C beta / V_1)`` (:func:`supply_rate_factor`).
    """
    p1 = y[VX.P1]
    q_supply = supply_net_flow(p1, pp, y[X.SUPPLY_LOADED])
    p_cyl = y[X.P_CYL]
    # With the valve's ports blocked (VALVE_CONNECTED = 0) the control orifice
    # sees no pressure drop and passes nothing: the strut is a sealed gas spring.
    connected = pp[PP.VALVE_CONNECTED] > 0.5
    p_load = p_cyl if connected else y[VX.P3]
    q_c = valve_rhs(y[:N_VALVE_STATES], u[U.CURRENT], q_supply, p_load, vp, dy[:N_VALVE_STATES])
    c_acc = supply_compliance(p1, pp)[0]
    if c_acc > 0.0:
        dy[VX.P1] *= supply_rate_factor(p1, c_acc, vp)[0]
    dy[X.SUPPLY_LOADED] = 0.0

    travel = y[X.Z_BODY] - y[X.Z_WHEEL]
    rate = y[X.V_BODY] - y[X.V_WHEEL]
    a_p = pp[PP.A_PISTON]
    q_d = damper_flow(p_cyl, y[X.V_GAS], vp, pp)
    v_cyl = pp[PP.V_CYL] + a_p * travel
    dy[X.P_CYL] = cylinder_bulk_modulus(p_cyl, vp, pp) / v_cyl * (q_c - q_d - a_p * rate)
    dy[X.V_GAS] = -q_d

    f_strut = strut_force(p_cyl, travel, rate, pp)
    f_tyre = tyre_force(y, u[U.ROAD], u[U.ROAD_RATE], pp)
    car_rates(y, f_strut, f_tyre, pp, X.Z_BODY, X.V_BODY, X.Z_WHEEL, X.V_WHEEL, dy)


@njit(cache=True)
def plant_outputs(
    y: np.ndarray, u: np.ndarray, vp: np.ndarray, pp: np.ndarray, out: np.ndarray
) -> None:
    """Fill ``out`` (slots :class:`Y`) with the plant's measured outputs."""
    travel = y[X.Z_BODY] - y[X.Z_WHEEL]
    rate = y[X.V_BODY] - y[X.V_WHEEL]
    f_strut = strut_force(y[X.P_CYL], travel, rate, pp)
    p_load = y[X.P_CYL] if pp[PP.VALVE_CONNECTED] > 0.5 else y[VX.P3]
    q_i, _, _, q_s, _, _, _, q_c = flows(y[:N_VALVE_STATES], p_load, vp)
    out[Y.BODY_ACCEL] = car_accelerations(f_strut, 0.0, pp)[0]
    out[Y.TRAVEL] = travel
    out[Y.TRAVEL_RATE] = rate
    out[Y.TYRE_LOAD] = tyre_force(y, u[U.ROAD], u[U.ROAD_RATE], pp)
    out[Y.STRUT_PRESSURE] = y[X.P_CYL]
    out[Y.HYDRAULIC_POWER] = y[VX.P1] * (q_i + q_s)
    out[Y.VALVE_FLOW] = q_c
    out[Y.SUPPLY_PRESSURE] = y[VX.P1]
    out[Y.BODY_VELOCITY] = y[X.V_BODY]
    out[Y.ACTUATOR_STATE] = y[VX.I_SOL]
    out[Y.PUMP_POWER] = supply_shaft_power(y[VX.P1], pp, y[X.SUPPLY_LOADED])
    out[Y.STRUT_POWER] = y[X.P_CYL] * q_c if pp[PP.VALVE_CONNECTED] > 0.5 else 0.0
    out[Y.COIL_POWER] = y[VX.I_SOL] * y[VX.I_SOL] * pp[PP.COIL_R]


def plant_state_scale() -> np.ndarray:
    """Typical magnitude of each plant state, for tolerances and difference steps."""

    s = np.empty(N_PLANT_STATES)
    s[:N_VALVE_STATES] = valve_state_scale()
    s[X.P_CYL] = 1e4
    s[X.V_GAS] = 1e-7
    s[[X.Z_BODY, X.Z_WHEEL]] = 1e-4
    s[[X.V_BODY, X.V_WHEEL]] = 1e-3
    s[X.SUPPLY_LOADED] = 1.0
    return s


def state_names() -> list[str]:
    """Names of the plant's state slots, valve first."""
    return [m.name for m in VX] + [m.name for m in X]
