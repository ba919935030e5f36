"""The layouts every actuator's plant shares: outputs (:class:`Y`), packed parameters (:class:`PP`).

Each actuator has its own state layout (the full valve's is
:class:`suspension.vehicle.plant.X`); what it measures and the car's packed
parameters are laid out the same for all, so that the env engine, the
simulator and the metrics read every actuator alike.
"""

from __future__ import annotations

from enum import auto

import numpy as np

from suspension._layout import ZeroBasedEnum
from suspension.fluid import P_ATM_PA
from suspension.valve.model import pack_valve_params
from suspension.vehicle.corner import PlantParams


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
