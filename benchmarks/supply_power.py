"""Each controller's power on each supply: the README's power table, from one command.

Run: ``python -m benchmarks.supply_power [--out DIR] [--scenario iso_C_20]``. The quick
suite's scenario (ISO C at 20 m/s, seeds 1-3 by default) on the full valve, once per supply
of :data:`~suspension.valve.supply.SUPPLY_KINDS` (``python -m benchmarks.ride_comfort
--supply KIND --scenarios iso_C_20``, each run's folder kept under ``DIR``), then one table:
per controller and supply the ride index and the pump's mean shaft power (W) and energy per
km (kJ/km), and on the car's default supply the valve's draw, the net power into the strut
and the coil's. Written to ``DIR/supply_power.md`` and printed.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

from benchmarks import ride_comfort
from benchmarks.ride_report import stats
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


def table(results: dict[str, dict], scenario: str) -> str:
    """The power table (module docstring) as Markdown."""
    default = PlantParams().supply.kind
    first = results[SUPPLY_KINDS[0]]
    names = list(dict.fromkeys(r["controller"] for r in first["runs"]))
    header = ["controller"]
    for kind in SUPPLY_KINDS:
        header += [f"ride index, {SHORT[kind]}", f"pump, {SHORT[kind]}, W",
                   f"pump, {SHORT[kind]}, kJ/km"]  # fmt: skip
    header += [f"valve draw ({SHORT[default]}), W", "net strut power, W", "coil, W"]
    rows = []
    for n in names:
        cells = [n]
        for kind in SUPPLY_KINDS:
            s = stats(results[kind]["runs"], n, scenario)
            m = s["mean"]
            failed = f" ({len(s['failed'])}/{s['n']} ended early)" if s["failed"] else ""
            cells += [f"{m['ride_index']:.3f}{failed}", f"{m['pump_power_W']:.0f}",
                      f"{m.get('pump_energy_kJ_km', float('nan')):.1f}"]  # fmt: skip
        m = stats(results[default]["runs"], n, scenario)["mean"]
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
