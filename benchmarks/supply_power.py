"""Each controller's power on each supply: the README's power table, from one command.

Run: ``python -m benchmarks.supply_power [--out DIR] [--scenario iso_C_20]``. The quick
suite's scenario (ISO C at 20 m/s, seeds 1-3 by default) on the full valve, once per supply
of :data:`~suspension.valve.supply.SUPPLY_KINDS` (``python -m benchmarks.ride_comfort
--supply KIND --scenarios iso_C_20``, each run's folder kept under ``DIR``), then one table:
per controller and supply the ride index and the pump's mean shaft power (W) and energy per
km (kJ/km), and on the car's default supply the valve's draw, the net power into the strut
and the coil's. An agent set is one row: each figure the IQM over its seeds and roads
(:mod:`benchmarks.set_report`), its members' early ends counted. Written to
``DIR/supply_power.md`` and printed.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

from benchmarks import ride_comfort
from benchmarks.ride_report import candidates, stats
from benchmarks.set_report import set_interval
from suspension.valve.supply import SUPPLY_KINDS
from suspension.vehicle.corner import PlantParams

#: How each supply is named in the table's header.
SHORT = {"fixed_pump": "fixed pump", "pressure_compensated": "compensated pump",
         "accumulator": "accumulator"}  # fmt: skip


def run_supplies(out: Path, scenario: str) -> dict[str, dict]:
    """The ride-comfort runs of ``scenario`` on every supply: results by supply kind."""
    results = {}
    for kind in SUPPLY_KINDS:
        folder = out / kind
        ride_comfort.main(["--supply", kind, "--scenarios", scenario, "--out", str(folder),
                           "--force"])  # fmt: skip
        results[kind] = json.loads((folder / "results.json").read_text())
    return results


#: The table's figures.
KEYS = ("ride_index", "pump_power_W", "pump_energy_kJ_km", "valve_power_W", "strut_power_W",
        "coil_power_W")  # fmt: skip


def row_figures(runs: list[dict], name: str, scenario: str,
                sets: dict[str, list[str]]) -> tuple[dict[str, float], int, int]:  # fmt: skip
    """``(figures, runs ended early, runs)`` of a controller (its seed means) or of a set
    (the IQM over its members and roads of each absolute figure)."""
    if name in sets:
        members = sets[name]
        ran = [r for r in runs if r["controller"] in members and r["scenario"] == scenario]
        out = {}
        for k in KEYS:
            ci = set_interval(runs, members, scenario, k, relative=False)
            out[k] = ci.iqm if ci is not None else float("nan")
        return out, sum(bool(r["failed"]) for r in ran), len(ran)
    s = stats(runs, name, scenario)
    return s["mean"], len(s["failed"]), s["n"]


def table(results: dict[str, dict], scenario: str) -> str:
    """The power table (module docstring) as Markdown."""
    default = PlantParams().supply.kind
    first = results[SUPPLY_KINDS[0]]
    sets = first["config"].get("agent_sets", {})
    names = candidates(list(dict.fromkeys(r["controller"] for r in first["runs"])), sets)
    header = ["controller"]
    for kind in SUPPLY_KINDS:
        header += [f"ride index, {SHORT[kind]}", f"pump, {SHORT[kind]}, W",
                   f"pump, {SHORT[kind]}, kJ/km"]  # fmt: skip
    header += [f"valve draw ({SHORT[default]}), W", "net strut power, W", "coil, W"]
    rows = []
    for n in names:
        cells = [n + (f" (IQM of {len(sets[n])} seeds)" if n in sets else "")]
        for kind in SUPPLY_KINDS:
            m, n_failed, n_runs = row_figures(results[kind]["runs"], n, scenario, sets)
            failed = f" ({n_failed}/{n_runs} ended early)" if n_failed else ""
            cells += [f"{m['ride_index']:.3f}{failed}", f"{m['pump_power_W']:.0f}",
                      f"{m.get('pump_energy_kJ_km', float('nan')):.1f}"]  # fmt: skip
        m = row_figures(results[default]["runs"], n, scenario, sets)[0]
        cells += [f"{m['valve_power_W']:.0f}", f"{m['strut_power_W']:.1f}",
                  f"{m['coil_power_W']:.2f}"]  # fmt: skip
        rows.append(cells)
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> str:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.supply_power",
                                 description=__doc__.split("\n\n")[0])  # fmt: skip
    ap.add_argument("--out", type=Path, default=None,
                    help="folder for the runs and the table (default: temporary)")  # fmt: skip
    ap.add_argument("--scenario", default="iso_C_20", help="a quick-suite scenario")
    args = ap.parse_args(argv)
    out = args.out if args.out is not None else Path(tempfile.mkdtemp(prefix="supply_power_"))
    out.mkdir(parents=True, exist_ok=True)
    text = table(run_supplies(out, args.scenario), args.scenario)
    (out / "supply_power.md").write_text(text)
    print(text)
    print(f"wrote {out / 'supply_power.md'}")
    return text


if __name__ == "__main__":
    main(sys.argv[1:])
