"""A small hyperparameter search on Ray Tune: ``python -m controllers.rl.search``.

Run: ``python -m controllers.rl.search --algo ppo --space FILE --trials 8 --timesteps N
--out DIR [--config FILE] [--seed S] [--search-seed K] [--workers N | --ray-address ADDR]``.

Each trial is one whole training run of the configuration (``--config``, the shipped one by
default) with some hyperparameters drawn from the space: the same task as a training seed
(:func:`controllers.rl.train.seed_task`, one CPU and one torch thread), into
``DIR/trials/<trial>``, a complete agent folder. Ray Tune schedules the trials on the
cluster's CPUs (a local cluster of ``--workers`` CPUs, or the one at ``--ray-address``),
draws them at random from the space (seeded by ``--search-seed``: the same seed draws the
same trials) and ranks them by the run's best evaluation return (the configuration's
held-out ``[eval]`` roads, the env's reward: higher is better). A trial that fails is
retried once (``FailureConfig(max_failures=1)``) and then listed with its error.

The space is a TOML file with one ``[space]`` table, a hyperparameter of the algorithm per
key, each a distribution: ``{ loguniform = [low, high] }``, ``{ uniform = [low, high] }``,
``{ randint = [low, high] }`` (``high`` excluded) or ``{ choice = [a, b, ...] }``
(``controllers/rl/configs/ppo_search.toml``). Writes ``DIR/search.json``: each trial's
drawn hyperparameters, folder, best evaluation return and wall time, the best first; Tune's
own records go to ``DIR/tune``. Needs the optional extra ``[ray]`` (Ray with Tune).
"""

from __future__ import annotations

import argparse
import inspect
import json
import math
import sys
import time
import tomllib
from pathlib import Path

from suspension.execution import RAY_MISSING, ray_session
from suspension.outputs import check_output_args

from .algos import algo_class
from .train import add_config_args, config_from_args, seed_task

#: The distributions a space may use, and how many numbers each takes (None: a list).
DISTRIBUTIONS = {"loguniform": 2, "uniform": 2, "randint": 2, "choice": None}
#: What the trials are ranked by (a key of the training card).
METRIC = "best_eval_return"


def load_space(path: Path, algo: str) -> dict[str, tuple[str, list]]:
    """The search space of ``path`` as ``{hyperparameter: (distribution, arguments)}``;
    ValueError naming the key and what is allowed."""
    try:
        space = tomllib.loads(Path(path).read_text()).get("space")
    except (OSError, tomllib.TOMLDecodeError) as e:
        raise ValueError(f"--space {path}: not a readable TOML file ({e})") from None
    if not isinstance(space, dict) or not space:
        raise ValueError(f"--space {path}: needs a [space] table of hyperparameters")
    known = set(inspect.signature(algo_class(algo).__init__).parameters) - {"self", "policy",
                                                                            "env"}  # fmt: skip
    out = {}
    for key, dist in space.items():
        if key not in known:
            raise ValueError(f"--space {path}: {key!r} is not a hyperparameter of {algo}")
        if not (isinstance(dist, dict) and len(dist) == 1 and next(iter(dist)) in DISTRIBUTIONS):
            kinds = " | ".join(DISTRIBUTIONS)
            raise ValueError(f"--space {path}: {key} must be {{ {kinds} = [...] }}, got {dist!r}")
        ((kind, args),) = dist.items()
        n = DISTRIBUTIONS[kind]
        if not isinstance(args, list) or not args or (n is not None and len(args) != n):
            takes = "a list" if n is None else f"{n} numbers [low, high]"
            raise ValueError(f"--space {path}: {key}.{kind} takes {takes}")
        if n == 2 and not (args[0] < args[1] and (kind != "loguniform" or args[0] > 0)):
            raise ValueError(f"--space {path}: {key}.{kind} needs low < high"
                             + (" and low > 0" if kind == "loguniform" else ""))  # fmt: skip
        out[key] = (kind, list(args))
    return out


def _tune_space(space: dict[str, tuple[str, list]]) -> dict:
    from ray import tune

    make = {"loguniform": lambda a: tune.loguniform(*a), "uniform": lambda a: tune.uniform(*a),
            "randint": lambda a: tune.randint(*a), "choice": tune.choice}  # fmt: skip
    return {k: make[kind](args) for k, (kind, args) in space.items()}


