"""LQR with a Kalman estimator on the sensors the env gives.

The gain is the continuous LQ gain (:func:`~controllers.conditioning.lq_gain`: scaled
and checked) on the design model (:mod:`~controllers.design_model`: the reduced valve
linearised in its regulating regime, coil and spool lags included), the estimator
:class:`~controllers.estimation.KalmanEstimator`, with the road velocity as the process
noise (white for ISO 8608 roads, its intensity that of the design road) and the env's sensors
(body acceleration, travel, travel rate, strut pressure, coil current) as
measurements; the estimator is discretised at the control period (zero-order
hold of the measurements) and runs per car.

The weights are stated in ride terms: the cost is
``(a_lp / 1 m/s^2)^2 + (travel / s_ref)^2 + (dF_tyre / F_ref)^2 + (q / q_ref)^2 + (dI / I_ref)^2``
integrated over time, where ``a_lp`` is the body acceleration through a
first-order low-pass at ``comfort_cutoff_Hz`` (the seed's band below 2 Hz,
where the valve follows the current; an unweighted acceleration cost spends
the actuator on the wheel hop it cannot reach) and ``q`` the integral of the
travel (the ride height, which a pressure valve does not hold). Both are
states of the design that the controller computes from measured signals. Defaults
from :mod:`controllers.tuning`.
"""

from __future__ import annotations

import numpy as np

from .base import Controller, Sensors
from .conditioning import STATE_MAGNITUDE, lq_gain, state_scales
from .design_choice import design_model_for
from .estimation import (
    SENSOR_SIGMA,
    KalmanEstimator,
    checked_sensor_sigma,
    road_velocity_intensity,
)

__all__ = ["LQR", "road_velocity_intensity"]

#: Defaults produced by controllers.tuning.
LQR_TRAVEL_REF_M = 1.0
LQR_TYRE_REF_N = 1.0e4
LQR_CURRENT_REF_A = 0.6
LQR_COMFORT_CUTOFF_HZ = 1.5
LQR_HEIGHT_REF_M_S = 0.05


class LQR(Controller):
    """State feedback from the estimated state of the design model."""

    name = "lqr"
    propagates_command = True  # its estimator steps on self._u (Controller.applied)
    requires = ("design_model",)

    def __init__(self, config=None, travel_ref_m: float = LQR_TRAVEL_REF_M,
                 tyre_ref_N: float = LQR_TYRE_REF_N, current_ref_A: float = LQR_CURRENT_REF_A,
                 comfort_cutoff_Hz: float = LQR_COMFORT_CUTOFF_HZ,
                 height_ref_m_s: float = LQR_HEIGHT_REF_M_S,
                 design_road: tuple = ("C", 20.0),
                 sensor_sigma: tuple = SENSOR_SIGMA) -> None:  # fmt: skip
        super().__init__(config)
        for name, val in (("travel_ref_m", travel_ref_m), ("tyre_ref_N", tyre_ref_N),
                          ("current_ref_A", current_ref_A),
                          ("comfort_cutoff_Hz", comfort_cutoff_Hz),
                          ("height_ref_m_s", height_ref_m_s)):  # fmt: skip
            if isinstance(val, (bool, str)) or not (np.isfinite(val) and val > 0):
                raise ValueError(f"{name} must be finite and > 0, got {val!r}")
        nyquist = 0.5 / self.dt
        if comfort_cutoff_Hz >= nyquist:
            raise ValueError(f"comfort_cutoff_Hz must lie below the control rate's Nyquist "
                             f"frequency ({nyquist:g} Hz), got {comfort_cutoff_Hz}")  # fmt: skip
        checked_sensor_sigma(sensor_sigma)
        m = design_model_for(self.actuator, self.car, self.dt)
        self.model = m
        n = m.A.shape[0]
        wf = 2.0 * np.pi * comfort_cutoff_Hz
        # augmented with the comfort filter a_lp' = wf (a - a_lp) and the travel's
        # integral q' = travel (ride height: the pressure valve holds none itself)
        a_aug = np.zeros((n + 2, n + 2))
        a_aug[:n, :n] = m.A
        a_aug[n, :n] = wf * m.C[0]
        a_aug[n, n] = -wf
        a_aug[n + 1, :n] = m.C[1]
        b_aug = np.vstack([m.B, [[0.0], [0.0]]])
        tyre = np.zeros(n + 2)
        tyre[m.index("tyre_defl")] = m.tyre_stiffness_N_m
        eye = np.eye(n + 2)
        cz = np.vstack([eye[n], np.append(m.C[1], [0.0, 0.0]), tyre, eye[n + 1]])
        w = np.diag([1.0, 1.0 / travel_ref_m**2, 1.0 / tyre_ref_N**2, 1.0 / height_ref_m_s**2])
        command_ref = self.command_for_current_share(current_ref_A)
        r = np.array([[1.0 / command_ref**2]])
        # scaled: the plant's states in their magnitudes, the filtered acceleration in m/s^2,
        # the travel integral in (travel magnitude) x 1 s
        t = np.concatenate([state_scales(m.states), [1.0, STATE_MAGNITUDE["travel"]]])
        k, self.closed_loop_poles = lq_gain(self.name, a_aug, b_aug, cz.T @ w @ cz, r, t,
                                            command_ref, discrete=False)  # fmt: skip
        self.K, self.K_filter, self.K_height = k[:, :n], float(k[0, n]), float(k[0, n + 1])
        self._alpha = float(np.exp(-wf * self.dt))
        self.estimator = KalmanEstimator(m, self.dt, design_road, sensor_sigma, who=self.name)
        self.L = self.estimator.L
        self._u = np.zeros(0)
        self._a_lp = np.zeros(0)
        self._q = np.zeros(0)

    def act(self, s: Sensors, episode_start: np.ndarray) -> np.ndarray:
        n = s.travel_m.size
        if self._u.shape[0] != n:
            self._u = np.zeros(n)
            self._a_lp = np.zeros(n)
            self._q = np.zeros(n)
        self._q[episode_start] = 0.0
        self._u[episode_start] = 0.0
        self._a_lp[episode_start] = 0.0
        i0 = self.model.rest_command
        y = np.stack([s.body_accel_m_s2, s.travel_m, s.travel_rate_m_s, s.pressure_dev_Pa,
                      s.actuator_state - i0], axis=1)  # fmt: skip
        x = self.estimator.step(self._u, y, episode_start)
        self._a_lp = self._alpha * self._a_lp + (1.0 - self._alpha) * s.body_accel_m_s2
        self._q += s.travel_m * self.dt
        du = -(x @ self.K.T)[:, 0] - self.K_filter * self._a_lp - self.K_height * self._q
        command = np.clip(i0 + du, self.command.low, self.command.high)
        self._u = command - i0
        return command

    def reset(self) -> None:
        self.estimator.reset()
        self._u = np.zeros(0)
        self._a_lp = np.zeros(0)
        self._q = np.zeros(0)
