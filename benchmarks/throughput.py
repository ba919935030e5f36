"""How fast, and how right, the compiled kernels are, measured side by side in one run.

The case: 10 s of an ISO 8608 class C road at 20 m/s (faded in over 0.5 s
from level), the static current held, the default control period of 10 ms.

- reference: scipy's Radau (rtol 1e-8, analytic Jacobian) on the full model;
- full: the compiled ROS2 kernel, one car, the full valve;
- reduced: the compiled RK4 kernel, one car, the reduced valve;
- batched: the full kernel on N = 256 and N = 4096 cars (a shorter stretch
  of the same road, so that each case takes seconds), and the reduced one at N = 256;
- the environments (``"env"``): the full-model scalar env, and the batched
  env with the reduced model at N = 256, at the default 10 ms control period; and a
  randomised full-valve fleet of 64 cars, resets included (:func:`randomised_fleet_rate`);
- the environments under load (``"env_under_load"``): the same two env cases with two
  CPU-bound processes running beside them, as the library runs them and with one numba
  thread, alternated under the same load (:func:`env_rates_under_load`);
- CartPole-v1 stepped with random actions in the same process, as a yardstick;
- RL training end to end (``"ppo"``): the shipped PPO configuration's batched env
  (:class:`envs.sb3.SB3VecEnv`, 64 cars, reduced valve) stepped raw with random actions,
  and PPO learning on it (collection and updates) with one torch thread and with as many
  as the machine has, numba beside it as :mod:`controllers.rl.train` runs it
  (:func:`ppo_rates`).

``realtime_factor`` is simulated seconds per wall second of one kernel call
over the whole run (the road pre-tabulated), the best of :data:`REPEATS`
calls, as the batched rates are the best of as many runs (``timeit``'s
rule: on a shared machine the fastest run is the least disturbed); ``realtime_factor_10ms_calls``
the same driven one 10 ms control period per call from Python, as an
environment drives it (which adds a few microseconds of call overhead per
period); ``max_rel_error`` is the largest error of strut
pressure and of body acceleration against the reference at every control
period, relative to each signal's range over the run.

Run: ``python -m benchmarks.throughput --json out/throughput.json``
"""

from __future__ import annotations

import time

import numpy as np

from benchmarks._cli import parse_args, parser, write_json
from suspension.road import FadeIn, RandomRoad, Road
from suspension.simulator import BatchSimulator
from suspension.vehicle.layout import Y
from suspension.vehicle.plant_model import Plant

DURATION_S = 10.0
SPEED_M_S = 20.0
CONTROL_PERIOD_S = 0.01
REPEATS = 3


def benchmark_road(duration_s: float = DURATION_S, seed: int = 3) -> Road:
    """The ISO C road of the benchmark, faded in."""
    length = SPEED_M_S * (duration_s + 1.0) + 1.0
    return FadeIn(RandomRoad("C", SPEED_M_S, length, 0.05, seed), 0.5)


def _tabulate(sim: BatchSimulator, road: Road, n_periods: int) -> tuple[np.ndarray, np.ndarray]:
    """Road samples of every period for one car: (n_periods, n_road_samples) each."""
    t = sim.road_sample_times()[0][None, :] + np.arange(n_periods)[:, None] * sim.control_period_s
    return road.elevation(t), road.rate(t)


def run_single(
    plant: Plant, actuator: str, road: Road, duration_s: float
) -> tuple[float, np.ndarray]:
    """Wall time of the kernel calls and the outputs (n_periods, N_OUTPUTS) of one car."""
    sim = BatchSimulator(actuator, 1, car=plant.params, control_period_s=CONTROL_PERIOD_S)
    n = round(duration_s / CONTROL_PERIOD_S)
    z, dz = _tabulate(sim, road, n)
    t_end = (np.arange(n) + 1) * CONTROL_PERIOD_S
    z_end, dz_end = road.elevation(t_end), road.rate(t_end)
    cur = np.array([sim.rest_command])
    sim.advance(cur, z[:1], dz[:1])  # compile / load from the cache
    sim.reset()
    out = np.empty((n, len(Y)))
    wall = 0.0
    for k in range(n):
        t0 = time.perf_counter()
        sim.advance(cur, z[k : k + 1], dz[k : k + 1])
        wall += time.perf_counter() - t0
        out[k] = sim.outputs(cur, z_end[k : k + 1], dz_end[k : k + 1])[0]
    if sim.failed().any():
        raise RuntimeError(f"{actuator} kernel failed: {sim.failures()}")
    return wall, out


