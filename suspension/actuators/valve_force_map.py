"""What the two valve actuators share: their capabilities, their command's rules, and force
demand to solenoid current through the valve's static characteristic."""

from __future__ import annotations

import numpy as np

from suspension.reduced.valve import ReducedValveParams
from suspension.vehicle.corner import PlantParams

from .base import Actuator, Capabilities, Command, Realiser

#: The valves' default delta-action range about the static current, A.
DEFAULT_DELTA_CURRENT_A = 0.25
#: The chatter term's reference change of the current over one period, A.
CHATTER_REF_A = 0.01


class ValveForceMap(Realiser):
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
        self.passive_command = self.rest_command

    def realise(self, force_N: np.ndarray, travel_rate_m_s=None) -> np.ndarray:
        p = self.p_static_Pa + np.asarray(force_N, dtype=float) / self.area_m2
        return np.clip(self._rv.current_for_pressure_A(p), self.command.low, self.command.high)


class PressureValve(Actuator):
    """A valve actuator: its command a current that sets the strut pressure (the seed's valve,
    full or reduced)."""

    capabilities = Capabilities(commands="pressure", supplies_power=True, design_model="valve")

    def default_delta(self, params: PlantParams) -> float:
        return DEFAULT_DELTA_CURRENT_A

    def command_step_reference(self, params: PlantParams) -> float:
        return CHATTER_REF_A
