"""H-infinity output feedback on the benchmark's score, from ``control.hinfsyn`` (slycot).

The generalised plant is :class:`~controllers.h2.ShapedDesign`'s continuous
design plant (the design model with the score's band filters and the
ride-height integral), its exogenous inputs the road velocity (scaled by the
design road's intensity) and the noise of every measurement, its performance
outputs the H2 design's weighted outputs and the command over its reference, its
measurements the env's five sensors, the filter states and the travel integral
(the controller computes the last two from measured signals, as LQG does).
``hinfsyn`` returns the controller minimising the largest gain from those inputs
to the outputs; it is discretised at the control period (Tustin) and runs per car.
Defaults from :mod:`controllers.tuning`.
"""

from __future__ import annotations

import control
import numpy as np

from .base import Controller, Sensors
from .design_model import design_model_for
from .estimation import SENSOR_SIGMA, checked_sensor_sigma, road_velocity_intensity
from .h2 import ScoreWeights, ShapedDesign

#: The design model's regulation (design_model_for). On the identified constants every
#: H-infinity design the tuning tried let the travel grow past the margin or ended runs
#: early (its worst-case design trusts the slow identified regulation lag); on the
#: derived secant it stays within the margin.
DESIGN_REGULATION = "derived"

HINF_TRAVEL_REF_M = 0.101
HINF_TYRE_REF_N = 2.0e3
HINF_CURRENT_REF_A = 0.119
HINF_HEIGHT_REF_M_S = 0.0707
#: noise of the computed filter states and travel integral, in their units
COMPUTED_SIGMA = 1e-3
#: the regularising disturbance of every state, in units of its RMS (module docstring)
STATE_DISTURBANCE = 1e-3


def hinf_available() -> bool:
    """True if slycot (which ``control.hinfsyn`` calls) can be imported."""
    try:
        import slycot  # noqa: F401
    except ImportError:
        return False
    return True


class HInfinity(Controller):
    """The H-infinity controller of the module docstring."""

    name = "hinf"

    def __init__(self, config=None, travel_ref_m: float = HINF_TRAVEL_REF_M,
                 tyre_ref_N: float = HINF_TYRE_REF_N, current_ref_A: float = HINF_CURRENT_REF_A,
                 height_ref_m_s: float = HINF_HEIGHT_REF_M_S, design_road: tuple = ("C", 20.0),
                 sensor_sigma=SENSOR_SIGMA) -> None:  # fmt: skip
        super().__init__(config)
        if not hinf_available():
            raise RuntimeError("hinf needs slycot for control.hinfsyn: pip install slycot")
        if isinstance(current_ref_A, (bool, str)) or not (np.isfinite(current_ref_A)
                                                          and current_ref_A > 0):  # fmt: skip
            raise ValueError(f"current_ref_A must be finite and > 0, got {current_ref_A!r}")
        sig = checked_sensor_sigma(sensor_sigma)
        command_ref = self.command_for_current_share(current_ref_A)
        weights = ScoreWeights(travel_ref_m, tyre_ref_N, command_ref, height_ref_m_s)
        self.model = design_model_for(self.actuator, self.car, self.dt, DESIGN_REGULATION)
        d = ShapedDesign(self.model, weights, self.dt)
        self.design = d
        a, b, g, cz = d.continuous
        # in units of each state's RMS under the H2 design (SLICOT's rank tests need states
        # of one scale: the gas volume is ~1e-5 m^3, the pressure error ~1e5 Pa)
        t = d.state_rms(road_velocity_intensity(*design_road))
        t = np.where(t > 0, t, 1.0)
        a, b, g, cz = a * t[None, :] / t[:, None], b / t[:, None], g / t[:, None], cz * t[None, :]
        na, ns = a.shape[0], len(sig)
        n, nf = d.n_plant, d.n_filter
        cy = np.vstack([np.hstack([self.model.C, np.zeros((ns, na - n))]), np.eye(na)[n:]])
        cy = cy * t[None, :]
        ny = cy.shape[0]
        noise = np.concatenate([sig, np.full(ny - ns, COMPUTED_SIGMA)])
        road = np.sqrt(road_velocity_intensity(*design_road))
        nz = cz.shape[0]
        # inputs [road velocity, measurement noise (ny), a small disturbance of every state],
        # then the command; the last keeps the oil-volume integrator (driven by the valve's
        # flow alone, not by the road) from being a mode on the imaginary axis that no
        # exogenous input reaches, which hinfsyn refuses
        b1 = np.hstack([g * road, np.zeros((na, ny)), STATE_DISTURBANCE * np.eye(na)])
        nw = b1.shape[1]
        c1 = np.vstack([cz, np.zeros((1, na))])
        d11 = np.zeros((nz + 1, nw))
        d12 = np.zeros((nz + 1, 1))
        d12[-1, 0] = 1.0 / weights.command_ref
        d21 = np.hstack([np.zeros((ny, 1)), np.diag(noise), np.zeros((ny, na))])
        plant = control.ss(a, np.hstack([b1, b]), np.vstack([c1, cy]),
                           np.block([[d11, d12], [d21, np.zeros((ny, 1))]]))  # fmt: skip
        try:
            k, _, gamma, _ = control.hinfsyn(plant, ny, 1)
        except ArithmeticError as e:  # SLICOT's rank and Riccati tests
            raise ValueError(f"hinf: no H-infinity controller for {weights} (SLICOT: "
                             f"{' '.join(str(e).split())[:200]})") from e  # fmt: skip
        self.gamma = float(gamma)
        kd = control.c2d(k, self.dt, method="tustin")
        self._A, self._B = np.asarray(kd.A), np.asarray(kd.B)
        self._C, self._D = np.asarray(kd.C), np.asarray(kd.D)
        #: the closed loop's poles with the design plant (continuous), all in the left half-plane
        self.closed_loop_poles = np.linalg.eigvals(
            control.feedback(control.ss(a, b, cy, 0), k, sign=1).A
        )
        self._nf = nf
        self.reset()

    def act(self, s: Sensors, episode_start: np.ndarray) -> np.ndarray:
        n = s.travel_m.size
        if self._x.shape[0] != n:
            self._x = np.zeros((n, self._A.shape[0]))
            self._f, self._q = np.zeros((n, self._nf)), np.zeros(n)
        for arr in (self._x, self._f, self._q):
            arr[episode_start] = 0.0
        d = self.design
        self._f = self._f @ d.filter_A.T + s.body_accel_m_s2[:, None] * d.filter_B[:, 0]
        self._q += s.travel_m * self.dt
        i0 = self.model.rest_command
        y = np.hstack([np.stack([s.body_accel_m_s2, s.travel_m, s.travel_rate_m_s,
                                 s.pressure_dev_Pa, s.actuator_state - i0], axis=1),
                       self._f, self._q[:, None]])  # fmt: skip
        du = (self._x @ self._C.T + y @ self._D.T)[:, 0]
        self._x = self._x @ self._A.T + y @ self._B.T
        return np.clip(i0 + du, self.command.low, self.command.high)

    def reset(self) -> None:
        self._x = np.zeros((0, self._A.shape[0]))
        self._f, self._q = np.zeros((0, self._nf)), np.zeros(0)