def run_one_call(plant: Plant, actuator: str, road: Road, duration_s: float) -> float:
    """Wall time of one kernel call over the whole run (the current held throughout).

    Call after :func:`run_single`, so that the kernel is compiled.
    """
    h = BatchSimulator(actuator, 1, car=plant.params).physics_step_s
    sim = BatchSimulator(actuator, 1, car=plant.params, control_period_s=duration_s,
                         physics_step_s=h)  # fmt: skip
    tt = sim.road_sample_times()
    z, dz = road.elevation(tt), road.rate(tt)
    cur = np.array([sim.rest_command])
    t0 = time.perf_counter()
    sim.advance(cur, z, dz)
    wall = time.perf_counter() - t0
    if sim.failed().any():
        raise RuntimeError(f"{actuator} kernel failed: {sim.failures()}")
    return wall


def run_batched(plant: Plant, actuator: str, n_cars: int, road: Road, duration_s: float) -> float:
    """Car-seconds simulated per wall second by the batched kernel."""
    sim = BatchSimulator(actuator, n_cars, car=plant.params, control_period_s=CONTROL_PERIOD_S)
    n = round(duration_s / CONTROL_PERIOD_S)
    z, dz = _tabulate(sim, road, n)
    cur = np.full(n_cars, sim.rest_command)
    zb = np.empty((n_cars, sim.n_road_samples))
    dzb = np.empty_like(zb)
    sim.advance(cur[:1].repeat(n_cars), np.tile(z[0], (n_cars, 1)), np.tile(dz[0], (n_cars, 1)))
    sim.reset()
    wall = 0.0
    for k in range(n):
        zb[:] = z[k]
        dzb[:] = dz[k]
        t0 = time.perf_counter()
        sim.advance(cur, zb, dzb)
        wall += time.perf_counter() - t0
    failed = int(sim.failed().sum())
    if failed:
        raise RuntimeError(f"{failed} of {n_cars} cars failed: {sim.failures()[:3]}")
    return n_cars * n * CONTROL_PERIOD_S / wall


def _env_cases(n: int = 256):
    """The two env cases, made, reset and stepped once: ``(env, action, venv, actions)``.

    The full-model scalar env with the action of the static current, and the
    batched env with the reduced model at ``n`` cars.
    """
    import gymnasium as gym

    import envs  # noqa: F401

    env = gym.make("ActiveSuspension-v0", actuator="full_valve").unwrapped
    env.reset(seed=0)
    rest = env.core.rest_command[:1]
    a = env.core.action_map.to_action(rest, rest).astype(np.float32)
    venv = gym.make_vec(
        "ActiveSuspension-v0", num_envs=n, vectorization_mode="vector_entry_point",
        actuator="reduced_valve",
    )  # fmt: skip
    venv.reset(seed=0)
    actions = np.zeros((n, 1))
    env.step(a)
    venv.step(actions)
    return env, a, venv, actions


def _scalar_rate(env, a, n_steps: int) -> float:
    """Simulated seconds per wall second of ``n_steps`` steps of the scalar env."""
    t0 = time.perf_counter()
    for _ in range(n_steps):
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()
    return n_steps * env.config.control_period_s / (time.perf_counter() - t0)


def _batched_rate(venv, actions, n_steps: int) -> float:
    """Env steps per wall second of ``n_steps`` steps of the batched env."""
    t0 = time.perf_counter()
    for _ in range(n_steps):
        venv.step(actions)
    return actions.shape[0] * n_steps / (time.perf_counter() - t0)


def env_rates(n_steps_scalar: int = 1000, n_steps_batched: int = 1000) -> dict:
    """The environments' own rates at the default control period (10 ms).

    The full-model scalar env stepped with the static current over random
    roads (simulated seconds per wall second), and the batched env with the
    reduced model at N = 256 (env steps per wall second), each the best of
    :data:`REPEATS` runs (as ``timeit`` reports: on a shared machine the
    fastest run is the one least disturbed). Episodes end and reset inside
    the runs.
    """
    env, a, venv, actions = _env_cases()
    scalar = max(_scalar_rate(env, a, n_steps_scalar) for _ in range(REPEATS))
    batched = max(_batched_rate(venv, actions, n_steps_batched) for _ in range(REPEATS))
    return {"full_scalar_sim_s_per_s": scalar, "reduced_n256_steps_per_s": batched}


