"""Which design model a model-based controller designs on, by its actuator.

The valve actuators (commanded in current) get the valve's regulating model
(:func:`controllers.design_model.design_model`), derived from the reduced valve or
identified from the full valve's describing functions
(:func:`controllers.design_validation.identify`); the force actuators the sealed strut
behind the force lag (:func:`controllers.design_model.force_design_model`). Kept apart
from both so that the model and its validation import neither each other nor this.
"""

from __future__ import annotations

from dataclasses import replace

from suspension.actuators import Actuator
from suspension.vehicle.corner import PlantParams

from .design_model import (
    IDENTIFIED_DEFAULT_CAR,
    RANDOM_IDENTIFIED_DEFAULT_CAR,
    DesignModel,
    design_model,
    force_design_model,
)
from .design_validation import identify
from .random_identification import identify_random

#: The valve's regulating models by ``regulation`` (:func:`design_model_for`).
REGULATIONS = ("derived", "identified", "random")


def design_model_for(actuator: Actuator, car: PlantParams, control_period_s: float,
                     regulation: str = "derived") -> DesignModel:  # fmt: skip
    """The design model of ``actuator`` in ``car``: by its capabilities' design family.

    ``regulation`` (valve actuators): ``"derived"``, the reduced valve's secant at
    :data:`E_TYP_PA` (module docstring), or ``"identified"``, its constants fitted to the
    full-valve car's describing functions (:func:`controllers.design_validation.identify`),
    or ``"random"``, fitted to its two-input H1 gains on ISO C at 20 m/s with a random
    current (:func:`controllers.random_identification.identify_random`). Each stored for
    the default car, identified on first use for another (10-45 s) and kept on disk
    (:func:`identified_constants`); an accumulator circuit's car on its steady rest supply,
    :meth:`SupplyParams.at_rest`.
    """
    if regulation not in REGULATIONS:
        raise ValueError(f"regulation must be one of {REGULATIONS}, got {regulation!r}")
    family = actuator.capabilities.design_model
    if family == "valve":
        if regulation == "derived":
            return design_model(car)
        if car == PlantParams():
            stored = {"identified": IDENTIFIED_DEFAULT_CAR,
                      "random": RANDOM_IDENTIFIED_DEFAULT_CAR}[regulation]  # fmt: skip
            return design_model(car, **stored)
        # identified as on a test bench, on a steady supply: an accumulator circuit at its
        # cut-out pressure (its swing between cut-in and cut-out is a disturbance the
        # controller meets on the road, not part of the valve's dynamics)
        at_rest = replace(car, supply=car.supply.at_rest())
        return design_model(car, **identified_constants(at_rest, regulation))
    if family == "force":
        lag = actuator.design_lag_s()
        return force_design_model(car, lag if lag > 0 else 0.5 * control_period_s)
    raise ValueError(f"the actuator {actuator.name!r} has no design model (its command sets "
                     f"{actuator.capabilities.commands}): a model-based controller cannot "
                     "design on it")  # fmt: skip


def identified_constants(car: PlantParams, regulation: str) -> dict[str, float]:
    """The six constants of ``regulation``'s identification of ``car`` (``"identified"``:
    :func:`~controllers.design_validation.identify`; ``"random"``:
    :func:`~controllers.random_identification.identify_random`), kept on disk
    (:func:`suspension.cache_dir`, keyed by the identification's sources and the car:
    another process, a worker or the next run reads them back instead of identifying again)."""
    import hashlib

    from suspension import cache_dir
    from suspension._artefacts import cached_json

    fit, module = {
        "identified": (identify, "controllers.design_validation"),
        "random": (identify_random, "controllers.random_identification"),
    }[regulation]
    key = hashlib.sha1(repr(car).encode()).hexdigest()[:20]
    path = cache_dir("design_identification", module) / f"{regulation}-{key}.json"
    return cached_json(path, lambda: fit(car), f"the {regulation} design model's constants")
