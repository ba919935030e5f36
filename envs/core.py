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

Reward: :mod:`envs.reward` (its terms, caps and filters). Termination:
:mod:`envs.termination` (when an episode ends early, and why) and the reward (what that
costs).

The ISO 2631 Wk-weighted acceleration (online, bilinear) is in ``info["accel_wk_m_s2"]``
for the benchmark's Wk column; it is no longer a reward term.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numba import njit

from suspension.actuators import make_actuator
from suspension.actuators.valve_force_map import CHATTER_REF_A as VALVE_CHATTER_REF_A
from suspension.road import FadeIn, RandomRoad, Road, iso8608_gd0, make_road, road_speed_m_s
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
    OBS_SLOT,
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
    clip_observation,
    sense,
)
from .reward import (  # noqa: F401 (re-exported: the engine's reward)
    CHATTER_REF_STEPS,
    REWARD_TERMS,
    SEVERITY_REF_GD0_M3,
    SEVERITY_REF_SPEED_M_S,
    STEP_COST_CAP,
    TERM_CAP,
    TERMINATION_STEP_COST,
    _sos_step,
    command_hf_sos,
    height_step,
    mean_square_step,
    reward_terms,
    ride_band_sos,
    step_reward,
    wk_sos,
)
from .termination import (  # noqa: F401 (re-exported: the engine's end causes)
    END_CAUSES,
    END_DIVERGED,
    END_LIFT_OFF,
    END_NONE,
    END_OUT_OF_RANGE,
    END_STOP_STRIKE,
    end_cause,
)

#: The valves' command step, A (the actuator declares its own:
#: ``Actuator.command_step_reference``); the chatter term prices the command above 6 Hz per
#: ``CHATTER_REF_STEPS`` of it.
CHATTER_REF_A = VALVE_CHATTER_REF_A
#: Sample spacing of a random road's profile, m.
ROAD_DX_M = 0.05
#: A random road's profile covers the episode plus this much, s, whatever the preview.
ROAD_MARGIN_S = 0.1


