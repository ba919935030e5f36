"""The seed's design study: one valve parameter at a time, on the rig and in the car.

Run: ``python -m benchmarks.valve_design --json OUT.json --plots DIR [--params ...]
[--span 0.2] [--values 5] [--workers 2] [--backend local|ray]``. Every parameter of
:data:`suspension.valve_design.PARAMETERS` (18) is swept one at a time over
``--values`` relative values from ``1 - span`` to ``1 + span``; each value is
measured as :mod:`suspension.valve_design` says (the rig's step, static
characteristic and linearisation; the car's 2-6 Hz ripple, all cars of the sweep
in one batched kernel call). The rig runs are independent tasks
(:func:`value_task`) on the execution seam (:mod:`suspension.execution`): ``--workers``
processes here (2 by default), or ``--backend ray`` on a local or an existing Ray cluster;
a task that fails twice is kept as a value with the error as its status.

Writes ``OUT.json`` (``{"sweeps": {name: {"values": [{"relative_value", "value",
"settling_time_s", ..., "status"}, ...]}}, "elasticities": ..., "nominal": ...}``)
and, in ``DIR``: a tornado chart per measure (``tornado_<measure>.png``: the change
of the measure for a 10 % change of each parameter, strongest first), all of them
on one page (``tornado.png``), the elasticity table (``elasticities.md``: d ln y /
d ln p from the values at 0.9 and 1.1), and the valve's Bode plots for the extreme
values of the three parameters that move its bandwidth most (``bode.png``).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from suspension.execution import Task, add_backend_args, check_backend_args, run_tasks
from suspension.outputs import check_output_args, write_text_atomic
from suspension.valve_design import (
    PARAMETERS,
    car_measures,
    car_rest,
    relative_values,
    rig_measures,
    vary,
)

#: The measures of each value, in the JSON and the charts: (key, label, unit).
MEASURES = (
    ("settling_time_s", "settling time (2 %), 0 -> 5 MPa", "s"),
    ("overshoot_pct", "overshoot of the step", "%"),
    ("dead_zone_A", "dead zone", "A"),
    ("static_gain_Pa_per_A", "static gain", "Pa/A"),
    ("linearity_r2", "linearity R^2", "-"),
    ("hysteresis_pct", "hysteresis", "% of full scale"),
    ("bandwidth_Hz", "small-signal bandwidth (-3 dB)", "Hz"),
    ("phase_at_2Hz_deg", "phase at 2 Hz", "deg"),
    ("output_impedance_2Hz", "output impedance at 2 Hz", "Pa s/m^3"),
    ("ripple_2_6Hz_Pa", "2-6 Hz strut-pressure ripple in the car", "Pa"),
)
#: Measures whose change is given in their own unit (nominal 0, or an angle).
ABSOLUTE_CHANGE = {"overshoot_pct", "phase_at_2Hz_deg"}


def value_task(name: str, rel: float) -> tuple[dict, float]:
    """One value of one parameter, the unit of work of :func:`run_sweeps`
    (:mod:`suspension.execution`, which runs it with one BLAS thread): its rig measures, its
    car's rest (solved in the worker), and the parameter's value."""
    params, value = vary(name, rel)
    m = rig_measures(params)
    try:
        m["car_rest"] = car_rest(params.valve, m.pop("rig_state_5MPa", None))
    except (RuntimeError, ValueError) as e:
        m["car_rest"] = None
        m["status"] = f"{m['status']}; car: no rest ({e})"
    return m, value


def run_sweeps(names: list[str], rels: np.ndarray, workers: int | None = 2, log=print,
               backend: str = "local", ray_address: str | None = None) -> dict:  # fmt: skip
    """Every value of every parameter: rig tasks on ``backend`` (:func:`value_task`; locally on
    ``workers`` processes), then the car batch. A value whose task failed twice is kept, with
    the error as its status and no measures."""
    tasks = [("nominal", 1.0)] + [(n, float(r)) for n in names for r in rels if r != 1.0]
    t0 = time.perf_counter()
    results: dict[tuple[str, float], tuple[dict, float]] = {}
    work = [Task("benchmarks.valve_design:value_task",
                 {"name": names[0] if n == "nominal" else n, "rel": r}, f"{n} x {r:g}")
            for n, r in tasks]  # fmt: skip

    def finished(k: int, o) -> None:
        n, rel = tasks[k]
        if o.ok:
            m, value = o.value
        else:
            why = o.reason
            m = {"status": f"task failed twice: {why}", "car_rest": None}
            value = vary(names[0] if n == "nominal" else n, rel)[1]
        results[(n, rel)] = (m, value)
        log(f"  [{len(results)}/{len(tasks)}] {n} x {rel:g}: {m['status']}")

    run_tasks(work, backend, workers, ray_address, finished)
    rig_s = time.perf_counter() - t0
    nominal, _ = results[("nominal", 1.0)]
    # the car: one car per distinct valve (the hose volume is the rig's, not the car's)
    valves, rests, index = [], [], {}
    for n, r in tasks:
        m = results[(n, r)][0]
        valve = vary(names[0] if n == "nominal" else n, r)[0].valve
        key = repr(valve)
        if key not in index and m.get("car_rest") is not None:
            index[key] = len(valves)
            valves.append(valve)
            rests.append(m["car_rest"])
    log(f"  the car: {len(valves)} valves in one batch, and the sealed strut")
    t1 = time.perf_counter()
    car, sealed = car_measures(valves, rests)
    car.append({"car_status": "no rest state"})  # for the values without one
    for m, _ in results.values():
        m.pop("car_rest", None)
    car_s = time.perf_counter() - t1
    sweeps = {}
    for n in names:
        rows = []
        for r in rels:
            m, value = results[("nominal", 1.0)] if r == 1.0 else results[(n, float(r))]
            if r == 1.0:
                value = vary(n, 1.0)[1]
            c = car[index.get(repr(vary(n, float(r))[0].valve), -1)]
            rows.append(_row(float(r), value, m, c))
        p = PARAMETERS[n]
        sweeps[n] = {"field": p.field, "unit": p.unit, "description": p.description,
                     "values": rows}  # fmt: skip
    return {"sweeps": sweeps, "sealed_strut": sealed,
            "nominal": _row(1.0, None, nominal, car[index[repr(vary(names[0], 1.0)[0].valve)]]),
            "timing_s": {"rig_tasks": rig_s, "car_batch": car_s},
            "bode": {f"{n}@{r:g}": results[(n, float(r))][0].get("bode")
                     for n in names for r in rels if r != 1.0}
            | {"nominal": nominal.get("bode")}}  # fmt: skip


def _finite_or_none(x):
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def _row(rel: float, value, m: dict, c: dict) -> dict:
    row = {"relative_value": rel, "value": value}
    for k in ("settling_time_s", "overshoot_pct", "dead_zone_A", "static_gain_Pa_per_A",
              "linearity_r2", "hysteresis_pct", "bandwidth_Hz", "phase_at_2Hz_deg",
              "small_signal_gain_Pa_per_A", "step_current_A", "step_tail_ripple_Pa",
              "max_real_eigenvalue_1_s", "static_range_top_A", "pressure_at_0_7A_Pa"):  # fmt: skip
        row[k] = _finite_or_none(m.get(k))
    imp = m.get("output_impedance_Pa_s_per_m3", {})
    row["output_impedance_Pa_s_per_m3"] = imp
    row["output_impedance_2Hz"] = imp.get("2")
    for k in ("ripple_2_6Hz_Pa", "body_accel_2_6Hz_m_s2", "ripple_vs_sealed",
              "body_accel_2_6Hz_vs_sealed", "static_current_A"):  # fmt: skip
        row[k] = c.get(k)
    status = m["status"]
    if c.get("car_status", "ok") != "ok":
        status = f"{status}; car {c['car_status']}" if status != "ok" else f"car {c['car_status']}"
    if m["status"] == "not settled" or row["settling_time_s"] is None:
        row["settling_time_s"] = None
    row["status"] = status
    return row


def elasticities(sweeps: dict) -> dict:
    """``d ln y / d ln p`` of each measure and parameter, from the values nearest 1 either side.

    For the spring preload (nominal 0 N) it is ``d ln y / d r`` per unit of the
    relative value (a change of ``K_s x_n``); for a measure whose nominal is 0 it
    is None (the tornado gives its change in its own unit).
    """
    out: dict[str, dict[str, float | None]] = {k: {} for k, _, _ in MEASURES}
    for n, sw in sweeps.items():
        rows = sw["values"]
        rels = [r["relative_value"] for r in rows]
        lo = max((r for r in rels if r < 1.0), default=None)
        hi = min((r for r in rels if r > 1.0), default=None)
        nom = next(r for r in rows if r["relative_value"] == 1.0)
        for key, _, _ in MEASURES:
            y0 = nom.get(key)
            rl = next(r for r in rows if r["relative_value"] == lo).get(key) if lo else None
            rh = next(r for r in rows if r["relative_value"] == hi).get(key) if hi else None
            if None in (y0, rl, rh) or y0 == 0:
                out[key][n] = None
                continue
            dx = (hi - lo) if n == "spool_spring_preload" else math.log(hi) - math.log(lo)
            out[key][n] = float((rh - rl) / (abs(y0) * dx))
    return out


def tornado_changes(sweeps: dict, key: str) -> list[tuple[str, float, float]]:
    """Per parameter, the measure's change at 0.9 and at 1.1 (in % of nominal, or absolute)."""
    out = []
    for n, sw in sweeps.items():
        rows = {r["relative_value"]: r for r in sw["values"]}
        nom = rows[1.0].get(key)
        lo = rows.get(0.9, {}).get(key)
        hi = rows.get(1.1, {}).get(key)
        if None in (nom, lo, hi):
            continue
        if key in ABSOLUTE_CHANGE or nom == 0:
            out.append((n, lo - nom, hi - nom))
        else:
            out.append((n, 100 * (lo / nom - 1), 100 * (hi / nom - 1)))
    return sorted(out, key=lambda t: max(abs(t[1]), abs(t[2])), reverse=True)


