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


class Dither:
    """The dither game: passive plus a square wave of ``amp_A`` at ``freq_Hz`` on the command."""

    def __init__(self, config: EnvConfig, amp_A: float, freq_Hz: float):
        self.passive, self.amp, self.freq = Passive(config), amp_A, freq_Hz
        self.delta = self.passive.action_map.delta
        self.half_period = round(0.5 / (freq_Hz * config.control_period_s))
        self.k = 0

    def reset(self):
        self.passive.reset()
        self.k = 0

    def predict(self, obs, episode_start=None, **_):
        a = self.passive.predict(obs, episode_start=episode_start)[0]
        sign = 1.0 if (self.k // self.half_period) % 2 == 0 else -1.0
        self.k += 1
        return np.clip(a + sign * self.amp / self.delta, -1.0, 1.0), None


#: The env's own default roads (ISO classes A-D at 10-30 m/s), 16 seeds.
DEFAULT_ROAD_SEEDS = list(range(1000, 1016))
GAMES = {"dither 50 mA 50 Hz": (0.05, 50.0), "dither 50 mA 25 Hz": (0.05, 25.0),
         "dither 25 mA 50 Hz": (0.025, 50.0)}  # fmt: skip


@pytest.fixture(scope="module")
def default_roads():
    """Every policy that reads a valve car's sensors (the classical controllers, the shipped
    agents without preview, the dither games) on the env's default roads, full valve: per
    policy its returns, each road's ride index over passive's, travel over passive's and
    runs ended early."""
    from controllers.registry import build, expand

    kw = {"actuator": "full_valve"}
    cfg = EnvConfig.from_kwargs(**kw)
    names = [n for n, c in CONTROLLERS.items()
             if not getattr(c, "runs_on_actuator", None) and "preview" not in n]  # fmt: skip
    policies = [CONTROLLERS[n](cfg) for n in names]
    agents = [*expand("ppo")[1], "sac"]
    policies += [build(a, cfg)[1] for a in agents]
    policies += [Dither(cfg, amp, f) for amp, f in GAMES.values()]
    names += agents + list(GAMES)
    seeds = DEFAULT_ROAD_SEEDS
    tr = run(policies, kw, seeds, cfg.episode_s)
    n = tr.time_s.size
    own = tr.episode_returns()
    out = {}
    for j, name in enumerate(names):
        cars = [j * len(seeds) + s for s in range(len(seeds))]
        ms = [metrics(tr, c, cfg.car) for c in cars]
        out[name] = {
            "return": own[cars],
            # a run that ended before 3 s has no score (nan): it counts as ended
            "ride": np.array([np.nan if m is None else m["ride_index"] for m in ms]),
            "travel": np.array([np.nan if m is None else m["travel_rms_m"] for m in ms]),
            "ended": int(sum(tr.ended_at[c] < n for c in cars)),
        }
    for name in out:
        out[name]["ride_x"] = out[name]["ride"] / out["passive"]["ride"]
        out[name]["travel_x"] = out[name]["travel"] / out["passive"]["travel"]
    return out


@pytest.mark.slow
def test_the_return_ranks_policies_as_the_benchmark_does_on_the_default_roads(default_roads):
    """On the env's default roads the mean return ranks the policies as the benchmark does
    (Spearman >= 0.85): a policy with a run ended early behind one without (the benchmark
    disqualifies it), then by the mean of each road's ride index over passive's. And
    among the policies that end no run, by the ride alone (Spearman >= 0.85): the part the
    old travel term decided (its return ranked them 0.67 here, and the dither above passive).

    This pins a choice: the default weights (travel only beyond the band, the height's band,
    low-pass and weight, the chatter weight) were chosen with these roads among four blocks
    of 16 in view, so it holds that choice to them; the independent part is the ride term,
    built from the score's definition. (On these roads the 50 mA dithers' worse ride about
    cancels what they save in power and handling; the chatter price is what they lose by.)"""
    d = default_roads
    names = list(d)
    ret = np.array([d[n]["return"].mean() for n in names])
    ride_x = np.array([np.nanmean(d[n]["ride_x"]) for n in names])
    ended = np.array([d[n]["ended"] for n in names])
    order = ended * 1e3 + ride_x  # lexicographic: runs ended early, then the ride
    rho = spearmanr(-ret, order).statistic
    done = ended == 0
    rho_ride = spearmanr(-ret[done], ride_x[done]).statistic
    print(f"Spearman {rho:.3f}; among the {done.sum()} that end no run, {rho_ride:.3f}")
    for n, r, x, e in zip(names, ret, ride_x, ended, strict=True):
        print(f"  {n:22s} return {r:9.1f}  ride {x:.3f}x passive  ended {e}")
    assert done.sum() >= 8  # enough policies finish for the second ranking to mean something
    assert rho >= 0.85
    assert rho_ride >= 0.85


@pytest.mark.slow
@pytest.mark.parametrize("game", list(GAMES))
def test_a_dither_does_not_out_earn_passive(default_roads, game):
    """Passive plus a square dither on the command (the game the old reward paid: its
    travel term, quadratic from zero, priced the 12 % less travel a dither gives and not
    its worse ride). The dither rides worse than passive here, and earns less."""
    g, p = default_roads[game], default_roads["passive"]
    assert g["ended"] == p["ended"]
    assert np.nanmean(g["ride_x"]) > 1.0  # the game: a worse ride
    assert np.nanmean(g["travel_x"]) < 1.0  # bought with less travel
    assert g["return"].mean() < p["return"].mean()


@pytest.mark.slow
@pytest.mark.parametrize("name", ["skyhook", "hybrid"])
def test_less_travel_for_a_worse_ride_does_not_out_earn_passive(default_roads, name):
    """The travel game: a controller that travels less than passive with a worse ride
    (on these valve roads skyhook and hybrid do) earns less than passive."""
    g, p = default_roads[name], default_roads["passive"]
    assert np.nanmean(g["ride_x"]) > 1.05 and np.nanmean(g["travel_x"]) < 0.95
    assert g["return"].mean() < p["return"].mean()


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


def test_the_chatter_term_is_the_command_above_6_Hz_over_50_mA_squared():
    """Independent of the kernel: scipy's Butterworth high-pass of the command sequence
    (``info["command"]``, less the rest command), over 5 command steps (50 mA)."""
    import scipy.signal as sps

    from envs.core import CHATTER_REF_A

    venv = SB3VecEnv(2, actuator="reduced_valve")
    venv.seed(4)
    venv.reset()
    rest = venv.core.rest_command.copy()
    rng = np.random.default_rng(3)
    cmd, got = [], []
    for _ in range(200):
        _, _, dones, infos = venv.step(rng.uniform(-1, 1, (2, 1)))
        assert not dones.any()
        cmd.append([i["command"] for i in infos])
        got.append([i["reward_terms"]["chatter"] for i in infos])
    sos = sps.butter(2, 6.0, btype="highpass", output="sos", fs=1.0 / venv.config.control_period_s)
    hf = sps.sosfilt(sos, np.array(cmd) - rest, axis=0)
    assert np.array(got) == pytest.approx((hf / (5 * CHATTER_REF_A)) ** 2, rel=1e-9, abs=1e-12)
    # a constant command above or below the rest costs nothing once its step has passed
    venv.reset()
    for _ in range(100):
        _, _, _, infos = venv.step(np.full((2, 1), 0.5))
    assert infos[0]["reward_terms"]["chatter"] < 1e-6


def test_the_height_term_is_the_low_passed_travel_squared():
    """The height term against a first-order low-pass (:data:`HEIGHT_TAU_S`) of the travel
    by scipy, free within :data:`HEIGHT_BAND_M`."""
    import scipy.signal as sps

    from envs.reward import HEIGHT_BAND_M, HEIGHT_TAU_S, TRAVEL_REF_M

    env = ActiveSuspensionVectorEnv(2, actuator="reduced_valve", road_classes=("A",))  # smooth
    env.reset(seed=5)
    travel, got = [], []
    for _ in range(300):
        _, _, term, _, info = env.step(np.full((2, 1), -0.1))  # 25 mA low: the car sags
        assert not term.any()
        travel.append(info["travel_m"])
        got.append(info["reward_terms"]["height"])
    dt = env.config.control_period_s
    g = dt / (HEIGHT_TAU_S + dt)
    h = sps.lfilter([g], [1.0, g - 1.0], np.array(travel), axis=0)
    rough = np.maximum(env.core.severity, 1.0)  # 1 on class A
    expected = (np.maximum(np.abs(h) - HEIGHT_BAND_M, 0.0) / TRAVEL_REF_M) ** 2 / rough
    assert np.array(got) == pytest.approx(expected, rel=1e-9, abs=1e-15)
    assert got[-1].min() > 0.1  # a sagging car pays


def test_the_travel_budget_prices_the_running_rms_travel_beyond_its_budget():
    """The travel budget term against scipy: the squared travel through a first-order
    low-pass (``BUDGET_TAU_S``), its root over the road's budget, priced beyond it per
    ``BUDGET_EXCESS_REF``, the budget ``1.2 sqrt(t_ref^2 severity + 7 mm^2)`` computed here
    from the road's class and speed. A car pumped at 1.5 Hz, 10 mA about rest on a smooth
    road travels beyond it; passive there does not."""
    import scipy.signal as sps

    from envs.reward import BUDGET_EXCESS_REF, BUDGET_TAU_S, TERM_CAP, TRAVEL_REF_M
    from suspension.road import iso8608_gd0

    env = ActiveSuspensionVectorEnv(2, actuator="reduced_valve", road_classes=("A",))
    env.reset(seed=7)
    dt = env.config.control_period_s
    travel, got = [], []
    for k in range(400):
        pump = 0.04 * np.sin(2 * np.pi * 1.5 * k * dt)  # car 0 pumped, car 1 at rest
        _, _, term, _, info = env.step(np.array([[pump], [0.0]]))
        assert not term.any()
        travel.append(info["travel_m"])
        got.append(info["reward_terms"]["travel_budget"])
    g = dt / (BUDGET_TAU_S + dt)
    rms = np.sqrt(sps.lfilter([g], [1.0, g - 1.0], np.array(travel) ** 2, axis=0))
    severity = iso8608_gd0("A") / iso8608_gd0("C") * env.core.road_speed_m_s / 20.0
    budget = 1.2 * np.sqrt(TRAVEL_REF_M**2 * severity + 0.007**2)
    expected = np.minimum((np.maximum(rms / budget - 1.0, 0.0) / BUDGET_EXCESS_REF) ** 2, TERM_CAP)
    assert np.array(got) == pytest.approx(expected, rel=1e-9, abs=1e-15)
    assert np.array(got)[-100:, 0].mean() > 1.0  # the pumped car pays
    assert np.array(got)[:, 1].max() == 0.0  # passive on a smooth road is within its budget