@njit(cache=True)
def _post_step(
    mask, out, action, command, rest_command, chatter_ref, noise, step, sos, wk_zi, sos_lo,
    lo_zi, sos_band, band_zi, sos_hf, hf_zi, height, travel_ms, ride_ref, severity, remaining,
    wk_out, v_est, memory, lift_off_s,
    failed, p_static, f_static, state_offset, state_gain, state_shift, dt, band_m, stop_speed,
    max_lift_s, bump_m, rebound_m, weights, obs, terms, reward, terminated, end_cause_out,
):  # fmt: skip
    """Every car's observation (:func:`~envs.observation.sense`), reward terms
    (:func:`~envs.reward.reward_terms`) and end (:func:`~envs.termination.end_cause`)
    after a step, in slots generated from their tables (compiled)."""
    for b in range(out.shape[0]):
        if not mask[b]:
            continue
        if failed[b]:
            reward[b] = -STEP_COST_CAP - TERMINATION_STEP_COST * remaining[b]
            terminated[b] = True
            end_cause_out[b] = END_DIVERGED
            terms[b, :] = 0.0
            wk_out[b] = 0.0
            continue
        a = out[b, Y.BODY_ACCEL]
        travel = out[b, Y.TRAVEL]
        rate = out[b, Y.TRAVEL_RATE]
        sense(a, travel, rate, out[b, Y.STRUT_PRESSURE], out[b, Y.ACTUATOR_STATE], action[b],
              noise[b, step[b]], p_static[b], state_offset[b], state_gain, state_shift, dt,
              v_est[b : b + 1], memory[b], obs[b])  # fmt: skip
        wk_out[b] = _sos_step(sos, wk_zi[b], a)
        a_lo = _sos_step(sos_lo, lo_zi[b], a) / ride_ref[0]
        a_band = _sos_step(sos_band, band_zi[b], a) / ride_ref[1]
        cmd_hf = _sos_step(sos_hf, hf_zi[b], command[b] - rest_command[b]) / chatter_ref
        height[b] = height_step(height[b], travel, dt)
        travel_ms[b] = mean_square_step(travel_ms[b], travel, dt)
        reward_terms(a_lo, a_band, severity[b], travel, band_m, height[b], out[b, Y.TYRE_LOAD],
                     f_static[b], out[b, Y.PUMP_POWER], cmd_hf, travel_ms[b],
                     terms[b])  # fmt: skip
        r = step_reward(terms[b], weights)
        if out[b, Y.TYRE_LOAD] <= 0.0:
            lift_off_s[b] += dt
        else:
            lift_off_s[b] = 0.0
        cause = end_cause(travel, rate, out[b, Y.BODY_VELOCITY], lift_off_s[b], bump_m[b],
                          rebound_m[b], stop_speed, max_lift_s)  # fmt: skip
        end_cause_out[b] = cause
        terminated[b] = cause != END_NONE
        if terminated[b]:
            r -= TERMINATION_STEP_COST * remaining[b]
        reward[b] = r
    for b in range(obs.shape[0]):
        if mask[b]:
            clip_observation(obs[b])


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
        #: the car the controller is designed for (what its ECU knows; EnvConfig.design_car)
        self.design: PlantParams = c.design_params
        self.action_map = ActionMap.for_command(self.command, c.action_mode, c.delta_range,
                                                self.model.default_delta(self.design))  # fmt: skip
        #: the design car's rest command: the reference of every car's action and observation
        self.reference_command = (self.sim.rest_command if self.design == self.car
                                  else float(self.model.rest(self.design)[1]))  # fmt: skip
        self.reference_pressure_Pa = self.design.static_pressure_Pa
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
        self.sos_hf = command_hf_sos(1.0 / self.dt)
        self.hf_zi = np.zeros((n_cars, self.sos_hf.shape[0], 2))
        self.height = np.zeros(n_cars)  # the reward's ride height: the low-passed travel, m
        self.travel_ms = np.zeros(n_cars)  # the travel budget's running mean square, m^2
        self._ride_ref = np.array([REFERENCE_BAND_RMS_M_S2[b] for b in RIDE_BANDS])
        self.severity = np.ones(n_cars)
        self.accel_wk = np.zeros(n_cars)
        self.p_static = np.zeros(n_cars)
        self.f_static = np.zeros(n_cars)
        self.rest = np.tile(self.sim.rest_state, (n_cars, 1))
        #: the design car's rest state: what the full-state observation is taken about (the
        #: driven car's own rest would hand the controller its true trim)
        design_rest = self.sim.rest_state if self.design == self.car else (
            self.model.rest(self.design)[0])  # fmt: skip
        self.reference_state = np.array(design_rest, dtype=float)
        self._parked_rest: np.ndarray | None = None  # the car parked, filled for the design
        #: the reference command of each car (the design car's rest command, whatever car
        #: is driven: the env levels no car; a delta action is an offset from it)
        self.rest_command = np.full(n_cars, self.reference_command)
        self.bump_m = np.full(n_cars, self.car.strut.bump_travel_m)
        self.rebound_m = np.full(n_cars, self.car.strut.rebound_travel_m)
        self.end_cause = np.zeros(n_cars, dtype=np.int64)
        self.weights = np.array([c.reward_weights[k] for k in REWARD_TERMS])
        self.obs = np.zeros((n_cars, self.obs_dim))
        self.terms = np.zeros((n_cars, len(REWARD_TERMS)))
        self._chatter_ref = CHATTER_REF_STEPS * self.model.command_step_reference(self.car)
        self.reward = np.zeros(n_cars)
        self.terminated = np.zeros(n_cars, dtype=bool)
        self.truncated = np.zeros(n_cars, dtype=bool)
        self.road_info = ["" for _ in range(n_cars)]
        #: each car's forward speed on its road, m/s (NaN on a road that has none: a flat
        #: road, a sine sweep), for the energy per distance
        self.road_speed_m_s = np.full(n_cars, np.nan)
        self._fixed_road = self._fixed_road_tables() if c.road != "random" else None
        self._state_scale = self.model.state_scale()
        self._out = np.zeros((n_cars, len(Y)))
        self._z_body = self.model.slot("Z_BODY")
        #: the sensor readings of the last sensor_delay_steps control periods, newest first
        self._sensor_hist = np.zeros((n_cars, c.sensor_delay_steps + 1, N_SENSOR_OBS))

    # --- episodes ------------------------------------------------------------------

    def seed(self, car: int, seed: int | None) -> None:
        """Give ``car`` a fresh generator (``seed`` None: from the OS)."""
        self.rngs[car] = np.random.default_rng(seed)

    def _fixed_road_tables(self):
        c = self.config
        road = c.road if isinstance(c.road, Road) else make_road(c.road, **c.road_kwargs)
        self._fixed_road_speed_m_s = road_speed_m_s(road)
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
        return self._tabulate(road), info, severity, speed

    def reset_cars(self, cars: np.ndarray) -> None:
        """Start a new episode for each of ``cars`` (indices), drawing from its generator."""
        c = self.config
        for b in np.atleast_1d(cars):
            rng = self.rngs[b]
            if self._fixed_road is None:
                (z, dz, ctrl, prev), info, self.severity[b], speed = self._random_road_tables(rng)
                self.road_speed_m_s[b] = speed
            else:
                (z, dz, ctrl, prev), info = self._fixed_road
                self.severity[b] = 1.0
                speed = self._fixed_road_speed_m_s
                self.road_speed_m_s[b] = np.nan if speed is None else speed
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
            self.hf_zi[b] = 0.0
            self.height[b] = 0.0
            self.travel_ms[b] = 0.0
            self.action[b] = float(self.action_map.to_action(self.rest_command[b],
                                                             self.rest_command[b]))  # fmt: skip
            self.command_now[b] = self.rest_command[b]
            self.terminated[b] = self.truncated[b] = False
        self.sim.reset(np.atleast_1d(cars), self.rest[np.atleast_1d(cars)])
        self._observe(np.atleast_1d(cars))

    def _reset_vehicle(self, b: int, rng: np.random.Generator) -> None:
        """Car ``b``: the configured car, or one drawn around it (``vehicle_randomisation``,
        ``payload_randomisation``). It starts at its own rest; its reference command and
        pressure stay the design car's (:attr:`design`): the env levels no car."""
        spread = self.config.vehicle_randomisation
        payload = self.config.payload_randomisation
        nominal = self.car
        params = nominal
        drawn = spread > 0 or payload > 0
        filled_for = None if self.design == nominal else self.design
        for _attempt in range(10):
            if not drawn:
                break
            f = np.round(rng.uniform(1 - spread, 1 + spread, 2), 3)  # keeps rest states cacheable
            m = round(float(rng.uniform(1 - payload, 1 + payload)), 3) if payload > 0 else 1.0
            car = dataclasses.replace(
                nominal.car,
                sprung_mass_kg=nominal.car.sprung_mass_kg * m,
                tyre_stiffness_N_m=nominal.car.tyre_stiffness_N_m * f[0],
            )
            strut = dataclasses.replace(
                nominal.strut, precharge_Pa=nominal.strut.precharge_Pa * f[1]
            )
            try:
                params = PlantParams(
                    valve=nominal.valve, supply=nominal.supply, strut=strut, car=car
                )
                rest, _ = self.sim.set_car(b, params, self.design)
                break
            except (RuntimeError, ValueError):  # no static equilibrium for this draw: again
                continue
        else:
            raise RuntimeError(
                "vehicle_randomisation, payload_randomisation: 10 draws without a static "
                "equilibrium"
            )
        if not drawn and filled_for is None:  # the car the simulator was built with
            rest = self.sim.rest_state
        elif not drawn:  # parked with its strut filled for the design car
            rest = self._parked_rest
            if rest is None:
                rest = self._parked_rest = self.model.parked(nominal, filled_for)[0]
        self.rest[b] = rest
        self.p_static[b] = self.reference_pressure_Pa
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
            mask, out, self.action, self.command_now, self.rest_command, self._chatter_ref,
            self.noise, k, self.sos, self.wk_zi,
            self.sos_lo, self.lo_zi, self.sos_band, self.band_zi, self.sos_hf, self.hf_zi,
            self.height, self.travel_ms, self._ride_ref,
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
        full[sel, :N_SENSOR_OBS] = self._delayed(obs, sel, cars is not None)
        col = N_SENSOR_OBS
        if self.n_preview:
            prev = self.road_preview[sel, k[sel]] - road[sel, :1]
            full[sel, col : col + self.n_preview] = np.clip(
                prev / PREVIEW_SCALE_M, -OBS_CLIP, OBS_CLIP
            )
            col += self.n_preview
        if self.config.full_state:
            st = (self.sim.y[sel] - self.reference_state) / self._state_scale
            full[sel, col:] = np.clip(np.nan_to_num(st), -OBS_CLIP, OBS_CLIP)

    def _delayed(self, obs: np.ndarray, sel: np.ndarray, reset: bool) -> np.ndarray:
        """The sensor observation of cars ``sel`` as the ECU reads it, ``sensor_delay_s`` late.

        The readings of the last ``d`` control periods wait in a history (a reset fills
        it with the rest's readings); the last action is the ECU's own and is never late.
        """
        d = self.config.sensor_delay_steps
        if d == 0:
            return obs[sel]
        hist = self._sensor_hist
        if reset:
            hist[sel] = obs[sel][:, None, :]
        else:
            hist[:, 1:] = hist[:, :-1].copy()
            hist[:, 0] = obs
        late = hist[sel, d].copy()
        late[:, OBS_SLOT["last_action"]] = obs[sel, OBS_SLOT["last_action"]]
        return late

    # --- copies ----------------------------------------------------------------------

    _STATE = (
        "road_z", "road_dz", "road_ctrl", "road_preview", "rngs", "noise", "step_count",
        "command_now", "action", "v_est", "memory", "lift_off_s", "wk_zi",
        "p_static", "f_static",
        "rest", "rest_command", "bump_m", "rebound_m", "end_cause", "obs", "terms", "reward",
        "terminated", "truncated",
        "road_info", "_out", "lo_zi", "band_zi", "hf_zi", "height", "travel_ms", "severity",
        "accel_wk",
        "_sensor_hist",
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
            "pump_power_W": out[:, Y.PUMP_POWER],
            "strut_power_W": out[:, Y.STRUT_POWER],
            "coil_power_W": out[:, Y.COIL_POWER],
            "body_velocity_m_s": out[:, Y.BODY_VELOCITY],
            "reward_terms": {k: terms[:, j] for j, k in enumerate(REWARD_TERMS)},
            "accel_wk_m_s2": self.accel_wk.copy(),
            "road_severity": self.severity.copy(),
            "diverged": self.sim.failed().copy(),
            "end_cause": self.end_cause.copy(),
        }
