"""Hydraulic supply: a pump (fixed or pressure-compensated) with a relief valve.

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
"""

from __future__ import annotations

from dataclasses import dataclass

from numba import njit

from suspension import _validate as v
from suspension.fluid import smooth_pos, smooth_pos_slope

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
}
#: The supplies there are, and their codes in the packed parameters.
SUPPLY_KINDS = ("fixed_pump", "pressure_compensated")
FIXED_PUMP, PRESSURE_COMPENSATED = range(2)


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

    @classmethod
    def production(cls) -> SupplyParams:
        """The supply of a production slow-active corner: the rig's 12 L/min and relief,
        from a pressure-compensated pump holding 9.7 MPa."""
        return cls(kind="pressure_compensated")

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

    def delivery_m3_s(self, p1_Pa: float) -> float:
        """What the pump delivers at supply pressure ``p1_Pa``, m^3/s (:func:`pump_delivery`)."""
        return pump_delivery(p1_Pa, self.pump_flow_m3_s, self.kind_code,
                             self.compensator_pressure_Pa, self.compensator_band_Pa)  # fmt: skip

    def net_flow_m3_s(self, p1_Pa: float) -> float:
        """Into the valve's supply chamber: the delivery less the relief's spill, m^3/s."""
        return self.delivery_m3_s(p1_Pa) - relief_flow(
            p1_Pa, self.relief_cracking_pressure_Pa, self.relief_gain_m3_s_Pa
        )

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
                  band_Pa: float) -> float:  # fmt: skip
    """The pump's delivery at supply pressure ``p1_Pa``, m^3/s.

    A fixed pump (``kind`` :data:`FIXED_PUMP`) delivers ``q_max`` at any pressure; a
    pressure-compensated one falls linearly from ``q_max`` at ``p_comp - band`` to zero at
    ``p_comp`` (both corners smoothed as the relief's).
    """
    if kind == FIXED_PUMP:
        return q_max_m3_s
    g = q_max_m3_s / band_Pa
    return q_max_m3_s - g * smooth_pos(p1_Pa - (p_comp_Pa - band_Pa), RELIEF_SMOOTHING_PA) + (
        g * smooth_pos(p1_Pa - p_comp_Pa, RELIEF_SMOOTHING_PA))  # fmt: skip


@njit(cache=True)
def pump_delivery_slope(p1_Pa: float, q_max_m3_s: float, kind: int, p_comp_Pa: float,
                        band_Pa: float) -> float:  # fmt: skip
    """``d pump_delivery / d p1``, m^3/(s Pa)."""
    if kind == FIXED_PUMP:
        return 0.0
    g = q_max_m3_s / band_Pa
    return -g * smooth_pos_slope(p1_Pa - (p_comp_Pa - band_Pa), RELIEF_SMOOTHING_PA) + (
        g * smooth_pos_slope(p1_Pa - p_comp_Pa, RELIEF_SMOOTHING_PA))  # fmt: skip
