"""A steady-state Kalman filter of a design model's state from the env's sensors, per car.

The steady-state filter (:func:`~controllers.conditioning.kalman_gain`: scaled, every
state lightly disturbed so that the neutral travel mode is reachable, checked) on the
design model with the road velocity as the process noise
(white for ISO 8608 roads, the intensity of a design road) and the env's sensors
(body acceleration, travel, travel rate, strut pressure less static, actuator state
less rest: :data:`~controllers.design_model.MEASURED`) as measurements, each with
its noise's standard deviation; discretised at the control period (zero-order
hold of the command and of the measurements). A road velocity known ahead (road
preview) enters as a known input.
"""

from __future__ import annotations

import numpy as np

from suspension.road import iso8608_gd0

from .conditioning import checked_stable, kalman_gain, state_scales, zoh
from .design_model import DesignModel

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
    """The filter of the module docstring for ``model``, stepped once per control period."""

    def __init__(self, model: DesignModel, dt: float, design_road: tuple = ("C", 20.0),
                 sensor_sigma=SENSOR_SIGMA, who: str = "Kalman filter") -> None:  # fmt: skip
        sig = checked_sensor_sigma(sensor_sigma)
        m = model
        self.n = m.A.shape[0]
        qn = np.array([[road_velocity_intensity(*design_road)]])
        rn = np.diag(np.square(sig)) * dt  # discrete noise as continuous intensity
        # measurements in units of their own noise, states in their physical magnitudes
        t = state_scales(m.states)
        self.L = kalman_gain(who, m.A, m.G, m.C, qn, rn, t, sig)
        # dx/dt = (A - L C) x + B u + L y, discretised at the control period; the road
        # velocity as a known input (preview) beside them
        ad, bd = zoh(m.A - self.L @ m.C, np.hstack([m.B, self.L, m.G]), dt, t)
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
