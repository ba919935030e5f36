"""The engine shared by every ActiveSuspension environment: ``N`` cars, one batched kernel.

The scalar env is this engine with ``N = 1``; the Gymnasium vector env and the
stable-baselines3 adapter are it with ``N`` cars. It owns, per car: the
kernel state (:class:`~suspension.simulator.BatchSimulator`), the road of the
current episode tabulated at the kernel's sample times, a random generator,
pre-drawn sensor noise, the ISO 2631 Wk filter of the reward, the body
velocity estimate and the episode clocks.

Observation: :mod:`envs.observation` (the contract controllers read). The
actuator's own state (the coil current, or the actuator force, normalised as the
action: :mod:`envs.action`) and the last action carry its slow state (the valve's
78 ms coil lag, the force lag), which keeps the sensor observation close to Markov;
``full_state`` makes it exactly so.

Reward: ``-min(sum_k w_k c_k, STEP_COST_CAP)`` over the named terms
(``info["reward_terms"]``, each dimensionless, of order one for passive on every road class
and speed, and capped at :data:`TERM_CAP`); the step's cost is capped at
:data:`STEP_COST_CAP` (passive's is about 1.6 on classes B-C, above 13 on one step in 10^4),
so that no step's reward can blow up a return's normalisation:

- ``ride``: the per-step form of the benchmark's ``ride_index``
  (:mod:`suspension.score`): the body acceleration through an online 0-2 Hz low-pass and
  a 2-6 Hz band-pass (4th-order Butterworth each), each over its reference, squared and
  averaged, ``0.5 ((a_0-2 / r_0-2)^2 + (a_2-6 / r_2-6)^2) / severity``; its episode mean
  is close to ``ride_index^2 / severity``;
- ``handling``: ``((F_tyre - F_static) / F_static / h_ref)^2 / severity``, the per-step
  form of the ``handling_index`` over passive's on the reference road (:data:`HANDLING_REF`);
- ``travel``: ``(travel / t_ref)^2 / severity`` (quadratic from zero: hold the ride
  height; :data:`TRAVEL_REF_M`) plus ``((|travel| - comfort_band_m) / 1 cm)^2`` beyond
  the band (the stops' margin, much costlier);
- ``power``: ``P_hydraulic / 1 kW``;
- ``chatter``: ``(delta command / ref)^2``, the command's change over one control period
  (the actuator's :meth:`~suspension.actuators.base.Actuator.command_step_reference`:
  10 mA on a valve, 2 % of the span elsewhere): an
  action-rate cost, since the 6-20 Hz part of a command helps no ride band and wears the
  valve.

``severity`` is the random road's ``(Gd(n0) / Gd_C(n0)) (speed / 20 m/s)``: body
accelerations grow with the square root of both, so it keeps passive's cost near one from
class A to H (1 on fixed roads).

Termination never pays: the step on which an episode is terminated (a stop strike, the
tyre off the road, the car outside the model's range: :data:`STOP_PENETRATION_LIMIT_M`
past a stop, the body or wheel faster than :data:`BODY_SPEED_LIMIT_M_S`,
:data:`WHEEL_SPEED_LIMIT_M_S`; divergence; ``info["end_cause"]`` says which) costs its own
cost plus :data:`TERMINATION_STEP_COST` for every step the episode had left. That is the
cap of a step's cost, so ending an episode early costs at least as much as playing it out
in the worst way the reward can price; no state is so bad that ending the episode from it
pays. (Before, with terms capped at 100 each and termination at 10 per step, a car in a bad
state paid less by striking its bump stop than by driving on, and PPO learned to do it:
70 % of its training episodes ended early.)

The ISO 2631 Wk-weighted acceleration (online, bilinear) is in ``info["accel_wk_m_s2"]``
for the benchmark's Wk column; it is no longer a reward term.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import scipy.signal as sps
from numba import njit

from suspension.actuators import make_actuator
from suspension.actuators.valve_force_map import CHATTER_REF_A as VALVE_CHATTER_REF_A
from suspension.metrics import WK_PARAMS, _wk_analog
from suspension.road import FadeIn, RandomRoad, Road, iso8608_gd0, make_road
from suspension.score import REFERENCE_BAND_RMS_M_S2, RIDE_BANDS
from suspension.simulator import BatchSimulator
from suspension.vehicle.corner import PlantParams
from suspension.vehicle.layout import Y

from .action import ActionMap
from .config import EnvConfig
from .observation import (  # noqa: F401 (re-exported: the engine's observation contract)
    ACCEL_SCALE_M_S2,
    N_SENSOR_OBS,
    NOISY_SCALES,
    OBS_CLIP,
    OBS_NAMES,
    PRESSURE_SCALE_PA,
    PREVIEW_SCALE_M,
    SENSOR_SCALES,
    TRAVEL_INTEGRAL_SCALE_M_S,
    TRAVEL_INTEGRAL_TAU_S,
    TRAVEL_LOWPASS_TAU_S,
    TRAVEL_RATE_SCALE_M_S,
    TRAVEL_SCALE_M,
    VELOCITY_ESTIMATE_TAU_S,
    VELOCITY_SCALE_M_S,
)

REWARD_TERMS = ("ride", "handling", "travel", "power", "chatter")
#: Every reward term is capped at this (``info["reward_terms"]``).
TERM_CAP = 100.0
#: A step's cost (the weighted sum of the terms) is capped at this; passive's is 1.6 on
#: average on classes B-C, 13 at its 99.99th percentile.
STEP_COST_CAP = 20.0
#: Cost per remaining step of an episode that is terminated: the cap of a step's cost, so
#: that no continuation can cost more than ending the episode.
TERMINATION_STEP_COST = STEP_COST_CAP
#: Passive's handling index and RMS travel (m) on the reference road (class C, 20 m/s, full
#: valve, seeds 1-8: ``tests/test_score.py`` measures the ride references the same way).
HANDLING_REF = 0.1966
TRAVEL_REF_M = 0.0111
#: The reference road's Gd(n0) (ISO 8608 class C), m^3, and speed, m/s.
SEVERITY_REF_GD0_M3 = 256e-6
SEVERITY_REF_SPEED_M_S = 20.0
ROAD_DX_M = 0.05
#: The car has left the range the model describes, and the episode is terminated (as a stop
#: strike), when its travel is more than this past a stop, m: the stop, a 2e5 N/m rubber,
#: would carry 6 kN more than the strut, 1.4 times the corner's static load, and is solid
#: beyond (in the benchmark's roads, classes A-D, a strike reaches 2 cm);
STOP_PENETRATION_LIMIT_M = 0.03
#: or its body faster than this, m/s (a body launched: its free fall from 0.46 m; on
#: classes A-D random actions stay below 1 m/s);
BODY_SPEED_LIMIT_M_S = 3.0
#: or its wheel faster than this, m/s (on classes A-D below 2 m/s; a point-contact tyre on
#: classes G-H at 40 m/s meets road rates of several m/s that no tyre follows).
WHEEL_SPEED_LIMIT_M_S = 5.0
#: Why an episode was terminated (``info["end_cause"]``): not, a bump-stop strike (the
#: bump stop met faster than ``stop_impact_speed_m_s``), the tyre off the road for longer
#: than ``max_lift_off_s``, the car outside the model's range (the limits above), or the
#: kernel's own range checks (``info["diverged"]``: a state the integrator cannot follow).
END_NONE, END_STOP_STRIKE, END_LIFT_OFF, END_OUT_OF_RANGE, END_DIVERGED = range(5)
END_CAUSES = ("", "bump-stop strike", "tyre off the road", "outside the model's range",
              "diverged")  # fmt: skip
#: The valves' chatter reference, A (the actuator declares its own:
#: ``Actuator.command_step_reference``).
CHATTER_REF_A = VALVE_CHATTER_REF_A
#: A random road's profile covers the episode plus this much, s, whatever the preview.
ROAD_MARGIN_S = 0.1


def wk_sos(fs_Hz: float) -> np.ndarray:
    """Second-order sections of the Wk weighting at sample rate ``fs_Hz`` (bilinear).

    The bilinear transform without prewarping, as :func:`suspension.metrics.wk_filter`.
    Below 250 Hz the 100 Hz band-limiting low-pass, above the Nyquist frequency, is
    left out. At the 100 Hz control rate the gain is within 1.1 % of the standard's up
    to 10 Hz, -2.9 % at 12.5 Hz, -6.9 % at 16 Hz and -12.8 % at 20 Hz (the transform's
    frequency warping; prewarping at any one frequency moves the error, it does not
    remove it: ``tests/test_metrics.py``).
    """
    num, den = _wk_analog()
    if fs_Hz < 250.0:
        w2 = 2 * math.pi * WK_PARAMS["f2"]
        num = np.polydiv(num, [w2**2])[0]
        den = np.polydiv(den, [1, w2 * math.sqrt(2.0), w2**2])[0]
    z, p, k = sps.tf2zpk(num, den)
    return sps.zpk2sos(*sps.bilinear_zpk(z, p, k, fs_Hz))


def ride_band_sos(fs_Hz: float) -> tuple[np.ndarray, np.ndarray]:
    """The ride term's online filters at ``fs_Hz``: a 0-2 Hz low-pass and a 2-6 Hz
    band-pass, 4th-order Butterworth each (bilinear, prewarped at their corners)."""
    lo = sps.butter(4, 2.0, btype="lowpass", output="sos", fs=fs_Hz)
    band = sps.butter(2, (2.0, 6.0), btype="bandpass", output="sos", fs=fs_Hz)
    return lo, band


@njit(cache=True)
def _sos_step(sos: np.ndarray, zi: np.ndarray, x: float) -> float:
    """One sample through second-order sections (transposed direct form II), state in ``zi``."""
    for s in range(sos.shape[0]):
        b0, b1, b2, a0, a1, a2 = sos[s]
        y = (b0 * x + zi[s, 0]) / a0
        zi[s, 0] = (b1 * x - a1 * y) / a0 + zi[s, 1]
        zi[s, 1] = (b2 * x - a2 * y) / a0
        x = y
    return x


@njit(cache=True)
def _post_step(
    mask,
    out,
    action,
    command,
    prev_command,
    chatter_ref,
    noise,
    step,
    sos,
    wk_zi,
    sos_lo,
    lo_zi,
    sos_band,
    band_zi,
    ride_ref,
    severity,
    remaining,
    wk_out,
    v_est,
    memory,
    lift_off_s,
    failed,
    p_static,
    f_static,
    state_offset,
    state_gain,
    state_shift,
    dt,
    band_m,
    stop_speed,
    max_lift_s,
    bump_m,
    rebound_m,
    weights,
    obs,
    terms,
    reward,
    terminated,
    end_cause,
):
    """Observation, reward terms and termination of every car after a step (compiled)."""
    alpha = math.exp(-dt / VELOCITY_ESTIMATE_TAU_S)
    beta = math.exp(-dt / TRAVEL_LOWPASS_TAU_S)
    gamma = math.exp(-dt / TRAVEL_INTEGRAL_TAU_S)
    for b in range(out.shape[0]):
        if not mask[b]:
            continue
        k = step[b]
        if failed[b]:
            reward[b] = -STEP_COST_CAP - TERMINATION_STEP_COST * remaining[b]
            terminated[b] = True
            end_cause[b] = END_DIVERGED
            for j in range(terms.shape[1]):
                terms[b, j] = 0.0
            wk_out[b] = 0.0
            continue
        a = out[b, Y.BODY_ACCEL]
        travel = out[b, Y.TRAVEL]
        rate = out[b, Y.TRAVEL_RATE]
        a_m = a + noise[b, k, 0]
        v_est[b] = alpha * v_est[b] + dt * a_m
        obs[b, 0] = a_m / ACCEL_SCALE_M_S2
        obs[b, 1] = (travel + noise[b, k, 1]) / TRAVEL_SCALE_M
        obs[b, 2] = (rate + noise[b, k, 2]) / TRAVEL_RATE_SCALE_M_S
        obs[b, 3] = (out[b, Y.STRUT_PRESSURE] - p_static[b] + noise[b, k, 3]) / PRESSURE_SCALE_PA
        obs[b, 4] = (out[b, Y.ACTUATOR_STATE] - state_offset[b]) * state_gain - state_shift
        obs[b, 5] = action[b]
        obs[b, 6] = v_est[b] / VELOCITY_SCALE_M_S
        t_m = travel + noise[b, k, 1]
        memory[b, 0] = beta * memory[b, 0] + (1.0 - beta) * t_m
        memory[b, 1] = gamma * memory[b, 1] + dt * t_m
        obs[b, 7] = memory[b, 0] / TRAVEL_SCALE_M
        obs[b, 8] = memory[b, 1] / TRAVEL_INTEGRAL_SCALE_M_S
        wk_out[b] = _sos_step(sos, wk_zi[b], a)
        a_lo = _sos_step(sos_lo, lo_zi[b], a) / ride_ref[0]
        a_band = _sos_step(sos_band, band_zi[b], a) / ride_ref[1]
        sev = severity[b]
        over = max(abs(travel) - band_m, 0.0) / 0.01
        dtyre = (out[b, Y.TYRE_LOAD] - f_static[b]) / f_static[b] / HANDLING_REF
        t_rel = travel / TRAVEL_REF_M
        terms[b, 0] = min(0.5 * (a_lo * a_lo + a_band * a_band) / sev, TERM_CAP)
        terms[b, 1] = min(dtyre * dtyre / sev, TERM_CAP)
        terms[b, 2] = min(t_rel * t_rel / sev + over * over, TERM_CAP)
        terms[b, 3] = min(max(out[b, Y.HYDRAULIC_POWER], 0.0) / 1000.0, TERM_CAP)
        d_cmd = (command[b] - prev_command[b]) / chatter_ref
        terms[b, 4] = min(d_cmd * d_cmd, TERM_CAP)
        cost = 0.0
        for j in range(terms.shape[1]):
            cost += weights[j] * terms[b, j]
        r = -min(cost, STEP_COST_CAP)
        if out[b, Y.TYRE_LOAD] <= 0.0:
            lift_off_s[b] += dt
        else:
            lift_off_s[b] = 0.0
        hit = travel <= -bump_m[b] and rate < -stop_speed
        past_stop = max(-bump_m[b] - travel, travel - rebound_m[b])
        v_body = out[b, Y.BODY_VELOCITY]
        v_wheel = v_body - rate
        outside = (past_stop > STOP_PENETRATION_LIMIT_M or abs(v_body) > BODY_SPEED_LIMIT_M_S
                   or abs(v_wheel) > WHEEL_SPEED_LIMIT_M_S)  # fmt: skip
        lifted = lift_off_s[b] > max_lift_s
        terminated[b] = hit or lifted or outside
        end_cause[b] = (END_OUT_OF_RANGE if outside else END_STOP_STRIKE if hit
                        else END_LIFT_OFF if lifted else END_NONE)  # fmt: skip
        if terminated[b]:
            r -= TERMINATION_STEP_COST * remaining[b]
        reward[b] = r
    for b in range(obs.shape[0]):
        if not mask[b]:
            continue
        for j in range(obs.shape[1]):
            v = obs[b, j]
            if not math.isfinite(v):
                v = 0.0
            obs[b, j] = min(max(v, -OBS_CLIP), OBS_CLIP)


@njit(cache=True)
def _gather_windows(z, dz, start, z_out, dz_out):
    """``z_out[b] = z[b, start[b] : start[b] + n]`` (and the same for ``dz``), every car."""
    n = z_out.shape[1]
    for b in range(z.shape[0]):
        s = start[b]
        for j in range(n):
            z_out[b, j] = z[b, s + j]
            dz_out[b, j] = dz[b, s + j]


#: The most memory an env's tables of its episodes' road and sensor noise may take, bytes.
MAX_EPISODE_TABLES_BYTES = 4 * 2**30


def checked_num_envs(num_envs, config: EnvConfig, default_step_s: float) -> int:
    """``num_envs`` as an int >= 1 whose episode tables fit :data:`MAX_EPISODE_TABLES_BYTES`
    (road at every physics sample, noise and preview at every control step), else a
    ValueError naming ``num_envs`` and ``episode_s`` (not a MemoryError from numpy)."""
    integer = isinstance(num_envs, (int, np.integer)) and not isinstance(num_envs, bool)
    if not integer or num_envs < 1:
        raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
    step = config.physics_step_s or default_step_s
    per_step = 2 * math.ceil(config.control_period_s / step - 1e-9) + 8 + config.preview_points
    need = int(num_envs) * (config.episode_steps + 1) * per_step * 8
    if need > MAX_EPISODE_TABLES_BYTES:
        raise ValueError(
            f"num_envs={num_envs} cars of episode_s={config.episode_s:g} s would tabulate "
            f"{need / 2**30:.1f} GiB of road and noise (at most "
            f"{MAX_EPISODE_TABLES_BYTES / 2**30:.0f} GiB): fewer cars or shorter episodes"
        )
    return int(num_envs)


class SuspensionBatch:
    """``n_cars`` ActiveSuspension episodes advanced together."""

    def __init__(self, config: EnvConfig, n_cars: int) -> None:
        self.config = c = config
        self.model = make_actuator(c.actuator)
        self.n_cars = n_cars = checked_num_envs(n_cars, c, self.model.default_step_s)
        self.car: PlantParams = c.car
        self.sim = BatchSimulator(
            self.model, n_cars, car=self.car,
            control_period_s=c.control_period_s, physics_step_s=c.physics_step_s,
        )  # fmt: skip
        self.command = self.sim.command
        self.action_map = ActionMap.for_command(self.command, c.action_mode, c.delta_range,
                                                self.model.default_delta(self.car))  # fmt: skip
        self.n_steps = c.episode_steps
        self.dt = c.control_period_s
        n_preview = c.preview_points if c.preview_s > 0 else 0
        self.n_preview = n_preview
        self.obs_dim = N_SENSOR_OBS + n_preview + (self.model.n_states if c.full_state else 0)
        ns = self.sim.n_road_samples
        self.n_road_samples = ns
        # road samples of the whole episode, per car, at the kernel's sample times
        stride = self.sim.road_stride
        self._stride = stride
        n_tab = stride * (self.n_steps - 1) + ns
        self._offs = self.sim.road_sample_times()[0]  # at t = 0
        self._t_tab = self._offs[0] + np.arange(n_tab) * (
            self._offs[1] - self._offs[0] if ns > 1 else 0
        )
        self._t_ctrl = np.arange(self.n_steps + 1) * self.dt
        self.road_z = np.zeros((n_cars, n_tab))
        self.road_dz = np.zeros((n_cars, n_tab))
        self._z_win = np.zeros((n_cars, ns))
        self._dz_win = np.zeros((n_cars, ns))
        self.road_ctrl = np.zeros((n_cars, self.n_steps + 1, 2))
        self.road_preview = np.zeros((n_cars, self.n_steps + 1, max(n_preview, 1)))
        self.rngs = [np.random.default_rng() for _ in range(n_cars)]
        self.noise = np.zeros((n_cars, self.n_steps + 1, 4))
        self.step_count = np.zeros(n_cars, dtype=np.int64)
        self.command_now = np.zeros(n_cars)
        self.action = np.zeros(n_cars)
        self.v_est = np.zeros(n_cars)
        self.memory = np.zeros((n_cars, 2))  # travel low-pass and leaky integral, m and m s
        self.lift_off_s = np.zeros(n_cars)
        self.sos = wk_sos(1.0 / self.dt)
        self.wk_zi = np.zeros((n_cars, self.sos.shape[0], 2))
        self.sos_lo, self.sos_band = ride_band_sos(1.0 / self.dt)
        self.lo_zi = np.zeros((n_cars, self.sos_lo.shape[0], 2))
        self.band_zi = np.zeros((n_cars, self.sos_band.shape[0], 2))
        self._ride_ref = np.array([REFERENCE_BAND_RMS_M_S2[b] for b in RIDE_BANDS])
        self.severity = np.ones(n_cars)
        self.accel_wk = np.zeros(n_cars)
        self.p_static = np.zeros(n_cars)
        self.f_static = np.zeros(n_cars)
        self.rest = np.tile(self.sim.rest_state, (n_cars, 1))
        self.rest_command = np.full(n_cars, self.sim.rest_command)
        self.bump_m = np.full(n_cars, self.car.strut.bump_travel_m)
        self.rebound_m = np.full(n_cars, self.car.strut.rebound_travel_m)
        self.end_cause = np.zeros(n_cars, dtype=np.int64)
        self.weights = np.array([c.reward_weights[k] for k in REWARD_TERMS])
        self.obs = np.zeros((n_cars, self.obs_dim))
        self.terms = np.zeros((n_cars, len(REWARD_TERMS)))
        self.prev_command = np.zeros(n_cars)
        self._chatter_ref = self.model.command_step_reference(self.car)
        self.reward = np.zeros(n_cars)
        self.terminated = np.zeros(n_cars, dtype=bool)
        self.truncated = np.zeros(n_cars, dtype=bool)
        self.road_info = ["" for _ in range(n_cars)]
        self._fixed_road = self._fixed_road_tables() if c.road != "random" else None
        self._state_scale = self.model.state_scale()
        self._out = np.zeros((n_cars, len(Y)))
        self._z_body = self.model.slot("Z_BODY")

    # --- episodes ------------------------------------------------------------------

    def seed(self, car: int, seed: int | None) -> None:
        """Give ``car`` a fresh generator (``seed`` None: from the OS)."""
        self.rngs[car] = np.random.default_rng(seed)

    def _fixed_road_tables(self):
        c = self.config
        road = c.road if isinstance(c.road, Road) else make_road(c.road, **c.road_kwargs)
        if c.fade_in_s > 0:
            road = FadeIn(road, c.fade_in_s)
        return self._tabulate(road), repr(road)

    def _tabulate(self, road: Road):
        t_prev = self._t_ctrl[:, None] + self._preview_offsets()[None, :]
        return (
            np.asarray(road.elevation(self._t_tab), dtype=float),
            np.asarray(road.rate(self._t_tab), dtype=float),
            np.stack([road.elevation(self._t_ctrl), road.rate(self._t_ctrl)], axis=1),
            np.asarray(road.elevation(t_prev), dtype=float) * np.ones_like(t_prev),
        )

    def _preview_offsets(self) -> np.ndarray:
        c = self.config
        if self.n_preview == 0:
            return np.zeros(1)
        return c.preview_s * np.arange(1, self.n_preview + 1) / self.n_preview

    def _random_road_tables(self, rng: np.random.Generator):
        """An ISO 8608 road of a random class and speed (:class:`~suspension.road.RandomRoad`).

        Linear between its 5 cm samples; its profile covers the episode and
        :data:`ROAD_MARGIN_S` more, whatever the preview (the preview reads on
        into the profile's periodic continuation), so that a seed meets the same
        road with and without preview.
        """
        c = self.config
        cls = c.road_classes[int(rng.integers(len(c.road_classes)))]
        speed = float(rng.uniform(*c.speed_range_m_s))
        seed = int(rng.integers(2**31))
        length = speed * (self.n_steps * self.dt + ROAD_MARGIN_S) + 2 * ROAD_DX_M
        road: Road = RandomRoad(cls, speed, length, ROAD_DX_M, seed, "linear", periodic=True)
        if c.fade_in_s > 0:
            road = FadeIn(road, c.fade_in_s)
        info = f"ISO 8608 class {cls} at {speed:.1f} m/s (profile seed {seed})"
        severity = iso8608_gd0(cls) / SEVERITY_REF_GD0_M3 * speed / SEVERITY_REF_SPEED_M_S
        return self._tabulate(road), info, severity

    def reset_cars(self, cars: np.ndarray) -> None:
        """Start a new episode for each of ``cars`` (indices), drawing from its generator."""
        c = self.config
        for b in np.atleast_1d(cars):
            rng = self.rngs[b]
            if self._fixed_road is None:
                (z, dz, ctrl, prev), info, self.severity[b] = self._random_road_tables(rng)
            else:
                (z, dz, ctrl, prev), info = self._fixed_road
                self.severity[b] = 1.0
            self.road_z[b], self.road_dz[b], self.road_ctrl[b] = z, dz, ctrl
            if self.n_preview:
                self.road_preview[b] = prev
            self.road_info[b] = info
            self._reset_vehicle(b, rng)
            if c.sensor_noise > 0:
                self.noise[b] = rng.normal(0.0, 1.0, (self.n_steps + 1, 4)) * (
                    c.sensor_noise * NOISY_SCALES
                )
            self.step_count[b] = 0
            self.v_est[b] = 0.0
            self.memory[b] = 0.0
            self.lift_off_s[b] = 0.0
            self.wk_zi[b] = 0.0
            self.lo_zi[b] = 0.0
            self.band_zi[b] = 0.0
            self.action[b] = float(self.action_map.to_action(self.rest_command[b],
                                                             self.rest_command[b]))  # fmt: skip
            self.command_now[b] = self.prev_command[b] = self.rest_command[b]
            self.terminated[b] = self.truncated[b] = False
        self.sim.reset(np.atleast_1d(cars), self.rest[np.atleast_1d(cars)])
        self._observe(np.atleast_1d(cars))

    def _reset_vehicle(self, b: int, rng: np.random.Generator) -> None:
        """Car ``b``: the configured car, or one drawn around it (``vehicle_randomisation``)."""
        spread = self.config.vehicle_randomisation
        nominal = self.car
        params = nominal
        for _attempt in range(10):
            if spread == 0:
                break
            f = np.round(rng.uniform(1 - spread, 1 + spread, 3), 3)  # keeps rest states cacheable
            car = dataclasses.replace(
                nominal.car,
                sprung_mass_kg=nominal.car.sprung_mass_kg * f[0],
                tyre_stiffness_N_m=nominal.car.tyre_stiffness_N_m * f[1],
            )
            strut = dataclasses.replace(
                nominal.strut, precharge_Pa=nominal.strut.precharge_Pa * f[2]
            )
            try:
                params = PlantParams(
                    valve=nominal.valve, supply=nominal.supply, strut=strut, car=car
                )
                rest, c_rest = self.sim.set_car(b, params)
                break
            except (RuntimeError, ValueError):  # no static equilibrium for this draw: again
                continue
        else:
            raise RuntimeError("vehicle_randomisation: 10 draws without a static equilibrium")
        if spread == 0:  # the car the simulator was built with, packed already
            rest, c_rest = self.sim.rest_state, self.sim.rest_command
        self.rest[b] = rest
        self.rest_command[b] = c_rest
        self.p_static[b] = params.static_pressure_Pa
        self.f_static[b] = params.car.static_tyre_load_N
        self.bump_m[b] = params.strut.bump_travel_m
        self.rebound_m[b] = params.strut.rebound_travel_m

    # --- stepping --------------------------------------------------------------------

    def step(self, action: np.ndarray) -> None:
        """Advance every car one control period with ``action`` (normalised, (N,))."""
        a = np.asarray(action, dtype=float).reshape(self.n_cars)
        if not np.all(np.isfinite(a)):
            raise ValueError(f"action must be finite, got {a}")
        a = np.clip(a, -1.0, 1.0)
        self.action[:] = a
        self.prev_command[:] = self.command_now
        self.command_now[:] = self.action_map.to_command(a, self.rest_command)
        k = np.minimum(self.step_count, self.n_steps - 1)
        _gather_windows(self.road_z, self.road_dz, k * self._stride, self._z_win, self._dz_win)
        self.sim.advance(self.command_now, self._z_win, self._dz_win)
        self.step_count += 1
        self._observe(None)
        self.truncated[:] = self.step_count >= self.n_steps

    def _observe(self, cars: np.ndarray | None) -> None:
        k = np.minimum(self.step_count, self.n_steps)
        rows = np.arange(self.n_cars)
        road = self.road_ctrl[rows, k]
        out = self.sim.outputs(self.command_now, road[:, 0], road[:, 1])
        self._out = out
        failed = self.sim.failed()
        mask = np.ones(self.n_cars, dtype=bool) if cars is None else np.isin(rows, cars)
        obs = np.zeros((self.n_cars, N_SENSOR_OBS))
        remaining = (self.n_steps - self.step_count).astype(float)
        _post_step(
            mask, out, self.action, self.command_now, self.prev_command, self._chatter_ref,
            self.noise, k, self.sos, self.wk_zi,
            self.sos_lo, self.lo_zi, self.sos_band, self.band_zi, self._ride_ref,
            self.severity, remaining, self.accel_wk,
            self.v_est, self.memory, self.lift_off_s, failed, self.p_static, self.f_static,
            *self.action_map.state_normalisation(self.rest_command),
            self.dt, self.config.comfort_band_m, self.config.stop_impact_speed_m_s,
            self.config.max_lift_off_s, self.bump_m, self.rebound_m, self.weights,
            obs, self.terms, self.reward, self.terminated, self.end_cause,
        )  # fmt: skip
        sel = rows if cars is None else np.asarray(cars)
        if cars is not None:  # a reset: its observation, no reward, not terminated
            self.reward[sel] = 0.0
            self.terms[sel] = 0.0
            self.terminated[sel] = False
            self.end_cause[sel] = END_NONE
        full = self.obs
        full[sel, :N_SENSOR_OBS] = obs[sel]
        col = N_SENSOR_OBS
        if self.n_preview:
            prev = self.road_preview[sel, k[sel]] - road[sel, :1]
            full[sel, col : col + self.n_preview] = np.clip(
                prev / PREVIEW_SCALE_M, -OBS_CLIP, OBS_CLIP
            )
            col += self.n_preview
        if self.config.full_state:
            st = (self.sim.y[sel] - self.rest[sel]) / self._state_scale
            full[sel, col:] = np.clip(np.nan_to_num(st), -OBS_CLIP, OBS_CLIP)

    # --- copies ----------------------------------------------------------------------

    _STATE = (
        "road_z", "road_dz", "road_ctrl", "road_preview", "rngs", "noise", "step_count",
        "command_now", "prev_command", "action", "v_est", "memory", "lift_off_s", "wk_zi",
        "p_static", "f_static",
        "rest", "rest_command", "bump_m", "rebound_m", "end_cause", "obs", "terms", "reward",
        "terminated", "truncated",
        "road_info", "_out", "lo_zi", "band_zi", "severity", "accel_wk",
    )  # fmt: skip
    _SIM_STATE = ("y", "t", "status")

    def state_dict(self) -> dict:
        """Everything that changes while stepping, for pickling (deep copies)."""
        import copy

        d = {k: copy.deepcopy(getattr(self, k)) for k in self._STATE}
        d["sim"] = {k: getattr(self.sim, k).copy() for k in self._SIM_STATE}
        d["sim"]["packed"] = [a.copy() for a in self.sim.packed]
        return d

    def load_state_dict(self, d: dict) -> None:
        """Restore :meth:`state_dict`'s output into an engine of the same configuration."""
        import copy

        for k in self._STATE:
            setattr(self, k, copy.deepcopy(d[k]))
        for k in self._SIM_STATE:
            getattr(self.sim, k)[:] = d["sim"][k]
        for arr, saved in zip(self.sim.packed, d["sim"]["packed"], strict=True):
            arr[:] = saved

    # --- views -----------------------------------------------------------------------

    def observations(self) -> np.ndarray:
        """Observations (N, obs_dim), float32."""
        return self.obs.astype(np.float32)

    def infos(self) -> dict[str, np.ndarray]:
        """Unscaled signals, physical state, reward terms and status of every car."""
        out = self._out.copy()  # one private copy; the entries are views of it
        terms = self.terms.copy()
        return {
            "state": self.sim.y.copy(),
            "time_s": self.step_count * self.dt,
            "command": self.command_now.copy(),
            "actuator_state": out[:, Y.ACTUATOR_STATE],
            "body_position_m": self.sim.y[:, self._z_body].copy(),
            "body_accel_m_s2": out[:, Y.BODY_ACCEL],
            "travel_m": out[:, Y.TRAVEL],
            "travel_rate_m_s": out[:, Y.TRAVEL_RATE],
            "tyre_load_N": out[:, Y.TYRE_LOAD],
            "strut_pressure_Pa": out[:, Y.STRUT_PRESSURE],
            "hydraulic_power_W": out[:, Y.HYDRAULIC_POWER],
            "body_velocity_m_s": out[:, Y.BODY_VELOCITY],
            "reward_terms": {k: terms[:, j] for j, k in enumerate(REWARD_TERMS)},
            "accel_wk_m_s2": self.accel_wk.copy(),
            "road_severity": self.severity.copy(),
            "diverged": self.sim.failed().copy(),
            "end_cause": self.end_cause.copy(),
        }
