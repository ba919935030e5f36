"""What every controller shares: stable-baselines3's ``predict`` and a ``reset``.

A controller maps observations of an ActiveSuspension env (scalar ``(d,)`` or
batched ``(N, d)``) to normalised actions, exactly as a trained SB3 policy
does, so that ``stable_baselines3.common.evaluation.evaluate_policy`` runs it.
It is built from the env's configuration (:class:`envs.config.EnvConfig`: its
actuator and car), never from an env's private attributes; :class:`Sensors`
undoes the observation's normalisation (:mod:`envs.observation`). A
controller asks for a strut force; the actuator's own map
(:meth:`~suspension.actuators.base.Actuator.realiser`: the valve's static
characteristic for the valves, the identity for the force actuators, the clipped
damping for a damper) turns it into the actuator's command. A controller declares what
it needs of the actuator (:attr:`Controller.requires`: capabilities, never names or
units); built for an actuator without them it refuses, naming both (:func:`unmet`).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from envs.action import ActionMap
from envs.config import EnvConfig
from envs.observation import (
    N_SENSOR_OBS,
    OBS_SLOT,
    PRESSURE_SCALE_PA,
    SENSOR_SCALES,
    checked_episode_start,
    checked_observations,
)
from suspension.actuators import Actuator, Realiser, make_actuator
from suspension.vehicle.corner import PlantParams

#: A car counts as levelled when its mean travel after 5 s lies within this of zero, m.
LEVELLED_WITHIN_M = 0.005


@dataclass
class Sensors:
    """The physical sensor signals of a batch of observations (each shape (N,))."""

    body_accel_m_s2: np.ndarray
    travel_m: np.ndarray
    travel_rate_m_s: np.ndarray
    pressure_dev_Pa: np.ndarray  # strut pressure less the static one
    #: the actuator's own state in its command's unit (coil current A, or force N)
    actuator_state: np.ndarray
    body_velocity_m_s: np.ndarray
    #: the measured travel low-passed (1 s) and its leaky integral (5 s), m and m s
    travel_lowpass_m: np.ndarray
    travel_integral_m_s: np.ndarray

    @classmethod
    def from_obs(cls, obs: np.ndarray, action_map: ActionMap, rest_command: float) -> Sensors:
        """Decode observations; the actuator state as :mod:`envs.action` normalises it."""
        o = np.atleast_2d(np.asarray(obs, dtype=float))

        def get(name: str) -> np.ndarray:
            return o[:, OBS_SLOT[name]] * SENSOR_SCALES[name]

        return cls(
            body_accel_m_s2=get("body_accel"),
            travel_m=get("travel"),
            travel_rate_m_s=get("travel_rate"),
            pressure_dev_Pa=o[:, OBS_SLOT["strut_pressure"]] * PRESSURE_SCALE_PA,
            actuator_state=action_map.to_command(o[:, OBS_SLOT["actuator_state"]], rest_command),
            body_velocity_m_s=get("body_velocity_est"),
            travel_lowpass_m=get("travel_lowpass"),
            travel_integral_m_s=get("travel_integral"),
        )


#: What a controller can need of an actuator: each a test of its capabilities and the
#: words of a refusal.
REQUIREMENTS = {
    "design_model": (lambda c: c.design_model is not None, "a linear design model"),
    "supplies_power": (lambda c: c.supplies_power, "to supply power"),
    "sealed_at_rest": (lambda c: c.sealed_at_rest, "the sealed strut's plant at rest"),
}
#: What an actuator's command can set (``Capabilities.commands``): an agent needs the one it
#: was trained on (``commands_<what>``), its action meaning nothing else.
COMMAND_KINDS = ("pressure", "force", "damping")
REQUIREMENTS |= {f"commands_{k}": (lambda c, k=k: c.commands == k, f"a command that sets {k}")
                 for k in COMMAND_KINDS}  # fmt: skip


def unmet(name: str, requires, actuator: Actuator | str, runs_on: str | None = None) -> str:
    """Why controller ``name``, needing ``requires``, cannot drive ``actuator`` ("" if it
    can): a message that names both."""
    model = make_actuator(actuator)
    caps = model.capabilities
    missing = [REQUIREMENTS[r][1] for r in requires if not REQUIREMENTS[r][0](caps)]
    if not missing:
        return ""
    hint = f" (run it on {runs_on!r})" if runs_on else ""
    return (
        f"{name} needs {' and '.join(missing)}; the actuator {model.name!r} (its command "
        f"sets {caps.commands}) has none{hint}"
    )


class Controller(ABC):
    """A classical controller with stable-baselines3's policy interface."""

    #: its name in the registry (messages name it)
    name = "controller"
    #: observation slots it reads (an env with preview or full state gives more)
    observation_slots = N_SENSOR_OBS
    #: what it needs of the actuator, among :data:`REQUIREMENTS`
    requires: tuple[str, ...] = ()
    #: whether it holds the ride height of a car heavier than the one it is designed for,
    #: with nothing but its sensors (the env levels no car: ``EnvConfig.design_car``).
    #: Measured, not assumed: ``tests/test_levelling.py`` drives every controller on the
    #: full valve with 25 % more sprung mass over ISO C at 20 m/s, and those that say so
    #: keep their mean travel after 5 s within :data:`LEVELLED_WITHIN_M` and end no run
    #: early, those that do not fail to
    levels_payload: bool = False

    def __init__(self, config: EnvConfig | None = None) -> None:
        self.config = config if config is not None else EnvConfig()
        #: the car it is designed for: what its ECU knows (EnvConfig.design_params)
        self.car: PlantParams = self.config.design_params
        self.actuator = make_actuator(self.config.actuator)
        runs_on = getattr(self, "runs_on_actuator", None)
        why = unmet(self.name, self.requires, self.actuator, runs_on)
        if why:
            raise ValueError(why)
        self.realiser: Realiser = self.actuator.realiser(self.car)
        self.command = self.realiser.command
        self.dt = self.config.control_period_s
        c = self.config
        self.action_map = ActionMap.for_command(self.command, c.action_mode, c.delta_range,
                                                self.actuator.default_delta(self.car))  # fmt: skip
        #: the design car's rest command (what a delta action is an offset from)
        self.rest_command = float(self.actuator.rest(self.car)[1])

    def command_for_current_share(self, current_A: float) -> float:
        """``current_A`` as the same share of this actuator's command range as it is of the
        valve's rated current (the command unit: A on a valve, N on a force actuator); a
        weight stated in current means the same on every actuator."""
        rated = self.car.valve.solenoid.rated_current_A
        return current_A / rated * (self.command.high - self.command.low)

    @abstractmethod
    def act(self, sensors: Sensors, episode_start: np.ndarray) -> np.ndarray:
        """Commands (the actuator's unit, shape (N,)) for a batch of sensor readings."""

    def reset(self) -> None:  # noqa: B027 (a controller without state needs none)
        """Forget any internal state (estimators, integrators)."""

    #: whether its estimator propagates the command it gave (as ``self._u``, less the design
    #: model's rest command): then :meth:`applied` must tell it another one
    propagates_command: bool = False

    def applied(self, action) -> None:
        """The normalised actions actually sent this period (shape ``(N,)`` or ``(N, 1)``),
        where something outside the controller changed its own (a residual agent adds to
        them: :mod:`controllers.rl.residual`). A controller whose estimator propagates its own
        command (:attr:`propagates_command`: lqr, lqg and their heirs) propagates these
        instead; one without such state ignores them."""
        if not self.propagates_command:
            return
        a = np.asarray(action, dtype=float).reshape(-1)
        if a.shape != self._u.shape:
            raise ValueError(f"{self.name}: applied() got {a.size} actions for the "
                             f"{self._u.size} cars of its last predict()")  # fmt: skip
        command = np.clip(self.action_map.to_command(a, self.rest_command), self.command.low,
                          self.command.high)  # fmt: skip
        self._u = command - self.model.rest_command

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        """Actions for observations, as ``stable_baselines3`` policies give them."""
        o, single = checked_observations(observation, self.observation_slots, self.name)
        starts = checked_episode_start(episode_start, o.shape[0], self.name)
        sensors = Sensors.from_obs(o, self.action_map, self.rest_command)
        command = self.act(sensors, starts)
        action = self.action_map.to_action(command, self.rest_command)
        action = action.astype(np.float32).reshape(-1, 1)
        return (action[0] if single else action), state


class HeightHold:
    """Ride height by slow feedback of the measured travel (a pressure valve holds no height).

    ``F = -k (travel) - k_i integral(travel)``: weak and slow (a corner
    frequency well below the body's 1.2 Hz), so it leaves the ride to the
    controller it is added to. One state per car.
    """

    def __init__(self, stiffness_N_m: float = 4e3, integral_N_m_s: float = 2e3) -> None:
        self.k, self.ki = stiffness_N_m, integral_N_m_s
        self._integral = np.zeros(0)

    def force(self, travel_m: np.ndarray, episode_start: np.ndarray, dt: float) -> np.ndarray:
        if self._integral.shape != travel_m.shape:
            self._integral = np.zeros_like(travel_m)
        self._integral[episode_start] = 0.0
        self._integral += travel_m * dt
        return -self.k * travel_m - self.ki * self._integral

    def reset(self) -> None:
        self._integral = np.zeros(0)
