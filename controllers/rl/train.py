"""Train an RL agent on the batched env: ``python -m controllers.rl.train``.

Run: ``python -m controllers.rl.train --algo ppo|sac|td3 [--config FILE]
[--timesteps N] [--seed S] --out DIR [--resume]``. The configuration is a versioned TOML
file (``controllers/rl/configs/<algo>.toml`` by default: the env's keywords to train on,
the held-out evaluation roads, the algorithm's hyperparameters). Training runs on
:class:`envs.sb3.SB3VecEnv` (one batched kernel for every car) wrapped in ``VecMonitor``
(episode returns for the curve) and ``VecNormalize`` (the config's ``[normalize]``:
observations normalised, rewards not by default, since the env's reward is already of
order one per step and a running return variance remembers the early episodes' termination
penalties for the whole run, which shrank every later reward to noise; its statistics are
saved). ``action_noise_sigma`` among the hyperparameters gives TD3 and SAC Gaussian
exploration noise on the action (SB3's ``NormalActionNoise``). Every
``eval.every_steps`` the policy is run deterministically on held-out roads (seeds from
``eval.seed``, the full valve by default) and the best is kept as ``best_model.zip``;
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
    return cfg


def _env_kwargs(section: dict) -> dict:
    kw = {k: v for k, v in section.items() if k not in ("n_envs", "seed", "every_steps")}
    for k in ("road_classes", "speed_range_m_s"):
        if k in kw:
            kw[k] = tuple(kw[k])
    return kw


def save_normalisation(vecnorm, folder: Path) -> None:
    """The observation statistics (the policy needs them at run time, a resumed run goes on
    from them), as plain arrays: never a pickle (:mod:`controllers.rl.agent_files`)."""
    np.savez(folder / "obs_normalisation.npz", mean=vecnorm.obs_rms.mean,
             var=vecnorm.obs_rms.var, count=vecnorm.obs_rms.count, clip_obs=vecnorm.clip_obs,
             epsilon=vecnorm.epsilon)  # fmt: skip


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
    from stable_baselines3.common.callbacks import CheckpointCallback, EvalCallback
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from envs.sb3 import SB3VecEnv

    torch.set_num_threads(torch_threads or max(1, (os.cpu_count() or 2) // 2))
    out.mkdir(parents=True, exist_ok=True)
    env_kw = _env_kwargs(cfg["env"])
    n_envs = int(cfg.get("n_envs", 16))
    venv = SB3VecEnv(n_envs, **env_kw)
    venv.seed(seed)
    # one monitor file per run segment: a resumed run writes the next one, so the curve joins
    segment = len(list(out.glob("monitor*.monitor.csv")))
    venv = VecMonitor(venv, str(out / (f"monitor_{segment}" if segment else "monitor")))
    ev = cfg["eval"]
    eval_env = VecMonitor(SB3VecEnv(int(ev.get("n_envs", 8)), **(env_kw | _env_kwargs(ev))))
    eval_env.seed(int(ev.get("seed", 100_000)))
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
        EvalCallback(eval_env, best_model_save_path=str(out), log_path=str(out),
                     eval_freq=every, n_eval_episodes=int(ev.get("n_envs", 8)),
                     deterministic=True, verbose=0),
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
        "best_eval_return": float(getattr(callbacks[0], "best_mean_reward", float("nan"))),
        "resumed_from_timesteps": done_before if resume else None,
    }  # fmt: skip
    if not np.isfinite(card["best_eval_return"]):
        card["best_eval_return"] = None
    (out / "card.json").write_text(json.dumps(card, indent=1))
    log(f"trained {algo} to {card['timesteps']} steps in {wall:.0f} s "
        f"({(card['timesteps'] - done_before) / wall:.0f} steps/s); wrote {out}")  # fmt: skip
    return card


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--algo", required=True, choices=ALGOS)
    ap.add_argument(
        "--config",
        type=Path,
        default=None,
        help="TOML configuration (default controllers/rl/configs/<algo>.toml)",
    )
    ap.add_argument("--timesteps", type=float, default=None,
                    help="env steps to train (default: the config's)")  # fmt: skip
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, required=True, help="output folder")
    ap.add_argument("--resume", action="store_true", help="continue the run in --out")
    ap.add_argument("--torch-threads", type=int, default=None)
    args = ap.parse_args(argv)
    path = args.config or CONFIG_DIR / f"{args.algo}.toml"
    try:
        cfg = load_config(path)
    except ValueError as e:
        ap.error(str(e))
    if cfg["algo"] != args.algo:
        ap.error(f"--config {path} is for {cfg['algo']}, not --algo {args.algo}")
    steps = args.timesteps if args.timesteps is not None else cfg.get("timesteps", 1_000_000)
    if not (np.isfinite(steps) and steps >= 1):
        ap.error(f"--timesteps must be >= 1, got {steps}")
    if args.seed < 0:
        ap.error(f"--seed must be >= 0, got {args.seed}")
    if args.torch_threads is not None and args.torch_threads < 1:
        ap.error(f"--torch-threads must be >= 1, got {args.torch_threads}")
    if (args.out / "model.zip").exists() and not args.resume:
        ap.error(f"--out {args.out} holds a trained model: give --resume, or another folder")
    if args.resume and not (args.out / "model.zip").exists():
        ap.error(f"--resume: --out {args.out} holds no model.zip to continue from")
    check_output_args(ap, args)
    try:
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
