"""Train an RL agent on the batched env: ``python -m controllers.rl.train``.

Run: ``python -m controllers.rl.train --algo ppo|sac|td3 [--config FILE] [--timesteps N]
[--seed S | --seeds 1-5 [--backend local|ray] [--workers N]] --out DIR [--resume]``. With
``--seeds``, each seed is a whole run into ``DIR/seed_<k>``, the seeds side by side on a
process pool or Ray (:mod:`suspension.execution`; one torch thread each), listed in
``DIR/seeds.json``; each seed's agent is the one its own ``--seed`` run gives. The
configuration is a versioned TOML file (``controllers/rl/configs/<algo>.toml`` by default:
the env's keywords to train on, the held-out evaluation roads, the algorithm's
hyperparameters). Training runs on :class:`envs.sb3.SB3VecEnv` (one batched kernel for every
car) wrapped in ``VecMonitor`` (episode returns for the curve) and ``VecNormalize`` (the
config's ``[normalize]``: observations normalised, rewards not by default, since the env's
reward is already of order one per step and a running return variance remembers the early
episodes' termination penalties for the whole run, which shrank every later reward to noise;
its statistics are saved). ``action_noise_sigma`` among the hyperparameters gives TD3 and
SAC Gaussian exploration noise on the action (SB3's ``NormalActionNoise``). Every
``eval.every_steps`` the policy is run deterministically on held-out roads (the same roads
each time: seeds from ``eval.seed``; the full valve by default) and the best is kept as
``best_model.zip``, with the observation statistics it was evaluated with
(``best_obs_normalisation.npz``);
checkpoints go to ``DIR/checkpoints``. ``--resume`` continues the run in ``DIR`` from its
last model, its normalisation and its step count (its episodes go to the next
``DIR/monitor_<k>.monitor.csv``, after ``DIR/monitor.monitor.csv``, its first step in
``DIR/segments.json``, the evaluations so far in ``DIR/evaluations_<k>.npz``, and the best
model is replaced only by a better one; ``python -m controllers.rl.curve DIR`` and
TensorBoard's curve join).

Writes to ``DIR``: ``model.zip``, ``best_model.zip``, ``obs_normalisation.npz`` (plain
arrays: for :class:`controllers.rl.policy.SB3Policy` and to resume; a resumed run reads
every file as data, never unpickled: :mod:`controllers.rl.agent_files`), ``card.json``
(algorithm, configuration, seed, timesteps, wall time, the env keywords, the best
evaluation return), ``evaluations.npz``. TensorBoard logs go to ``DIR/tb`` when
tensorboard is installed (``pip install -e ".[rl]"``), and a progress bar is shown when
``tqdm`` and ``rich`` are.

Threads: numba's kernels and torch share the machine's cores; the env runs its batched
kernel on the calling thread when that measures faster (``SUSPENSION_THREADING``), and
torch is given one thread per two cores (``--torch-threads``), so that neither starves the
other on a 2-core machine.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import sys
import time
import tomllib
from pathlib import Path

import numpy as np

from suspension.outputs import check_output_args

from .algos import ALGOS, algo_class

CONFIG_DIR = Path(__file__).parent / "configs"


def load_config(path: Path) -> dict:
    """A training configuration; ValueError naming what is wrong."""
    try:
        cfg = tomllib.loads(Path(path).read_text())
    except (OSError, tomllib.TOMLDecodeError) as e:
        raise ValueError(f"--config {path}: not a readable TOML file ({e})") from None
    for key in ("algo", "env", "hyperparameters", "eval"):
        if key not in cfg:
            raise ValueError(f"--config {path}: missing [{key}]" if key != "algo"
                             else f"--config {path}: missing algo = ...")  # fmt: skip
    bad = sorted(set(cfg.get("normalize", {})) - {"norm_obs", "norm_reward", "clip_obs",
                                                   "clip_reward"})  # fmt: skip
    if bad:
        raise ValueError(f"--config {path}: [normalize] has unknown key(s) {bad}; keys are "
                         "norm_obs, norm_reward, clip_obs, clip_reward")  # fmt: skip
    if cfg["algo"] not in ALGOS:
        raise ValueError(f"--config {path}: algo must be one of {ALGOS}, got {cfg['algo']!r}")
    from .residual import ResidualSpec

    ResidualSpec.from_dict(cfg.get("residual"), f"--config {path}: [residual]")
    return cfg


def _env_kwargs(section: dict) -> dict:
    kw = {k: v for k, v in section.items() if k not in ("n_envs", "seed", "every_steps")}
    for k in ("road_classes", "speed_range_m_s"):
        if k in kw:
            kw[k] = tuple(kw[k])
    return kw


def save_normalisation(vecnorm, folder: Path, name: str = "obs_normalisation.npz") -> None:
    """The observation statistics (the policy needs them at run time, a resumed run goes on
    from them), as plain arrays: never a pickle (:mod:`controllers.rl.agent_files`)."""
    np.savez(folder / name, mean=vecnorm.obs_rms.mean,
             var=vecnorm.obs_rms.var, count=vecnorm.obs_rms.count, clip_obs=vecnorm.clip_obs,
             epsilon=vecnorm.epsilon)  # fmt: skip


def _evaluation_callback(eval_env, out: Path, road_seed: int, every: int, n_episodes: int):
    """stable-baselines3's ``EvalCallback``, with two changes that make its best model the
    best one:

    - every evaluation runs on the same roads: the evaluation env is seeded with
      ``road_seed`` before each (seeded once, each evaluation drew the next roads, so the
      candidates were compared on different roads);
    - each new best model's observation statistics are saved beside it, as
      ``best_obs_normalisation.npz`` (:data:`~controllers.rl.agent_files.BEST_NORMALISATION`):
      the statistics go on moving after the best evaluation, and the final ones
      (``obs_normalisation.npz``) are not those the best model was evaluated with.
    """
    from stable_baselines3.common.callbacks import BaseCallback, EvalCallback

    from .agent_files import BEST_NORMALISATION

    class SaveStatistics(BaseCallback):
        def _on_step(self) -> bool:
            save_normalisation(self.model.get_vec_normalize_env(), out, BEST_NORMALISATION)
            return True

    class SameRoadsEval(EvalCallback):
        def _on_step(self) -> bool:
            if self.eval_freq > 0 and self.n_calls % self.eval_freq == 0:
                self.eval_env.seed(road_seed)
            return super()._on_step()

    return SameRoadsEval(eval_env, callback_on_new_best=SaveStatistics(),
                         best_model_save_path=str(out), log_path=str(out), eval_freq=every,
                         n_eval_episodes=n_episodes, deterministic=True, verbose=0)  # fmt: skip


def _new_model(cls, cfg: dict, venv, seed: int, tb):
    hp = dict(cfg["hyperparameters"])
    sigma = hp.pop("action_noise_sigma", None)  # TD3/SAC: Gaussian exploration noise
    if sigma is not None:
        from stable_baselines3.common.noise import NormalActionNoise

        hp["action_noise"] = NormalActionNoise(np.zeros(1), np.full(1, float(sigma)))
    return cls("MlpPolicy", venv, seed=seed, device="cpu", verbose=0, tensorboard_log=tb, **hp)


def train(algo: str, cfg: dict, timesteps: int, seed: int, out: Path, resume: bool = False,
          torch_threads: int | None = None, log=print) -> dict:  # fmt: skip
    """Train (or resume) and save; returns the card."""
    import torch
    from stable_baselines3.common.callbacks import CheckpointCallback
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from envs.sb3 import SB3VecEnv

    from .residual import ResidualSpec
    from .residual import wrap as wrap_residual

    torch.set_num_threads(torch_threads or max(1, (os.cpu_count() or 2) // 2))
    out.mkdir(parents=True, exist_ok=True)
    env_kw = _env_kwargs(cfg["env"])
    n_envs = int(cfg.get("n_envs", 16))
    residual = ResidualSpec.from_dict(cfg.get("residual"), "the configuration's [residual]")
    venv = SB3VecEnv(n_envs, **env_kw)
    venv.seed(seed)
    venv = wrap_residual(venv, residual, venv.config)  # the agent a residual on a base
    # one monitor file per run segment: a resumed run writes the next one, so the curve joins
    segment = len(list(out.glob("monitor*.monitor.csv")))
    venv = VecMonitor(venv, str(out / (f"monitor_{segment}" if segment else "monitor")))
    ev = cfg["eval"]
    eval_cars = SB3VecEnv(int(ev.get("n_envs", 8)), **(env_kw | _env_kwargs(ev)))
    eval_env = VecMonitor(wrap_residual(eval_cars, residual, eval_cars.config))
    cls = algo_class(algo)
    tb = str(out / "tb") if importlib.util.find_spec("tensorboard") else None
    done_before = 0
    norm = {"norm_obs": True, "norm_reward": False, "clip_obs": 10.0} | cfg.get("normalize", {})
    venv = VecNormalize(venv, gamma=float(cfg["hyperparameters"].get("gamma", 0.99)), **norm)
    model = _new_model(cls, cfg, venv, seed, tb)
    if resume:  # read as data, never unpickled (controllers.rl.agent_files)
        from .agent_files import read_card, read_model, read_normalisation

        if not (out / "model.zip").exists():
            raise ValueError(f"--resume: {out} holds no model.zip to continue")
        before = read_card(out / "card.json")
        stats = read_normalisation(out / "obs_normalisation.npz")
        if stats["mean"].shape != venv.obs_rms.mean.shape:
            raise ValueError(
                f"--resume: {out / 'obs_normalisation.npz'} has "
                f"{stats['mean'].size} observations, this env {venv.obs_rms.mean.size}"
            )
        venv.obs_rms.mean, venv.obs_rms.var = stats["mean"], stats["var"]
        venv.obs_rms.count = stats.get("count", float(before.get("timesteps", 1)))
        read_model(out / "model.zip")  # plain kwargs and tensors only, or refused naming it
        # the weights and optimiser states (stable-baselines3 reads them with
        # weights_only=True and, with load_data=False inside, unpickles no data entry)
        model.set_parameters(str(out / "model.zip"), exact_match=True, device="cpu")
        done_before = int(before.get("timesteps", 0))
        model.num_timesteps = done_before
    eval_env = VecNormalize(eval_env, training=False, norm_reward=False, clip_obs=10.0)
    every = max(int(ev.get("every_steps", 100_000)) // n_envs, 1)
    callbacks = [
        _evaluation_callback(eval_env, out, int(ev.get("seed", 100_000)), every,
                             int(ev.get("n_envs", 8))),
        CheckpointCallback(save_freq=every, save_path=str(out / "checkpoints"),
                           name_prefix=algo),
    ]  # fmt: skip
    if resume:
        # the evaluation callback starts afresh: keep the evaluations so far (the curve joins
        # them) and the best return so far (a worse resumed model must not replace the best)
        if (out / "evaluations.npz").exists():
            (out / "evaluations.npz").rename(out / f"evaluations_{segment - 1}.npz")
        best = json.loads((out / "card.json").read_text()).get("best_eval_return")
        if best is not None:
            callbacks[0].best_mean_reward = float(best)
    progress = all(importlib.util.find_spec(m) for m in ("tqdm", "rich"))
    t0 = time.perf_counter()
    # where each monitor segment starts on the run's step axis (controllers.rl.curve)
    seg_file = out / "segments.json"
    segments = json.loads(seg_file.read_text()) if resume and seg_file.exists() else []
    name = f"monitor_{segment}" if segment else "monitor"
    seg_file.write_text(json.dumps([*segments, {"monitor": f"{name}.monitor.csv",
                                             "start_timesteps": done_before}]))  # fmt: skip
    model.learn(total_timesteps=timesteps, callback=callbacks, reset_num_timesteps=not resume,
                progress_bar=progress, tb_log_name=algo)  # fmt: skip
    wall = time.perf_counter() - t0
    model.save(out / "model.zip")
    save_normalisation(venv, out)
    previous = json.loads((out / "card.json").read_text()) if resume else {}
    card = {
        "name": out.name, "algo": algo, "seed": seed, "config": cfg,
        "timesteps": int(model.num_timesteps),
        "wall_time_s": previous.get("wall_time_s", 0.0) + wall,
        "env": {k: list(x) if isinstance(x, tuple) else x for k, x in env_kw.items()},
        "action_mode": env_kw.get("action_mode", "delta"),
        "preview_s": env_kw.get("preview_s", 0.0),
        "residual": None if residual is None else residual.as_dict(),
        "best_eval_return": float(getattr(callbacks[0], "best_mean_reward", float("nan"))),
        "resumed_from_timesteps": done_before if resume else None,
    }  # fmt: skip
    if not np.isfinite(card["best_eval_return"]):
        card["best_eval_return"] = None
    (out / "card.json").write_text(json.dumps(card, indent=1))
    log(f"trained {algo} to {card['timesteps']} steps in {wall:.0f} s "
        f"({(card['timesteps'] - done_before) / wall:.0f} steps/s); wrote {out}")  # fmt: skip
    return card


def add_config_args(ap: argparse.ArgumentParser) -> None:
    """``--algo`` and ``--config`` (the training and the search commands')."""
    ap.add_argument("--algo", required=True, choices=ALGOS)
    ap.add_argument(
        "--config",
        type=Path,
        default=None,
        help="TOML configuration (default controllers/rl/configs/<algo>.toml)",
    )


def config_from_args(ap: argparse.ArgumentParser, args: argparse.Namespace) -> dict:
    """The configuration ``--config`` (or ``--algo``'s shipped one) names, for ``--algo``;
    ``ap.error`` naming what is wrong."""
    path = args.config or CONFIG_DIR / f"{args.algo}.toml"
    try:
        cfg = load_config(path)
    except ValueError as e:
        ap.error(str(e))
    if cfg["algo"] != args.algo:
        ap.error(f"--config {path} is for {cfg['algo']}, not --algo {args.algo}")
    return cfg


def parse_seeds(text: str) -> list[int]:
    """``"1-5"``, ``"1,3,7"`` or ``"1-3,8"``: the training seeds, in order, each once;
    ValueError naming the bad part."""
    seeds: list[int] = []
    for part in text.replace(" ", ",").split(","):
        if not part:
            continue
        lo, dash, hi = part.partition("-")
        try:
            first, last = int(lo), int(hi) if dash else int(lo)
        except ValueError:
            raise ValueError(f"--seeds: {part!r} is not a seed or a range a-b") from None
        if first < 0 or last < first:
            raise ValueError(f"--seeds: {part!r} must be seeds >= 0, a range a-b with a <= b")
        seeds += [k for k in range(first, last + 1) if k not in seeds]
    if not seeds:
        raise ValueError(f"--seeds: {text!r} names no seed")
    return seeds


def seed_folder(out: Path, seed: int) -> Path:
    """Where seed ``seed`` of a run over several seeds (``--seeds``) lands in ``out``."""
    return out / f"seed_{seed}"


def seed_task(algo: str, cfg: dict, timesteps: int, seed: int, out: str, resume: bool = False,
              torch_threads: int | None = 1) -> dict:  # fmt: skip
    """One training seed as a task of the execution seam (:mod:`suspension.execution`): a
    whole :func:`train` run into ``out``, its card returned. One torch thread by default:
    a task holds one CPU."""
    return train(algo, cfg, timesteps, seed, Path(out), resume, torch_threads,
                 log=lambda *a: None)  # fmt: skip


def train_seeds(algo: str, cfg: dict, timesteps: int, seeds: list[int], out: Path,
                resume: bool = False, torch_threads: int | None = None,
                backend: str = "local", workers: int | None = None,
                ray_address: str | None = None, log=print) -> dict:  # fmt: skip
    """Every seed of ``seeds`` trained (:func:`seed_task`) into ``out/seed_<k>`` on
    ``backend``, side by side on a pool or a Ray cluster; writes ``out/seeds.json`` (the
    configuration, each seed's folder, steps, wall time and best evaluation return, and the
    seeds whose run failed twice, with the error) and returns it."""
    from suspension.execution import Task, run_tasks

    out.mkdir(parents=True, exist_ok=True)
    threads = torch_threads or (1 if backend == "ray" or (workers or 1) > 1 else None)
    tasks = [Task("controllers.rl.train:seed_task",
                  {"algo": algo, "cfg": cfg, "timesteps": timesteps, "seed": k,
                   "out": str(seed_folder(out, k)), "resume": resume,
                   "torch_threads": threads}, f"seed {k}") for k in seeds]  # fmt: skip

    def done(i: int, o) -> None:
        if o.ok:
            c = o.value
            log(f"seed {seeds[i]}: {c['timesteps']} steps in {c['wall_time_s']:.0f} s, best "
                f"evaluation return {c['best_eval_return']}")  # fmt: skip
        else:
            log(f"seed {seeds[i]}: FAILED twice: {o.reason}")

    t0 = time.perf_counter()
    outcomes = run_tasks(tasks, backend, workers, ray_address, done)
    record = {
        "algo": algo, "config": cfg, "timesteps": timesteps, "seeds": seeds,
        "backend": backend, "workers": workers, "wall_time_s": time.perf_counter() - t0,
        "members": [{"seed": k, "folder": seed_folder(out, k).name,
                     "timesteps": o.value["timesteps"], "wall_time_s": o.value["wall_time_s"],
                     "best_eval_return": o.value["best_eval_return"]}
                    for k, o in zip(seeds, outcomes, strict=True) if o.ok],
        "failed": [{"seed": k, "error": o.error}
                   for k, o in zip(seeds, outcomes, strict=True) if not o.ok],
    }  # fmt: skip
    (out / "seeds.json").write_text(json.dumps(record, indent=1))
    log(f"{len(record['members'])} of {len(seeds)} seeds trained in {record['wall_time_s']:.0f} s"
        f" on {backend}; wrote {out / 'seeds.json'}")  # fmt: skip
    return record


def main(argv: list[str] | None = None) -> dict:
    from suspension.execution import add_backend_args, check_backend_args

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    add_config_args(ap)
    ap.add_argument("--timesteps", type=float, default=None,
                    help="env steps to train (default: the config's)")  # fmt: skip
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument(
        "--seeds",
        default=None,
        help="several seeds (1-5, 1,3,7): each a whole run into --out/seed_<k>, "
        "side by side on --backend/--workers; --out/seeds.json lists them",
    )
    ap.add_argument("--out", type=Path, required=True, help="output folder")
    ap.add_argument("--resume", action="store_true", help="continue the run in --out")
    ap.add_argument("--torch-threads", type=int, default=None)
    add_backend_args(ap, "the training seeds (--seeds)")
    args = ap.parse_args(argv)
    check_backend_args(ap, args)
    cfg = config_from_args(ap, args)
    steps = args.timesteps if args.timesteps is not None else cfg.get("timesteps", 1_000_000)
    if not (np.isfinite(steps) and steps >= 1):
        ap.error(f"--timesteps must be >= 1, got {steps}")
    if args.seed < 0:
        ap.error(f"--seed must be >= 0, got {args.seed}")
    if args.torch_threads is not None and args.torch_threads < 1:
        ap.error(f"--torch-threads must be >= 1, got {args.torch_threads}")
    if args.seeds is None and (args.backend != "local" or args.workers is not None):
        ap.error("--backend and --workers spread training seeds: give --seeds with them")
    folders = [args.out]
    if args.seeds is not None:
        try:
            seeds = parse_seeds(args.seeds)
        except ValueError as e:
            ap.error(str(e))
        folders = [seed_folder(args.out, k) for k in seeds]
    for f in folders:
        if (f / "model.zip").exists() and not args.resume:
            ap.error(f"--out {f} holds a trained model: give --resume, or another folder")
        if args.resume and not (f / "model.zip").exists():
            ap.error(f"--resume: --out {f} holds no model.zip to continue from")
    check_output_args(ap, args)
    try:
        if args.seeds is not None:
            return train_seeds(args.algo, cfg, int(steps), seeds, args.out, args.resume,
                               args.torch_threads, args.backend, args.workers,
                               args.ray_address)  # fmt: skip
        return train(args.algo, cfg, int(steps), args.seed, args.out, args.resume,
                     args.torch_threads)  # fmt: skip
    except ValueError as e:
        ap.error(str(e))


def cli() -> int:
    """The console command ``suspension-train`` (pyproject's scripts): :func:`main` on
    the command line's arguments, exit status 0 (its errors exit with their own)."""
    main()
    return 0


if __name__ == "__main__":
    main()
    sys.exit(0)
