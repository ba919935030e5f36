"""Hydraulic supply: a fixed or compensated pump, or an accumulator circuit, with a relief.

The seed paper's rig (Fig. 9) supplies the valve with 12 L/min, limited to
10.5 MPa by a relief valve (``kind="fixed_pump"``): the pump always delivers its
full flow at the supply pressure, and what the valve does not take the relief
spills, about 2 kW per corner. A production slow-active system uses a
variable-displacement pump whose compensator holds a set pressure and delivers
only what the valves draw (``kind="pressure_compensated"``, the car's default):
its displacement falls linearly from full at ``compensator_pressure_Pa -
compensator_band_Pa`` to zero at ``compensator_pressure_Pa`` (a compensator's
droop), the relief above it a safety that stays shut. The net flow into the
valve's supply chamber is the pump's delivery less what the relief valve spills
(departure 9 of docs/model.md: eq. (14)'s Q_pp and Q_rif). The pump's shaft power
is the supply pressure times the delivery over ``pump_efficiency``.

The third supply (``kind="accumulator"``) is the classic slow-active circuit: a fixed
pump charges a gas accumulator on the supply line through an unloading valve. Below
``cut_in_pressure_Pa`` the unloading valve closes and the pump delivers its whole flow
into the line; above ``cut_out_pressure_Pa`` it opens and the pump circulates to tank
at ``unloaded_pressure_Pa``, while the accumulator alone feeds the valve and the supply
pressure falls as the valve draws. The accumulator is rigidly on the valve's supply
chamber: its gas (polytropic, ``p V^n`` constant, empty below its precharge) adds the
compliance ``V_gas / (n p_abs)`` to the chamber's (:func:`accumulator_compliance`), so
that its state is the supply pressure itself; the unloading valve's state (loaded or
not) is a state of its own, switched after each step (:func:`unloader_loaded`). The
pump's shaft power is the line pressure times its flow over the efficiency while
loaded, the unloaded pressure times its flow over it while not.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from numba import njit

from suspension import _validate as v
from suspension.fluid import P_ATM_PA, smooth_pos, smooth_pos_slope

#: Width of the relief valve's cracking corner, Pa.
RELIEF_SMOOTHING_PA = 5e3


#: Plausible ranges of a supply's parameters, ``(low, high)`` in each field's unit: a
#: suspension pump of 0.5-60 L/min, a relief set at 2-35 MPa, its override 10 kPa to 5 MPa.
#: A value outside is a typing or unit error (12 for 12 L/min in m^3/s), refused.
SUPPLY_PLAUSIBLE = {
    "pump_flow_m3_s": (0.5 / 60_000.0, 60.0 / 60_000.0),
    "relief_pressure_Pa": (2e6, 35e6),
    "relief_override_Pa": (1e4, 5e6),
    "pump_efficiency": (0.3, 1.0),
    "compensator_pressure_Pa": (1e6, 35e6),
    "compensator_band_Pa": (1e4, 5e6),
    "accumulator_volume_m3": (0.05e-3, 20e-3),
    "accumulator_precharge_Pa": (0.5e6, 30e6),
    "accumulator_polytropic_index": (1.0, 1.67),
    "cut_in_pressure_Pa": (1e6, 35e6),
    "cut_out_pressure_Pa": (1e6, 35e6),
    "unloaded_pressure_Pa": (0.0, 2e6),
}
#: The supplies there are, and their codes in the packed parameters.
SUPPLY_KINDS = ("fixed_pump", "pressure_compensated", "accumulator")
FIXED_PUMP, PRESSURE_COMPENSATED, ACCUMULATOR = range(3)


@dataclass(frozen=True)
class SupplyParams:
    """Pump and relief valve (module docstring); the rig's fixed pump by default.

    ``pump_flow_m3_s`` is the fixed pump's flow, or the variable pump's full-stroke flow.
    """

    pump_flow_m3_s: float = 12.0 / 60_000.0  # 12 L/min, the paper
    relief_pressure_Pa: float = 10.5e6  # the paper; reached at full pump flow
    # Pressure rise of a direct-acting relief valve from cracking to full flow
    # (its override): 2-5 % of the setting for a small cartridge relief.
    relief_override_Pa: float = 0.3e6
    kind: str = "fixed_pump"
    # Overall efficiency of pump and drive (shaft power = p Q / efficiency): 0.8-0.9 for a
    # gear or axial-piston pump near its rated point.
    pump_efficiency: float = 0.85
    # The compensator's setting (zero displacement) and its droop to full displacement:
    # 0.5 MPa below the relief's cracking pressure, a 0.3 MPa band (pressure_compensated).
    compensator_pressure_Pa: float = 9.7e6
    compensator_band_Pa: float = 0.3e6
    # The accumulator circuit (kind "accumulator"): a 0.75 L sphere precharged to 7.5 MPa
    # (about 0.9 of the cut-in pressure, the usual rule for a bladder accumulator) on the
    # supply line, the pump unloaded between 8.5 MPa (cut-in) and 10.0 MPa (cut-out, below
    # the relief's cracking); unloaded, the pump circulates to tank against 0.3 MPa.
    # Charging takes about a third of a second, the valve's draw empties the band in a few
    # seconds, adiabatic gas (n = 1.4) over both.
    accumulator_volume_m3: float = 0.75e-3
    accumulator_precharge_Pa: float = 7.5e6
    accumulator_polytropic_index: float = 1.4
    cut_in_pressure_Pa: float = 8.5e6
    cut_out_pressure_Pa: float = 10.0e6
    unloaded_pressure_Pa: float = 0.3e6

    @classmethod
    def production(cls) -> SupplyParams:
        """The supply of a production slow-active corner: the rig's 12 L/min and relief,
        from a pressure-compensated pump holding 9.7 MPa."""
        return cls(kind="pressure_compensated")

    @classmethod
    def accumulator(cls, **changes) -> SupplyParams:
        """The accumulator circuit (module docstring) at its defaults, with ``changes``."""
        return cls(kind="accumulator", **changes)

    def __post_init__(self) -> None:
        v.check_dataclass(
            self,
            {name: (v.in_range, *bounds) for name, bounds in SUPPLY_PLAUSIBLE.items()}
            | {"kind": (v.one_of, SUPPLY_KINDS)},
        )
        if self.kind == "pressure_compensated" and not (
            self.compensator_pressure_Pa <= self.relief_cracking_pressure_Pa
        ):
            raise ValueError(
                "SupplyParams.compensator_pressure_Pa must be at most the relief's cracking "
                f"pressure ({self.relief_cracking_pressure_Pa:g} Pa), got "
                f"{self.compensator_pressure_Pa:g}"
            )
        if self.compensator_band_Pa >= self.compensator_pressure_Pa:
            raise ValueError(
                "SupplyParams.compensator_band_Pa must be below compensator_pressure_Pa "
                f"({self.compensator_pressure_Pa:g}), got {self.compensator_band_Pa:g}"
            )
        if self.kind == "accumulator" and not (
            self.accumulator_precharge_Pa
            < self.cut_in_pressure_Pa
            < self.cut_out_pressure_Pa
            <= self.relief_cracking_pressure_Pa
        ):
            raise ValueError(
                "SupplyParams: an accumulator needs accumulator_precharge_Pa < cut_in_pressure_Pa"
                " < cut_out_pressure_Pa <= the relief's cracking pressure, got "
                f"{self.accumulator_precharge_Pa:g} < {self.cut_in_pressure_Pa:g} < "
                f"{self.cut_out_pressure_Pa:g} <= {self.relief_cracking_pressure_Pa:g}"
            )
        if self.relief_override_Pa >= self.relief_pressure_Pa:
            raise ValueError(
                "SupplyParams.relief_override_Pa must be below relief_pressure_Pa "
                f"({self.relief_pressure_Pa}), got {self.relief_override_Pa}"
            )

    @property
    def relief_cracking_pressure_Pa(self) -> float:
        """Pressure at which the relief valve starts to open, Pa."""
        return self.relief_pressure_Pa - self.relief_override_Pa

    @property
    def kind_code(self) -> int:
        """:data:`FIXED_PUMP` or :data:`PRESSURE_COMPENSATED`, for the packed parameters."""
        return SUPPLY_KINDS.index(self.kind)

    def delivery_m3_s(self, p1_Pa: float, loaded: bool = True) -> float:
        """What the pump delivers into the line at supply pressure ``p1_Pa``, m^3/s
        (:func:`pump_delivery`; an accumulator circuit's pump only while ``loaded``)."""
        return pump_delivery(p1_Pa, self.pump_flow_m3_s, self.kind_code,
                             self.compensator_pressure_Pa, self.compensator_band_Pa,
                             1.0 if loaded else 0.0)  # fmt: skip

    def net_flow_m3_s(self, p1_Pa: float, loaded: bool = True) -> float:
        """Into the valve's supply chamber: the delivery less the relief's spill, m^3/s."""
        return self.delivery_m3_s(p1_Pa, loaded) - relief_flow(
            p1_Pa, self.relief_cracking_pressure_Pa, self.relief_gain_m3_s_Pa
        )

    def shaft_power_W(self, p1_Pa: float, loaded: bool = True) -> float:
        """The pump's shaft power at supply pressure ``p1_Pa``, W (:func:`pump_shaft_power`)."""
        return pump_shaft_power(p1_Pa, self.delivery_m3_s(p1_Pa, loaded), self.pump_flow_m3_s,
                                self.kind_code, 1.0 if loaded else 0.0,
                                self.unloaded_pressure_Pa, self.pump_efficiency)  # fmt: skip

    def at_rest(self) -> SupplyParams:
        """The supply a steady state is solved on: this one, or for an accumulator circuit a
        compensated pump holding the cut-out pressure (the accumulator just charged and the
        pump unloaded: the state a car starts in; the circuit itself has no steady state,
        it cycles between its two pressures)."""
        if self.kind != "accumulator":
            return self
        return SupplyParams(
            pump_flow_m3_s=self.pump_flow_m3_s, relief_pressure_Pa=self.relief_pressure_Pa,
            relief_override_Pa=self.relief_override_Pa, kind="pressure_compensated",
            pump_efficiency=self.pump_efficiency,
            compensator_pressure_Pa=self.cut_out_pressure_Pa,
            compensator_band_Pa=SUPPLY_PLAUSIBLE["compensator_band_Pa"][0],
        )  # fmt: skip

    @property
    def accumulator_precharge_abs_Pa(self) -> float:
        """The accumulator's precharge, absolute, Pa."""
        return self.accumulator_precharge_Pa + P_ATM_PA

    def accumulator_gas_volume_m3(self, p1_Pa: float) -> float:
        """The accumulator's gas volume at supply pressure ``p1_Pa`` (gauge), m^3: its
        whole volume at or below the precharge, ``V_0 (p_pre / p)^(1/n)`` above it."""
        p_abs = max(p1_Pa + P_ATM_PA, self.accumulator_precharge_abs_Pa)
        return self.accumulator_volume_m3 * (self.accumulator_precharge_abs_Pa / p_abs) ** (
            1.0 / self.accumulator_polytropic_index
        )

    def accumulator_energy_J(self, p1_Pa: float) -> float:
        """Hydraulic energy stored in the accumulator at ``p1_Pa`` against its precharge, J.

        The integral of the gauge line pressure over the oil it took in since it was empty,
        ``int p dV_oil``: with ``p_abs V^n`` constant, ``(p V - p_pre V_0) / (n - 1)`` less
        the atmosphere's share ``p_atm (V_0 - V)`` (absolute pressures; ``n = 1``: the
        isothermal ``p V ln(V_0 / V)``). The closed form the energy balance is checked on.
        """
        v0, v = self.accumulator_volume_m3, self.accumulator_gas_volume_m3(p1_Pa)
        p_pre = self.accumulator_precharge_abs_Pa
        p_abs = p_pre * (v0 / v) ** self.accumulator_polytropic_index
        n = self.accumulator_polytropic_index
        work = p_pre * v0 * math.log(v0 / v) if n == 1.0 else (p_abs * v - p_pre * v0) / (n - 1)
        return work - P_ATM_PA * (v0 - v)

    @property
    def relief_gain_m3_s_Pa(self) -> float:
        """Relief flow per pascal above cracking, m^3/(s Pa)."""
        return self.pump_flow_m3_s / self.relief_override_Pa


@njit(cache=True)
def relief_flow(p1_Pa: float, p_crack_Pa: float, gain_m3_s_Pa: float) -> float:
    """Flow through the relief valve, m^3/s: linear in the pressure above cracking.

    The relief passes the full pump flow at its setting (cracking pressure
    plus override).
    """
    return gain_m3_s_Pa * smooth_pos(p1_Pa - p_crack_Pa, RELIEF_SMOOTHING_PA)


@njit(cache=True)
def pump_delivery(p1_Pa: float, q_max_m3_s: float, kind: int, p_comp_Pa: float,
                  band_Pa: float, loaded: float) -> float:  # fmt: skip
    """The pump's delivery into the line at supply pressure ``p1_Pa``, m^3/s.

    A fixed pump (``kind`` :data:`FIXED_PUMP`) delivers ``q_max`` at any pressure; a
    pressure-compensated one falls linearly from ``q_max`` at ``p_comp - band`` to zero at
    ``p_comp`` (both corners smoothed as the relief's); an accumulator circuit's pump
    delivers ``q_max`` while its unloading valve is shut (``loaded`` 1), nothing while it
    is open (0).
    """
    if kind == FIXED_PUMP:
        return q_max_m3_s
    if kind == ACCUMULATOR:
        return q_max_m3_s * loaded
    g = q_max_m3_s / band_Pa
    return q_max_m3_s - g * smooth_pos(p1_Pa - (p_comp_Pa - band_Pa), RELIEF_SMOOTHING_PA) + (
        g * smooth_pos(p1_Pa - p_comp_Pa, RELIEF_SMOOTHING_PA))  # fmt: skip


@njit(cache=True)
def pump_delivery_slope(p1_Pa: float, q_max_m3_s: float, kind: int, p_comp_Pa: float,
                        band_Pa: float) -> float:  # fmt: skip
    """``d pump_delivery / d p1``, m^3/(s Pa)."""
    if kind == FIXED_PUMP or kind == ACCUMULATOR:
        return 0.0
    g = q_max_m3_s / band_Pa
    return -g * smooth_pos_slope(p1_Pa - (p_comp_Pa - band_Pa), RELIEF_SMOOTHING_PA) + (
        g * smooth_pos_slope(p1_Pa - p_comp_Pa, RELIEF_SMOOTHING_PA))  # fmt: skip


@njit(cache=True)
def pump_shaft_power(p1_Pa: float, delivery_m3_s: float, q_max_m3_s: float, kind: int,
                     loaded: float, p_unloaded_Pa: float, efficiency: float) -> float:  # fmt: skip
    """The pump's shaft power, W: the line pressure times what it delivers into the line over
    the efficiency; an unloaded accumulator pump its flow against ``p_unloaded_Pa``."""
    if kind == ACCUMULATOR and loaded < 0.5:
        return p_unloaded_Pa * q_max_m3_s / efficiency
    return p1_Pa * delivery_m3_s / efficiency


@njit(cache=True)
def accumulator_compliance(p1_Pa: float, v0_m3: float, p_pre_abs_Pa: float,
                           n: float) -> tuple[float, float]:  # fmt: skip
    """The accumulator's compliance ``-dV_gas/dp`` at gauge ``p1_Pa`` (m^3/Pa), and its slope
    (m^3/Pa^2): ``V / (n p_abs)`` with ``V = V_0 (p_pre / p_abs)^(1/n)``; zero at or below
    the precharge (the accumulator is empty, the bladder on its seat)."""
    p_abs = p1_Pa + P_ATM_PA
    if p_abs <= p_pre_abs_Pa:
        return 0.0, 0.0
    c = v0_m3 * (p_pre_abs_Pa / p_abs) ** (1.0 / n) / (n * p_abs)
    return c, -c * (1.0 + 1.0 / n) / p_abs


@njit(cache=True)
def unloader_loaded(loaded: float, p1_Pa: float, cut_in_Pa: float, cut_out_Pa: float) -> float:
    """The unloading valve's state after a step that ended at ``p1_Pa``: it loads the pump
    (1) at or below the cut-in pressure, unloads it (0) at or above the cut-out pressure,
    and holds its state between (the hysteresis that makes it cycle)."""
    if p1_Pa <= cut_in_Pa:
        return 1.0
    if p1_Pa >= cut_out_Pa:
        return 0.0
    return loaded
