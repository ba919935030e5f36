"""What changed between two ride-comfort runs, metric by metric.

Run: ``python -m benchmarks.compare A/results.json B/results.json [--out DIR]``.

For every controller, scenario and metric it gives the seed means of A and B and
their difference, and flags the differences that exceed the run-to-run spread:
``|mean_B - mean_A| > 2 sqrt(s_A^2 / n_A + s_B^2 / n_B)`` with ``s`` the spread over
seeds (two standard errors); a scenario of one seed has no spread, and there any
change beyond 1e-9 relative is flagged (the benchmark is deterministic). Writes
``compare.md`` to ``--out`` (default: beside B; an existing one only with ``--force``)
and prints the flagged lines.

Refused, with a message and exit status 2, never a traceback: a results.json of
another schema or with a metric that is not a finite number; two runs with no
scenario in common; two runs with different settings (actuators, suite, seeds,
car) unless ``--allow-different-settings``. Runs that ended early (``failed``)
are left out of the means and counted in the report.
"""

from __future__ import annotations

import argparse
import html
import json
import math
import sys
from pathlib import Path

from benchmarks.ride_comfort import BANDS
from suspension import metric_table
from suspension.outputs import prepare_output, write_text_atomic


class SchemaError(ValueError):
    """A results.json that is not the ride-comfort benchmark's."""


def load_results(path: Path) -> dict:
    """Read and check a results.json; SchemaError saying what is wrong."""
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError, UnicodeDecodeError) as e:
        raise SchemaError(f"{path}: not a readable JSON file ({e})") from None
    readable = metric_table.readable_schemas()
    if not isinstance(data, dict) or data.get("schema") not in readable:
        got = data.get("schema") if isinstance(data, dict) else type(data).__name__
        raise SchemaError(f"{path}: schema {got!r} is not one of {list(readable)} "
                          "(benchmarks.ride_comfort)")  # fmt: skip
    for key, kind in (("runs", list), ("config", dict), ("versions", dict)):
        if key not in data:
            raise SchemaError(f"{path}: missing top-level key {key!r}")
        if not isinstance(data[key], kind):
            raise SchemaError(f"{path}: {key!r} must be a {kind.__name__}, got "
                              f"{type(data[key]).__name__}")  # fmt: skip
    if not data["runs"]:
        raise SchemaError(f"{path}: 'runs' must be a non-empty list")
    version = metric_table.version_of(data["schema"])
    for i, run in enumerate(data["runs"]):
        _check_run(path, i, run, version)
    return data


#: The fields of a run and their types (``actuator`` and ``failed`` may be absent).
RUN_FIELDS = {"controller": str, "scenario": str, "seed": int, "actuator": str, "failed": bool}


def _check_run(path: Path, i: int, run, version: int) -> None:
    """SchemaError naming the run and the field of ``run`` that is missing or mistyped."""
    if not isinstance(run, dict):
        raise SchemaError(f"{path}: run {i} is not an object")
    for key in ("controller", "scenario", "seed", "metrics"):
        if key not in run:
            raise SchemaError(f"{path}: run {i} lacks {key!r}")
    for key, kind in RUN_FIELDS.items():
        x = run.get(key)
        wrong = isinstance(x, bool) != (kind is bool) or not isinstance(x, kind)
        if key in run and wrong:
            raise SchemaError(f"{path}: run {i}: {key!r} must be a {kind.__name__}, got {x!r}")
    where = f"{path}: run {i} ({run['controller']}, {run['scenario']})"
    metrics = run["metrics"]
    if metrics is None:
        if not run.get("failed"):
            raise SchemaError(f"{path}: run {i} has no metrics and is not marked failed")
        return
    if not isinstance(metrics, dict):
        raise SchemaError(f"{where}: 'metrics' must be an object, got {type(metrics).__name__}")
    own = [m for m in metric_table.METRICS if m.since <= version]  # what its schema holds
    missing = [m.key for m in own if m.key not in metrics]
    if missing:
        raise SchemaError(f"{path}: run {i} lacks metric(s) {missing}")
    for m in metric_table.METRICS:
        if m.key not in metrics:
            continue
        x = metrics[m.key]
        if x is None and m.optional:  # it does not apply to this run
            continue
        if m.kind == "bands":
            if not isinstance(x, dict) or any(b not in x for b in BANDS):
                raise SchemaError(f"{where}: metric {m.key} must be an object of the bands "
                                  f"{list(BANDS)}, got {x!r}")  # fmt: skip
            values = {f"{m.key}[{b}]": x[b] for b in BANDS}
        elif m.kind == "number":
            values = {m.key: x}
        else:
            if not isinstance(x, str):
                raise SchemaError(f"{where}: metric {m.key} must be a string, got {x!r}")
            continue
        for k, y in values.items():
            if isinstance(y, bool) or not isinstance(y, (int, float)) or not math.isfinite(y):
                raise SchemaError(f"{where}: metric {k} is {y!r}, not a finite number")


