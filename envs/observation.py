"""The observation contract of every ActiveSuspension environment: slots, scales, clip.

Controllers read observations through this module (``controllers.base.Sensors``),
not through the env's engine. Observation, normalised and clipped to
+-:data:`OBS_CLIP`, in order:

=======================  =============================================  ============
slot                     signal                                         scale
=======================  =============================================  ============
``body_accel``           body acceleration (accelerometer)              5 m/s^2
``travel``               suspension travel (+ rebound)                  0.08 m
``travel_rate``          its rate                                       1 m/s
``strut_pressure``       strut pressure less the static one             3 MPa
``actuator_state``       the actuator's own state (coil current, or     as the action
                         actuator force), normalised as the action
``last_action``          the action held over the last period           1
``body_velocity_est``    leaky integral of the measured accel           0.5 m/s
``travel_lowpass``       measured travel, first-order low-pass (1 s)    0.08 m
``travel_integral``      leaky integral of the measured travel (5 s)    0.4 m s
=======================  =============================================  ============

The last two are what a controller's memory holds (the height hold's integral, the
ECU's ride-height error): with them a memoryless policy can hold the ride height.

then ``preview_points`` road elevations ahead (less the one under the tyre,
over :data:`PREVIEW_SCALE_M`) if ``preview_s > 0``, then the full state less
its rest value over the actuator's state scale if ``full_state``.
"""

from __future__ import annotations

import math
from enum import IntEnum

import numpy as np
from numba import njit

OBS_NAMES = (
    "body_accel",
    "travel",
    "travel_rate",
    "strut_pressure",
    "actuator_state",
    "last_action",
    "body_velocity_est",
    "travel_lowpass",
    "travel_integral",
)
N_SENSOR_OBS = len(OBS_NAMES)
#: Slot of each named sensor observation.
OBS_SLOT = {name: k for k, name in enumerate(OBS_NAMES)}
#: The same slots for compiled code (``OBS.TRAVEL``...), generated from :data:`OBS_NAMES`.
OBS = IntEnum("OBS", [(name.upper(), k) for k, name in enumerate(OBS_NAMES)])
OBS_CLIP = 10.0
ACCEL_SCALE_M_S2 = 5.0
TRAVEL_SCALE_M = 0.08
TRAVEL_RATE_SCALE_M_S = 1.0
PRESSURE_SCALE_PA = 3e6
VELOCITY_SCALE_M_S = 0.5
TRAVEL_INTEGRAL_SCALE_M_S = 0.4
#: Time constants of the travel's low-pass and of its leaky integral, s.
TRAVEL_LOWPASS_TAU_S = 1.0
TRAVEL_INTEGRAL_TAU_S = 5.0
#: Physical value of one unit of each normalised sensor observation.
SENSOR_SCALES = {
    "body_accel": ACCEL_SCALE_M_S2,
    "travel": TRAVEL_SCALE_M,
    "travel_rate": TRAVEL_RATE_SCALE_M_S,
    "strut_pressure": PRESSURE_SCALE_PA,
    "body_velocity_est": VELOCITY_SCALE_M_S,
    "travel_lowpass": TRAVEL_SCALE_M,
    "travel_integral": TRAVEL_INTEGRAL_SCALE_M_S,
}
#: Sensors that carry noise: accelerometer, travel, travel rate, pressure (their scales).
NOISY_SCALES = np.array(
    [ACCEL_SCALE_M_S2, TRAVEL_SCALE_M, TRAVEL_RATE_SCALE_M_S, PRESSURE_SCALE_PA]
)
#: Time constant of the ECU's leaky integrator for the body velocity, s.
VELOCITY_ESTIMATE_TAU_S = 1.0
PREVIEW_SCALE_M = 0.05


