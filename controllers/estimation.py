"""A steady-state Kalman filter of a design model's state from the env's sensors, per car.

The steady-state filter (:func:`~controllers.conditioning.kalman_gain`: scaled, every
state lightly disturbed so that the neutral travel mode is reachable, checked) on the
design model with the road velocity as the process noise
(white for ISO 8608 roads, the intensity of a design road) and the env's sensors
(body acceleration, travel, travel rate, strut pressure less static, actuator state
less rest: :data:`~controllers.design_model.MEASURED`) as measurements, each with
its noise's standard deviation; discretised at the control period (zero-order
hold of the command and of the measurements). A road velocity known ahead (road
preview) enters as a known input. With ``disturbance_drift_s`` the state also holds the
car's load and the actuator's offset as random walks (:mod:`~controllers.offset_free`),
the last two entries of the estimate.
"""

from __future__ import annotations

import numpy as np

from suspension.road import iso8608_gd0

from .conditioning import checked_stable, kalman_gain, state_scales, zoh
from .design_model import DesignModel
from .offset_free import augmented

#: Sensor noise standard deviations assumed by the filter, in MEASURED's order and units.
SENSOR_SIGMA = (0.05, 1e-3, 0.01, 2e4, 1e-3)


def road_velocity_intensity(road_class: str = "C", speed_m_s: float = 20.0) -> float:
    """Two-sided intensity of the road's vertical velocity under the tyre, m^2/s.

    ``Gd(n) = Gd(n0) (n/n0)^-2`` gives a flat one-sided velocity PSD
    ``4 pi^2 Gd(n0) n0^2 V``; half of it is the two-sided intensity.
    """
    n0 = 0.1
    return 2.0 * np.pi**2 * iso8608_gd0(road_class) * n0**2 * speed_m_s


def checked_sensor_sigma(sensor_sigma) -> np.ndarray:
    """``sensor_sigma`` as 5 finite values > 0, or ValueError naming it."""
    sig = np.asarray(sensor_sigma, dtype=float) if not isinstance(sensor_sigma, str) else None
    if sig is None or sig.shape != (5,) or not np.all(np.isfinite(sig)) or np.any(sig <= 0):
        raise ValueError("sensor_sigma must be 5 finite values > 0 (body acceleration m/s^2, "
                         f"travel m, travel rate m/s, pressure Pa, current A), got "
                         f"{sensor_sigma!r}")  # fmt: skip
    return sig


class KalmanEstimator:
    """The filter of the module docstring for ``model``, stepped once per control period.

    ``disturbance_drift_s`` (s, or None: none): estimate the load and the actuator's
    offset too, each a random walk drifting by its magnitude in about that time
    (:func:`~controllers.offset_free.augmented`).
    """

    def __init__(self, model: DesignModel, dt: float, design_road: tuple = ("C", 20.0),
                 sensor_sigma=SENSOR_SIGMA, who: str = "Kalman filter",
                 disturbance_drift_s: float | None = None) -> None:  # fmt: skip
        sig = checked_sensor_sigma(sensor_sigma)
        m = model
        q_road = road_velocity_intensity(*design_road)
        # measurements in units of their own noise, states in their physical magnitudes
        t = state_scales(m.states)
        a, b, g, c = m.A, m.B, m.G, m.C
        qn = np.array([[q_road]])
        if disturbance_drift_s is not None:
            a, b, g, c, q_d, t_d = augmented(m, disturbance_drift_s)
            qn = np.diag(np.concatenate([[q_road], q_d]))
            t = np.concatenate([t, t_d])
        self.n = a.shape[0]
        rn = np.diag(np.square(sig)) * dt  # discrete noise as continuous intensity
        self.L = kalman_gain(who, a, g, c, qn, rn, t, sig)
        # dx/dt = (A - L C) x + B u + L y, discretised at the control period; the road
        # velocity as a known input (preview) beside them
        ad, bd = zoh(a - self.L @ c, np.hstack([b, self.L, g[:, :1]]), dt, t)
        self.Ad, self.Bd, self.Gd = ad, bd[:, :-1], bd[:, -1:]
        checked_stable(who, self.Ad, True, "the Kalman filter, discretised")
        self.x = np.zeros((0, self.n))

    def step(self, u: np.ndarray, y: np.ndarray, starts: np.ndarray,
             road_velocity: np.ndarray | None = None) -> np.ndarray:  # fmt: skip
        """The estimates (N, n) after the command held ``u`` (N,) and the readings ``y`` (N, 5)."""
        if self.x.shape[0] != u.shape[0]:
            self.x = np.zeros((u.shape[0], self.n))
        self.x[starts] = 0.0
        self.x = self.x @ self.Ad.T + np.hstack([u[:, None], y]) @ self.Bd.T
        if road_velocity is not None:
            self.x += road_velocity[:, None] * self.Gd[:, 0]
        return self.x

    def reset(self) -> None:
        self.x = np.zeros((0, self.n))
