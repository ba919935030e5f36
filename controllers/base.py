"""What every controller shares: stable-baselines3's ``predict`` and a ``reset``.

A controller maps observations of an ActiveSuspension env (scalar ``(d,)`` or
batched ``(N, d)``) to normalised actions, exactly as a trained SB3 policy
does, so that ``stable_baselines3.common.evaluation.evaluate_policy`` runs it.
It is built from the env's configuration (:class:`envs.config.EnvConfig`) and
the plant model, never from an env's private attributes; :class:`Sensors`
undoes the observation's normalisation (:mod:`envs.core`).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from envs.config import EnvConfig
from envs.core import OBS_NAMES, PRESSURE_SCALE_PA, SENSOR_SCALES
from suspension.plant_model import Plant
from suspension.reduced_valve import ReducedValveParams

_SLOT = {name: k for k, name in enumerate(OBS_NAMES)}


@dataclass
class Sensors:
    """The physical sensor signals of a batch of observations (each shape (N,))."""

    body_accel_m_s2: np.ndarray
    travel_m: np.ndarray
    travel_rate_m_s: np.ndarray
    pressure_dev_Pa: np.ndarray  # strut pressure less the static one
    coil_current_A: np.ndarray
    body_velocity_m_s: np.ndarray

    @classmethod
    def from_obs(cls, obs: np.ndarray, rated_A: float) -> Sensors:
        o = np.atleast_2d(np.asarray(obs, dtype=float))

        def get(name: str) -> np.ndarray:
            return o[:, _SLOT[name]] * SENSOR_SCALES[name]

        return cls(
            body_accel_m_s2=get("body_accel"),
            travel_m=get("travel"),
            travel_rate_m_s=get("travel_rate"),
            pressure_dev_Pa=o[:, _SLOT["strut_pressure"]] * PRESSURE_SCALE_PA,
            coil_current_A=0.5 * (o[:, _SLOT["coil_current"]] + 1.0) * rated_A,
            body_velocity_m_s=get("body_velocity_est"),
        )


class ValveMap:
    """Desired strut force to solenoid current through the valve's static characteristic.

    The characteristic is the blocked-port set pressure against current of
    the full valve (the table of :class:`~suspension.reduced_valve.ReducedValveParams`,
    Newton steady states of the full model), inverted on its rising part: the
    current whose set pressure is ``p_static + F / A_piston``.
    """

    def __init__(self, plant: Plant) -> None:
        self._rv = ReducedValveParams.from_full(plant.params)
        self._i, self._p = self._rv.rising_table()
        self.p_static_Pa = plant.params.static_pressure_Pa
        self.area_m2 = plant.params.strut.piston_area_m2
        self.rated_A = plant.params.valve.solenoid.rated_current_A
        self.static_current_A = float(self._rv.current_for_pressure_A(self.p_static_Pa))

    def current_for_force(self, force_N: np.ndarray) -> np.ndarray:
        """Current (A) whose set pressure makes the strut push ``force_N`` more than at rest."""
        p = self.p_static_Pa + np.asarray(force_N, dtype=float) / self.area_m2
        return self._rv.current_for_pressure_A(p)

    def action(self, current_A: np.ndarray) -> np.ndarray:
        """Normalised action of a current."""
        return np.clip(2.0 * np.asarray(current_A) / self.rated_A - 1.0, -1.0, 1.0)


class Controller(ABC):
    """A classical controller with stable-baselines3's policy interface."""

    def __init__(self, config: EnvConfig | None = None, plant: Plant | None = None) -> None:
        self.config = config if config is not None else EnvConfig()
        self.plant = plant if plant is not None else Plant()
        self.valve = ValveMap(self.plant)
        self.dt = self.config.control_period_s

    @abstractmethod
    def act(self, sensors: Sensors, episode_start: np.ndarray) -> np.ndarray:
        """Currents (A, shape (N,)) for a batch of sensor readings."""

    def reset(self) -> None:  # noqa: B027 (a controller without state needs none)
        """Forget any internal state (estimators, integrators)."""

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        """Actions for observations, as ``stable_baselines3`` policies give them."""
        obs = np.asarray(observation, dtype=float)
        single = obs.ndim == 1
        o = np.atleast_2d(obs)
        starts = (
            np.zeros(o.shape[0], dtype=bool)
            if episode_start is None
            else np.broadcast_to(np.asarray(episode_start, dtype=bool), (o.shape[0],))
        )
        sensors = Sensors.from_obs(o, self.valve.rated_A)
        current = self.act(sensors, starts)
        action = self.valve.action(current).astype(np.float32).reshape(-1, 1)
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
