"""The hydro-pneumatic strut: a cylinder sprung by a gas accumulator.

The valve's control orifice feeds the strut's cylinder (the seed's node P7
becomes the cylinder). The cylinder's oil is connected through a damping
orifice to a gas-charged accumulator: the gas is the spring, the orifice the
damper, as in Fig. 1 of the seed paper and in Citroen's hydropneumatic
suspension. The piston pushes the body up and the wheel down with
``P_cyl * A_piston``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from suspension import _validate as v
from suspension.fluid import P_ATM_PA

#: Plausible ranges of a strut's parameters, ``(low, high)`` in each field's unit: from a
#: motorcycle's strut to a light truck's (a Citroen-class sphere is 0.4-0.5 L at 4-6 MPa).
#: A value outside is a typing or unit error (a bore of 32 m for 32 mm), refused.
STRUT_PLAUSIBLE = {
    "piston_diameter_m": (10e-3, 100e-3),
    "cylinder_volume_m3": (10e-6, 5e-3),
    "line_bulk_modulus_Pa": (1e8, 1e11),
    "accumulator_volume_m3": (50e-6, 5e-3),
    "precharge_Pa": (0.2e6, 20e6),
    "gas_polytropic_index": (1.0, 1.67),
    "damper_diameter_m": (0.3e-3, 20e-3),
    "damper_transition_pressure_Pa": (1e3, 5e6),
    "bump_travel_m": (0.01, 0.3),
    "rebound_travel_m": (0.01, 0.3),
    "stop_stiffness_N_m": (1e4, 1e7),
    "stop_damping_N_s_m": (0.0, 1e5),
    "stop_damping_fade_m": (1e-4, 0.05),
}


@dataclass(frozen=True)
class StrutParams:
    """Cylinder, gas spring, damping orifice and travel stops of one strut.

    Defaults: a 32 mm bore carries a 400 kg corner at 4.9 MPa, the middle of
    the seed valve's 0-9.8 MPa range. The gas volume is sized for a body mode
    near 1.2 Hz (``n P A^2 / V_gas`` at the static point), the damping orifice
    for about 30 % of critical damping of that mode at small amplitude.
    """

    piston_diameter_m: float = 32e-3
    # Oil in cylinder and line at mid travel: 0.15 L.
    cylinder_volume_m3: float = 0.15e-3
    # Hose or steel-line compliance of the cylinder line, in series with the oil:
    # a short steel line, so stiff.
    line_bulk_modulus_Pa: float = 1.0e10
    # Accumulator ("sphere"): 0.35 L of nitrogen precharged to 1.8 MPa, a
    # Citroen-class front sphere is 0.4-0.5 L at 4-6 MPa for a heavier corner.
    accumulator_volume_m3: float = 0.35e-3
    precharge_Pa: float = 1.8e6
    # Polytropic index of the nitrogen: 1.4 at ride frequencies (adiabatic).
    gas_polytropic_index: float = 1.4
    # Damping orifice between cylinder and sphere, with a laminar bleed region:
    # below its transition pressure the flow is proportional to the pressure drop
    # (the bleed of a damper valve), above it the orifice is turbulent.
    damper_diameter_m: float = 3.0e-3
    damper_discharge_coefficient: float = 0.7
    damper_transition_pressure_Pa: float = 0.5e6
    # Travel from the static (levelled) position to the rubber stops.
    bump_travel_m: float = 0.07
    rebound_travel_m: float = 0.08
    # Polyurethane bump stop: 2e5 N/m, near-critical damping on the unsprung mass.
    stop_stiffness_N_m: float = 2.0e5
    stop_damping_N_s_m: float = 3.0e3
    stop_damping_fade_m: float = 2e-3

    def __post_init__(self) -> None:
        v.check_dataclass(
            self,
            {name: (v.in_range, *bounds) for name, bounds in STRUT_PLAUSIBLE.items()}
            | {"damper_discharge_coefficient": (v.in_range, 0.0, 1.0, True)},
        )
        if self.cylinder_volume_m3 <= self.piston_area_m2 * self.bump_travel_m:
            raise ValueError(
                "StrutParams.cylinder_volume_m3 must exceed the volume swept to the bump stop "
                f"({self.piston_area_m2 * self.bump_travel_m:.3g} m^3), got "
                f"{self.cylinder_volume_m3}"
            )

    @property
    def piston_area_m2(self) -> float:
        """Piston area A_piston, m^2."""
        return 0.25 * math.pi * self.piston_diameter_m**2

    @property
    def damper_area_m2(self) -> float:
        """Flow area of the damping orifice, m^2."""
        return 0.25 * math.pi * self.damper_diameter_m**2

    def gas_volume_at(self, pressure_Pa: float) -> float:
        """Gas volume in the sphere at gauge pressure ``pressure_Pa``, m^3.

        Polytropic from the precharge: ``p_abs V^n = p_pre,abs V_acc^n``;
        the full sphere below the precharge.
        """

        p = max(pressure_Pa, self.precharge_Pa)
        n = self.gas_polytropic_index
        return self.accumulator_volume_m3 * ((self.precharge_Pa + P_ATM_PA) / (p + P_ATM_PA)) ** (
            1.0 / n
        )

    def gas_stiffness_N_m(self, pressure_Pa: float) -> float:
        """Spring rate of the gas at the wheel for small motions, N/m: ``n p_abs A^2 / V``."""

        a = self.piston_area_m2
        return (
            self.gas_polytropic_index
            * (pressure_Pa + P_ATM_PA)
            * a
            * a
            / self.gas_volume_at(pressure_Pa)
        )
