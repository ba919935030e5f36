"""Quarter-car parameters: the masses and the tyre of one corner."""

from __future__ import annotations

import math
from dataclasses import dataclass

from suspension import _validate as v

#: Standard gravity, m/s^2.
GRAVITY_M_S2 = 9.80665
#: Plausible ranges of a corner's parameters, ``(low, high)`` in each field's unit: a small
#: car to a light truck (Gillespie ch. 5; Jazar ch. 14), Earth's gravity.
PLAUSIBLE = {
    "sprung_mass_kg": (50.0, 2000.0),
    "unsprung_mass_kg": (10.0, 300.0),
    "tyre_stiffness_N_m": (5.0e4, 2.0e6),
    "tyre_damping_N_s_m": (0.0, 5.0e3),
    "gravity_m_s2": (9.7, 9.9),
}
#: The tyre's largest plausible static deflection, m (the default corner: 20 mm).
MAX_STATIC_TYRE_DEFLECTION_M = 0.06


@dataclass(frozen=True)
class QuarterCarParams:
    """One corner of a mid-size passenger car.

    A 1600 kg car with 180 kg of unsprung mass gives about 400 kg sprung and
    45 kg unsprung per corner; a 205/55 R16 tyre at 2.2 bar has a vertical
    rate of about 220 kN/m and little damping (Gillespie, *Fundamentals of
    Vehicle Dynamics*, ch. 5; Jazar, *Vehicle Dynamics*, ch. 14).
    """

    sprung_mass_kg: float = 400.0
    unsprung_mass_kg: float = 45.0
    tyre_stiffness_N_m: float = 220e3
    tyre_damping_N_s_m: float = 150.0
    gravity_m_s2: float = GRAVITY_M_S2

    def __post_init__(self) -> None:
        # plausible ranges for one corner of a road vehicle, from a small car to a light
        # truck: a value outside is a typing or unit error (220 N/m for 220 kN/m), refused
        v.check_dataclass(
            self,
            {
                "sprung_mass_kg": (v.in_range, *PLAUSIBLE["sprung_mass_kg"]),
                "unsprung_mass_kg": (v.in_range, *PLAUSIBLE["unsprung_mass_kg"]),
                "tyre_stiffness_N_m": (v.in_range, *PLAUSIBLE["tyre_stiffness_N_m"]),
                "tyre_damping_N_s_m": (v.in_range, *PLAUSIBLE["tyre_damping_N_s_m"]),
                "gravity_m_s2": (v.in_range, *PLAUSIBLE["gravity_m_s2"]),
            },
        )
        if self.static_tyre_deflection_m > MAX_STATIC_TYRE_DEFLECTION_M:
            raise ValueError(
                f"QuarterCarParams: the tyre's static deflection (sprung_mass_kg + "
                f"unsprung_mass_kg) g / tyre_stiffness_N_m = "
                f"{1e3 * self.static_tyre_deflection_m:.0f} mm must be at most "
                f"{1e3 * MAX_STATIC_TYRE_DEFLECTION_M:.0f} mm: a tyre too soft for its load"
            )

    @property
    def static_tyre_load_N(self) -> float:
        """Tyre load at rest, N."""
        return (self.sprung_mass_kg + self.unsprung_mass_kg) * self.gravity_m_s2

    @property
    def static_tyre_deflection_m(self) -> float:
        """Tyre deflection at rest, m."""
        return self.static_tyre_load_N / self.tyre_stiffness_N_m

    def wheel_hop_estimate_Hz(self, suspension_stiffness_N_m: float) -> float:
        """Uncoupled wheel-hop frequency ``sqrt((k_t + k_s) / m_u) / 2 pi``, Hz."""
        return math.sqrt(
            (self.tyre_stiffness_N_m + suspension_stiffness_N_m) / self.unsprung_mass_kg
        ) / (2 * math.pi)

    def body_mode_estimate_Hz(self, suspension_stiffness_N_m: float) -> float:
        """Uncoupled body frequency with suspension and tyre in series, Hz."""
        k = 1.0 / (1.0 / suspension_stiffness_N_m + 1.0 / self.tyre_stiffness_N_m)
        return math.sqrt(k / self.sprung_mass_kg) / (2 * math.pi)
