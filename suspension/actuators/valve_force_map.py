"""Force demand to solenoid current through the valve's static characteristic."""

from __future__ import annotations

import numpy as np

from suspension.reduced.valve import ReducedValveParams
from suspension.vehicle.plant import PlantParams

from .base import Command, ForceMap


class ValveForceMap(ForceMap):
    """Desired strut force to current through the valve's static characteristic.

    The characteristic is the blocked-port set pressure against current of
    the full valve (the table of :class:`~suspension.reduced.valve.ReducedValveParams`,
    Newton steady states of the full model), inverted on its rising part: the
    current whose set pressure is ``p_static + F / A_piston``.
    """

    def __init__(self, params: PlantParams, command: Command,
                 reduced_valve: ReducedValveParams | None = None) -> None:  # fmt: skip
        self.command = command
        self._rv = (
            reduced_valve if reduced_valve is not None else ReducedValveParams.from_full(params)
        )
        self.p_static_Pa = params.static_pressure_Pa
        self.area_m2 = params.strut.piston_area_m2
        self.rest_command = float(self._rv.current_for_pressure_A(self.p_static_Pa))

    def command_for_force(self, force_N: np.ndarray) -> np.ndarray:
        p = self.p_static_Pa + np.asarray(force_N, dtype=float) / self.area_m2
        return np.clip(self._rv.current_for_pressure_A(p), self.command.low, self.command.high)
