"""Validate the valve model against the seed paper's results.

Runs the paper's two experiments on its test rig with one parameter set,
``RigParams.seed_paper()``: the quasi-static characteristic (current ramped
0 -> 0.7 A -> 0, Fig. 10), and a current step to the current that gives
5 MPa (Figs. 5, 6, 11). Prints model beside paper, writes JSON and PNG plots.
It also measures what sets the settling time, by switching the coil's lag
and the hose's compliance off one at a time.

Usage::

    python -m benchmarks.valve_validation --json OUT.json --plots DIR
"""

from __future__ import annotations

import dataclasses
import sys
import time

import numpy as np

from benchmarks._cli import parse_args, parser, write_json
from suspension.rig.experiments import static_characteristic, step_response
from suspension.rig.plotting import (
    plot_static_characteristic,
    plot_step_displacements,
    plot_step_pressures,
)
from suspension.rig.test_rig import RigParams, ValveTestRig

#: The paper's figures, and the band each model figure must fall in (issue 2).
PAPER = {
    "settling_time_s": ("310 ms simulated, 325 ms measured", 0.279, 0.341),
    "final_pressure_Pa": ("5 MPa", 4.9e6, 5.1e6),
    "dead_zone_A": ("below 0.05 A", 0.03, 0.07),
    "pressure_at_max_current_Pa": ("9.8 MPa at 0.7 A", 9.8e6 * 0.97, 9.8e6 * 1.03),
    "linearity_r2": ("linear 0-0.7 A", 0.995, 1.0),
    "hysteresis_pct": ("under 4.5 %", 1.0, 4.5),
}


def _variant(rig: RigParams, *, coil_lag: bool = True, hose: bool = True) -> RigParams:
    valve = rig.valve
    if not coil_lag:
        valve = dataclasses.replace(
            valve, solenoid=dataclasses.replace(valve.solenoid, time_constant_s=1e-3)
        )
    out = dataclasses.replace(rig, valve=valve)
    if not hose:
        # A rigid steel line: the oil's own compressibility only.
        out = dataclasses.replace(out, hose_bulk_modulus_Pa=1e15)
    return out


def run(params: RigParams | None = None) -> tuple[dict, object, object]:
    """Run both experiments; return the JSON-ready result and the two raw results."""
    params = params if params is not None else RigParams.seed_paper()
    rig = ValveTestRig(params)
    static = static_characteristic(rig, peak_current_A=0.7, ramp_time_s=60.0)
    i_5mpa = static.current_for_pressure(5e6)
    step = step_response(rig, i_5mpa)
    m = static.measures
    lags = {}
    for label, kw in (
        ("calibrated", {}),
        ("coil_lag_off", {"coil_lag": False}),
        ("coil_lag_off_rigid_line", {"coil_lag": False, "hose": False}),
    ):
        s = step_response(ValveTestRig(_variant(params, **kw)), i_5mpa, require_settled=False)
        settled = bool(np.isfinite(s.settling_time_s))
        lags[label] = {
            "settled": settled,
            "settling_time_s": s.settling_time_s if settled else None,
        }
        tail = s.solution["P7_Pa"][-len(s.solution.time_s) // 5 :]
        lags[label]["overshoot_pct"] = s.overshoot_pct
        lags[label]["final_ripple_peak_to_peak_Pa"] = float(tail.max() - tail.min())
    result = {
        "step": {
            "current_A": step.current_A,
            "settling_time_s": step.settling_time_s,
            "final_pressure_Pa": step.final_pressure_Pa,
            "initial_pressure_Pa": step.initial_pressure_Pa,
            "overshoot_pct": step.overshoot_pct,
        },
        "static": {
            "dead_zone_A": m.dead_zone_A,
            "max_current_A": m.max_current_A,
            "pressure_at_max_current_Pa": m.pressure_at_max_current_Pa,
            "linearity_r2": m.linearity_r2,
            "linearity_r2_up": m.linearity_r2_up,
            "linearity_r2_down": m.linearity_r2_down,
            "hysteresis_pct": m.hysteresis_pct,
            "zero_current_pressure_Pa": m.zero_current_pressure_Pa,
            "gain_Pa_per_A": m.gain_Pa_per_A,
        },
        "what_sets_the_settling_time": lags,
    }
    return result, static, step


def _table(result: dict) -> tuple[str, bool]:
    flat = {**result["step"], **result["static"]}
    rows = [f"{'figure':28s} {'model':>14s}   {'paper':34s} {'band':>22s}  ok"]
    all_ok = True
    for key, (paper, lo, hi) in PAPER.items():
        val = flat[key]
        ok = lo <= val <= hi
        all_ok &= ok
        rows.append(
            f"{key:28s} {val:14.5g}   {paper:34s} [{lo:.4g}, {hi:.4g}]  {'yes' if ok else 'NO'}"
        )
    rows.append("")
    rows.append("what sets the settling time (2 % band of P7):")
    for label, d in result["what_sets_the_settling_time"].items():
        ts = f"{d['settling_time_s'] * 1e3:7.1f} ms" if d["settled"] else "not settled"
        rows.append(
            f"  {label:26s} {ts:>12s}, overshoot {d['overshoot_pct']:5.1f} %, ripple at the end "
            f"{d['final_ripple_peak_to_peak_Pa'] / 1e6:.3f} MPa p-p"
        )
    return "\n".join(rows), all_ok


def main(argv: list[str] | None = None) -> int:
    args = parse_args(parser(__doc__, "write PNG plots (Figs. 5, 6, 10) to this folder"), argv)
    t0 = time.perf_counter()
    result, static, step = run()
    result["wall_time_s"] = time.perf_counter() - t0
    table, ok = _table(result)
    print(table)
    print(
        f"\n{'all figures inside their bands' if ok else 'SOME FIGURES OUTSIDE THEIR BANDS'}"
        f" ({result['wall_time_s']:.1f} s)"
    )
    write_json(args.json, result)
    if args.plots:
        args.plots.mkdir(parents=True, exist_ok=True)
        for p in (
            plot_step_pressures(step, args.plots / "fig5_step_pressures.png"),
            plot_step_displacements(step, args.plots / "fig6_step_displacements.png"),
            plot_static_characteristic(static, args.plots / "fig10_static_characteristic.png"),
        ):
            print(f"wrote {p}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