def _md(text: str) -> str:
    """``text`` for a Markdown table cell: HTML's special characters and pipes escaped (a
    controller named ``<script>`` is shown, never run by a viewer that renders HTML)."""
    return html.escape(str(text)).replace("|", "\\|")


def _flat(metrics: dict) -> dict[str, float]:
    return metric_table.flat(metrics)


def _version(data: dict) -> int:
    return metric_table.version_of(data["schema"])


def newer_metrics(a: dict, b: dict) -> list[str]:
    """The metrics that the runs of one file carry and the other's lack (a file written
    before they were declared: its schema is older)."""

    def keys(data: dict) -> set[str]:
        return {k for r in data["runs"] if r["metrics"] for k in r["metrics"]}

    ka, kb = keys(a), keys(b)
    return [m.key for m in metric_table.METRICS if (m.key in ka) != (m.key in kb)]


def settings(data: dict) -> dict:
    """What must match for two runs to be compared: actuators, suite, seeds, car."""
    c = data["config"]
    acts = c.get("actuators") or [_LEGACY_ACTUATOR.get(c.get("valve_model", "full"))]
    seeds = {
        s["name"]: (s.get("seeds"), s.get("car_params")) if s.get("car_params") else s.get("seeds")
        for s in c.get("scenarios", [])
    }  # a scenario's own car with them
    return {"actuators": sorted(acts), "suite": c.get("suite"), "seeds": seeds,
            "car": c.get("car_params")}  # fmt: skip


def setting_differences(a: dict, b: dict) -> list[str]:
    """The settings that differ between two runs (on the scenarios they share)."""
    sa, sb = settings(a), settings(b)
    out = [f"{k}: {sa[k]} vs {sb[k]}" for k in ("actuators", "suite")
           if sa[k] != sb[k]]  # fmt: skip
    for name in sorted(set(sa["seeds"]) & set(sb["seeds"])):
        if sa["seeds"][name] != sb["seeds"][name]:
            out.append(f"seeds or car of {name}: {sa['seeds'][name]} vs {sb['seeds'][name]}")
    if sa["car"] is not None and sb["car"] is not None and sa["car"] != sb["car"]:
        out.append("car: the car parameters differ")
    return out


#: The actuator of a run written before runs named theirs (results.json of schema 1).
_LEGACY_ACTUATOR = {"full": "full_valve", "reduced": "reduced_valve"}


def _actuator(run: dict, config: dict) -> str:
    if "actuator" in run:
        return run["actuator"]
    return _LEGACY_ACTUATOR.get(config.get("valve_model", "full"), "full_valve")


def _groups(data: dict) -> dict[tuple[str, str], list[dict[str, float]]]:
    """Runs by (controller, "scenario [actuator]")."""
    g: dict[tuple[str, str], list[dict[str, float]]] = {}
    for run in data["runs"]:
        if run.get("failed") or run["metrics"] is None:
            continue
        key = (run["controller"], f"{run['scenario']} [{_actuator(run, data['config'])}]")
        g.setdefault(key, []).append(_flat(run["metrics"]))
    return g


def _mean_sd(xs: list[float]) -> tuple[float, float]:
    m = sum(xs) / len(xs)
    sd = math.sqrt(sum((x - m) ** 2 for x in xs) / (len(xs) - 1)) if len(xs) > 1 else 0.0
    return m, sd


def compare(a: dict, b: dict) -> list[dict]:
    """One row per (controller, scenario, metric) present in both runs."""
    ga, gb = _groups(a), _groups(b)
    rows = []
    for key in sorted(set(ga) & set(gb)):
        for metric in [m for m in ga[key][0] if m in gb[key][0]]:
            xa = [m[metric] for m in ga[key]]
            xb = [m[metric] for m in gb[key]]
            ma, sa = _mean_sd(xa)
            mb, sb = _mean_sd(xb)
            se = math.sqrt(sa**2 / len(xa) + sb**2 / len(xb))
            diff = mb - ma
            if se > 0:
                flagged = abs(diff) > 2.0 * se
            else:
                flagged = abs(diff) > 1e-9 * max(abs(ma), abs(mb), 1e-300)
            rows.append({"controller": key[0], "scenario": key[1], "metric": metric, "a": ma,
                         "b": mb, "diff": diff, "rel": diff / ma if ma else math.nan,
                         "spread": 2.0 * se, "flagged": flagged})  # fmt: skip
    return rows


