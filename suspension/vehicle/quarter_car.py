"""Quarter-car parameters: the masses and the tyre of one corner."""

from __future__ import annotations

import math
from dataclasses import dataclass

from suspension import _validate as v

#: Standard gravity, m/s^2.
GRAVITY_M_S2 = 9.80665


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
        v.check_dataclass(
            self,
            {
                "sprung_mass_kg": (v.positive,),
                "unsprung_mass_kg": (v.positive,),
                "tyre_stiffness_N_m": (v.positive,),
                "tyre_damping_N_s_m": (v.non_negative,),
                "gravity_m_s2": (v.positive,),
            },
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
