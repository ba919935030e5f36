"""The default reward as a contract of incentives: ending early never pays, every step is
bounded, and it ranks controllers as the benchmark's ride index does."""

import numpy as np
import pytest
from scipy.stats import spearmanr

from controllers import CONTROLLERS, Passive
from envs.config import EnvConfig
from envs.core import STEP_COST_CAP, TERMINATION_STEP_COST
from envs.evaluation import metrics, run
from envs.sb3 import SB3VecEnv
from envs.vector import ActiveSuspensionVectorEnv


@pytest.mark.parametrize("road_class", ["A", "B", "C", "D"])
@pytest.mark.slow
def test_dropping_the_car_or_driving_the_current_to_a_limit_never_pays(road_class):
    """16 seeds each: passive; passive that drops to 0 A at 1 s; the current held at
    either limit (0 and 0.8 A). In absolute action mode, so that 0 A and the limits are
    reachable (the delta mode's band, rest +- 0.25 A, lies inside them); the reward is the
    same in both modes. Before this reward, the drop scored -1129 on class D against
    passive's -6575 and won on 98 % of the roads."""
    n = 16
    kw = {"actuator": "full_valve", "road_classes": (road_class,), "action_mode": "absolute"}
    env = ActiveSuspensionVectorEnv(4 * n, **kw)
    obs, _ = env.reset(seed=[s for _ in range(4) for s in range(100, 100 + n)])
    ctrl = Passive(EnvConfig.from_kwargs(**kw))
    ret, done = np.zeros(4 * n), np.zeros(4 * n, dtype=bool)
    for k in range(env.core.n_steps):
        a = ctrl.predict(obs, episode_start=np.full(4 * n, k == 0))[0].copy()
        if k >= 100:
            a[n : 2 * n] = -1.0  # drop to 0 A at 1 s
        a[2 * n : 3 * n], a[3 * n :] = 1.0, -1.0
        obs, r, term, _, _ = env.step(a)
        ret += np.where(done, 0.0, r)
        done |= term
    passive, drop, high, low = (ret[j * n : (j + 1) * n].mean() for j in range(4))
    print(f"class {road_class}: passive {passive:.0f}, drop {drop:.0f}, 0.8 A {high:.0f}, "
          f"0 A {low:.0f}")  # fmt: skip
    assert not done[:n].any()
    assert drop < passive and high < passive and low < passive
    assert max(drop, high, low) < 2.0 * passive  # and by a wide margin


def test_a_terminated_step_costs_the_remaining_steps_and_every_step_is_bounded():
    env = ActiveSuspensionVectorEnv(8, actuator="reduced_valve", road_classes=("G", "H"),
                                    speed_range_m_s=(30.0, 40.0), episode_s=5.0)  # fmt: skip
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    bound = STEP_COST_CAP
    assert TERMINATION_STEP_COST >= STEP_COST_CAP  # no continuation costs more than ending
    seen_terminal = False
    for _ in range(500):
        steps_before = env.core.step_count.copy()
        _, r, term, _, _ = env.step(rng.uniform(-1, 1, (8, 1)).astype(np.float32))
        assert np.all(np.isfinite(r))
        live = ~term
        assert np.all(-r[live] <= bound + 1e-9)
        for b in np.flatnonzero(term):
            seen_terminal = True
            remaining = env.core.n_steps - (steps_before[b] + 1)
            assert -r[b] >= TERMINATION_STEP_COST * remaining - 1e-9
            assert -r[b] <= TERMINATION_STEP_COST * remaining + bound + 1e-9
    assert seen_terminal


def test_the_reward_ranks_the_controllers_as_the_ride_index_does():
    """The quick suite's random roads on the full valve: Spearman >= 0.8 between mean return
    and mean ride index. Before, the Wk term (mostly 6-20 Hz) ranked passive first.

    The default weights of the travel and handling terms were lowered with this ranking in
    view (at 0.5 each it was 0.7), so it pins that choice on these roads; the independent
    part is the ride term itself, built from the score's definition, not fitted to it.
    """
    # the controllers on the valve car that read only its sensors (sealed is another plant,
    # preview reads another observation)
    names = [n for n, c in CONTROLLERS.items()
             if not getattr(c, "runs_on_actuator", None) and n != "preview"]  # fmt: skip
    ret = {n: [] for n in names}
    ride = {n: [] for n in names}
    for cls, speed, seeds in (("C", 20.0, [1, 2, 3]), ("B", 30.0, [1, 2])):
        kw = {"actuator": "full_valve", "road_classes": (cls,), "speed_range_m_s": (speed, speed)}
        cfg = EnvConfig.from_kwargs(**kw, episode_s=10.0)
        tr = run([CONTROLLERS[n](cfg) for n in names], kw, seeds, 10.0)
        for j, n in enumerate(names):
            for s in range(len(seeds)):
                car = j * len(seeds) + s
                assert tr.ended_at[car] == tr.time_s.size
                ret[n].append(tr.reward[:, car].sum())
                ride[n].append(metrics(tr, car, cfg.car)["ride_index"])
    r = [-np.mean(ret[n]) for n in names]
    i = [np.mean(ride[n]) for n in names]
    rho = spearmanr(r, i).statistic
    print(
        f"Spearman {rho:.2f}:",
        {n: (round(x), round(y, 3)) for n, x, y in zip(names, r, i, strict=True)},
    )
    assert rho >= 0.8
    # and passive's cost per step is of order one
    assert 0.5 < np.mean(ret["passive"]) / -1000 < 3.0


def test_sb3_infos_carry_the_physical_signals_every_step():
    venv = SB3VecEnv(3, actuator="reduced_valve")
    venv.seed(1)
    venv.reset()
    for _ in range(3):
        venv.step_async(np.zeros((3, 1)))
        _, rewards, _, infos = venv.step_wait()
        for info, rw in zip(infos, rewards, strict=True):
            assert {"body_accel_m_s2", "travel_m", "tyre_load_N", "reward_terms"} <= set(info)
            w = venv.config.reward_weights
            assert rw == pytest.approx(-sum(w[t] * x for t, x in info["reward_terms"].items()),
                                       rel=1e-5)  # fmt: skip


def test_the_chatter_term_is_the_commands_change_per_step_over_10_mA_squared():
    """Independent of the kernel: the command is rest + action * delta_range in delta mode."""
    from envs.core import CHATTER_REF_A

    venv = SB3VecEnv(2, actuator="reduced_valve", reward_weights={"chatter": 1.0})
    venv.seed(4)
    venv.reset()
    delta = venv.core.action_map.delta
    a0, a1 = np.array([[0.1], [-0.3]]), np.array([[0.15], [-0.2]])
    venv.step(a0)
    _, _, _, infos = venv.step(a1)
    for b in range(2):
        expected = ((a1[b, 0] - a0[b, 0]) * delta / CHATTER_REF_A) ** 2
        assert infos[b]["reward_terms"]["chatter"] == pytest.approx(expected, rel=1e-9)
    # and the default reward leaves it out (weight 0: a dither the agents use, see envs.core)
    assert EnvConfig().reward_weights["chatter"] == 0.0
