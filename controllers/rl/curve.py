"""A training run's learning curve: ``python -m controllers.rl.curve RUN_DIR``.

Reads what :mod:`controllers.rl.train` wrote in ``RUN_DIR``: the training episodes'
returns (``monitor.monitor.csv`` then, after each ``--resume``, ``monitor_<k>.monitor.csv``,
joined in order on one step axis) and the held-out evaluations (``evaluations_<k>.npz``
kept by each resume, then ``evaluations.npz``: the deterministic policy on full-valve
roads). Prints the evaluation returns and writes
``RUN_DIR/curve.png``: the training return (mean of each 1 % of the episodes) and the
evaluation return against env steps, with passive's and LQR's returns on the same
evaluation roads (and a residual agent's base's: :mod:`~controllers.rl.residual`), with
the fraction of training episodes that ended early (a policy that learns to end episodes
shows here first).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np


def training_episodes(run_dir: Path) -> np.ndarray:
    """``(n, 3)``: env steps at each episode's end, its return, whether it ended early.

    Steps are counted over all cars from the run's start: a resumed segment starts where
    ``segments.json`` says (the run's step count when it was resumed), or else after the
    last episode of the segment before."""
    files = sorted(run_dir.glob("monitor*.monitor.csv"),
                   key=lambda p: int(p.name.split(".")[0].partition("_")[2] or 0))  # fmt: skip
    if not files:
        raise ValueError(f"{run_dir} holds no monitor.monitor.csv: not a training run folder")
    card = (
        json.loads((run_dir / "card.json").read_text()) if (run_dir / "card.json").exists() else {}
    )
    from envs.config import EnvConfig

    from .train import _env_kwargs

    env = EnvConfig.from_kwargs(**_env_kwargs(card.get("config", {}).get("env", {})))
    full = round(env.episode_s / env.control_period_s)  # the steps of an episode played out
    seg_file = run_dir / "segments.json"
    starts = ({g["monitor"]: g["start_timesteps"] for g in json.loads(seg_file.read_text())}
              if seg_file.exists() else {})  # fmt: skip
    rows, steps = [], 0.0
    for f in files:
        steps = float(starts.get(f.name, steps))  # where the segment began (a --resume)
        lines = f.read_text().splitlines()[2:]  # a JSON header, then the column names
        if not lines:
            continue
        d = np.loadtxt(lines, delimiter=",", ndmin=2)
        r, length = d[:, 0], d[:, 1]
        s = steps + np.cumsum(length)  # env steps summed over cars, as SB3 counts them
        rows.append(np.column_stack([s, r, length < full]))
        steps = s[-1]
    return np.concatenate(rows) if rows else np.zeros((0, 3))


def evaluations(run_dir: Path) -> tuple[np.ndarray, np.ndarray]:
    """``(steps, mean return)`` of every held-out evaluation, over all segments of the run
    (``evaluations_<k>.npz`` kept by each ``--resume``, then ``evaluations.npz``)."""
    files = sorted(run_dir.glob("evaluations_*.npz"), key=lambda p: int(p.stem.split("_")[1]))
    files += [run_dir / "evaluations.npz"] if (run_dir / "evaluations.npz").exists() else []
    steps, mean = [], []
    for f in files:
        z = np.load(f)
        steps.append(z["timesteps"])
        mean.append(z["results"].mean(axis=1))
    return (np.concatenate(steps), np.concatenate(mean)) if steps else (np.zeros(0), np.zeros(0))


def reference_returns(run_dir: Path) -> dict[str, float]:
    """Passive's and LQR's mean return on the run's held-out evaluation roads (the same
    seeds and env as the evaluation callback's): the lines an agent has to rise above;
    empty without a card."""
    from controllers import LQR, Passive
    from envs.config import EnvConfig
    from envs.evaluation import run

    from .residual import ResidualSpec
    from .train import _env_kwargs

    card_file = run_dir / "card.json"
    if not card_file.exists():
        return {}
    cfg = json.loads(card_file.read_text())["config"]
    ev = cfg["eval"]
    kw = _env_kwargs(cfg["env"]) | _env_kwargs(ev)
    n, seed = int(ev.get("n_envs", 8)), int(ev.get("seed", 100_000))
    episode_s = float(kw.pop("episode_s", 10.0))
    config = EnvConfig.from_kwargs(**kw)
    refs = {"passive": Passive(config), "lqr": LQR(config)}
    residual = ResidualSpec.from_dict(cfg.get("residual"))
    if residual is not None:  # a residual agent's base: where it starts from
        refs.setdefault(residual.base, residual.build_base(config))
    tr = run(list(refs.values()), kw, list(range(seed, seed + n)), episode_s)
    total = tr.episode_returns()
    return {name: float(total[k * n : (k + 1) * n].mean()) for k, name in enumerate(refs)}


def main(argv: list[str] | None = None) -> Path:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("run_dir", type=Path)
    args = ap.parse_args(argv)
    try:
        ep = training_episodes(args.run_dir)
    except ValueError as e:
        ap.error(str(e))
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True,
                                  gridspec_kw={"height_ratios": [3, 1]})  # fmt: skip
    k = max(len(ep) // 100, 1)
    m = len(ep) // k * k
    if m:
        s, r, early = (ep[:m, j].reshape(-1, k).mean(1) for j in range(3))
        ax.plot(s, r, label="training episodes (reduced valve, noise, randomised cars)")
        ax2.plot(s, 100 * early)
    steps, mean = evaluations(args.run_dir)
    if steps.size:
        ax.plot(steps, mean, "o-", label="held-out evaluation (deterministic, full valve)")
        print(f"{'steps':>12} {'evaluation return':>18}")
        for t, v in zip(steps, mean, strict=True):
            print(f"{int(t):>12} {v:>18.0f}")
    refs = reference_returns(args.run_dir)
    for (name, value), style in zip(refs.items(), ("--", ":", "-."), strict=False):
        ax.axhline(
            value, color="k", ls=style, lw=1, label=f"{name} on the evaluation roads ({value:.0f})"
        )
        print(f"{name} on the same evaluation roads: {value:.0f}")
    ax.set_ylabel("episode return")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    if refs:  # the interesting part is near passive: early crashes off the scale
        ax.set_ylim(3 * refs["passive"], 0.5 * refs["passive"])
    ax2.set_ylabel("ended early, %")
    ax2.set_xlabel("env steps (all cars)")
    ax2.grid(alpha=0.3)
    fig.suptitle(f"learning curve: {args.run_dir}")
    fig.tight_layout()
    out = args.run_dir / "curve.png"
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")
    return out


if __name__ == "__main__":
    main()