def randomised_fleet_rate(n_cars: int = 64, n_steps: int = 200) -> float:
    """Car-steps per wall second of a randomised full-valve fleet, resets included.

    ``n_cars`` cars of the full valve, each drawn +-20 % around the default corner at every
    reset (``vehicle_randomisation=0.2``), in 1 s episodes on class C at 20 m/s, so that
    ``n_steps`` steps hold two resets of the whole fleet (every car's rest state solved
    anew: :func:`suspension.actuators.full_valve.full_valve_rest`); the kernels compiled and
    the default corner's rest solved before the clock starts.
    """
    from envs.vector import ActiveSuspensionVectorEnv

    env = ActiveSuspensionVectorEnv(n_cars, actuator="full_valve", vehicle_randomisation=0.2,
                                    episode_s=1.0, road_classes=("C",),
                                    speed_range_m_s=(20.0, 20.0))  # fmt: skip
    env.reset(seed=0)
    env.step(np.zeros((n_cars, 1), np.float32))
    rng = np.random.default_rng(0)
    t0 = time.perf_counter()
    env.reset(seed=1)
    for _ in range(n_steps):
        env.step(rng.uniform(-1.0, 1.0, (n_cars, 1)).astype(np.float32))
    return n_cars * n_steps / (time.perf_counter() - t0)


#: A CPU-bound loop that ends by itself when its parent is gone (killed before its cleanup).
_BUSY_LOOP = "import os\nparent = os.getppid()\nwhile os.getppid() == parent:\n    pass\n"


def _busy_processes(n: int) -> list:
    """``n`` CPU-bound processes (a bare Python loop each), to be killed by the caller."""
    import subprocess
    import sys

    return [subprocess.Popen([sys.executable, "-c", _BUSY_LOOP]) for _ in range(n)]


def env_rates_under_load(n_load: int = 2, rounds: int = 3) -> dict:
    """The env rates of :func:`env_rates` with ``n_load`` CPU-bound processes beside them.

    Each case is run as the library runs it (numba's threads, the kernel
    chosen by :class:`~suspension.numerics.thread_policy.AdaptiveThreads`) and with one
    numba thread (``numba.set_num_threads(1)``), the two alternated ``rounds``
    times under the same load so that both meet the same machine; each rate is
    the best of its rounds, each case's thread policy kept across them (as in
    a long run, where it has settled). ``*_ratio`` is the first over the second: at least
    0.5 means the threaded kernels degrade gracefully on a busy machine.
    """
    import numba

    from suspension.numerics.thread_policy import AdaptiveThreads

    env, a, venv, actions = _env_cases()
    threads = numba.get_num_threads()
    best = {"default": [0.0, 0.0], "one_thread": [0.0, 0.0]}
    # one thread policy per case, kept across rounds: it settles as in a long run
    policies = {"default": AdaptiveThreads(), "one_thread": AdaptiveThreads()}
    procs = _busy_processes(n_load)
    try:
        time.sleep(0.5)
        for _ in range(rounds):
            for mode in ("default", "one_thread"):
                numba.set_num_threads(1 if mode == "one_thread" else threads)
                venv.unwrapped.core.sim.threads = policies[mode]
                _batched_rate(venv, actions, 50)  # settle after the switch
                scalar = _scalar_rate(env, a, 100)
                batched = _batched_rate(venv, actions, 500)
                b = best[mode]
                b[0], b[1] = max(b[0], scalar), max(b[1], batched)
    finally:
        for p in procs:
            p.kill()
        numba.set_num_threads(threads)
    d, o = best["default"], best["one_thread"]
    return {
        "load_processes": n_load,
        "numba_threads": threads,
        "threading_layer": numba.threading_layer(),
        "full_scalar_sim_s_per_s": d[0],
        "full_scalar_one_thread_sim_s_per_s": o[0],
        "full_scalar_ratio": d[0] / o[0],
        "reduced_n256_steps_per_s": d[1],
        "reduced_n256_one_thread_steps_per_s": o[1],
        "reduced_n256_ratio": d[1] / o[1],
    }


