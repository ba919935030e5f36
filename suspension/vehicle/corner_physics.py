"""The physics every plant variant shares: gas spring, damper, stops, tyre and quarter car.

Pure compiled functions of states and the packed parameters
(:class:`suspension.vehicle.layout.PP`), each the one home of its law; the full
valve's plant (:mod:`suspension.vehicle.plant`), the reduced valve's and the
force and damper actuators' kernels call them.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from suspension.fluid import P_ATM_PA, effective_bulk_modulus, orifice_flow, orifice_pressure_drop
from suspension.numerics.kernel_status import (
    MIN_PRESSURE_PA,
    STATUS_MECHANICAL_RANGE,
    STATUS_OK,
    STATUS_PRESSURE_RANGE,
)
from suspension.valve.model import VP, stop_force
from suspension.vehicle.layout import PP

#: Floor of a strut pressure solved from its flow balance, Pa (gauge): a vacuum.
P_ROOT_LOW_PA = -0.1e6


# The physics every plant variant shares is inlined into each kernel (numba IR inlining:
# ``inline="always"``): called as functions, they cost the reduced valve's kernel a third
# of its speed (measured; README), the slot constants and tuples no longer folded away.
@njit(cache=True, inline="always")
def gas_pressure(v_gas_m3: float, pp: np.ndarray) -> float:
    """Gauge pressure of the sphere's gas, Pa: ``p_abs V^n = p_pre,abs V_acc^n``.

    The gas volume is floored at 1 % of the sphere so that a flooded sphere
    is very stiff rather than singular.
    """
    vg = max(v_gas_m3, 0.01 * pp[PP.V_ACC])
    return pp[PP.P_PRE_ABS] * (pp[PP.V_ACC] / vg) ** pp[PP.N_GAS] - P_ATM_PA


#: A stop pushed in further than this, m, means the car has left physics (the stop's
#: 2e5 N/m would then carry 20 kN, five times the corner's static load).
MAX_STOP_OVERTRAVEL_M = 0.1
#: Body or wheel faster than this, m/s, means the car has left physics (a 40 m/s drive
#: over ISO 8608 class H stays below 5 m/s).
MAX_CAR_SPEED_M_S = 20.0

#: Which quantity :func:`car_out_of_range` found out of range.
CAR_RANGE_OK, CAR_RANGE_TRAVEL, CAR_RANGE_BODY_SPEED, CAR_RANGE_WHEEL_SPEED, CAR_RANGE_GAS = (
    -1, 0, 1, 2, 3)  # fmt: skip


@njit(cache=True, inline="always")
def car_out_of_range(
    travel_m: float, v_body_m_s: float, v_wheel_m_s: float, v_gas_m3: float, pp: np.ndarray
) -> int:
    """Which of the car's quantities has left physics (``CAR_RANGE_*``), or ``CAR_RANGE_OK``.

    Travel beyond a stop by more than :data:`MAX_STOP_OVERTRAVEL_M`, a body or
    wheel speed above :data:`MAX_CAR_SPEED_M_S`, or a gas volume that is not
    positive or so large that the gas law gives a pressure below the physical
    range (``MIN_PRESSURE_PA``, as for every pressure); pass ``v_gas_m3 = NaN``
    for a model without one. A sphere emptied of oil (``V_gas > V_acc``, the gas
    law extrapolated past the membrane) is not flagged. Every kernel calls it, so
    that a run-away car is flagged, never stepped on.
    """
    if travel_m < -pp[PP.BUMP] - MAX_STOP_OVERTRAVEL_M:
        return CAR_RANGE_TRAVEL
    if travel_m > pp[PP.REBOUND] + MAX_STOP_OVERTRAVEL_M:
        return CAR_RANGE_TRAVEL
    if abs(v_body_m_s) > MAX_CAR_SPEED_M_S:
        return CAR_RANGE_BODY_SPEED
    if abs(v_wheel_m_s) > MAX_CAR_SPEED_M_S:
        return CAR_RANGE_WHEEL_SPEED
    if not math.isnan(v_gas_m3):
        if v_gas_m3 <= 0.0:
            return CAR_RANGE_GAS
        p_gas = pp[PP.P_PRE_ABS] * (pp[PP.V_ACC] / v_gas_m3) ** pp[PP.N_GAS] - P_ATM_PA
        if p_gas < MIN_PRESSURE_PA:
            return CAR_RANGE_GAS
    return CAR_RANGE_OK


@njit(cache=True, inline="always")
def car_range_status(
    y: np.ndarray, z_body: int, v_body: int, z_wheel: int, v_wheel: int, v_gas: int,
    pp: np.ndarray,
) -> tuple[int, int]:  # fmt: skip
    """``(status code, slot)`` of :func:`car_out_of_range` on a state with the given slots.

    ``v_gas`` < 0 for a model without a gas volume. The code is
    ``STATUS_MECHANICAL_RANGE`` (travel, speeds) or ``STATUS_PRESSURE_RANGE`` (gas).
    """
    gas = y[v_gas] if v_gas >= 0 else math.nan
    which = car_out_of_range(y[z_body] - y[z_wheel], y[v_body], y[v_wheel], gas, pp)
    if which == CAR_RANGE_OK:
        return STATUS_OK, -1
    if which == CAR_RANGE_TRAVEL:
        return STATUS_MECHANICAL_RANGE, z_body
    if which == CAR_RANGE_BODY_SPEED:
        return STATUS_MECHANICAL_RANGE, v_body
    if which == CAR_RANGE_WHEEL_SPEED:
        return STATUS_MECHANICAL_RANGE, v_wheel
    return STATUS_PRESSURE_RANGE, v_gas


@njit(cache=True, inline="always")
def tyre_contact_force(
    z_wheel_m: float, v_wheel_m_s: float, road_m: float, road_rate_m_s: float, pp: np.ndarray
) -> float:
    """Tyre contact force, N: spring and damper on the deflection, never pulling.

    ``F = max(0, k_t (z_r - z_u + d0) + c_t (dz_r/dt - dz_u/dt))`` with the
    static deflection ``d0``: the tyre leaves the road when the force would
    go negative. Every plant variant's tyre (the one home of this law).
    """
    f = pp[PP.K_T] * (road_m - z_wheel_m + pp[PP.TYRE_PRELOAD]) + pp[PP.C_T] * (
        road_rate_m_s - v_wheel_m_s
    )
    return max(f, 0.0)


@njit(cache=True, inline="always")
def travel_stop_force(travel: float, rate: float, pp: np.ndarray) -> float:
    """Force of the bump and rebound stops on the body (upwards +), N.

    The same penalty law as the valve's end stops
    (:func:`~suspension.valve.model.stop_force`), at ``-bump`` and ``+rebound``.
    """
    return stop_force(
        travel, rate, -pp[PP.BUMP], pp[PP.REBOUND], pp[PP.K_STOP], pp[PP.C_STOP], pp[PP.STOP_FADE]
    )


@njit(cache=True, inline="always")
def strut_force(p_cyl_Pa: float, travel_m: float, rate_m_s: float, pp: np.ndarray) -> float:
    """Force of the strut on the body (upwards +), N: ``A_p P_cyl + F_stop``."""
    return pp[PP.A_PISTON] * p_cyl_Pa + travel_stop_force(travel_m, rate_m_s, pp)


@njit(cache=True, inline="always")
def car_accelerations(f_up_N: float, f_tyre_N: float, pp: np.ndarray) -> tuple[float, float]:
    """Body and wheel accelerations of the quarter car, m/s^2 (the one home of its equations).

    ``m_s a_s = F - m_s g`` and ``m_u a_u = F_tyre - F - m_u g``, where ``F``
    is everything the suspension pushes the body up with (and the wheel down):
    the strut, its stops and any actuator in parallel.
    """
    return f_up_N / pp[PP.M_S] - pp[PP.G], (f_tyre_N - f_up_N) / pp[PP.M_U] - pp[PP.G]


@njit(cache=True, inline="always")
def car_rates(
    y: np.ndarray, f_up_N: float, f_tyre_N: float, pp: np.ndarray,
    z_body: int, v_body: int, z_wheel: int, v_wheel: int, dy: np.ndarray,
) -> None:  # fmt: skip
    """Write the quarter car's four rates into ``dy`` at the given slots.

    The accelerations are :func:`car_accelerations`'.
    """
    a_body, a_wheel = car_accelerations(f_up_N, f_tyre_N, pp)
    dy[z_body] = y[v_body]
    dy[v_body] = a_body
    dy[z_wheel] = y[v_wheel]
    dy[v_wheel] = a_wheel


@njit(cache=True)
def damper_flow(p_cyl: float, v_gas: float, vp: np.ndarray, pp: np.ndarray) -> float:
    """Flow from the cylinder into the sphere through the damping orifice, m^3/s."""
    return orifice_flow(
        pp[PP.CD_DAMPER],
        pp[PP.A_DAMPER],
        p_cyl - gas_pressure(v_gas, pp),
        vp[VP.RHO],
        pp[PP.DPCR_DAMPER],
    )


@njit(cache=True, inline="always")
def strut_pressure_from_flow(
    q_damper_m3_s: float, v_gas_m3: float, rho_kg_m3: float, pp: np.ndarray
) -> tuple[float, float]:
    """Cylinder pressure when the damper passes ``q_damper_m3_s``, Pa, and its slope, Pa s/m^3.

    With the oil column taken as incompressible (its mode lies at kilohertz),
    the cylinder's flow balance fixes the damper's flow, and
    ``P = P_gas(V_gas) + dp_d(Q_d)`` inverts the orifice law
    (:func:`~suspension.fluid.orifice_pressure_drop`). Floored at
    :data:`P_ROOT_LOW_PA`: a strut extending faster than it can be filled
    cavitates rather than pulling a deeper vacuum (slope 0 there). Used by
    every plant variant without a compressible cylinder (the reduced valve's
    and the sealed strut of the force actuators).
    """
    k = pp[PP.CD_DAMPER] * pp[PP.A_DAMPER] * math.sqrt(2.0 / rho_kg_m3)
    dp, slope = orifice_pressure_drop(q_damper_m3_s, k, pp[PP.DPCR_DAMPER])
    p = gas_pressure(v_gas_m3, pp) + dp
    if p < P_ROOT_LOW_PA:
        return P_ROOT_LOW_PA, 0.0
    return p, slope


@njit(cache=True)
def cylinder_bulk_modulus(p_cyl: float, vp: np.ndarray, pp: np.ndarray) -> float:
    """Oil with entrained air in series with the line's compliance, Pa."""
    b = effective_bulk_modulus(p_cyl, vp[VP.BETA], vp[VP.AIR], vp[VP.N_AIR])
    return 1.0 / (1.0 / b + 1.0 / pp[PP.BETA_LINE])
