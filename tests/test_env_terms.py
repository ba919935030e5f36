"""The env engine's compiled pieces, each on its own: sensing, reward terms, end causes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from envs import observation as ob
from envs.reward import (
    BUDGET_EXCESS_REF,
    HANDLING_REF,
    HEIGHT_BAND_M,
    REWARD_TERMS,
    STEP_COST_CAP,
    TERM,
    TERM_CAP,
    TRAVEL_REF_M,
    reward_terms,
    step_reward,
    travel_budget_m,
)
from envs.termination import (
    END_LIFT_OFF,
    END_NONE,
    END_OUT_OF_RANGE,
    END_STOP_STRIKE,
    STOP_PENETRATION_LIMIT_M,
    end_cause,
)


def test_slots_follow_their_tables():
    assert [m.name.lower() for m in ob.OBS] == list(ob.OBS_NAMES)
    assert [int(m) for m in ob.OBS] == list(range(ob.N_SENSOR_OBS))
    assert [m.name.lower() for m in TERM] == list(REWARD_TERMS)


def test_sense_scales_each_signal_and_advances_the_filters():
    obs = np.zeros(ob.N_SENSOR_OBS)
    v_est, memory = np.array([0.2]), np.array([0.01, 0.03])
    noise = np.array([0.5, 0.001, 0.01, 1e4])
    dt = 0.01
    ob.sense(2.0, 0.02, -0.3, 5.1e6, 0.4, 0.25, noise, 5.0e6, 0.1, 2.0, 0.5, dt,
             v_est, memory, obs)  # fmt: skip
    alpha = math.exp(-dt / ob.VELOCITY_ESTIMATE_TAU_S)
    beta = math.exp(-dt / ob.TRAVEL_LOWPASS_TAU_S)
    gamma = math.exp(-dt / ob.TRAVEL_INTEGRAL_TAU_S)
    assert obs[ob.OBS_SLOT["body_accel"]] == pytest.approx(2.5 / ob.ACCEL_SCALE_M_S2)
    assert obs[ob.OBS_SLOT["travel"]] == pytest.approx(0.021 / ob.TRAVEL_SCALE_M)
    assert obs[ob.OBS_SLOT["travel_rate"]] == pytest.approx(-0.29 / ob.TRAVEL_RATE_SCALE_M_S)
    assert obs[ob.OBS_SLOT["strut_pressure"]] == pytest.approx(1.1e5 / ob.PRESSURE_SCALE_PA)
    assert obs[ob.OBS_SLOT["actuator_state"]] == pytest.approx((0.4 - 0.1) * 2.0 - 0.5)
    assert obs[ob.OBS_SLOT["last_action"]] == 0.25
    assert v_est[0] == pytest.approx(alpha * 0.2 + dt * 2.5)
    assert memory[0] == pytest.approx(beta * 0.01 + (1 - beta) * 0.021)
    assert memory[1] == pytest.approx(gamma * 0.03 + dt * 0.021)
    assert obs[ob.OBS_SLOT["travel_integral"]] == pytest.approx(
        memory[1] / ob.TRAVEL_INTEGRAL_SCALE_M_S)  # fmt: skip


def test_clip_observation_clips_and_zeroes_non_finite():
    o = np.array([20.0, -30.0, np.nan, np.inf, 0.3])
    ob.clip_observation(o)
    assert o.tolist() == [ob.OBS_CLIP, -ob.OBS_CLIP, 0.0, 0.0, 0.3]


def test_reward_terms_closed_forms_and_caps():
    terms = np.zeros(len(REWARD_TERMS))
    f_static, sev, band = 3000.0, 2.0, 0.05
    ms = (1.5 * travel_budget_m(sev)) ** 2  # a running RMS half as much again as the budget
    reward_terms(1.0, 2.0, sev, 0.07, band, -0.02, 3300.0, f_static, 500.0, 3.0, ms, terms)
    assert terms[TERM.RIDE] == pytest.approx(0.5 * (1 + 4) / sev)
    assert terms[TERM.HANDLING] == pytest.approx((0.1 / HANDLING_REF) ** 2 / sev)
    assert terms[TERM.TRAVEL] == pytest.approx(2.0**2)  # 2 cm beyond the band, nothing inside
    assert terms[TERM.HEIGHT] == pytest.approx(((0.02 - HEIGHT_BAND_M) / TRAVEL_REF_M) ** 2 / sev)
    assert terms[TERM.POWER] == pytest.approx(0.5)
    assert terms[TERM.CHATTER] == pytest.approx(9.0)
    assert terms[TERM.TRAVEL_BUDGET] == pytest.approx((0.5 / BUDGET_EXCESS_REF) ** 2)
    # the budget: 1.2 x sqrt(t_ref^2 sev + floor^2), here at sev 2: 1.2 sqrt(11.1^2 2 + 7^2) mm
    assert travel_budget_m(sev) == pytest.approx(1.2 * np.sqrt(2 * 0.0111**2 + 0.007**2))
    reward_terms(0.0, 0.0, 1.0, 0.049, band, 0.0, 3000.0, f_static, 0.0, 0.0, 0.0, terms)
    assert terms[TERM.TRAVEL] == 0.0  # within the band travel is free
    reward_terms(0.0, 0.0, 1.0, 0.0, band, HEIGHT_BAND_M - 1e-4, 3000.0, f_static, 0.0, 0.0,
                 (0.99 * travel_budget_m(1.0)) ** 2, terms)  # fmt: skip
    assert terms[TERM.HEIGHT] == 0.0  # and so is the height within its band
    assert terms[TERM.TRAVEL_BUDGET] == 0.0  # and the running RMS travel within its budget
    reward_terms(0.0, 0.0, 0.2, 0.0, band, 0.02, 3000.0, f_static, 0.0, 0.0, 0.0, terms)
    assert terms[TERM.HEIGHT] == pytest.approx(
        ((0.02 - HEIGHT_BAND_M) / TRAVEL_REF_M) ** 2
    )  # smooth
    reward_terms(1e3, 0.0, 1.0, 0.0, band, 0.0, 3000.0, f_static, -50.0, 0.0, 0.0, terms)
    assert terms[TERM.RIDE] == TERM_CAP and terms[TERM.POWER] == 0.0  # regenerated: not paid
    w = np.ones(len(REWARD_TERMS))
    assert step_reward(terms, w) == -STEP_COST_CAP
    n = len(REWARD_TERMS)
    assert step_reward(np.full(n, 0.1), w) == pytest.approx(-0.1 * n)


def test_end_cause_precedence():
    bump, rebound, stop_speed, max_lift = 0.08, 0.1, 0.5, 0.1
    args = (bump, rebound, stop_speed, max_lift)
    assert end_cause(0.0, 0.0, 0.0, 0.0, *args) == END_NONE
    assert end_cause(-bump, -0.6, -0.6, 0.0, *args) == END_STOP_STRIKE
    assert end_cause(-bump, -0.4, -0.4, 0.0, *args) == END_NONE  # met slowly: no strike
    deep = -bump - STOP_PENETRATION_LIMIT_M - 1e-3
    assert end_cause(deep, -0.6, -0.6, 0.2, *args) == END_OUT_OF_RANGE  # before strike, lift
    assert end_cause(0.0, 0.0, 0.0, 0.2, *args) == END_LIFT_OFF
    assert end_cause(0.0, -6.0, 0.0, 0.0, *args) == END_OUT_OF_RANGE  # the wheel at 6 m/s