def ppo_rates(updates: int = 3, raw_steps: int = 500) -> dict:
    """Env steps per wall second: the raw batched env of the PPO configuration, and PPO
    learning on it end to end with 1 torch thread and with ``os.cpu_count()``.

    PPO's rate includes the policy's forward pass every step, the rollout buffer and
    ``n_epochs`` passes of minibatch updates per ``n_steps * n_envs`` collected steps;
    the first update (torch's warm-up) is left out of the timing.
    """
    import os

    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    from controllers.rl.train import CONFIG_DIR, _env_kwargs, load_config
    from envs.sb3 import SB3VecEnv

    cfg = load_config(CONFIG_DIR / "ppo.toml")
    n_envs = int(cfg["n_envs"])
    venv = SB3VecEnv(n_envs, **_env_kwargs(cfg["env"]))
    venv.seed(0)
    venv.reset()
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (raw_steps, n_envs, 1))
    venv.step(actions[0])
    t0 = time.perf_counter()
    for a in actions:
        venv.step(a)
    out = {"n_envs": n_envs, "raw_env_steps_per_s": n_envs * raw_steps / (time.perf_counter() - t0)}
    hp = dict(cfg["hyperparameters"])
    per_update = int(hp["n_steps"]) * n_envs
    before = torch.get_num_threads()
    for threads in sorted({1, os.cpu_count() or 1}):
        torch.set_num_threads(threads)
        env = VecNormalize(SB3VecEnv(n_envs, **_env_kwargs(cfg["env"])), norm_reward=False)
        model = PPO("MlpPolicy", env, seed=0, device="cpu", verbose=0, **hp)
        model.learn(per_update)  # warm-up: torch's first passes
        t0 = time.perf_counter()
        model.learn(updates * per_update, reset_num_timesteps=False)
        out[f"ppo_torch{threads}_steps_per_s"] = updates * per_update / (time.perf_counter() - t0)
    torch.set_num_threads(before)
    out["ppo_over_raw"] = out["ppo_torch1_steps_per_s"] / out["raw_env_steps_per_s"]
    return out


def cartpole_steps_per_s(n_steps: int = 20000) -> float:
    """Gymnasium's CartPole-v1 with random actions, steps per wall second."""
    import gymnasium as gym

    env = gym.make("CartPole-v1")
    env.reset(seed=0)
    env.action_space.seed(0)
    t0 = time.perf_counter()
    for _ in range(n_steps):
        _, _, term, trunc, _ = env.step(env.action_space.sample())
        if term or trunc:
            env.reset()
    return n_steps / (time.perf_counter() - t0)


def max_rel_error(out: np.ndarray, ref: dict[str, np.ndarray]) -> float:
    """Largest error of strut pressure and body acceleration, relative to each one's range."""
    errs = []
    for slot, key in ((Y.STRUT_PRESSURE, "strut_pressure"), (Y.BODY_ACCEL, "body_accel")):
        r = np.asarray(ref[key])
        errs.append(np.max(np.abs(out[:, slot] - r)) / np.ptp(r))
    return float(max(errs))


def main(argv: list[str] | None = None) -> dict:
    args = parse_args(parser(__doc__, "unused"), argv)
    plant = Plant()
    road = benchmark_road()
    n = round(DURATION_S / CONTROL_PERIOD_S)
    t_eval = (np.arange(n) + 1) * CONTROL_PERIOD_S
    print("reference (scipy Radau, rtol 1e-8) ...", flush=True)
    t0 = time.perf_counter()
    ref_traj = plant.simulate(road, np.concatenate([[0.0], t_eval]), rtol=1e-8, max_step_s=1e-3)
    ref_wall = time.perf_counter() - t0
    ref = {k: np.asarray(ref_traj[k])[1:] for k in ("strut_pressure", "body_accel")}

    case = {"road": "ISO 8608 C, 20 m/s, faded in over 0.5 s", "duration_s": DURATION_S}
    result: dict = {"case": case | {"control_period_s": CONTROL_PERIOD_S}}
    result["reference"] = {"wall_s": ref_wall, "realtime_factor": DURATION_S / ref_wall}
    for model, actuator in (("full", "full_valve"), ("reduced", "reduced_valve")):
        print(f"{model} kernel, one car ...", flush=True)
        try:
            wall_periods, out = run_single(plant, actuator, road, DURATION_S)
            wall = min(run_one_call(plant, actuator, road, DURATION_S) for _ in range(REPEATS))
            result[model] = {
                "realtime_factor": DURATION_S / wall,
                "speedup_vs_scipy": ref_wall / wall,
                "max_rel_error": max_rel_error(out, ref),
                "realtime_factor_10ms_calls": DURATION_S / wall_periods,
                "physics_step_s": BatchSimulator(actuator, 1).physics_step_s,
            }
        except RuntimeError as e:
            result[model] = {"error": str(e)}
    print("batched ...", flush=True)
    batched = {}
    for key, model, n_cars, dur in (
        ("n256_car_seconds_per_s", "full_valve", 256, 0.2),
        ("n4096_car_seconds_per_s", "full_valve", 4096, 0.05),
        ("reduced_n256_car_seconds_per_s", "reduced_valve", 256, 5.0),
        ("force_lag_n256_car_seconds_per_s", "force_lag", 256, 5.0),
    ):
        try:
            batched[key] = max(run_batched(plant, model, n_cars, road, dur) for _ in range(REPEATS))
        except RuntimeError as e:
            batched[key] = None
            batched[key.replace("car_seconds_per_s", "error")] = str(e)
    result["batched"] = batched
    print("environments ...", flush=True)
    result["env"] = env_rates()
    result["env"]["randomised_full_n64_car_steps_per_s"] = randomised_fleet_rate()
    print("environments under load (two CPU-bound processes beside them) ...", flush=True)
    result["env_under_load"] = env_rates_under_load()
    result["cartpole_steps_per_s"] = cartpole_steps_per_s()
    result["env"]["cartpole_steps_per_s"] = result["cartpole_steps_per_s"]
    print("RL training end to end (PPO on the batched env) ...", flush=True)
    result["ppo"] = ppo_rates()
    _print_table(result)
    write_json(args.json, result)
    return result


