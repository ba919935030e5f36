"""Hydraulic supply: a fixed-displacement pump with a relief valve.

The seed paper's rig (Fig. 9) supplies the valve with 12 L/min, limited to
10.5 MPa by a relief valve; the car's circuit (Fig. 1) is fed the same way
here. The net flow into the valve's supply chamber is the pump's flow less
what the relief valve spills (departure 9 of docs/model.md: eq. (14)'s Q_pp and Q_rif).
"""

from __future__ import annotations

from dataclasses import dataclass

from numba import njit

from suspension import _validate as v
from suspension.fluid import smooth_pos

#: Width of the relief valve's cracking corner, Pa.
RELIEF_SMOOTHING_PA = 5e3


#: Plausible ranges of a supply's parameters, ``(low, high)`` in each field's unit: a
#: suspension pump of 0.5-60 L/min, a relief set at 2-35 MPa, its override 10 kPa to 5 MPa.
#: A value outside is a typing or unit error (12 for 12 L/min in m^3/s), refused.
SUPPLY_PLAUSIBLE = {
    "pump_flow_m3_s": (0.5 / 60_000.0, 60.0 / 60_000.0),
    "relief_pressure_Pa": (2e6, 35e6),
    "relief_override_Pa": (1e4, 5e6),
}


@dataclass(frozen=True)
class SupplyParams:
    """Pump and relief valve."""

    pump_flow_m3_s: float = 12.0 / 60_000.0  # 12 L/min, the paper
    relief_pressure_Pa: float = 10.5e6  # the paper; reached at full pump flow
    # Pressure rise of a direct-acting relief valve from cracking to full flow
    # (its override): 2-5 % of the setting for a small cartridge relief.
    relief_override_Pa: float = 0.3e6

    def __post_init__(self) -> None:
        v.check_dataclass(
            self,
            {name: (v.in_range, *bounds) for name, bounds in SUPPLY_PLAUSIBLE.items()},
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
