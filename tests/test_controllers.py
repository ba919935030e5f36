"""Controllers: their interface, their physics, and that they do what they are for."""

import gymnasium as gym
import numpy as np
import pytest

import envs  # noqa: F401
from controllers import LQR, Groundhook, Hybrid, Passive, Skyhook
from controllers.base import Sensors, ValveMap
from controllers.evaluation import score
from envs.config import EnvConfig
from suspension.plant_model import Plant
from suspension.reduced_valve import ReducedValveParams

REDUCED_C = {"valve_model": "reduced", "road_classes": ("C",), "speed_range_m_s": (20.0, 20.0)}


@pytest.fixture(scope="module")
def plant():
    return Plant()


def test_sb3_evaluate_policy_runs_a_classical_controller():
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.monitor import Monitor

    env = Monitor(gym.make("ActiveSuspension-v0", **REDUCED_C, episode_s=1.0))
    cfg = EnvConfig(**REDUCED_C, episode_s=1.0)
    mean, std = evaluate_policy(Skyhook(cfg), env, n_eval_episodes=2)
    assert np.isfinite(mean) and mean < 0 and np.isfinite(std)


def test_valve_map_inverts_the_static_characteristic(plant):
    vm = ValveMap(plant)
    rv = ReducedValveParams.from_full(plant.params)
    assert vm.current_for_force(0.0) == pytest.approx(vm.static_current_A)
    for f in (-800.0, 300.0, 1500.0):
        i = vm.current_for_force(f)
        assert rv.set_pressure_Pa(i) == pytest.approx(vm.p_static_Pa + f / vm.area_m2, rel=1e-9)
    assert vm.current_for_force(-1e6) == pytest.approx(vm._i[0])  # saturates, never extrapolates


def _sensors(v_body=0.0, rate=0.0):
    one = np.array([0.0])
    return Sensors(one, one, np.array([rate]), one, one, np.array([v_body]))


def test_skyhook_and_groundhook_push_the_right_way(plant):
    sky = Skyhook(plant=plant, height_hold=False)
    rest = sky.valve.static_current_A
    start = np.array([True])
    assert sky.act(_sensors(v_body=0.2), start)[0] < rest  # body rising: less strut force
    assert sky.act(_sensors(v_body=-0.2), start)[0] > rest
    ground = Groundhook(plant=plant, height_hold=False)
    # wheel moving up (v_wheel = v_body - rate > 0): the damper to ground pulls the wheel down,
    # so the strut pushes harder
    assert ground.act(_sensors(v_body=0.0, rate=-0.2), start)[0] > rest
    hyb = Hybrid(plant=plant, alpha=1.0, height_hold=False)
    np.testing.assert_allclose(hyb.act(_sensors(0.1), start), sky.act(_sensors(0.1), start))


def test_bad_gains_are_refused(plant):
    with pytest.raises(ValueError, match="c_sky_N_s_m"):
        Skyhook(plant=plant, c_sky_N_s_m=-1.0)
    with pytest.raises(ValueError, match="alpha"):
        Hybrid(plant=plant, alpha=1.5)
    with pytest.raises(ValueError, match="current_ref_A"):
        LQR(plant=plant, current_ref_A=0.0)


def test_lqr_closed_loop_is_stable_and_its_design_model_has_the_car_modes(plant):
    lqr = LQR(plant=plant)
    assert np.all(np.real(lqr.closed_loop_poles) < 0)
    f = np.abs(np.linalg.eigvals(lqr.model.A)) / (2 * np.pi)
    # a body mode near 1 Hz and a wheel hop near sqrt(k_t / m_u) / 2 pi = 11 Hz
    assert np.any((f > 0.7) & (f < 1.5))
    k_t, m_u = plant.params.car.tyre_stiffness_N_m, plant.params.car.unsprung_mass_kg
    assert np.any(np.abs(f - np.sqrt(k_t / m_u) / (2 * np.pi)) < 1.5)


def test_predict_takes_single_and_batched_observations(plant):
    c = Passive(plant=plant)
    obs = np.zeros(7, dtype=np.float32)
    a, state = c.predict(obs)
    assert a.shape == (1,) and state is None
    a, _ = c.predict(np.zeros((5, 7)), episode_start=np.ones(5, dtype=bool))
    assert a.shape == (5, 1)
    np.testing.assert_allclose(a, 2 * c.valve.static_current_A / c.valve.rated_A - 1, atol=1e-6)


def test_skyhook_and_lqr_lower_the_0_2_hz_band_on_the_reduced_car(plant):
    res = score([Passive(plant=plant), Skyhook(plant=plant), LQR(plant=plant)], REDUCED_C,
                [7, 8], 6.0)  # fmt: skip
    p, sky, lqr = (r["accel_band_rms_m_s2"]["0-2Hz"] for r in res)
    assert sky < 0.85 * p and lqr < 0.85 * p


def test_default_gains_are_what_the_tuning_functions_produce():
    from controllers import classical, lqr

    c_sky, height = classical.tune_skyhook()
    assert (c_sky, height) == (classical.SKYHOOK_C_SKY, classical.SKYHOOK_HEIGHT_N_M)
    c_ground = classical.tune_groundhook()
    assert c_ground == classical.GROUNDHOOK_C_GROUND
    assert classical.tune_hybrid(c_sky, c_ground, height) == classical.HYBRID_ALPHA
    assert lqr.tune_lqr() == (lqr.LQR_HEIGHT_REF_M_S, lqr.LQR_CURRENT_REF_A)
