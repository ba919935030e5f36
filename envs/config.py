"""Configuration of the ActiveSuspension environments, validated where it enters.

Everything :func:`gymnasium.make` passes on arrives here as keywords; an
unknown keyword is a TypeError naming it, a bad value a ValueError naming the
parameter and the allowed range.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from suspension import _validate as v
from suspension.actuators import ACTUATORS, Actuator, make_actuator
from suspension.road import ISO8608_CLASSES, ROADS, Road, make_road
from suspension.vehicle.car_file import load_car
from suspension.vehicle.corner import PlantParams

from .action import ACTION_MODES, ActionMap

#: Default reward weights of the dimensionless terms of :mod:`envs.reward` (ride and handling
#: near 1 for passive on every road; travel and height near 0 for a car that holds its height
#: and its stops' margin). Chosen so that the return ranks policies as the benchmark does on
#: the env's default roads (``tests/test_reward.py``).
DEFAULT_REWARD_WEIGHTS: dict[str, float] = {
    "ride": 1.0,
    "handling": 0.2,
    "travel": 0.15,
    "height": 2.0,
    "power": 0.5,
    "chatter": 0.01,
    "travel_budget": 0.05,
}


#: The control period's range, s: 0.1 ms to 50 ms (an ECU's loop; 50 ms still resolves the
#: 2-6 Hz band, a 2 s period is a typing error).
CONTROL_PERIOD_RANGE_S = (1e-4, 0.05)
#: The smallest physics step, s (the full valve's default is 50 us).
MIN_PHYSICS_STEP_S = 1e-6
#: The longest episode, s (an hour; the env tabulates the episode's road and noise).
MAX_EPISODE_S = 3600.0
#: The longest sensor delay a config may ask for, s.
MAX_SENSOR_DELAY_S = 0.1


@dataclass(frozen=True)
class EnvConfig:
    """Everything that defines an ActiveSuspension task.

    Attributes
    ----------
    actuator : str or Actuator
        The plant variant (:mod:`suspension.actuators`): ``"full_valve"``,
        ``"reduced_valve"``, ``"force_lag"``, ``"ideal_force"``, or a model
        object (for its parameters, e.g. ``ForceLag(bandwidth_Hz=5.0)``).
    car : PlantParams, str or Path
        The car (strut, quarter car, supply), or a JSON/TOML file of one
        (:mod:`suspension.vehicle.car_file`); the default corner by default. The
        randomised fleet is drawn around it.
    design_car : PlantParams, str, Path or None
        The car the controller is designed for, what its ECU knows (:attr:`design_params`):
        its rest command is the reference a delta action is an offset from and the
        actuator-state observation is taken about, its static strut pressure the one the
        pressure observation is taken about. None (default): ``car``. A car driven that
        differs from it (a payload, a drawn car of the randomised fleet) is not levelled by
        the env: holding its ride height is the controller's job.
    road : str, Road or dict
        ``"random"``: an ISO 8608 road of a class drawn from ``road_classes``
        at a speed drawn uniformly from ``speed_range_m_s``, a fresh profile
        per episode. A road name of :data:`suspension.road.ROADS` with
        ``road_kwargs``, or a :class:`~suspension.road.Road` itself: the same
        road every episode.
    road_classes : tuple of str
        ISO 8608 classes of the random road.
    speed_range_m_s : tuple of float
        (low, high) speed of the random road, m/s.
    road_kwargs : dict
        Keywords of a named road.
    control_period_s : float
        Time between actions, s; a whole multiple of the physics step.
    physics_step_s : float or None
        Kernel step, s; None for the actuator model's default.
    episode_s : float
        Episode length, s (truncation).
    fade_in_s : float
        The road rises from level over the first this many seconds, s.
    vehicle_randomisation : float
        Relative spread (uniform, +-) of the tyre stiffness and the sphere's precharge
        about ``car``'s, drawn per episode; 0 for ``car`` itself.
    payload_randomisation : float
        Relative spread (uniform, +-) of the sprung mass about ``car``'s, drawn per
        episode (a payload and the static load it brings); 0 for ``car``'s.
    sensor_delay_s : float
        Every sensor reading (all sensor slots but the last action, which is the ECU's
        own) reaches the controller this late, s: a whole number of control periods,
        at most 0.1 s.
    sensor_noise : float
        Standard deviation of each sensor's noise as a fraction of its scale.
    preview_s : float
        Road preview horizon, s (0: none); ``preview_points`` samples of the
        road ahead are appended to the observation.
    preview_points : int
        Number of preview samples.
    full_state : bool
        Append the full, normalised physical state to the observation.
    reward_weights : dict
        Weights of the reward terms (``ride``, ``handling``, ``travel``, ``height``,
        ``power``, ``chatter``: :mod:`envs.reward`); missing ones take the defaults.
    comfort_band_m : float
        Suspension travel beyond which the travel term's steep part begins (the
        stops' margin), m.
    stop_impact_speed_m_s : float
        Terminate when the travel reaches a bump stop at more than this speed, m/s.
    max_lift_off_s : float
        Terminate when the tyre has been off the road longer than this, s.
    action_mode : str
        ``"delta"`` (default): the action is the command's offset from the car's rest
        command, ``delta_range`` per unit; ``"absolute"``: the command's whole range
        (:mod:`envs.action`).
    delta_range : float or None
        Half-range of the delta action in the command's unit (A or N); None for the
        default (0.25 A for the valves, the whole force limit for the force actuators).
    """

    actuator: Any = "full_valve"
    car: Any = field(default_factory=PlantParams)
    design_car: Any = None
    road: Any = "random"
    road_classes: tuple[str, ...] = ("A", "B", "C", "D")
    speed_range_m_s: tuple[float, float] = (10.0, 30.0)
    road_kwargs: dict = field(default_factory=dict)
    control_period_s: float = 0.01
    physics_step_s: float | None = None
    episode_s: float = 10.0
    fade_in_s: float = 0.5
    vehicle_randomisation: float = 0.0
    payload_randomisation: float = 0.0
    sensor_noise: float = 0.0
    sensor_delay_s: float = 0.0
    preview_s: float = 0.0
    preview_points: int = 5
    full_state: bool = False
    reward_weights: dict = field(default_factory=dict)
    comfort_band_m: float = 0.03
    stop_impact_speed_m_s: float = 0.5
    max_lift_off_s: float = 0.2
    action_mode: str = "delta"
    delta_range: float | None = None

    def __post_init__(self) -> None:
        if not (isinstance(self.actuator, Actuator) or self.actuator in ACTUATORS):
            make_actuator(self.actuator)  # a name with parameters; the error names the valid ones
        for name in ("car", "design_car"):
            value = getattr(self, name)
            if isinstance(value, (str, Path)):
                object.__setattr__(self, name, load_car(value))
            elif not (isinstance(value, PlantParams) or (name == "design_car" and value is None)):
                raise ValueError(
                    f"{name} must be a PlantParams or the path of a .json/.toml car file"
                    f"{' (or None: car)' if name == 'design_car' else ''}, "
                    f"got {type(value).__name__}"
                )
        if isinstance(self.road, str):
            if self.road != "random" and self.road not in ROADS:
                raise ValueError(
                    f"road must be 'random', a Road or one of {sorted(ROADS)}, got {self.road!r}"
                )
        elif not isinstance(self.road, Road):
            raise ValueError(f"road must be a str or a Road, got {type(self.road).__name__}")
        classes = tuple(self.road_classes)
        if not classes or any(c not in ISO8608_CLASSES for c in classes):
            raise ValueError(
                f"road_classes must be a non-empty tuple of {ISO8608_CLASSES}, got {classes}"
            )
        object.__setattr__(self, "road_classes", classes)
        sr = self.speed_range_m_s
        if isinstance(sr, (str, bytes)) or not hasattr(sr, "__len__") or len(sr) != 2:
            raise ValueError(f"speed_range_m_s must be a (low, high) pair in m/s, got {sr!r}")
        lo = v.finite("speed_range_m_s[0]", sr[0])
        hi = v.finite("speed_range_m_s[1]", sr[1])
        if not (0 < lo <= hi <= 60.0):
            raise ValueError(f"speed_range_m_s must satisfy 0 < low <= high <= 60, got {(lo, hi)}")
        object.__setattr__(self, "speed_range_m_s", (lo, hi))
        v.in_range("control_period_s", self.control_period_s, *CONTROL_PERIOD_RANGE_S)
        if self.physics_step_s is not None:
            v.in_range("physics_step_s", self.physics_step_s, MIN_PHYSICS_STEP_S,
                       CONTROL_PERIOD_RANGE_S[1])  # fmt: skip
        v.in_range("episode_s", self.episode_s, 0.0, MAX_EPISODE_S, lo_open=True)
        v.non_negative("fade_in_s", self.fade_in_s)
        v.in_range("vehicle_randomisation", self.vehicle_randomisation, 0.0, 0.3)
        v.in_range("payload_randomisation", self.payload_randomisation, 0.0, 0.5)
        v.in_range("sensor_delay_s", self.sensor_delay_s, 0.0, MAX_SENSOR_DELAY_S)
        delay_steps = self.sensor_delay_s / self.control_period_s
        if abs(delay_steps - round(delay_steps)) > 1e-9 * max(delay_steps, 1.0):
            raise ValueError(
                f"sensor_delay_s ({self.sensor_delay_s}) must be a whole multiple of "
                f"control_period_s ({self.control_period_s})"
            )
        v.in_range("sensor_noise", self.sensor_noise, 0.0, 1.0)
        v.in_range("preview_s", self.preview_s, 0.0, 2.0)
        if not isinstance(self.preview_points, int) or not 1 <= self.preview_points <= 50:
            raise ValueError(
                f"preview_points must be an integer in [1, 50], got {self.preview_points!r}"
            )
        if not isinstance(self.full_state, bool):
            raise ValueError(f"full_state must be a bool, got {self.full_state!r}")
        if not isinstance(self.reward_weights, dict):
            raise ValueError(
                f"reward_weights must be a dict of term -> weight, got {self.reward_weights!r}"
            )
        unknown = sorted(set(self.reward_weights) - set(DEFAULT_REWARD_WEIGHTS))
        if unknown:
            raise ValueError(
                f"reward_weights has unknown term(s) {unknown}; "
                f"terms are {sorted(DEFAULT_REWARD_WEIGHTS)}"
            )
        weights = DEFAULT_REWARD_WEIGHTS | {
            k: v.non_negative(f"reward_weights[{k!r}]", x) for k, x in self.reward_weights.items()
        }
        object.__setattr__(self, "reward_weights", weights)
        stops = min(self.car.strut.bump_travel_m, self.car.strut.rebound_travel_m)
        v.in_range("comfort_band_m", self.comfort_band_m, 0.0, stops, lo_open=True, hi_open=True)
        v.in_range("stop_impact_speed_m_s", self.stop_impact_speed_m_s, 0.0, 5.0, lo_open=True)
        v.in_range("max_lift_off_s", self.max_lift_off_s, 0.0, 10.0, lo_open=True)
        if not isinstance(self.road_kwargs, dict):
            raise ValueError(f"road_kwargs must be a dict, got {self.road_kwargs!r}")
        if self.road_kwargs and not (isinstance(self.road, str) and self.road in ROADS):
            raise ValueError(
                "road_kwargs are the keywords of a named road; with road="
                f"{self.road!r} they would be ignored: got {sorted(self.road_kwargs)} (the "
                "random road is set by road_classes and speed_range_m_s)"
            )
        if isinstance(self.road, str) and self.road in ROADS:
            make_road(self.road, **self.road_kwargs)  # unknown or bad keywords: named errors
        if self.physics_step_s is not None and self.physics_step_s > self.control_period_s:
            raise ValueError(
                f"physics_step_s must be at most control_period_s ({self.control_period_s} s), "
                f"got {self.physics_step_s}"
            )
        if self.fade_in_s > self.episode_s:
            raise ValueError(
                f"fade_in_s must be at most episode_s ({self.episode_s} s), got {self.fade_in_s}"
            )
        if isinstance(self.preview_points, bool):
            raise ValueError(
                f"preview_points must be an integer in [1, 50], got {self.preview_points!r}"
            )
        if self.action_mode not in ACTION_MODES:
            raise ValueError(f"action_mode must be one of {ACTION_MODES}, got {self.action_mode!r}")
        if self.delta_range is not None:
            v.positive("delta_range", self.delta_range)
            actuator = self.actuator if isinstance(self.actuator, Actuator) else make_actuator(
                self.actuator)  # fmt: skip
            design = self.design_params
            ActionMap.for_command(actuator.command(design), self.action_mode, self.delta_range,
                                  actuator.default_delta(design))  # fmt: skip
        n_steps = self.episode_s / self.control_period_s
        if abs(n_steps - round(n_steps)) > 1e-9 * n_steps:
            raise ValueError(
                f"episode_s ({self.episode_s}) must be a whole multiple of control_period_s "
                f"({self.control_period_s})"
            )

    @property
    def design_params(self) -> PlantParams:
        """The car the controller is designed for: ``design_car``, or ``car`` if None."""
        return self.design_car if self.design_car is not None else self.car

    @property
    def sensor_delay_steps(self) -> int:
        """Control periods by which the sensor readings lag."""
        return round(self.sensor_delay_s / self.control_period_s)

    @property
    def episode_steps(self) -> int:
        """Control steps per episode."""
        return round(self.episode_s / self.control_period_s)

    @classmethod
    def from_kwargs(cls, **kwargs: Any) -> EnvConfig:
        """Build from ``make``'s keywords; TypeError naming any unknown one."""
        allowed = {f.name for f in dataclasses.fields(cls)}
        if "valve_model" in kwargs:
            raise TypeError(
                "valve_model is gone: pass actuator='full_valve' or actuator='reduced_valve' "
                f"(or one of {sorted(ACTUATORS)})"
            )
        unknown = sorted(set(kwargs) - allowed)
        if unknown:
            raise TypeError(
                f"ActiveSuspension-v0 got unknown keyword(s) {unknown}; it takes {sorted(allowed)}"
            )
        return cls(**kwargs)