def trial(params: dict, *, algo: str, cfg: dict, timesteps: int, seed: int, out: str) -> None:
    """One trial (Ray Tune's function trainable): a training run of ``cfg`` with ``params``
    among its hyperparameters, into ``out/trials/<the trial's name>``; reports the card's
    :data:`METRIC` to Tune."""
    from ray import tune

    name = tune.get_context().get_trial_name()
    run = cfg | {"hyperparameters": cfg["hyperparameters"] | params}
    card = seed_task(algo, run, timesteps, seed, str(Path(out) / "trials" / name))
    best = card[METRIC]
    tune.report({METRIC: -math.inf if best is None else best, "folder": f"trials/{name}",
                 "wall_time_s": card["wall_time_s"]})  # fmt: skip


def search(algo: str, cfg: dict, space: dict[str, tuple[str, list]], trials: int,
           timesteps: int, out: Path, seed: int = 0, search_seed: int = 0,
           workers: int | None = None, ray_address: str | None = None,
           log=print) -> dict:  # fmt: skip
    """Run the search (module docstring); writes and returns ``out/search.json``'s record."""
    from ray import tune
    from ray.tune.search.basic_variant import BasicVariantGenerator

    out = out.resolve()
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    with ray_session(workers, ray_address):
        trainable = tune.with_resources(
            tune.with_parameters(trial, algo=algo, cfg=cfg, timesteps=timesteps, seed=seed,
                                 out=str(out)), {"cpu": 1})  # fmt: skip
        tuner = tune.Tuner(
            trainable, param_space=_tune_space(space),
            tune_config=tune.TuneConfig(
                num_samples=trials, metric=METRIC, mode="max",
                search_alg=BasicVariantGenerator(random_state=search_seed)),
            run_config=tune.RunConfig(storage_path=str(out / "tune"), name="search", verbose=0,
                                      failure_config=tune.FailureConfig(max_failures=1)),
        )  # fmt: skip
        grid = tuner.fit()
        rows = []
        for r in grid:
            m = r.metrics or {}
            best = m.get(METRIC)
            rows.append({"hyperparameters": {k: r.config[k] for k in space},
                         "folder": m.get("folder"), METRIC: None if best in (None, -math.inf)
                         else float(best), "wall_time_s": m.get("wall_time_s"),
                         "error": None if r.error is None else str(r.error)})  # fmt: skip
    rows.sort(key=lambda r: (r[METRIC] is None, -(r[METRIC] or 0.0)))
    drawn_from = {k: {kind: a} for k, (kind, a) in space.items()}
    record = {"algo": algo, "config": cfg, "space": drawn_from,
              "trials": rows, "timesteps": timesteps, "seed": seed, "search_seed": search_seed,
              "metric": METRIC, "wall_time_s": time.perf_counter() - t0}  # fmt: skip
    (out / "search.json").write_text(json.dumps(record, indent=1))
    for r in rows:
        log(f"  {r[METRIC]}  {r['hyperparameters']}  {r['folder'] or r['error']}")
    log(f"{len(rows)} trials in {record['wall_time_s']:.0f} s; wrote {out / 'search.json'}")
    return record


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(prog="python -m controllers.rl.search", description=__doc__,
                                 formatter_class=argparse.RawTextHelpFormatter)  # fmt: skip
    add_config_args(ap)
    ap.add_argument("--space", type=Path, required=True, help="TOML file with a [space] table")
    ap.add_argument("--trials", type=int, default=8, help="trials to draw (8)")
    ap.add_argument("--timesteps", type=float, required=True, help="env steps per trial")
    ap.add_argument("--seed", type=int, default=0, help="every trial's training seed (0)")
    ap.add_argument("--search-seed", type=int, default=0, help="the draws' seed (0)")
    ap.add_argument("--out", type=Path, required=True, help="output folder")
    ap.add_argument("--workers", type=int, default=None, help="the local cluster's CPUs")
    ap.add_argument("--ray-address", default=None, help="join the Ray cluster at this address")
    args = ap.parse_args(argv)
    for name in ("trials", "timesteps", "workers"):
        v = getattr(args, name)
        if v is not None and not (math.isfinite(v) and v >= 1):
            ap.error(f"--{name} must be at least 1, got {v}")
    if args.seed < 0 or args.search_seed < 0:
        ap.error("--seed and --search-seed must be >= 0")
    if (args.out / "search.json").exists():
        ap.error(f"--out {args.out} holds a search.json: give another folder")
    check_output_args(ap, args)
    cfg = config_from_args(ap, args)
    try:
        space = load_space(args.space, args.algo)
    except ValueError as e:
        ap.error(str(e))
    try:
        from ray import tune  # noqa: F401
    except ImportError:
        ap.error(RAY_MISSING)
    return search(args.algo, cfg, space, args.trials, int(args.timesteps), args.out, args.seed,
                  args.search_seed, args.workers, args.ray_address)  # fmt: skip


if __name__ == "__main__":
    main()
    sys.exit(0)