def checked_observations(observation, n_needed: int, who: str) -> tuple[np.ndarray, bool]:
    """``observation`` as a float (N, d) array and whether it was one (d,) observation.

    What every controller's ``predict`` takes: one observation ``(d,)`` or a batch
    ``(N, d)``, N >= 1, of finite real numbers, ``d >= n_needed`` (the slots ``who``
    reads: an env with preview or full state gives more, read from the front). Anything
    else is a ValueError that names ``who``, the shape and what it reads (a (9, 1)
    column, a (5,) slice, strings, NaN), never an IndexError from inside it.
    """
    o = np.asarray(observation)
    if o.dtype.kind not in "iuf":
        raise ValueError(f"{who}: observation must be real numbers, got dtype {o.dtype}")
    if o.ndim not in (1, 2) or o.shape[-1] < n_needed or (o.ndim == 2 and o.shape[0] == 0):
        raise ValueError(f"{who}: observation must be (d,) or (N, d) with N >= 1 and d >= "
                         f"{n_needed} (the slots it reads), got shape {o.shape}")  # fmt: skip
    o = o.astype(float)
    if not np.all(np.isfinite(o)):
        raise ValueError(f"{who}: observation must be finite (the env never gives NaN or inf)")
    return np.atleast_2d(o), o.ndim == 1


def checked_episode_start(episode_start, n: int, who: str) -> np.ndarray:
    """``episode_start`` (None, a bool or n of them) as an (n,) bool array; ValueError
    naming ``who`` otherwise."""
    if episode_start is None:
        return np.zeros(n, dtype=bool)
    e = np.asarray(episode_start)
    if e.dtype.kind not in "biuf" or e.size not in (1, n) or e.ndim > 1:
        raise ValueError(f"{who}: episode_start must be a bool or {n} of them (one per "
                         f"observation), got {e.shape} of {e.dtype}")  # fmt: skip
    return np.broadcast_to(e.astype(bool).reshape(-1), (n,)).copy()


@njit(cache=True)
def sense(
    accel_m_s2: float, travel_m: float, rate_m_s: float, strut_pressure_Pa: float,
    actuator_state: float, action: float, noise: np.ndarray, p_static_Pa: float,
    state_offset: float, state_gain: float, state_shift: float, dt_s: float,
    v_est: np.ndarray, memory: np.ndarray, obs: np.ndarray,
) -> None:  # fmt: skip
    """One car's sensor observation (slots :class:`OBS`), before the clip.

    ``noise`` holds this step's accelerometer, travel, travel-rate and pressure noise
    (physical units); ``v_est`` (one value) and ``memory`` (low-pass, integral) are the
    ECU's filter states, advanced here. The actuator's state is normalised as the action
    (``(state - offset) gain - shift``: :meth:`envs.action.ActionMap.state_normalisation`).
    """
    alpha = math.exp(-dt_s / VELOCITY_ESTIMATE_TAU_S)
    beta = math.exp(-dt_s / TRAVEL_LOWPASS_TAU_S)
    gamma = math.exp(-dt_s / TRAVEL_INTEGRAL_TAU_S)
    a_m = accel_m_s2 + noise[0]
    v_est[0] = alpha * v_est[0] + dt_s * a_m
    obs[OBS.BODY_ACCEL] = a_m / ACCEL_SCALE_M_S2
    obs[OBS.TRAVEL] = (travel_m + noise[1]) / TRAVEL_SCALE_M
    obs[OBS.TRAVEL_RATE] = (rate_m_s + noise[2]) / TRAVEL_RATE_SCALE_M_S
    obs[OBS.STRUT_PRESSURE] = (strut_pressure_Pa - p_static_Pa + noise[3]) / PRESSURE_SCALE_PA
    obs[OBS.ACTUATOR_STATE] = (actuator_state - state_offset) * state_gain - state_shift
    obs[OBS.LAST_ACTION] = action
    obs[OBS.BODY_VELOCITY_EST] = v_est[0] / VELOCITY_SCALE_M_S
    t_m = travel_m + noise[1]
    memory[0] = beta * memory[0] + (1.0 - beta) * t_m
    memory[1] = gamma * memory[1] + dt_s * t_m
    obs[OBS.TRAVEL_LOWPASS] = memory[0] / TRAVEL_SCALE_M
    obs[OBS.TRAVEL_INTEGRAL] = memory[1] / TRAVEL_INTEGRAL_SCALE_M_S


@njit(cache=True)
def clip_observation(obs: np.ndarray) -> None:
    """Clip one observation to +-:data:`OBS_CLIP` in place; a non-finite slot reads 0."""
    for j in range(obs.shape[0]):
        v = obs[j]
        if not math.isfinite(v):
            v = 0.0
        obs[j] = min(max(v, -OBS_CLIP), OBS_CLIP)