def main(argv: list[str] | None = None) -> list[dict]:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("a", type=Path, help="the earlier results.json")
    ap.add_argument("b", type=Path, help="the later results.json")
    ap.add_argument("--out", type=Path, default=None, help="folder of compare.md (beside B)")
    ap.add_argument(
        "--allow-different-settings",
        action="store_true",
        help="compare runs whose actuators, suite, seeds or car differ",
    )
    ap.add_argument("--force", action="store_true", help="overwrite an existing compare.md")
    args = ap.parse_args(argv)

    def refuse(msg: str) -> None:
        print(f"compare: {msg}", file=sys.stderr)
        raise SystemExit(2)

    try:
        a, b = load_results(args.a), load_results(args.b)
    except SchemaError as e:
        refuse(str(e))
    scen_a = {r["scenario"] for r in a["runs"]}
    scen_b = {r["scenario"] for r in b["runs"]}
    if not scen_a & scen_b:
        refuse(f"no scenario in common: {sorted(scen_a)} vs {sorted(scen_b)}")
    diffs = setting_differences(a, b)
    if diffs and not args.allow_different_settings:
        refuse(
            "the runs' settings differ ("
            + "; ".join(diffs)
            + "); give --allow-different-settings to compare them anyway"
        )
    out = args.out or args.b.parent
    if (out / "compare.md").exists() and not args.force:
        refuse(f"{out / 'compare.md'} exists: give --out elsewhere, or --force")
    problem = prepare_output(out, "folder")
    if problem:
        refuse(f"--out {out}: {problem}")
    rows = compare(a, b)
    failed = {name: sum(bool(r.get("failed")) for r in d["runs"]) for name, d in
              (("A", a), ("B", b))}  # fmt: skip
    only_a = sorted(set(_groups(a)) - set(_groups(b)))
    only_b = sorted(set(_groups(b)) - set(_groups(a)))
    flagged = [r for r in rows if r["flagged"]]
    lines = [f"# Ride-comfort comparison: {_md(str(args.a))} -> {_md(str(args.b))}", "",
             f"{len(rows)} metrics compared, {len(flagged)} changed beyond the run-to-run "
             "spread (two standard errors over seeds; for one-seed scenarios, any change).", "",
             "| controller | scenario | metric | A | B | change | spread | flagged |",
             "|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for r in rows:
        lines.append(f"| {_md(r['controller'])} | {_md(r['scenario'])} | {r['metric']} | "
                     f"{r['a']:.5g} | "
                     f"{r['b']:.5g} | {100 * r['rel']:+.2f} % | {r['spread']:.3g} | "
                     f"{'**yes**' if r['flagged'] else ''} |")  # fmt: skip
    if only_a or only_b:
        lines += ["", "Not compared, in one run only:", "", "| in | controller | scenario |",
                  "|---|---|---|"]  # fmt: skip
        lines += [f"| {side} | {_md(c)} | {_md(sc)} |"
                  for side, only in (("A", only_a), ("B", only_b)) for c, sc in only]  # fmt: skip
    newer = newer_metrics(a, b)
    if newer:
        lines += [
            "",
            f"Not compared: {', '.join(newer)}, newer than the older run's schema (version "
            f"{min(_version(a), _version(b))}); that run was written before them.",
        ]
    if any(failed.values()):
        lines += ["", f"Runs that ended early, left out of the means: A {failed['A']}, "
                  f"B {failed['B']}."]  # fmt: skip
    if diffs:
        lines += ["", "Settings differ (compared on request): " + _md("; ".join(diffs))]
    write_text_atomic(out / "compare.md", "\n".join(lines) + "\n")
    for r in flagged:
        print(f"CHANGED {r['controller']:>10} {r['scenario']:>10} {r['metric']:<28} "
              f"{r['a']:.5g} -> {r['b']:.5g} ({100 * r['rel']:+.2f} %)")  # fmt: skip
    if newer:
        print(f"not compared: {', '.join(newer)}, in one run only (written before them)")
    print(
        f"{len(flagged)} of {len(rows)} metrics changed beyond the spread; wrote {out}/compare.md"
    )
    return rows


def cli() -> int:
    """The console command ``suspension-compare`` (pyproject's scripts): :func:`main` on
    the command line's arguments, exit status 0 (its errors exit with their own)."""
    main()
    return 0


if __name__ == "__main__":
    main()
