"""The layouts every actuator's plant shares: outputs (:class:`Y`), packed parameters (:class:`PP`).

Each actuator has its own state layout (the full valve's is
:class:`suspension.vehicle.plant.X`); what it measures and the car's packed
parameters are laid out the same for all, so that the env engine, the
simulator and the metrics read every actuator alike.
"""

from __future__ import annotations

from enum import auto

import numpy as np
from numba import njit

from suspension._layout import ZeroBasedEnum
from suspension.fluid import P_ATM_PA
from suspension.valve.model import pack_valve_params
from suspension.valve.supply import (
    ACCUMULATOR,
    accumulator_compliance,
    pump_delivery,
    pump_shaft_power,
    relief_flow,
    unloader_loaded,
)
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
    #: the pump's shaft power, W: supply pressure x delivery / efficiency (a valve's
    #: supply, :mod:`suspension.valve.supply`); a force actuator's positive power over the
    #: same efficiency (an ideal supply without regeneration); 0 for a damper
    PUMP_POWER = auto()
    #: net hydraulic power into the strut, W: P_cyl Q_c for a valve (negative while the
    #: strut returns oil), the actuator's F d(travel)/dt beside the strut otherwise
    STRUT_POWER = auto()
    #: the coil's electrical power, I^2 R, W (0 where there is no coil)
    COIL_POWER = auto()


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
    "PUMP_POWER": "W",
    "STRUT_POWER": "W",
    "COIL_POWER": "W",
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
    SUPPLY_KIND = auto()
    P_COMP = auto()
    COMP_BAND = auto()
    PUMP_EFF = auto()
    COIL_R = auto()
    ACC_V0 = auto()  #: the supply accumulator's volume, m^3
    ACC_P_PRE_ABS = auto()  #: its precharge, absolute, Pa
    ACC_N = auto()  #: its gas's polytropic index
    CUT_IN = auto()  #: the unloading valve's cut-in pressure, Pa
    CUT_OUT = auto()  #: its cut-out pressure, Pa
    P_UNLOADED = auto()  #: the unloaded pump's circulating pressure, Pa
    #: the current driver's dither (:mod:`suspension.valve.driver`): its amplitude, A (0: off;
    #: the car's parameters pack it off, a valve actuator sets its own)
    DITHER_A = auto()
    DITHER_HZ = auto()  #: its frequency, Hz
    DRIVE_MAX_A = auto()  #: the driver's largest output current (the coil's rated), A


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
    p[PP.SUPPLY_KIND] = sup.kind_code
    p[PP.P_COMP] = sup.compensator_pressure_Pa
    p[PP.COMP_BAND] = sup.compensator_band_Pa
    p[PP.PUMP_EFF] = sup.pump_efficiency
    p[PP.COIL_R] = params.valve.solenoid.coil_resistance_ohm
    p[PP.ACC_V0] = sup.accumulator_volume_m3
    p[PP.ACC_P_PRE_ABS] = sup.accumulator_precharge_abs_Pa
    p[PP.ACC_N] = sup.accumulator_polytropic_index
    p[PP.CUT_IN] = sup.cut_in_pressure_Pa
    p[PP.CUT_OUT] = sup.cut_out_pressure_Pa
    p[PP.P_UNLOADED] = sup.unloaded_pressure_Pa
    p[PP.DITHER_A] = 0.0
    p[PP.DITHER_HZ] = 0.0
    p[PP.DRIVE_MAX_A] = params.valve.solenoid.rated_current_A
    return pack_valve_params(params.valve), p


@njit(cache=True, inline="always")
def supply_delivery(p1_Pa: float, pp: np.ndarray, loaded: float) -> float:
    """The pump's delivery into the line at supply pressure ``p1_Pa``, m^3/s
    (:func:`~suspension.valve.supply.pump_delivery` on the packed supply; ``loaded``: the
    accumulator circuit's unloading valve state, ignored by the other supplies)."""
    return pump_delivery(p1_Pa, pp[PP.Q_PUMP], int(pp[PP.SUPPLY_KIND]), pp[PP.P_COMP],
                         pp[PP.COMP_BAND], loaded)  # fmt: skip


@njit(cache=True, inline="always")
def supply_net_flow(p1_Pa: float, pp: np.ndarray, loaded: float) -> float:
    """Into the valve's supply chamber: the pump's delivery less the relief's spill, m^3/s."""
    return supply_delivery(p1_Pa, pp, loaded) - relief_flow(p1_Pa, pp[PP.P_CRACK],
                                                            pp[PP.RELIEF_GAIN])  # fmt: skip


@njit(cache=True, inline="always")
def supply_shaft_power(p1_Pa: float, pp: np.ndarray, loaded: float) -> float:
    """The pump's shaft power at supply pressure ``p1_Pa``, W
    (:func:`~suspension.valve.supply.pump_shaft_power` on the packed supply)."""
    return pump_shaft_power(p1_Pa, supply_delivery(p1_Pa, pp, loaded), pp[PP.Q_PUMP],
                            int(pp[PP.SUPPLY_KIND]), loaded, pp[PP.P_UNLOADED],
                            pp[PP.PUMP_EFF])  # fmt: skip


@njit(cache=True, inline="always")
def is_accumulator(pp: np.ndarray) -> bool:
    """Is the packed supply the accumulator circuit?"""
    return int(pp[PP.SUPPLY_KIND]) == ACCUMULATOR


@njit(cache=True, inline="always")
def supply_compliance(p1_Pa: float, pp: np.ndarray) -> tuple[float, float]:
    """The supply accumulator's compliance and its slope at ``p1_Pa``
    (:func:`~suspension.valve.supply.accumulator_compliance`; zero without one)."""
    if not is_accumulator(pp):
        return 0.0, 0.0
    return accumulator_compliance(p1_Pa, pp[PP.ACC_V0], pp[PP.ACC_P_PRE_ABS], pp[PP.ACC_N])


@njit(cache=True, inline="always")
def next_unloader_state(loaded: float, p1_Pa: float, pp: np.ndarray) -> float:
    """The unloading valve's state after a step ending at ``p1_Pa``
    (:func:`~suspension.valve.supply.unloader_loaded`; held without an accumulator)."""
    if not is_accumulator(pp):
        return loaded
    return unloader_loaded(loaded, p1_Pa, pp[PP.CUT_IN], pp[PP.CUT_OUT])
