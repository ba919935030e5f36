"""One corner's parameters: valve, supply, strut and quarter car (:class:`PlantParams`).

The container every actuator, env and controller reads the car from; validated
where it enters (the static strut pressure between the sphere's precharge and the
relief valve's cracking pressure).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from suspension import _validate as v
from suspension.valve.params import ValveParams, _is
from suspension.valve.supply import SupplyParams
from suspension.vehicle.quarter_car import QuarterCarParams
from suspension.vehicle.strut import StrutParams


@dataclass(frozen=True)
class PlantParams:
    """All parameters of one corner: valve, supply, strut, car."""

    valve: ValveParams = field(default_factory=ValveParams.seed_paper)
    #: a production slow-active corner's pressure-compensated pump (the rig keeps the
    #: paper's fixed pump: :class:`~suspension.rig.test_rig.RigParams`)
    supply: SupplyParams = field(default_factory=SupplyParams.production)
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
