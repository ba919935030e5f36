"""LQG on the benchmark's score, and LQ preview control with the road ahead.

``lqg``: the H2 design of :mod:`~controllers.h2` (the score's two bands as shaping
filters, travel, tyre load, ride height and command weights) on the design model
(:mod:`~controllers.design_model`), its state estimated by the Kalman filter of
:mod:`~controllers.estimation` from the env's sensors; the shaping filters run
on the measured body acceleration and the ride-height integral on the measured
travel, as the design has them.

``preview``: the same with ``horizon_s`` of road ahead (the env's ``preview_s``
samples, ``preview_points`` of them, interpolated to one per control period):
the road velocities of the next ``N = horizon_s / dt`` periods are states of the
design, fed forward by the LQ preview gain, and the road velocity of the present
period is a known input of the estimator.

Both see only what the env observes (plus the preview for ``preview``). With
``load_drift_s`` (s; default None: off) the estimator also estimates the car's load and
the valve's offset and the law steers about the state that holds them at zero travel
(:mod:`~controllers.offset_free`; :mod:`~controllers.mpc` has it on), with
``target_lowpass_s`` (s) on that estimate low-passed.
Defaults from :mod:`controllers.tuning`.
"""

from __future__ import annotations

import numpy as np

from envs.observation import N_SENSOR_OBS, PREVIEW_SCALE_M, checked_observations

from .base import Controller, HeightHold, Sensors
from .conditioning import state_scales
from .design_choice import design_model_for
from .estimation import SENSOR_SIGMA, KalmanEstimator
from .h2 import ScoreWeights, ShapedDesign
from .offset_free import LowpassedDisturbance, SteadyTarget

#: Defaults from controllers.tuning: the H2 weights' travel and tyre references
#: and the command's (as a share of the rated current, on any actuator). lqg's on the
#: sine-identified model (:data:`DESIGN_REGULATION`), preview's on the random-excitation
#: one (:data:`PREVIEW_DESIGN_REGULATION`; ``python -m controllers.tuning preview``)
LQG_TRAVEL_REF_M = 0.707
LQG_TYRE_REF_N = 7.08e4
LQG_CURRENT_REF_A = 0.26
LQG_HEIGHT_REF_M_S = 0.114
LQG_BAND_2_6_WEIGHT = 0.707
PREVIEW_TRAVEL_REF_M = 1.0  # no travel weight: the height integral and the margin hold it
#: preview's (and mpc_preview's) tyre reference, not tuned: lqg's (with 4.21e4 N, lqg's
#: optimum on the random-excitation model, preview strikes on the tuning's class D roads)
PREVIEW_TYRE_REF_N = 7.08e4
PREVIEW_CURRENT_REF_A = 0.218
PREVIEW_HEIGHT_REF_M_S = 0.0265
PREVIEW_BAND_2_6_WEIGHT = 1.0
#: The preview controller carries passive's slow height hold (N/m; its integral gain half
#: of it per s) beside its own travel integral: without it the car sinks 17-30 mm on
#: class D roads and strikes the bump stop (5 of 8 runs at 15 m/s, measured)
PREVIEW_HEIGHT_HOLD_N_M = 4000.0
#: lqg's design model (design_model_for): the constants identified from the full-valve
#: car's describing functions ride better than the derived secant (README). Redesigned and
#: retuned on the random-excitation model (within 4 % of the car on ISO C at 20 m/s, where
#: this one misses by 44-53 %) lqg rode 0.882x passive there against 0.863x and spent 1.21x
#: passive's travel on B at 30 m/s, so it keeps this one (docs/measured.md)
DESIGN_REGULATION = "identified"
#: preview's (and mpc_preview's): the constants fitted to the full-valve car's two-input H1
#: gains on the benchmark's own road, ISO C at 20 m/s, with a random current; retuned on it
#: preview rides 0.336x passive there against 0.446x on the sine-identified model
PREVIEW_DESIGN_REGULATION = "random"
#: The preview controller's default horizon, s, and its samples (one per 10 ms).
PREVIEW_HORIZON_S = 0.5
PREVIEW_POINTS = 50


