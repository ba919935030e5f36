"""What changed between two ride-comfort runs, metric by metric.

Run: ``python -m benchmarks.compare A/results.json B/results.json [--out DIR]``.

For every controller, scenario and metric it gives the seed means of A and B and
their difference, and flags the differences that exceed the run-to-run spread:
``|mean_B - mean_A| > 2 sqrt(s_A^2 / n_A + s_B^2 / n_B)`` with ``s`` the spread over
seeds (two standard errors); a scenario of one seed has no spread, and there any
change beyond 1e-9 relative is flagged (the benchmark is deterministic). Writes
``compare.md`` to ``--out`` (default: beside B) and prints the flagged lines.
A results.json of another schema is refused with a message saying what is missing.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from benchmarks.ride_comfort import BANDS, METRIC_KEYS, SCHEMA


class SchemaError(ValueError):
    """A results.json that is not the ride-comfort benchmark's."""


def load_results(path: Path) -> dict:
    """Read and check a results.json; SchemaError saying what is wrong."""
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise SchemaError(f"{path}: not a readable JSON file ({e})") from None
    if not isinstance(data, dict) or data.get("schema") != SCHEMA:
        got = data.get("schema") if isinstance(data, dict) else type(data).__name__
        raise SchemaError(f"{path}: schema {got!r} is not {SCHEMA!r} (benchmarks.ride_comfort)")
    for key in ("runs", "config", "versions"):
        if key not in data:
            raise SchemaError(f"{path}: missing top-level key {key!r}")
    for i, run in enumerate(data["runs"]):
        for key in ("controller", "scenario", "seed", "metrics"):
            if key not in run:
                raise SchemaError(f"{path}: run {i} lacks {key!r}")
        missing = [k for k in METRIC_KEYS if k not in run["metrics"]]
        if missing:
            raise SchemaError(f"{path}: run {i} lacks metric(s) {missing}")
    return data


def _flat(metrics: dict) -> dict[str, float]:
    out = {}
    for k in METRIC_KEYS:
        if k == "accel_band_rms_m_s2":
            out.update({f"accel_band_rms_m_s2[{b}]": metrics[k][b] for b in BANDS})
        else:
            out[k] = metrics[k]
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
        for metric in ga[key][0]:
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
    args = ap.parse_args(argv)
    try:
        a, b = load_results(args.a), load_results(args.b)
    except SchemaError as e:
        print(f"compare: {e}", file=sys.stderr)
        raise SystemExit(2) from None
    rows = compare(a, b)
    only_a = sorted(set(_groups(a)) - set(_groups(b)))
    only_b = sorted(set(_groups(b)) - set(_groups(a)))
    flagged = [r for r in rows if r["flagged"]]
    lines = [f"# Ride-comfort comparison: {args.a} -> {args.b}", "",
             f"{len(rows)} metrics compared, {len(flagged)} changed beyond the run-to-run "
             "spread (two standard errors over seeds; for one-seed scenarios, any change).", "",
             "| controller | scenario | metric | A | B | change | spread | flagged |",
             "|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for r in rows:
        lines.append(f"| {r['controller']} | {r['scenario']} | {r['metric']} | {r['a']:.5g} | "
                     f"{r['b']:.5g} | {100 * r['rel']:+.2f} % | {r['spread']:.3g} | "
                     f"{'**yes**' if r['flagged'] else ''} |")  # fmt: skip
    if only_a or only_b:
        lines += ["", f"Only in A: {only_a}", f"Only in B: {only_b}"]
    out = args.out or args.b.parent
    out.mkdir(parents=True, exist_ok=True)
    (out / "compare.md").write_text("\n".join(lines) + "\n")
    for r in flagged:
        print(f"CHANGED {r['controller']:>10} {r['scenario']:>10} {r['metric']:<28} "
              f"{r['a']:.5g} -> {r['b']:.5g} ({100 * r['rel']:+.2f} %)")  # fmt: skip
    print(
        f"{len(flagged)} of {len(rows)} metrics changed beyond the spread; wrote {out}/compare.md"
    )
    return rows


if __name__ == "__main__":
    main()