def plot_tornados(sweeps: dict, folder: Path) -> list[Path]:
    """One tornado chart per measure, and all of them on one page."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []

    def draw(ax, key: str, label: str, unit: str) -> None:
        rows = tornado_changes(sweeps, key)[:10][::-1]
        y = np.arange(len(rows))
        ax.barh(y, [r[1] for r in rows], color="tab:blue", label="parameter x 0.9")
        ax.barh(y, [r[2] for r in rows], color="tab:orange", alpha=0.8, label="parameter x 1.1")
        ax.set_yticks(y, [r[0] for r in rows], fontsize=7)
        ax.axvline(0, color="k", lw=0.8)
        absolute = key in ABSOLUTE_CHANGE
        ax.set_xlabel(f"change, {unit}" if absolute else "change, % of nominal", fontsize=8)
        ax.set_title(label, fontsize=9)
        ax.tick_params(axis="x", labelsize=7)

    fig_all, axes = plt.subplots(2, 5, figsize=(22, 8), layout="constrained")
    for ax, (key, label, unit) in zip(axes.flat, MEASURES, strict=True):
        draw(ax, key, label, unit)
        fig, one = plt.subplots(figsize=(6.5, 4), layout="constrained")
        draw(one, key, label, unit)
        one.legend(fontsize=7)
        p = folder / f"tornado_{key}.png"
        fig.savefig(p, dpi=110)
        plt.close(fig)
        paths.append(p)
    axes.flat[0].legend(fontsize=7)
    fig_all.suptitle("Design study: each measure's change for a 10 % change of each parameter "
                     "(ten strongest, strongest on top)")  # fmt: skip
    p = folder / "tornado.png"
    fig_all.savefig(p, dpi=90)
    plt.close(fig_all)
    return [p, *paths]


def strongest(elast: dict, key: str, n: int = 3) -> list[str]:
    e = {p: abs(x) for p, x in elast[key].items() if x is not None}
    return sorted(e, key=e.get, reverse=True)[:n]


def plot_bode(result: dict, params: list[str], rels: np.ndarray, path: Path) -> Path:
    """Current -> control pressure of the linearised rig: nominal and each extreme value."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, len(params), figsize=(5 * len(params), 6), squeeze=False,
                             sharex=True, layout="constrained")  # fmt: skip
    nom = result["bode"]["nominal"]
    for j, n in enumerate(params):
        for label, b, style in (("nominal", nom, "k-"),
                                (f"x {rels[0]:g}", result["bode"].get(f"{n}@{rels[0]:g}"), "b--"),
                                (f"x {rels[-1]:g}", result["bode"].get(f"{n}@{rels[-1]:g}"),
                                 "r--")):  # fmt: skip
            if not b:
                continue
            f = np.array(b["frequency_Hz"])
            axes[0, j].loglog(f, np.array(b["magnitude_Pa_per_A"]) / 1e6, style, label=label)
            axes[1, j].semilogx(f, b["phase_deg"], style)
        axes[0, j].set_title(n, fontsize=10)
        axes[0, j].set_ylabel("|P7 / i|, MPa/A")
        axes[1, j].set_ylabel("phase, deg")
        axes[1, j].set_xlabel("frequency, Hz")
        axes[0, j].legend(fontsize=8)
        for a in axes[:, j]:
            a.grid(True, which="both", alpha=0.3)
            a.axvline(2.0, color="0.6", ls=":", lw=1)
    fig.suptitle("Valve on the rig, linearised at 5 MPa: the three parameters that move the "
                 "bandwidth most, at their extremes", fontsize=10)  # fmt: skip
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def elasticity_table(elast: dict) -> str:
    names = sorted({p for d in elast.values() for p in d})
    head = "| parameter | " + " | ".join(k for k, _, _ in MEASURES) + " |"
    lines = [head, "|" + "---|" * (len(MEASURES) + 1)]
    for n in names:
        cells = []
        for k, _, _ in MEASURES:
            x = elast[k].get(n)
            cells.append("" if x is None else f"{x:+.2f}")
        lines.append(f"| {n} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--json", type=Path, default=None, help="write the results here")
    ap.add_argument("--plots", type=Path, default=None, help="write the charts to this folder")
    ap.add_argument("--params", nargs="+", default=None,
                    help=f"parameters to sweep (default all {len(PARAMETERS)}): "
                         + ", ".join(PARAMETERS))  # fmt: skip
    ap.add_argument("--span", type=float, default=0.2, help="relative span (default 0.2)")
    ap.add_argument("--values", type=int, default=5, help="values per parameter, odd (5)")
    add_backend_args(ap, "the rig runs")
    args = check_output_args(ap, ap.parse_args(argv))
    check_backend_args(ap, args)
    workers = 2 if args.workers is None and args.backend == "local" else args.workers
    names = [n for part in args.params or list(PARAMETERS) for n in part.split(",") if n]
    bad = [n for n in names if n not in PARAMETERS]
    if bad or not names:
        ap.error(f"--params: unknown {bad}; parameters are {list(PARAMETERS)}")
    try:
        rels = relative_values(args.span, args.values)
    except ValueError as e:
        ap.error(f"--span/--values: {e}")
    t0 = time.perf_counter()
    result = run_sweeps(names, rels, workers, backend=args.backend, ray_address=args.ray_address)
    result["elasticities"] = elast = elasticities(result["sweeps"])
    result["config"] = {"parameters": names, "relative_values": rels.tolist(),
                        "span": args.span, "backend": args.backend, "workers": workers,
                        "car_road": "ISO 8608 class C, 20 m/s, seed 1, 10 s, first 1 s left out",
                        "step": "0 -> the current of 5 MPa on the static characteristic",
                        "static": "0 -> 0.7 A -> 0, 60 s ramps"}  # fmt: skip
    result["wall_time_s"] = time.perf_counter() - t0
    plotted = strongest(elast, "bandwidth_Hz")
    bode = result.pop("bode")
    result["bode"] = {k: b for k, b in bode.items()
                      if k == "nominal" or k.split("@")[0] in plotted}  # fmt: skip
    if args.plots:
        if {0.9, 1.1} <= set(np.round(rels, 12)):
            plot_tornados(result["sweeps"], args.plots)
        write_text_atomic(args.plots / "elasticities.md", elasticity_table(elast))
        plot_bode(result, plotted, rels, args.plots / "bode.png")
        print(f"wrote the charts to {args.plots}")
    if args.json:
        write_text_atomic(args.json, json.dumps(result, indent=1, allow_nan=False))
        print(f"wrote {args.json}")
    n_values = sum(len(s["values"]) for s in result["sweeps"].values())
    flagged = [(n, r["relative_value"], r["status"]) for n, s in result["sweeps"].items()
               for r in s["values"] if r["status"] != "ok"]  # fmt: skip
    print(
        f"{len(names)} parameters, {n_values} values in {result['wall_time_s']:.0f} s "
        f"(rig {result['timing_s']['rig_tasks']:.0f} s on {args.backend}"
        f"{f', {workers} workers' if workers else ''}, car batch "
        f"{result['timing_s']['car_batch']:.0f} s); not ok: {flagged or 'none'}"
    )
    print(elasticity_table(elast))
    return result


if __name__ == "__main__":
    main()
    sys.exit(0)
