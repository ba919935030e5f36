"""What every actuator model declares, and what the simulator and the controllers ask of it.

An actuator model (:class:`Actuator`) is one plant variant: the same strut,
quarter car, tyre and road with a different way of pushing on them. It
declares its state layout (named slots), its command (name, unit, range),
its compiled kernel (how to advance ``B`` cars over a control period and
where it wants the road sampled), its output map (slots of
:class:`~suspension.vehicle.layout.Y`), its rest state, what it can do
(:class:`Capabilities`: what its command sets, whether it supplies power, its design
model's family) and how a controller's force demand becomes its command
(:class:`Realiser`, from the demand and the strut's rate).
:class:`~suspension.simulator.BatchSimulator` drives any of them; nothing
above this layer tests which one it has.

A new actuator is one module with a subclass of :class:`Actuator` and one
line in :data:`suspension.actuators.ACTUATORS`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import ClassVar, Literal

import numpy as np

from suspension.vehicle.corner import PlantParams

RoadSampling = Literal["midpoint", "half_step"]


@dataclass(frozen=True)
class Command:
    """What an actuator is commanded in: name, SI unit and range.

    The environments' action is this range normalised to [-1, 1]
    (:meth:`from_action`, :meth:`to_action`: the one home of that scaling).
    """

    name: str  #: "current" or "force"
    unit: str  #: "A" or "N"
    low: float
    high: float

    def __post_init__(self) -> None:
        if not (np.isfinite(self.low) and np.isfinite(self.high) and self.low < self.high):
            raise ValueError(
                f"Command {self.name!r}: need finite low < high, got [{self.low}, {self.high}]"
            )

    def from_action(self, action: np.ndarray | float) -> np.ndarray:
        """The command of a normalised action (-1: ``low``, +1: ``high``)."""
        a = np.asarray(action, dtype=float)
        return self.low + 0.5 * (a + 1.0) * (self.high - self.low)

    def to_action(self, command: np.ndarray | float) -> np.ndarray:
        """The normalised action of a command, clipped to [-1, 1]."""
        c = np.asarray(command, dtype=float)
        return np.clip(2.0 * (c - self.low) / (self.high - self.low) - 1.0, -1.0, 1.0)


@dataclass(frozen=True)
class Capabilities:
    """What an actuator can do: what the controllers ask of it, never its name or unit.

    ``commands`` is what its command sets: ``"pressure"`` (a current that sets the strut
    pressure: the valves), ``"force"`` (a force beside the strut) or ``"damping"`` (a
    damping coefficient beside the strut). ``supplies_power``: it can put energy into the
    suspension (False: it can only dissipate, as a damper, and cannot hold a ride height).
    ``design_model``: the family of linear model the model-based controllers design on
    (``"valve"``: the regulating valve; ``"force"``: the sealed strut behind a first-order
    force lag, :meth:`Actuator.design_lag_s`), or None if it has none.
    ``sealed_at_rest``: commanded nothing, its plant is the sealed strut (the conventional
    car), which the ``sealed`` baseline runs on.
    """

    commands: Literal["pressure", "force", "damping"]
    supplies_power: bool
    design_model: Literal["valve", "force"] | None
    sealed_at_rest: bool = False


class Realiser(ABC):
    """How an actuator realises a controller's strut-force demand (N, more than at rest).

    ``realise(force_N, travel_rate_m_s)`` gives the command, in range, that comes
    nearest to the demand with the strut moving at ``travel_rate_m_s`` (a damper can only
    oppose the motion; a valve or a force actuator ignores the rate).
    """

    command: Command
    #: the command that holds the car at rest on a level road
    rest_command: float
    #: the command of the passive car (what ``passive`` holds); the rest command by default
    passive_command: float

    @abstractmethod
    def realise(self, force_N: np.ndarray, travel_rate_m_s: np.ndarray) -> np.ndarray:
        """The command that comes nearest to ``force_N`` more than at rest (in range)."""

    def action(self, command: np.ndarray) -> np.ndarray:
        """Normalised action of a command."""
        return self.command.to_action(command)


class Actuator(ABC):
    """One plant variant as a model object: layout, kernel, outputs, rest, capabilities and
    the realiser of a controller's force demand."""

    #: registry name (:data:`suspension.actuators.ACTUATORS`)
    name: ClassVar[str]
    #: names of the state slots, in order
    state_names: ClassVar[tuple[str, ...]]
    #: physics step the kernel is accurate at, s
    default_step_s: ClassVar[float]
    #: where :meth:`advance` wants the road: step midpoints (n samples) or every half
    #: step from the start to the end of the period (2 n + 1 samples)
    road_sampling: ClassVar[RoadSampling]
    #: what it can do (the controllers and the benchmark ask this, never the name)
    capabilities: ClassVar[Capabilities]

    def slot(self, name: str) -> int:
        """Index of the state slot ``name``; KeyError naming the slots if there is none."""
        try:
            return self.state_names.index(name)
        except ValueError:
            raise KeyError(f"{self.name} has no state {name!r}; its states: "
                           f"{list(self.state_names)}") from None  # fmt: skip

    @property
    def n_states(self) -> int:
        return len(self.state_names)

    @abstractmethod
    def command(self, params: PlantParams) -> Command:
        """The actuator's command in the car ``params``."""

    @abstractmethod
    def pack(self, params: PlantParams) -> tuple[np.ndarray, ...]:
        """The per-car parameter arrays its kernel takes, for the car ``params``."""

    @abstractmethod
    def rest(self, params: PlantParams) -> tuple[np.ndarray, float]:
        """``(state, command)`` at rest on a level road, car levelled."""

    def parked(self, params: PlantParams, filled_for: PlantParams) -> tuple[np.ndarray, float]:
        """``(state, command)`` of car ``params`` parked on a level road, its strut filled for
        the car ``filled_for`` (the design car: a payload it was not filled for).

        An actuator that supplies its strut's oil (a valve) parks any car levelled at its own
        rest, as :meth:`rest` (holding it there under the design car's command is the
        controller's job); one whose strut is sealed parks it where its gas spring, filled
        for ``filled_for``, carries it (:class:`~.force_lag.BesideSealedStrut`).
        """
        return self.rest(params)

    @abstractmethod
    def advance(self, y: np.ndarray, command: np.ndarray, road_m: np.ndarray,
                road_rate_m_s: np.ndarray, packed: tuple[np.ndarray, ...], h: float,
                t0: np.ndarray, status: np.ndarray, serial: bool) -> None:  # fmt: skip
        """Advance ``B`` cars in place over the road samples (the kernel call).

        ``packed`` holds :meth:`pack`'s arrays stacked over cars, (B, k) each.
        """

    @abstractmethod
    def outputs(self, y: np.ndarray, command: np.ndarray, road_m: np.ndarray,
                road_rate_m_s: np.ndarray, packed: tuple[np.ndarray, ...],
                out: np.ndarray, serial: bool = True) -> None:  # fmt: skip
        """Fill ``out`` (B, N_OUTPUTS), slots :class:`~suspension.vehicle.layout.Y`, for every car.

        ``serial``: on the calling thread (else threaded, where the model has that).
        """

    @abstractmethod
    def state_scale(self) -> np.ndarray:
        """Typical excursion of each state from rest (for a normalised full-state observation)."""

    @abstractmethod
    def realiser(self, params: PlantParams) -> Realiser:
        """How this actuator realises a controller's force demand in the car ``params``."""

    def default_delta(self, params: PlantParams) -> float:
        """The env's default delta-action range about the rest command (half the span)."""
        c = self.command(params)
        return 0.5 * (c.high - c.low)

    def command_step_reference(self, params: PlantParams) -> float:
        """The reference change of the command over one period (the chatter term's unit):
        2 % of the span by default."""
        c = self.command(params)
        return 0.02 * (c.high - c.low)

    def design_lag_s(self) -> float:
        """The force lag of a ``"force"`` design model, s (0: none)."""
        return 0.0

    def prepare(self) -> None:  # noqa: B027 (an actuator with nothing to prepare needs nothing)
        """Compile or load what the kernel needs (first use); a no-op once done."""

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"