class LQG(Controller):
    """H2 state feedback on the estimated state (module docstring)."""

    name = "lqg"
    propagates_command = True  # its estimator steps on self._u (Controller.applied)
    requires = ("design_model",)
    #: the law it runs is its design's gain on the estimated state, so the design's
    #: full-state prediction (:meth:`~controllers.h2.ShapedDesign.predicted`) is what its
    #: design model promises it: the benchmark sets it beside the measured point
    predicts_with_design = True

    def __init__(self, config=None, travel_ref_m: float = LQG_TRAVEL_REF_M,
                 tyre_ref_N: float = LQG_TYRE_REF_N, current_ref_A: float = LQG_CURRENT_REF_A,
                 height_ref_m_s: float = LQG_HEIGHT_REF_M_S,
                 band_2_6_weight: float = LQG_BAND_2_6_WEIGHT, design_road: tuple = ("C", 20.0),
                 sensor_sigma=SENSOR_SIGMA, preview_steps: int = 0,
                 height_hold_N_m: float = 0.0, load_drift_s: float | None = None,
                 design_regulation: str = DESIGN_REGULATION,
                 target_lowpass_s: float | None = None) -> None:  # fmt: skip
        super().__init__(config)
        if isinstance(height_hold_N_m, (bool, str)) or not (np.isfinite(height_hold_N_m)
                                                            and height_hold_N_m >= 0):  # fmt: skip
            raise ValueError(f"height_hold_N_m must be finite and >= 0, got {height_hold_N_m!r}")
        #: passive's slow ride-height hold beside the design's own travel integral (0: none)
        self.height = (
            HeightHold(height_hold_N_m, 0.5 * height_hold_N_m) if height_hold_N_m else None
        )
        if isinstance(current_ref_A, (bool, str)) or not (np.isfinite(current_ref_A)
                                                          and current_ref_A > 0):  # fmt: skip
            raise ValueError(f"current_ref_A must be finite and > 0, got {current_ref_A!r}")
        command_ref = self.command_for_current_share(current_ref_A)
        self.weights = ScoreWeights(travel_ref_m, tyre_ref_N, command_ref, height_ref_m_s,
                                    band_2_6_weight)  # fmt: skip
        self.model = design_model_for(self.actuator, self.car, self.dt, design_regulation)
        self.design = ShapedDesign(self.model, self.weights, self.dt, preview_steps, self.name)
        self.estimator = KalmanEstimator(self.model, self.dt, design_road, sensor_sigma,
                                         who=self.name,
                                         disturbance_drift_s=load_drift_s)  # fmt: skip
        #: the offset-free target on the estimated load and actuator offset (None: the
        #: plain law, the load left to the travel integral and the height hold)
        self.target = (
            None if load_drift_s is None else SteadyTarget.of(
                self.model, state_scales(self.model.states), self.weights.command_ref, self.name)
        )  # fmt: skip
        if target_lowpass_s is not None and load_drift_s is None:
            raise ValueError(f"{self.name}: target_lowpass_s low-passes the load estimate; "
                             "give load_drift_s too (None: no load estimated)")  # fmt: skip
        #: the estimate the target steers on, low-passed (None: the estimate itself)
        self.target_filter = (
            None if target_lowpass_s is None
            else LowpassedDisturbance(target_lowpass_s, self.dt, who=self.name)
        )  # fmt: skip
        d = self.design
        k = d.K[0]
        n, nf = d.n_plant, d.n_filter
        self.K_x, self.K_f, self.K_q = k[:n], k[n : n + nf], float(k[n + nf])
        self.K_w = k[n + nf + 1 :]
        self.reset()

    def _road_velocities(self) -> np.ndarray | None:
        """The road velocities of the next periods (N, steps), or None (no preview)."""
        return None

    def act(self, s: Sensors, episode_start: np.ndarray) -> np.ndarray:
        n = s.travel_m.size
        if self._u.shape[0] != n:
            self._u, self._q = np.zeros(n), np.zeros(n)
            self._f = np.zeros((n, self.design.n_filter))
        for a in (self._u, self._q, self._f):
            a[episode_start] = 0.0
        i0 = self.model.rest_command
        y = np.stack([s.body_accel_m_s2, s.travel_m, s.travel_rate_m_s, s.pressure_dev_Pa,
                      s.actuator_state - i0], axis=1)  # fmt: skip
        w = self._road_velocities()
        x = self.estimator.step(self._u, y, episode_start, None if w is None else w[:, 0])
        n_p = self.model.A.shape[0]
        u_ss = np.zeros(n)
        if self.target is not None:  # steer about the state that holds the estimated load
            d = x[:, n_p:]
            if self.target_filter is not None:
                d = self.target_filter(d, episode_start)
            x_ss, u_ss = self.target.target(d)
            x = x[:, :n_p] - x_ss
        d = self.design
        self._f = self._f @ d.filter_A.T + s.body_accel_m_s2[:, None] * d.filter_B[:, 0]
        self._q += s.travel_m * self.dt
        du = u_ss + self._feedback(x, w, s.travel_m, episode_start, u_ss)
        if self.height is not None:
            f_hold = self.height.force(s.travel_m, episode_start, self.dt)
            du += self.realiser.realise(f_hold, s.travel_rate_m_s) - self.realiser.rest_command
        command = np.clip(i0 + du, self.command.low, self.command.high)
        self._u = command - i0
        return command

    def _feedback(self, x: np.ndarray, w: np.ndarray | None, travel_m: np.ndarray,
                  starts: np.ndarray, u_ss: np.ndarray) -> np.ndarray:  # fmt: skip
        """The command (less rest and less the target's ``u_ss``) of the design's state:
        plant estimate ``x`` (less the target's), the filters' and the integral's own
        states, the road velocities ahead ``w`` (or None); the LQ law
        (:mod:`controllers.mpc` constrains it, with the measured travel; ``starts``: the
        cars whose episode starts now)."""
        du = -(x @ self.K_x) - self._f @ self.K_f - self.K_q * self._q
        if w is not None:
            du -= w @ self.K_w
        return du

    def reset(self) -> None:
        self.estimator.reset()
        if self.target_filter is not None:
            self.target_filter.reset()
        self._u, self._q = np.zeros(0), np.zeros(0)
        self._f = np.zeros((0, self.design.n_filter))
        if getattr(self, "height", None) is not None:
            self.height.reset()


