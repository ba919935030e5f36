"""The coupled plant: valve + hydro-pneumatic strut + quarter car.

One state vector with named slots (:class:`X`), one right-hand side and one
output map, pure compiled functions of ``(state, inputs, parameters)``. The
valve's right-hand side is the same function the test rig uses
(:func:`suspension.valve.model.valve_rhs`); here its control port feeds the
strut's cylinder instead of the rig's throttle.

Inputs (:class:`U`): the commanded solenoid current (A), the road elevation
under the tyre (m) and its rate (m/s).

Positions ``z_s`` (body) and ``z_u`` (wheel) are measured upwards from the
static equilibrium on a level road, so the suspension travel
``z_s - z_u`` is zero at rest, positive in rebound (extension).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import IntEnum, auto

import numpy as np
from numba import njit

from suspension import _validate as v
from suspension._layout import ZeroBasedEnum
from suspension.fluid import P_ATM_PA, effective_bulk_modulus, orifice_flow, orifice_pressure_drop
from suspension.numerics.kernel_status import (
    MIN_PRESSURE_PA,
    STATUS_MECHANICAL_RANGE,
    STATUS_OK,
    STATUS_PRESSURE_RANGE,
)
from suspension.rig.test_rig import rig_state_scale
from suspension.valve.model import (
    N_VALVE_STATES,
    VP,
    VX,
    flows,
    pack_valve_params,
    stop_force,
    valve_rhs,
)
from suspension.valve.params import ValveParams, _is
from suspension.valve.supply import SupplyParams, relief_flow
from suspension.vehicle.quarter_car import QuarterCarParams
from suspension.vehicle.strut import StrutParams


@dataclass(frozen=True)
class PlantParams:
    """All parameters of one corner: valve, supply, strut, car."""

    valve: ValveParams = field(default_factory=ValveParams.seed_paper)
    supply: SupplyParams = field(default_factory=SupplyParams)
    strut: StrutParams = field(default_factory=StrutParams)
    car: QuarterCarParams = field(default_factory=QuarterCarParams)

    def __post_init__(self) -> None:
        v.check_dataclass(
            self,
            {
                "valve": (_is(ValveParams),),
                "supply": (_is(SupplyParams),),
                "strut": (_is(StrutParams),),
                "car": (_is(QuarterCarParams),),
            },
        )
        p = self.static_pressure_Pa
        if not self.strut.precharge_Pa < p < self.supply.relief_cracking_pressure_Pa:
            raise ValueError(
                "PlantParams: the static strut pressure "
                f"{p / 1e6:.3g} MPa (sprung weight over piston area) must lie between the "
                f"sphere's precharge ({self.strut.precharge_Pa / 1e6:.3g} MPa) and the relief "
                f"valve's cracking pressure ({self.supply.relief_cracking_pressure_Pa / 1e6:.3g} "
                "MPa)"
            )

    @classmethod
    def default(cls) -> PlantParams:
        """The seed valve in a mid-size passenger car's corner."""
        return cls()

    @property
    def static_pressure_Pa(self) -> float:
        """Strut pressure that carries the sprung weight, Pa."""
        return self.car.sprung_mass_kg * self.car.gravity_m_s2 / self.strut.piston_area_m2


class X(IntEnum):
    """Slots of the plant state after the valve's (:class:`~suspension.valve.model.VX`)."""

    P_CYL = N_VALVE_STATES  #: strut cylinder pressure (the seed's P7), Pa
    V_GAS = N_VALVE_STATES + 1  #: gas volume in the sphere, m^3
    Z_BODY = N_VALVE_STATES + 2  #: body position z_s, m
    V_BODY = N_VALVE_STATES + 3  #: body velocity, m/s
    Z_WHEEL = N_VALVE_STATES + 4  #: wheel position z_u, m
    V_WHEEL = N_VALVE_STATES + 5  #: wheel velocity, m/s


N_PLANT_STATES = N_VALVE_STATES + len(X)

#: Floor of a strut pressure solved from its flow balance, Pa (gauge): a vacuum.
P_ROOT_LOW_PA = -0.1e6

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
}


class U(ZeroBasedEnum):
    """Slots of the plant input."""

    CURRENT = auto()  #: commanded solenoid current, A
    ROAD = auto()  #: road elevation under the tyre, m
    ROAD_RATE = auto()  #: its rate of change, m/s


N_INPUTS = len(U)


class Y(ZeroBasedEnum):
    """Slots of the plant output."""

    BODY_ACCEL = auto()  #: body vertical acceleration, m/s^2
    TRAVEL = auto()  #: suspension travel z_s - z_u (+ rebound), m
    TRAVEL_RATE = auto()  #: its rate, m/s
    TYRE_LOAD = auto()  #: tyre contact force, N (>= 0)
    STRUT_PRESSURE = auto()  #: cylinder pressure, Pa
    HYDRAULIC_POWER = auto()  #: power the valve draws from the supply, P1 (Q_i + Q_s), W
    VALVE_FLOW = auto()  #: flow into the strut through the control orifice, m^3/s
    SUPPLY_PRESSURE = auto()  #: P1, Pa
    BODY_VELOCITY = auto()  #: body vertical velocity, m/s
    #: the actuator's own state in its command's unit: coil current (A) or force (N)
    ACTUATOR_STATE = auto()


