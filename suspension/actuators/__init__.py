"""Actuator models: one object per plant variant, all on the same strut, car, tyre and road.

========================  ================================================  =========
name                      what pushes on the car                            command
========================  ================================================  =========
``full_valve``            the seed paper's valve, every chamber (ROS2)      current, A
``reduced_valve``         its main stage, faster parts instantaneous (RK4)  current, A
``force_lag``             sealed strut + force actuator, 10 Hz lag (RK4)    force, N
``ideal_force``           sealed strut + force actuator, no lag (RK4)       force, N
========================  ================================================  =========

:func:`make_actuator` turns a name (or a model object) into a model. A new
actuator is one module with a subclass of :class:`~.base.Actuator` and one
line in :data:`ACTUATORS`.
"""

from __future__ import annotations

from .base import Actuator, Command, ForceMap
from .force_lag import ForceLag
from .full_valve import FullValve
from .ideal_force import IdealForce
from .reduced_valve import ReducedValve

#: Actuator models by name.
ACTUATORS: dict[str, type[Actuator]] = {
    "full_valve": FullValve,
    "reduced_valve": ReducedValve,
    "force_lag": ForceLag,
    "ideal_force": IdealForce,
}


def make_actuator(actuator: str | Actuator) -> Actuator:
    """The model of ``actuator``: a name of :data:`ACTUATORS` or a model object itself."""
    if isinstance(actuator, Actuator):
        return actuator
    if isinstance(actuator, str) and actuator in ACTUATORS:
        return ACTUATORS[actuator]()
    raise ValueError(
        f"actuator must be one of {sorted(ACTUATORS)} or an Actuator object, got {actuator!r}"
    )


__all__ = ["ACTUATORS", "Actuator", "Command", "ForceMap", "make_actuator"]