def _print_table(r: dict) -> None:
    def fmt(x: float | None, spec: str = ".3g") -> str:
        return "-" if x is None else format(x, spec)

    print()
    print(
        f"{'case':<34} {'realtime x':>11} {'vs scipy':>9} {'max rel err':>12} {'10 ms calls':>12}"
    )
    print(f"{'scipy reference (Radau 1e-8)':<34} {fmt(r['reference']['realtime_factor']):>11}")
    for m in ("full", "reduced"):
        d = r[m]
        if "error" in d:
            print(f"{m + ' kernel, 1 car':<34} failed: {d['error']}")
            continue
        print(
            f"{m + ' kernel, 1 car':<34} {fmt(d['realtime_factor']):>11} "
            f"{fmt(d['speedup_vs_scipy']):>9} {fmt(d['max_rel_error'] * 100, '.2f') + ' %':>12} "
            f"{fmt(d['realtime_factor_10ms_calls']):>12}"
        )
    b = r["batched"]
    for key, label in (
        ("n256_car_seconds_per_s", "full, N = 256 (car-s per s)"),
        ("n4096_car_seconds_per_s", "full, N = 4096 (car-s per s)"),
        ("reduced_n256_car_seconds_per_s", "reduced, N = 256 (car-s per s)"),
    ):
        print(f"{label:<34} {fmt(b.get(key)):>11}")
    e = r["env"]
    print(f"{'env, full, 1 car (sim-s per s)':<34} {fmt(e['full_scalar_sim_s_per_s']):>11}")
    print(f"{'env, reduced, N = 256 (steps/s)':<34} {fmt(e['reduced_n256_steps_per_s']):>11}")
    fleet = e.get("randomised_full_n64_car_steps_per_s")
    print(f"{'env, full, 64 random cars (steps/s)':<34} {fmt(fleet):>11}")
    u = r["env_under_load"]
    print(
        f"under load, full env, 1 car: {fmt(u['full_scalar_sim_s_per_s'])} sim-s/s, one thread "
        f"{fmt(u['full_scalar_one_thread_sim_s_per_s'])} (ratio {u['full_scalar_ratio']:.2f})"
    )
    print(
        f"under load, reduced env, N = 256: {fmt(u['reduced_n256_steps_per_s'])} steps/s, one "
        f"thread {fmt(u['reduced_n256_one_thread_steps_per_s'])} "
        f"(ratio {u['reduced_n256_ratio']:.2f})"
    )
    print(f"{'CartPole-v1 (steps per s)':<34} {fmt(r['cartpole_steps_per_s']):>11}")
    p = r.get("ppo")
    if p:
        print(
            f"PPO end to end, {p['n_envs']} cars (reduced valve): raw env "
            f"{fmt(p['raw_env_steps_per_s'])} steps/s; PPO "
            + ", ".join(f"{fmt(v)} steps/s with {k[9:-12]} torch thread(s)"
                        for k, v in p.items() if k.startswith("ppo_torch"))
            + f" ({100 * p['ppo_over_raw']:.1f} % of raw)"
        )  # fmt: skip


if __name__ == "__main__":
    main()
