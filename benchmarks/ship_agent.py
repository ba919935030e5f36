"""Ship a trained agent: ``python -m benchmarks.ship_agent RUN_DIR --name NAME``.

Copies the agent that :mod:`controllers.rl.train` wrote in ``RUN_DIR`` (its best
evaluated model by default, ``--model final`` for the last one) with its observation
normalisation into ``controllers/agents/NAME/``, runs the benchmark's quick suite on the
full valve for it beside passive (:func:`benchmarks.ride_comfort.run_suite`, the same
roads and seeds as ``ride_comfort``), and writes the scores into its ``card.json``
(``quick_suite``: per scenario, the agent's and passive's mean ride index, handling
index, RMS travel, RMS command and its 6-20 Hz part, the ratios to passive, and how many
runs ended early). The agent is then a controller by ``NAME``
(``ride_comfort --controllers NAME``).
"""

from __future__ import annotations

import argparse
import json
import shutil
import tempfile
from pathlib import Path

import numpy as np

from controllers.agents import AGENTS_DIR
from controllers.rl.agent_files import read_card

#: The card's per-scenario figures: metric keys of ``envs.evaluation.metrics``.
CARD_METRICS = ("ride_index", "handling_index", "travel_rms_m", "accel_wk_rms_m_s2",
                "command_rms", "command_6_20Hz_rms")  # fmt: skip


def quick_suite_scores(agent_dir: Path, actuator: str = "full_valve") -> dict:
    """``{scenario: {"agent": {...}, "passive": {...}, "ratio": {...}}}`` on the quick suite."""
    from benchmarks.ride_comfort import run_suite, suites

    name = f"agent:{agent_dir}"
    runs, _ = run_suite(suites()["quick"], ["passive", name], actuator)
    out: dict = {}
    for sc in dict.fromkeys(r["scenario"] for r in runs):
        entry: dict = {}
        for label, ctrl in (("agent", name), ("passive", "passive")):
            rs = [r for r in runs if r["scenario"] == sc and r["controller"] == ctrl]
            scored = [r["metrics"] for r in rs if r["metrics"] is not None]
            entry[label] = {k: float(np.mean([m[k] for m in scored])) if scored else None
                            for k in CARD_METRICS}  # fmt: skip
            entry[label]["ended_early"] = sum(r["failed"] for r in rs)
            entry[label]["runs"] = len(rs)
        a, p = entry["agent"], entry["passive"]
        entry["ratio"] = {k: a[k] / p[k] for k in ("ride_index", "handling_index", "travel_rms_m")
                          if a[k] is not None and p[k]}  # fmt: skip
        out[sc] = entry
    return out


def config_file_of(card: dict) -> str | None:
    """The repository's config file (``controllers/rl/configs/*.toml``) the agent was trained
    with, found by content, or None if none of them is it (the card then says so)."""
    from controllers.rl.train import CONFIG_DIR, load_config

    for path in sorted(CONFIG_DIR.glob("*.toml")):
        if load_config(path) == card.get("config"):
            return f"controllers/rl/configs/{path.name}"
    return None


def ship(run_dir: Path, name: str, model: str = "best", dest: Path = AGENTS_DIR) -> dict:
    """Copy the agent into ``dest/name`` with its scores in the card; returns the card."""
    run_dir = Path(run_dir)
    src = run_dir / ("best_model.zip" if model == "best" else "model.zip")
    if not name.isidentifier():
        raise ValueError(f"--name must be a Python identifier (a controller's name), got {name!r}")
    for f in (src, run_dir / "obs_normalisation.npz", run_dir / "card.json"):
        if not f.exists():
            raise ValueError(f"{run_dir} lacks {f.name}: not written by controllers.rl.train")
    card = read_card(run_dir / "card.json")
    with tempfile.TemporaryDirectory() as tmp:
        stage = Path(tmp) / name
        stage.mkdir()
        shutil.copy(src, stage / "model.zip")
        shutil.copy(run_dir / "obs_normalisation.npz", stage / "obs_normalisation.npz")
        config_file = config_file_of(card)
        card |= {
            "name": name,
            "shipped_from": {"run": run_dir.name, "model": src.name},
            "config_file": config_file,
            "reproduce": (f"python -m controllers.rl.train --algo {card['algo']} --config "
                          f"{config_file} --seed {card['seed']} --out runs/{name}"
                          if config_file else None),
            "git_commit": _git_commit(),
        }  # fmt: skip
        (stage / "card.json").write_text(json.dumps(card, indent=1))
        card["quick_suite"] = quick_suite_scores(stage)
        (stage / "card.json").write_text(json.dumps(card, indent=1))
        target = Path(dest) / name
        if target.exists():
            shutil.rmtree(target)
        shutil.copytree(stage, target)
    _record_hashes(Path(dest), target)
    return card


def _record_hashes(dest: Path, folder: Path) -> None:
    """The SHA-256 of each of the shipped agent's files into ``dest/manifest.json``, checked
    whenever it is loaded (:func:`controllers.rl.agent_files.check_shipped`)."""
    from controllers.rl.agent_files import manifest_entry

    path = dest / "manifest.json"
    manifest = json.loads(path.read_text()) if path.exists() else {}
    manifest[folder.name] = manifest_entry(folder)
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(dict(sorted(manifest.items())), indent=1) + "\n")
    tmp.replace(path)


def _git_commit() -> str:
    import subprocess

    r = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True,
                       cwd=Path(__file__).parent, check=False)  # fmt: skip
    return r.stdout.strip()


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("run_dir", type=Path, help="a folder written by controllers.rl.train")
    ap.add_argument("--name", required=True,
                    help="the controller's name (its folder in controllers/agents)")  # fmt: skip
    ap.add_argument("--model", choices=("best", "final"), default="best")
    args = ap.parse_args(argv)
    try:
        card = ship(args.run_dir, args.name, args.model)
    except ValueError as e:
        ap.error(str(e))
    nan = float("nan")
    for sc, e in card["quick_suite"].items():
        r, a = e["ratio"], e["agent"]
        print(
            f"{sc:>12}: ride index {a['ride_index']:.3f} ({r.get('ride_index', nan):.3f} x "
            f"passive), travel {r.get('travel_rms_m', nan):.2f} x, handling "
            f"{r.get('handling_index', nan):.3f} x, ended early {a['ended_early']}/{a['runs']}"
        )
    print(f"shipped {args.name} to {AGENTS_DIR / args.name}")
    return card


if __name__ == "__main__":
    main()
