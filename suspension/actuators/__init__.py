"""Actuator models: one object per plant variant, all on the same strut, car, tyre and road.

========================  ================================================  =========
name                      what pushes on the car                            command
========================  ================================================  =========
``full_valve``            the seed paper's valve, every chamber (ROS2)      current, A
``reduced_valve``         its main stage, faster parts instantaneous (RK4)  current, A
``force_lag``             sealed strut + force actuator, 10 Hz lag (RK4)    force, N
``ideal_force``           sealed strut + force actuator, no lag (RK4)       force, N
``semi_active``           sealed strut + variable damper, 10 ms lag (RK4)   damping, N s/m
========================  ================================================  =========

:func:`make_actuator` turns a name (or a model object) into a model. A new
actuator is one module with a subclass of :class:`~.base.Actuator` and one
line in :data:`ACTUATORS`.
"""

from __future__ import annotations

import inspect

from .base import Actuator, Capabilities, Command, Realiser
from .force_lag import ForceLag
from .full_valve import FullValve
from .ideal_force import IdealForce
from .reduced_valve import ReducedValve
from .semi_active import SemiActive

#: Actuator models by name.
ACTUATORS: dict[str, type[Actuator]] = {
    "full_valve": FullValve,
    "reduced_valve": ReducedValve,
    "force_lag": ForceLag,
    "ideal_force": IdealForce,
    "semi_active": SemiActive,
}


def make_actuator(actuator: str | Actuator, **parameters: float) -> Actuator:
    """The model of ``actuator``: a model object itself, or a name of :data:`ACTUATORS`
    with its parameters, given as keywords or in the name as ``name:key=value,key=value``
    (``semi_active:c_max_N_s_m=3000``); an unknown name or parameter is a ValueError that
    names the valid ones."""
    if isinstance(actuator, Actuator):
        if parameters:
            raise ValueError(f"parameters {sorted(parameters)} given for a model object; set "
                             "them on the object")  # fmt: skip
        return actuator
    if not isinstance(actuator, str):
        raise ValueError(f"actuator must be one of {sorted(ACTUATORS)} or an Actuator object, "
                         f"got {actuator!r}")  # fmt: skip
    name, _, given = actuator.partition(":")
    if name not in ACTUATORS:
        raise ValueError(
            f"actuator must be one of {sorted(ACTUATORS)} or an Actuator object, got {actuator!r}"
        )
    kw = dict(parameters)
    for item in filter(None, given.split(",")):
        key, eq, value = item.partition("=")
        try:
            kw[key.strip()] = float(value)
        except ValueError:
            raise ValueError(f"actuator {actuator!r}: {item!r} must be key=number") from None
        if not eq:
            raise ValueError(f"actuator {actuator!r}: {item!r} must be key=number")
    cls = ACTUATORS[name]
    allowed = [p for p in inspect.signature(cls).parameters if p != "self"]
    bad = sorted(set(kw) - set(allowed))
    if bad:
        raise ValueError(f"actuator {name}: unknown parameter(s) {bad}; it takes {allowed}")
    return cls(**kw)


__all__ = ["ACTUATORS", "Actuator", "Capabilities", "Command", "Realiser", "make_actuator"]
