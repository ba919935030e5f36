"""LQR with a Kalman estimator on the sensors the env gives, designed with python-control.

The gain comes from ``control.lqr`` on the design model
(:mod:`~controllers.design_model`: the reduced valve linearised in its
regulating regime, coil and spool lags included), the estimator from
``control.lqe`` with the road velocity as the process noise (white for ISO
8608 roads, its intensity that of the design road) and the env's sensors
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
from :func:`tune_lqr` (end of this module).
"""

from __future__ import annotations

import itertools

import control
import numpy as np

from suspension.road import iso8608_gd0

from .base import Controller, Sensors
from .design_model import design_model_for

#: Defaults produced by tune_lqr (at the end of this module).
LQR_TRAVEL_REF_M = 0.1
LQR_TYRE_REF_N = 1.0e4
LQR_CURRENT_REF_A = 0.3
LQR_COMFORT_CUTOFF_HZ = 1.5
LQR_HEIGHT_REF_M_S = 0.05


def road_velocity_intensity(road_class: str = "C", speed_m_s: float = 20.0) -> float:
    """Two-sided intensity of the road's vertical velocity under the tyre, m^2/s.

    ``Gd(n) = Gd(n0) (n/n0)^-2`` gives a flat one-sided velocity PSD
    ``4 pi^2 Gd(n0) n0^2 V``; half of it is the two-sided intensity.
    """
    n0 = 0.1
    return 2.0 * np.pi**2 * iso8608_gd0(road_class) * n0**2 * speed_m_s


class LQR(Controller):
    """State feedback from the estimated state of the design model."""

    name = "lqr"

    def __init__(self, config=None, travel_ref_m: float = LQR_TRAVEL_REF_M,
                 tyre_ref_N: float = LQR_TYRE_REF_N, current_ref_A: float = LQR_CURRENT_REF_A,
                 comfort_cutoff_Hz: float = LQR_COMFORT_CUTOFF_HZ,
                 height_ref_m_s: float = LQR_HEIGHT_REF_M_S,
                 design_road: tuple = ("C", 20.0),
                 sensor_sigma: tuple = (0.05, 1e-3, 0.01, 2e4, 1e-3)) -> None:  # fmt: skip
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
        sig = np.asarray(sensor_sigma, dtype=float) if not isinstance(sensor_sigma, str) else None
        if sig is None or sig.shape != (5,) or not np.all(np.isfinite(sig)) or np.any(sig <= 0):
            raise ValueError("sensor_sigma must be 5 finite values > 0 (body acceleration m/s^2, "
                             f"travel m, travel rate m/s, pressure Pa, current A), got "
                             f"{sensor_sigma!r}")  # fmt: skip
        m = design_model_for(self.actuator, self.car, self.dt)
        self.model = m
        n = m.A.shape[0]
        self._n = n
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
        # the command's weight: current_ref_A as a share of the valve's range, on any actuator
        rated = self.car.valve.solenoid.rated_current_A
        command_ref = current_ref_A / rated * (self.command.high - self.command.low)
        r = np.array([[1.0 / command_ref**2]])
        k, _, self.closed_loop_poles = control.lqr(a_aug, b_aug, cz.T @ w @ cz, r)
        self.K, self.K_filter, self.K_height = k[:, :n], float(k[0, n]), float(k[0, n + 1])
        self._alpha = float(np.exp(-wf * self.dt))
        qn = np.array([[road_velocity_intensity(*design_road)]])
        rn = np.diag(np.square(sensor_sigma)) * self.dt  # discrete noise as continuous intensity
        self.L, _, _ = control.lqe(m.A, m.G, m.C, qn, rn)
        # estimator: dx/dt = (A - L C) x + B u + L y, discretised at the control period
        est = control.ss(m.A - self.L @ m.C, np.hstack([m.B, self.L]), np.eye(n), 0)
        d = control.c2d(est, self.dt, method="zoh")
        self._Ad, self._Bd = np.asarray(d.A), np.asarray(d.B)
        self._x = np.zeros((0, self._n))
        self._u = np.zeros(0)
        self._a_lp = np.zeros(0)
        self._q = np.zeros(0)

    def act(self, s: Sensors, episode_start: np.ndarray) -> np.ndarray:
        n = s.travel_m.size
        if self._x.shape[0] != n:
            self._x = np.zeros((n, self._n))
            self._u = np.zeros(n)
            self._a_lp = np.zeros(n)
            self._q = np.zeros(n)
        self._x[episode_start] = 0.0
        self._q[episode_start] = 0.0
        self._u[episode_start] = 0.0
        self._a_lp[episode_start] = 0.0
        i0 = self.model.rest_command
        y = np.stack([s.body_accel_m_s2, s.travel_m, s.travel_rate_m_s, s.pressure_dev_Pa,
                      s.actuator_state - i0], axis=1)  # fmt: skip
        inputs = np.hstack([self._u[:, None], y])
        self._x = self._x @ self._Ad.T + inputs @ self._Bd.T
        self._a_lp = self._alpha * self._a_lp + (1.0 - self._alpha) * s.body_accel_m_s2
        self._q += s.travel_m * self.dt
        du = -(self._x @ self.K.T)[:, 0] - self.K_filter * self._a_lp - self.K_height * self._q
        command = np.clip(i0 + du, self.command.low, self.command.high)
        self._u = command - i0
        return command

    def reset(self) -> None:
        self._x = np.zeros((0, self._n))
        self._u = np.zeros(0)
        self._a_lp = np.zeros(0)
        self._q = np.zeros(0)


def tune_lqr(height_grid=(0.02, 0.05, 0.1), current_grid=(0.3, 1.0)) -> tuple[float, float]:
    """LQR's ``(height_ref_m_s, current_ref_A)`` of :mod:`controllers.tuning`'s criterion."""
    from . import tuning

    cands = [((h, i), LQR(height_ref_m_s=h, current_ref_A=i))
             for h, i in itertools.product(height_grid, current_grid)]  # fmt: skip
    return tuning.best(cands, tuning.comfort)[0]
