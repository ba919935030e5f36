"""Ship a trained agent: ``python -m benchmarks.ship_agent RUN_DIR --name NAME``.

A ``controllers.rl.train --seeds`` run folder (its ``seeds.json``) is shipped as a set:
every seed in ``controllers/agents/NAME/seed_<k>``, listed in ``NAME/set.json``; the set
is a controller by ``NAME`` (each member by ``NAME@<k>``), reported over its seeds.

``python -m benchmarks.ship_agent --rescore NAME`` measures a shipped agent's card figures
again when the benchmark changes under it (the car's supply, a metric).

Copies the agent that :mod:`controllers.rl.train` wrote in ``RUN_DIR`` (its best
evaluated model by default, with the observation statistics it was evaluated with;
``--model final`` for the last one, with the run's final statistics) into
``controllers/agents/NAME/``, runs the benchmark's quick suite on the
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


def learning_curve(run_dir: Path) -> dict:
    """The run's held-out evaluations as data for its card folder's ``curve.json``: env
    steps, and the mean and spread of the evaluation return over the evaluation roads (of
    every segment, :func:`controllers.rl.curve.evaluations`' files)."""
    files = [*sorted(Path(run_dir).glob("evaluations_*.npz")), Path(run_dir) / "evaluations.npz"]
    steps, mean, sd = [], [], []
    for f in files:
        if f.is_file():
            with np.load(f, allow_pickle=False) as d:
                steps += d["timesteps"].tolist()
                mean += d["results"].mean(axis=1).tolist()
                sd += d["results"].std(axis=1).tolist()
    return {"timesteps": steps, "eval_return_mean": mean, "eval_return_sd": sd}


def ship(run_dir: Path, name: str, model: str = "best", dest: Path = AGENTS_DIR,
         target: Path | None = None, reproduce: str | None = None) -> dict:  # fmt: skip
    """Copy the agent into ``dest/name`` (or ``target``, a set's member folder inside
    ``dest``) with its scores in the card and its learning curve beside it; returns the card."""
    run_dir = Path(run_dir)
    from controllers.rl.agent_files import BEST_NORMALISATION, NORMALISATION

    src = run_dir / ("best_model.zip" if model == "best" else "model.zip")
    stats = run_dir / (BEST_NORMALISATION if model == "best" else NORMALISATION)
    if not name.replace("@", "_").isidentifier():
        raise ValueError(f"--name must be a Python identifier (a controller's name), got {name!r}")
    for f in (src, run_dir / NORMALISATION, run_dir / "card.json"):
        if not f.exists():
            raise ValueError(f"{run_dir} lacks {f.name}: not written by controllers.rl.train")
    if not stats.exists():
        raise ValueError(f"{run_dir} lacks {stats.name}, the statistics its best model "
                         "was evaluated with (a run from before they were saved): give "
                         "--model final")  # fmt: skip
    card = read_card(run_dir / "card.json")
    with tempfile.TemporaryDirectory() as tmp:
        stage = Path(tmp) / name
        stage.mkdir()
        shutil.copy(src, stage / "model.zip")
        shutil.copy(stats, stage / NORMALISATION)  # the model's own statistics
        config_file = config_file_of(card)
        card |= {
            "name": name,
            "shipped_from": {"run": run_dir.name, "model": src.name},
            "config_file": config_file,
            "reproduce": reproduce or (
                f"python -m controllers.rl.train --algo {card['algo']} --config "
                f"{config_file} --seed {card['seed']} --out runs/{name}"
                if config_file else None),
            "git_commit": _git_commit(),
        }  # fmt: skip
        (stage / "card.json").write_text(json.dumps(card, indent=1))
        (stage / "curve.json").write_text(json.dumps(learning_curve(run_dir)))
        card["quick_suite"] = quick_suite_scores(stage)
        (stage / "card.json").write_text(json.dumps(card, indent=1))
        target = Path(target) if target is not None else Path(dest) / name
        if target.exists():
            shutil.rmtree(target)
        shutil.copytree(stage, target)
    _record_hashes(Path(dest), target)
    return card


def ship_set(run_dir: Path, name: str, model: str = "best", dest: Path = AGENTS_DIR) -> dict:
    """Ship every seed of a ``controllers.rl.train --seeds`` run (``run_dir/seeds.json``) as
    the set ``dest/name``: each member in ``name/seed_<k>`` (:func:`ship`), and ``set.json``
    (the members, the command that trains them all, each member's card figures); returns it.
    A run with a failed seed is refused: a set is every seed it was asked for."""
    from controllers.agents import SET_FILE, read_set

    run_dir = Path(run_dir)
    if not (run_dir / "seeds.json").is_file():
        raise ValueError(f"{run_dir} holds no seeds.json: not a controllers.rl.train --seeds run")
    record = json.loads((run_dir / "seeds.json").read_text())
    if record.get("failed"):
        raise ValueError(f"{run_dir}: seeds {[f['seed'] for f in record['failed']]} failed; "
                         "train them again before shipping the set")  # fmt: skip
    members = read_set(run_dir / "seeds.json")
    seeds = [m["seed"] for m in members]
    first = read_card(run_dir / members[0]["folder"] / "card.json")
    config_file = config_file_of(first)
    span = f"{min(seeds)}-{max(seeds)}" if seeds == list(range(min(seeds), max(seeds) + 1)) else (
        ",".join(map(str, seeds)))  # fmt: skip
    command = (
        f"python -m controllers.rl.train --algo {first['algo']} --config {config_file} "
        f"--seeds {span} --workers 2 --out runs/{name}"
        if config_file
        else None
    )
    home = Path(dest) / name
    if home.exists():
        shutil.rmtree(home)
    home.mkdir(parents=True)
    manifest = Path(dest) / "manifest.json"
    if manifest.exists():  # the folder's old entries (a single agent, or another set's)
        m = json.loads(manifest.read_text())
        m = {k: v for k, v in m.items() if k != name and not k.startswith(f"{name}/")}
        manifest.write_text(json.dumps(dict(sorted(m.items())), indent=1) + "\n")
    cards = {}
    for mem in members:
        cards[mem["seed"]] = ship(run_dir / mem["folder"], f"{name}@{mem['seed']}", model, dest,
                                  home / f"seed_{mem['seed']}", command)  # fmt: skip
    out = {
        "name": name, "algo": first["algo"], "config_file": config_file, "reproduce": command,
        "timesteps": record.get("timesteps"), "wall_time_s": record.get("wall_time_s"),
        "members": [{"seed": k, "folder": f"seed_{k}",
                     "best_eval_return": cards[k].get("best_eval_return")} for k in seeds],
        "git_commit": _git_commit(),
    }  # fmt: skip
    (home / SET_FILE).write_text(json.dumps(out, indent=1))
    _record_hashes(Path(dest), home)
    return out


def rescore(name: str, dest: Path = AGENTS_DIR) -> dict:
    """Measure a shipped agent's quick-suite scores again on today's benchmark (its car,
    supply or metrics changed: the agent itself did not) and write them into its card, the
    manifest's hashes with them; returns the card."""
    from controllers.agents import SET_FILE, read_set

    folder = Path(dest) / name
    if (folder / SET_FILE).is_file():  # a set: each member
        members = read_set(folder / SET_FILE)
        cards = [rescore(f"{name}/{m['folder']}", dest) for m in members]
        _record_hashes(Path(dest), folder)
        return cards[0] | {"members": cards}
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
    manifest[folder.resolve().relative_to(dest.resolve()).as_posix()] = manifest_entry(folder)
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
        if args.rescore is not None:
            card = rescore(args.rescore)
        elif (args.run_dir / "seeds.json").is_file():  # a --seeds run: ship it as a set
            record = ship_set(args.run_dir, args.name, args.model)
            card = {"members": [read_card(AGENTS_DIR / args.name / m["folder"] / "card.json")
                                for m in record["members"]]}  # fmt: skip
        else:
            card = ship(args.run_dir, args.name, args.model)
    except ValueError as e:
        ap.error(str(e))
    nan = float("nan")
    for c in card.get("members", [card]):
        for sc, e in c["quick_suite"].items():
            r, a = e["ratio"], e["agent"]
            print(
                f"{c['name']:>14} {sc:>12}: ride index {a['ride_index']:.3f} "
                f"({r.get('ride_index', nan):.3f} x passive), travel "
                f"{r.get('travel_rms_m', nan):.2f} x, handling "
                f"{r.get('handling_index', nan):.3f} x, ended early {a['ended_early']}/{a['runs']}"
            )
    done = f"rescored {args.rescore}" if args.rescore else f"shipped {args.name}"
    print(f"{done} in {AGENTS_DIR / (args.rescore or args.name)}")
    return card


if __name__ == "__main__":
    main()
