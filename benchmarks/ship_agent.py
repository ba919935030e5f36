"""Ship a trained agent: ``python -m benchmarks.ship_agent RUN_DIR --name NAME``.

``python -m benchmarks.ship_agent --rescore NAME`` measures a shipped agent's card figures
again when the benchmark changes under it (the car's supply, a metric).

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


def rescore(name: str, dest: Path = AGENTS_DIR) -> dict:
    """Measure a shipped agent's quick-suite scores again on today's benchmark (its car,
    supply or metrics changed: the agent itself did not) and write them into its card, the
    manifest's hashes with them; returns the card."""
    folder = Path(dest) / name
    if not (folder / "card.json").exists():
        raise ValueError(f"no shipped agent {name!r} in {dest}")
    card = read_card(folder / "card.json")
    scores = quick_suite_scores(folder)  # loads the agent as shipped (hashes checked)
    card["quick_suite"] = scores
    card["rescored_at"] = _git_commit()
    tmp = folder / "card.json.tmp"
    tmp.write_text(json.dumps(card, indent=1))
    tmp.replace(folder / "card.json")
    _record_hashes(Path(dest), folder)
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
    ap.add_argument("run_dir", type=Path, nargs="?", default=None,
                    help="a folder written by controllers.rl.train")  # fmt: skip
    ap.add_argument("--name", default=None,
                    help="the controller's name (its folder in controllers/agents)")  # fmt: skip
    ap.add_argument("--model", choices=("best", "final"), default="best")
    ap.add_argument("--rescore", metavar="NAME", default=None,
                    help="measure shipped agent NAME's card figures again on today's "
                         "benchmark (no run folder needed)")  # fmt: skip
    args = ap.parse_args(argv)
    if args.rescore is None and (args.run_dir is None or args.name is None):
        ap.error("give RUN_DIR and --name to ship an agent, or --rescore NAME")
    try:
        card = (rescore(args.rescore) if args.rescore is not None
                else ship(args.run_dir, args.name, args.model))  # fmt: skip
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
    done = f"rescored {args.rescore}" if args.rescore else f"shipped {args.name}"
    print(f"{done} in {AGENTS_DIR / (args.rescore or args.name)}")
    return card


if __name__ == "__main__":
    main()