class Preview(LQG):
    """LQ preview control with ``horizon_s`` of road ahead (module docstring).

    Parameters
    ----------
    horizon_s : float
        How far ahead the road is read, s: a whole number of control periods in
        (0, 2] (the env's ``preview_s``).
    points : int
        Road samples over the horizon the env gives (``preview_points``), 1-50;
        interpolated linearly to one per control period.
    """

    name = "preview"

    def __init__(self, config=None, horizon_s: float = PREVIEW_HORIZON_S,
                 points: int = PREVIEW_POINTS, travel_ref_m: float = PREVIEW_TRAVEL_REF_M,
                 tyre_ref_N: float = PREVIEW_TYRE_REF_N,
                 current_ref_A: float = PREVIEW_CURRENT_REF_A,
                 height_ref_m_s: float = PREVIEW_HEIGHT_REF_M_S,
                 band_2_6_weight: float = PREVIEW_BAND_2_6_WEIGHT,
                 height_hold_N_m: float = PREVIEW_HEIGHT_HOLD_N_M,
                 design_regulation: str = PREVIEW_DESIGN_REGULATION, **kw) -> None:  # fmt: skip
        from envs.config import EnvConfig

        c = config if config is not None else EnvConfig()
        if isinstance(horizon_s, (bool, str)) or not (0 < horizon_s <= 2.0):
            raise ValueError(f"horizon_s must lie in (0, 2] s, got {horizon_s!r}")
        if (
            isinstance(points, bool)
            or not isinstance(points, (int, np.integer))
            or not (1 <= points <= 50)
        ):
            raise ValueError(f"points must be an integer in [1, 50], got {points!r}")
        steps = round(horizon_s / c.control_period_s)
        if abs(steps * c.control_period_s - horizon_s) > 1e-9:
            raise ValueError(f"horizon_s must be a whole number of control periods "
                             f"({c.control_period_s} s), got {horizon_s}")  # fmt: skip
        #: what this controller asks of the env: (preview_s, preview_points)
        self.preview = (float(horizon_s), int(points))
        super().__init__(config, travel_ref_m=travel_ref_m, tyre_ref_N=tyre_ref_N,
                         current_ref_A=current_ref_A,
                         height_ref_m_s=height_ref_m_s, band_2_6_weight=band_2_6_weight,
                         preview_steps=steps, height_hold_N_m=height_hold_N_m,
                         design_regulation=design_regulation, **kw)  # fmt: skip
        t_pts = horizon_s * np.arange(points + 1) / points
        t_steps = np.arange(steps + 1) * self.dt
        # road elevation ahead at every period from the samples: z_steps = P z_points
        self._interp = np.stack([np.interp(t_steps, t_pts, e) for e in np.eye(points + 1)], 1)
        self._reads = c.preview_s == horizon_s and c.preview_points == points
        self.observation_slots = N_SENSOR_OBS + points
        self._obs = np.zeros((0, points))

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        p = self.preview[1]
        if not self._reads or np.shape(observation)[-1:] < (N_SENSOR_OBS + p,):
            raise ValueError(f"preview: an observation of shape {np.shape(observation)}; it "
                             f"reads {N_SENSOR_OBS} sensors and {p} road samples over "
                             f"{self.preview[0]} s: give it an env with preview_s="
                             f"{self.preview[0]}, preview_points={p}")  # fmt: skip
        o, _ = checked_observations(observation, self.observation_slots, self.name)
        self._obs = o[:, N_SENSOR_OBS : N_SENSOR_OBS + p] * PREVIEW_SCALE_M
        return super().predict(observation, state, episode_start, deterministic)

    def _road_velocities(self) -> np.ndarray:
        ahead = np.hstack([np.zeros((self._obs.shape[0], 1)), self._obs])  # less the one now
        z = ahead @ self._interp.T
        return np.diff(z, axis=1) / self.dt