N_OUTPUTS = len(Y)

OUTPUT_UNITS = {
    "BODY_ACCEL": "m/s^2",
    "TRAVEL": "m",
    "TRAVEL_RATE": "m/s",
    "TYRE_LOAD": "N",
    "STRUT_PRESSURE": "Pa",
    "HYDRAULIC_POWER": "W",
    "VALVE_FLOW": "m^3/s",
    "SUPPLY_PRESSURE": "Pa",
    "BODY_VELOCITY": "m/s",
    "ACTUATOR_STATE": "the actuator's command unit (A or N)",
}


class PP(ZeroBasedEnum):
    """Slots of the packed plant (non-valve) parameter array."""

    Q_PUMP = auto()
    P_CRACK = auto()
    RELIEF_GAIN = auto()
    A_PISTON = auto()
    V_CYL = auto()
    BETA_LINE = auto()
    V_ACC = auto()
    P_PRE_ABS = auto()
    N_GAS = auto()
    A_DAMPER = auto()
    CD_DAMPER = auto()
    DPCR_DAMPER = auto()
    BUMP = auto()
    REBOUND = auto()
    K_STOP = auto()
    C_STOP = auto()
    STOP_FADE = auto()
    M_S = auto()
    M_U = auto()
    K_T = auto()
    C_T = auto()
    G = auto()
    TYRE_PRELOAD = auto()
    VALVE_CONNECTED = auto()


def pack_plant_params(params: PlantParams) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(valve_array, plant_array)`` for the compiled plant functions."""
    s, c, sup = params.strut, params.car, params.supply
    p = np.empty(len(PP))
    p[PP.Q_PUMP] = sup.pump_flow_m3_s
    p[PP.P_CRACK] = sup.relief_cracking_pressure_Pa
    p[PP.RELIEF_GAIN] = sup.relief_gain_m3_s_Pa
    p[PP.A_PISTON] = s.piston_area_m2
    p[PP.V_CYL] = s.cylinder_volume_m3
    p[PP.BETA_LINE] = s.line_bulk_modulus_Pa
    p[PP.V_ACC] = s.accumulator_volume_m3
    p[PP.P_PRE_ABS] = s.precharge_Pa + P_ATM_PA
    p[PP.N_GAS] = s.gas_polytropic_index
    p[PP.A_DAMPER] = s.damper_area_m2
    p[PP.CD_DAMPER] = s.damper_discharge_coefficient
    p[PP.DPCR_DAMPER] = s.damper_transition_pressure_Pa
    p[PP.BUMP] = s.bump_travel_m
    p[PP.REBOUND] = s.rebound_travel_m
    p[PP.K_STOP] = s.stop_stiffness_N_m
    p[PP.C_STOP] = s.stop_damping_N_s_m
    p[PP.STOP_FADE] = s.stop_damping_fade_m
    p[PP.M_S] = c.sprung_mass_kg
    p[PP.M_U] = c.unsprung_mass_kg
    p[PP.K_T] = c.tyre_stiffness_N_m
    p[PP.C_T] = c.tyre_damping_N_s_m
    p[PP.G] = c.gravity_m_s2
    p[PP.TYRE_PRELOAD] = c.static_tyre_deflection_m
    p[PP.VALVE_CONNECTED] = 1.0
    return pack_valve_params(params.valve), p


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
def tyre_force(y: np.ndarray, road_m: float, road_rate_m_s: float, pp: np.ndarray) -> float:
    """:func:`tyre_contact_force` of a state in the plant's layout (:class:`X`), N."""
    return tyre_contact_force(y[X.Z_WHEEL], y[X.V_WHEEL], road_m, road_rate_m_s, pp)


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
    """
    p1 = y[VX.P1]
    q_supply = pp[PP.Q_PUMP] - relief_flow(p1, pp[PP.P_CRACK], pp[PP.RELIEF_GAIN])
    p_cyl = y[X.P_CYL]
    # With the valve's ports blocked (VALVE_CONNECTED = 0) the control orifice
    # sees no pressure drop and passes nothing: the strut is a sealed gas spring.
    connected = pp[PP.VALVE_CONNECTED] > 0.5
    p_load = p_cyl if connected else y[VX.P3]
    q_c = valve_rhs(y[:N_VALVE_STATES], u[U.CURRENT], q_supply, p_load, vp, dy[:N_VALVE_STATES])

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


def plant_state_scale() -> np.ndarray:
    """Typical magnitude of each plant state, for tolerances and difference steps."""

    s = np.empty(N_PLANT_STATES)
    s[:N_VALVE_STATES] = rig_state_scale()[:N_VALVE_STATES]
    s[X.P_CYL] = 1e4
    s[X.V_GAS] = 1e-7
    s[[X.Z_BODY, X.Z_WHEEL]] = 1e-4
    s[[X.V_BODY, X.V_WHEEL]] = 1e-3
    return s


def state_names() -> list[str]:
    """Names of the plant's state slots, valve first."""
    return [m.name for m in VX] + [m.name for m in X]
