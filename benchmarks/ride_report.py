"""The ride-comfort report: statistics over seeds, the summary, the tables and the figures.

:mod:`benchmarks.ride_comfort` runs the controllers and hands its runs here. A run
is a dict with ``controller``, ``scenario``, ``seed``, ``actuator``, ``failed``,
``ended_early_at_s``, ``end_reason`` and ``metrics`` (None for a run that ended
before enough of it could be scored; :func:`envs.evaluation.metrics`).
"""

from __future__ import annotations

import base64
import io
import math

import numpy as np

from controllers.h2 import ENVELOPE_GRID
from suspension import metric_table
from suspension.metrics import SEED_BANDS_HZ

BANDS = tuple(SEED_BANDS_HZ)
#: A controller is admissible for "best" if its RMS travel and handling index are
#: at most this multiple of passive's on the same scenario and no run of it ended early.
CONSTRAINT_FACTOR = 1.2

BASELINES = (
    "**sealed**: the conventional hydro-pneumatic car, the valve's ports blocked: the same strut "
    "(gas spring and damping orifice) with its oil volume sealed, no height hold (the gas spring "
    "holds the height by itself); run on the force actuators' plant at zero force, on the same "
    "roads. It is the car a user would compare an active strut with. "
    "**passive** on a valve actuator (full_valve, reduced_valve): the pressure-control valve "
    "held at the static current that carries the car at its ride height, plus the slow height "
    "hold every controller here has (4 kN/m on the travel and 2 kN/(m s) on its integral, a "
    "corner well below the body mode). It is not a conventional car: the valve's spool still "
    "regulates the strut pressure by itself in 2-6 Hz. On a force actuator (ideal_force, "
    "force_lag), passive is the sealed strut (ports blocked: gas spring and damping orifice) "
    "with the same height hold and otherwise zero force."
)


def _grid_size(grid: dict) -> int:
    return int(np.prod([len(v) for v in grid.values()]))


FRONT_NOTE = (
    "Lines: the H2 envelope of the linear design model (controllers/h2.py, h2_envelope): over "
    f"{_grid_size(ENVELOPE_GRID)} weight sets of travel, command, height hold and 2-6 Hz band "
    "(solid; dashed: with the road ahead, as the legend says), the lowest ride index a "
    "full-state linear controller reaches at each RMS travel with its RMS command at most half "
    "the actuator's delta range, so that it stays in the range. Nothing is drawn beyond its "
    "last design. It bounds the linear design model its controllers design on (solid: "
    "lqg's, identified from the full valve's describing functions, python -m "
    "benchmarks.design_validation; dashed: preview's, fitted to the full valve's gains on "
    "ISO C at 20 m/s with a random current, python -m benchmarks.design_identification), "
    "not the nonlinear car."
)


def front_note(suite, names: list[str], runs: list[dict], fronts: dict | None) -> str:
    """:data:`FRONT_NOTE` and, computed from this run, how far above its front each measured
    point lies (its ride index over the front's at its RMS travel, where the front reaches;
    a controller that read the road ahead against the preview front)."""
    ratios = []
    for sc in suite:
        lines = (fronts or {}).get(sc.name)
        if not lines:
            continue
        curves = list(lines.values())
        blind, seeing = curves[0], curves[-1]
        for n in names:
            s = stats(runs, n, sc.name)
            if not s["mean"] or s["failed"]:
                continue
            pts = np.array(seeing if preview_of_runs(runs, n, sc.name) else blind)
            order = np.argsort(pts[:, 0])
            x, y = pts[order, 0], pts[order, 1]
            t = s["mean"]["travel_rms_m"]
            if x[0] <= t <= x[-1]:
                ratios.append(s["mean"]["ride_index"] / float(np.interp(t, x, y)))
    errors = [f"{n} {meas['ride_index'] / pred['ride_index'] - 1:+.0%} in ride index, "
              f"{meas['travel_rms_m'] / pred['travel_rms_m'] - 1:+.0%} in travel ({sc.name})"
              for sc in suite if (fronts or {}).get(sc.name)
              for n, (pred, meas) in design_predictions(runs, names, sc.name).items()]  # fmt: skip
    error_note = (" The design model's own error, measured against its full-state predictions "
                  "for the controllers designed on it (hollow markers; for an output-feedback "
                  "design the gap holds its estimator's loss too): " + "; ".join(errors) + "."
                  if errors else "")  # fmt: skip
    if not ratios:
        return (FRONT_NOTE + error_note
                + " No measured point here lies within a front's travel range.")  # fmt: skip
    below = sum(r < 1.0 for r in ratios)
    return (FRONT_NOTE + error_note
            + f" In this run, {len(ratios)} measured points lie within a front's "
            f"travel range, at {min(ratios):.2f}-{max(ratios):.2f}x the front's ride index"
            + (f"; {below} of them below it (the design model is not the car)." if below
               else "; none below it."))  # fmt: skip


#: Report entries that are not metrics (each metric's own is in suspension.metric_table).
NOTES = (
    ("ended early", "", "runs whose episode was terminated (bump-stop strike, tyre off the road "
     "for 0.2 s, the car outside the model's range, divergence): the run counts as failed for "
     "its controller and scenario, is scored on its own samples up to the end only (none if "
     "under 2 s are left after the 1 s lead-in), and the controller cannot be the scenario's "
     "best"),
)  # fmt: skip


def definitions() -> list[tuple[str, str, str]]:
    """``(label, unit, definition)`` of every metric (the metric table's order), then the
    notes: the report's list of definitions."""
    return [(m.label, m.unit, m.definition) for m in metric_table.METRICS] + list(NOTES)


# --- statistics ----------------------------------------------------------------------


def _flat(m: dict) -> dict[str, float]:
    return metric_table.flat(m)


def select(runs: list[dict], controller: str, scenario: str) -> list[dict]:
    return [r for r in runs if r["controller"] == controller and r["scenario"] == scenario]


def stats(runs: list[dict], controller: str, scenario: str) -> dict:
    """Mean and spread (sample standard deviation) over seeds of each metric, and the failures.

    ``{"n": runs, "failed": [run, ...], "mean": {key: x}, "sd": {key: x}, "label": str}``:
    means over the runs that have metrics (a failed run has them up to its end).
    """
    rs = select(runs, controller, scenario)
    scored = [_flat(r["metrics"]) for r in rs if r["metrics"] is not None]
    mean, sd = {}, {}
    if scored:
        for k in scored[0]:
            xs = np.array([m[k] for m in scored])
            mean[k] = float(xs.mean())
            sd[k] = float(xs.std(ddof=1)) if xs.size > 1 else 0.0
    labels = [r["metrics"].get("comfort_label", "") for r in rs if r["metrics"] is not None]
    label = max(set(labels), key=labels.count) if labels else ""
    return {"n": len(rs), "failed": [r for r in rs if r["failed"]], "mean": mean, "sd": sd,
            "label": label}  # fmt: skip


def mean_metrics(runs: list[dict], controller: str, scenario: str) -> dict:
    """Seed means of each metric (bands flattened as ``band_<name>``)."""
    return stats(runs, controller, scenario)["mean"]


def preview_of_runs(runs: list[dict], controller: str, scenario: str,
                    sets: dict[str, list[str]] | None = None) -> float:  # fmt: skip
    """The road preview, s, the controller (a set: its members) read in this scenario's runs
    (0: none)."""
    if controller in (sets or {}):
        return max((preview_of_runs(runs, m, scenario) for m in sets[controller]), default=0.0)
    return max(
        (
            r.get("preview_s", 0.0)
            for r in runs
            if r["controller"] == controller and r["scenario"] == scenario
        ),
        default=0.0,
    )


def candidates(names: list[str], sets: dict[str, list[str]] | None) -> list[str]:
    """The controllers a verdict chooses among: a set of agents as one (its members are
    not candidates on their own: the best seed of a set is a draw, not a result)."""
    sets = sets or {}
    members = {m for ms in sets.values() for m in ms}
    return [n for n in names if n not in members] + [k for k in sets if k not in names]


def best_controller(runs: list[dict], names: list[str], scenario: str,
                    sets: dict[str, list[str]] | None = None) -> tuple[str, str]:  # fmt: skip
    """``(name, why)``: the lowest mean ride index under the travel and tyre-load constraint;
    a set of agents (``sets``) competes by its IQM over seeds and roads of each figure over
    passive's (:mod:`benchmarks.set_report`), its members not on their own."""
    from benchmarks.set_report import set_interval

    ref = stats(runs, "passive", scenario)
    if not ref["mean"]:
        return "", "passive has no scored run here"
    ok = []
    sets = sets or {}
    for n in candidates(names, sets):
        if n in sets:
            ran = [r for r in runs if r["controller"] in sets[n] and r["scenario"] == scenario]
            ride = set_interval(runs, sets[n], scenario) if ran else None
            if ride is None or any(r["failed"] for r in ran):
                continue
            travel = set_interval(runs, sets[n], scenario, "travel_rms_m").iqm
            tyre = set_interval(runs, sets[n], scenario, "handling_index").iqm
            if travel <= CONSTRAINT_FACTOR and tyre <= CONSTRAINT_FACTOR:
                ok.append((ride.iqm * ref["mean"]["ride_index"], n))
            continue
        s = stats(runs, n, scenario)
        if s["failed"] or not s["mean"]:
            continue
        if (s["mean"]["travel_rms_m"] <= CONSTRAINT_FACTOR * ref["mean"]["travel_rms_m"]
                and s["mean"]["handling_index"]
                <= CONSTRAINT_FACTOR * ref["mean"]["handling_index"]):  # fmt: skip
            ok.append((s["mean"]["ride_index"], n))
    if not ok:
        return "", "no controller meets the constraint"
    ri, n = min(ok)
    if n in sets:
        return n, f"ride index {ri:.3f}, the IQM of its {len(sets[n])} seeds"
    return n, f"ride index {ri:.3f}"


def _pm(s: dict, key: str, scale: float = 1.0, fmt: str = ".3f") -> str:
    if key not in s["mean"]:
        return "n/a"
    m, d = scale * s["mean"][key], scale * s["sd"][key]
    return f"{m:{fmt}} +- {d:{fmt}}" if s["n"] > 1 else f"{m:{fmt}}"


def ended_early_cell(s: dict) -> str:
    if not s["failed"]:
        return f"0/{s['n']}"
    parts = [f"seed {r['seed']} at {r['ended_early_at_s']:.2f} s: {r['end_reason']}"
             for r in s["failed"]]  # fmt: skip
    return f"**{len(s['failed'])}/{s['n']} FAILED** (" + "; ".join(parts) + ")"


def summary_header() -> list[str]:
    """The summary table's header: the controller, the metric table's summary columns,
    ended early."""
    return ["controller", *(h for _, h, _ in metric_table.columns("summary")), "ended early"]


def summary_rows(runs: list[dict], names: list[str], scenario: str) -> list[list[str]]:
    """Per controller: its summary metrics, mean +- spread over seeds, and its failures."""
    rows = []
    for n in names:
        s = stats(runs, n, scenario)
        cells = [n]
        for key, _, m in metric_table.columns("summary"):
            cells.append(s["label"] if m.kind == "label" else _pm(s, key, m.scale, m.fmt))
        rows.append([*cells, ended_early_cell(s)])
    return rows


#: A change is given in per cent of passive's value unless passive's is this small beside it
#: (a command against passive's few mA would read thousands of per cent): then as a difference.
NEAR_ZERO_BASELINE = 0.1


def _pct(x: float, ref: float) -> str:
    return "" if ref == 0 or not math.isfinite(ref) else f"{100 * (x / ref - 1):+.1f} %"


def _change(x: float, ref: float, m, command_unit: str) -> str:
    """``x``'s change against passive's ``ref`` in per cent, or, against a near-zero baseline
    (:data:`NEAR_ZERO_BASELINE`), as the difference in the column's unit."""
    if not math.isfinite(ref):
        return ""
    if abs(ref) <= NEAR_ZERO_BASELINE * abs(x):
        unit = command_unit if m.unit == "A or N" else m.unit
        return f"{m.scale * (x - ref):+{m.fmt}} {unit}".rstrip(" -")
    return _pct(x, ref)


def detail_header() -> list[str]:
    """The detailed table's header: the metric table's detail columns."""
    return ["controller", *(h for _, h, _ in metric_table.columns("detail")), "ended early"]


def table_rows(runs: list[dict], names: list[str], scenario: str,
               command_unit: str = "A") -> list[list[str]]:  # fmt: skip
    """The detailed table: each metric's seed mean and its change against passive (per
    cent, or a difference where passive's value is near zero: :func:`_change`)."""
    ref = stats(runs, "passive", scenario)["mean"]
    rows = []
    for n in names:
        s = stats(runs, n, scenario)
        cells = [n]
        for c, _, m in metric_table.columns("detail"):
            if c not in s["mean"]:
                cells.append("n/a")
                continue
            txt = f"{m.scale * s['mean'][c]:{m.fmt}}"
            if n != "passive" and c in ref:
                change = _change(s["mean"][c], ref[c], m, command_unit)
                txt += f" ({change})" if change else ""
            cells.append(txt)
        cells.append(ended_early_cell(s))
        rows.append(cells)
    return rows


#: The fidelity table's metrics: (key of the flattened metrics, label).
FIDELITY_METRICS = (
    ("ride_index", "ride index"), ("band_0-2Hz", "0-2 Hz accel"), ("band_2-6Hz", "2-6 Hz accel"),
    ("accel_wk_rms_m_s2", "Wk accel RMS"), ("travel_rms_m", "travel RMS"),
    ("handling_index", "handling index"),
)  # fmt: skip


def fidelity_rows(runs, names, suite, actuators) -> tuple[list[str], list[list[str]]]:
    """Each controller's change against passive on each actuator, side by side."""
    header = ["scenario", "controller", "metric", *actuators]
    rows = []
    for sc in suite:
        for n in names:
            if n == "passive":
                continue
            for key, label in FIDELITY_METRICS:
                cells = [sc.name, n, label]
                for a in actuators:
                    ra = [r for r in runs if r["actuator"] == a]
                    ref = mean_metrics(ra, "passive", sc.name).get(key, math.nan)
                    s = stats(ra, n, sc.name)
                    x = s["mean"].get(key, math.nan)
                    cells.append(_pct(x, ref) + (" (failed)" if s["failed"] else ""))
                rows.append(cells)
    return header, rows


# --- figures -------------------------------------------------------------------------


def _png(fig) -> str:
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90, bbox_inches="tight")
    plt.close(fig)
    return base64.b64encode(buf.getvalue()).decode()


def _legend_outside(fig, ax) -> None:
    """The legend of ``ax``'s lines beside the figure's axes, never on the data."""
    handles, texts = ax.get_legend_handles_labels()
    fig.legend(handles, texts, loc="outside right upper", fontsize=8)


def _ended(tr, car: int) -> int:
    return int(tr.ended_at[car])


def tradeoff_figure(suite, names, runs, fronts: dict | None = None,
                    sets: dict[str, list[str]] | None = None) -> str | None:  # fmt: skip
    """:func:`tradeoff_axes` as a base64 PNG (None without a trade-off scenario)."""
    drawn = tradeoff_axes(suite, names, runs, fronts, sets)
    return None if drawn is None else _png(drawn[0])


#: A point this many times further from the median of the others (either way) is drawn at
#: the axis's edge with its value written, so that one outlier does not squeeze the rest.
OUTLIER_FACTOR = 2.0


def _axis_limits(xs: list[float]) -> tuple[float | None, float | None]:
    """``(left, right)``: the x-limits that leave out points beyond :data:`OUTLIER_FACTOR`
    times the median or below it over that factor (None: no outlier on that side)."""
    if len(xs) < 3:
        return None, None
    med = float(np.median(xs))
    inside = [x for x in xs if med / OUTLIER_FACTOR <= x <= OUTLIER_FACTOR * med]
    if len(inside) == len(xs) or len(inside) < 2:
        return None, None
    pad = 0.12 * (max(inside) - min(inside)) or 0.1 * abs(med)
    left = min(inside) - pad if min(xs) < min(inside) else None
    right = max(inside) + pad if max(xs) > max(inside) else None
    return left, right


def _trade_point(runs: list[dict], n: str, scenario: str, key: str,
                 sets: dict[str, list[str]]) -> dict | None:  # fmt: skip
    """One point of the trade-off figure: ``x`` (``key``) and the ride index with their
    bars (``xerr``, ``yerr``: a controller's spread over the road seeds, symmetric; a set's
    95 % interval of its IQM over seeds and roads, :mod:`benchmarks.set_report`) and whether
    a run ended early; None if nothing was scored."""
    from benchmarks.set_report import set_interval

    if n in sets:
        xi = set_interval(runs, sets[n], scenario, key, relative=False)
        yi = set_interval(runs, sets[n], scenario, "ride_index", relative=False)
        if xi is None or yi is None:
            return None
        failed = any(r["failed"] for r in runs if r["controller"] in sets[n]
                     and r["scenario"] == scenario)  # fmt: skip
        return {"x": xi.iqm, "y": yi.iqm, "failed": failed,
                "xerr": [[xi.iqm - xi.low], [xi.high - xi.iqm]],
                "yerr": [[yi.iqm - yi.low], [yi.high - yi.iqm]]}  # fmt: skip
    st = stats(runs, n, scenario)
    if not st["mean"] or key not in st["mean"]:
        return None
    return {"x": st["mean"][key], "y": st["mean"]["ride_index"], "failed": bool(st["failed"]),
            "xerr": st["sd"][key], "yerr": st["sd"]["ride_index"]}  # fmt: skip


def tradeoff_axes(suite, names, runs, fronts: dict | None = None,
                  sets: dict[str, list[str]] | None = None):  # fmt: skip
    """Ride index against RMS travel (top) and against the pump's mean shaft power (bottom),
    one point per controller (spread as bars) in its own look (:mod:`benchmarks.styles`),
    per road; ``(figure, placed labels)`` or None. A set of agents (``sets``) is one point,
    its IQM over seeds and roads with its 95 % interval as bars (:func:`_trade_point`).

    Each point is labelled without overlap (:func:`benchmarks.labels.place_labels`; a label
    with no room is left to the legend, beside the axes). A point far right of the rest
    or left (:data:`OUTLIER_FACTOR`) sits on the axis's edge as a triangle with its value.
    ``fronts`` (optional) maps a scenario to ``{label: [(travel_m, ride_index), ...]}``:
    the H2 envelopes of the design model (:func:`controllers.h2.h2_envelope`), drawn as lines.
    """
    import matplotlib.pyplot as plt

    from benchmarks.labels import place_labels
    from benchmarks.styles import styles_for

    rand = [sc for sc in suite if "tradeoff" in sc.figures]
    if not rand:
        return None
    sets, shown = _sets_shown(names, sets)
    look = styles_for(shown)
    fig, axes = plt.subplots(
        2, len(rand), figsize=(6.0 * len(rand), 9.0), squeeze=False, layout="constrained"
    )
    panels = (("travel_rms_m", 1e3, "RMS travel, mm"), ("pump_power_W", 1.0,
              "pump shaft power, W (mean)"))  # fmt: skip
    to_label = []
    for row, (key, scale, xlabel) in enumerate(panels):
        for ax, sc in zip(axes[row], rand, strict=True):
            pts = []
            for n in shown:
                p = _trade_point(runs, n, sc.name, key, sets)
                if p is not None:
                    pts.append((n, p, scale * p["x"], p["y"]))
            left, right = _axis_limits([x for _, _, x, _ in pts])
            labels = []
            for n, s, x, y in pts:
                st = look[n]
                tag = n + (f" (IQM of {len(sets[n])} seeds, 95 % interval)" if n in sets
                           else "") + (" (failed runs)" if s["failed"] else "")  # fmt: skip
                edge = (right if right is not None and x > right else
                        left if left is not None and x < left else None)  # fmt: skip
                if edge is not None:  # an outlier: on the edge, pointing out, with its value
                    unit = xlabel.split(", ")[-1].split(" ")[0]
                    off = f"{tag} ({x:.0f} {unit}, off the axis)"
                    ax.plot(edge, y, ">" if edge == right else "<", color=st.colour, ms=9,
                            clip_on=False, label=off)  # fmt: skip
                    labels.append((edge, y, f"{n}: {x:.0f}", st.colour))
                    continue
                ax.errorbar(x, y, xerr=scale * np.asarray(s["xerr"]), yerr=s["yerr"],
                            fmt="x" if s["failed"] else st.marker, capsize=3, ms=7,
                            color=st.colour, label=tag)  # fmt: skip
                labels.append((x, y, n, st.colour))
            if row == 0:
                _draw_predictions(ax, runs, names, sc.name, look)
                for label, line in (fronts or {}).get(sc.name, {}).items():
                    xs, ys = zip(*sorted(line), strict=True)
                    ax.plot(1e3 * np.array(xs), ys, "--" if "preview" in label else "-",
                            color="0.4", lw=1, label=label)  # fmt: skip
            ax.set_xlim(left=left, right=right)
            ax.set_xlabel(xlabel)
            ax.set_ylabel("ride index (lower is better)")
            ax.set_title(sc.description, fontsize=10)
            ax.grid(alpha=0.3)
            to_label.append((ax, labels))
    handles, texts = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, texts, loc="outside right upper", fontsize=8)  # off the points
    placed = []
    for ax, labels in to_label:
        placed += place_labels(ax, labels)[0]
    return fig, placed


def design_predictions(runs: list[dict], names: list[str], scenario: str) -> dict:
    """Per model-based controller, its design model's prediction on ``scenario``'s road
    (``design_prediction`` of its runs: ride index, RMS travel) and its measured seed mean,
    ``{name: (predicted, measured)}``; controllers without a prediction are left out."""
    out = {}
    for n in names:
        preds = [r.get("design_prediction") for r in select(runs, n, scenario)]
        s = stats(runs, n, scenario)
        if preds and preds[0] and s["mean"]:
            out[n] = (preds[0], s["mean"])
    return out


def _draw_predictions(ax, runs: list[dict], names: list[str], scenario: str, look) -> None:
    """Each model-based controller's design-model prediction as a hollow marker joined to its
    measured point: the design model's error beside the envelope it draws."""
    first = True
    for n, (pred, meas) in design_predictions(runs, names, scenario).items():
        st = look[n]
        xp, yp = 1e3 * pred["travel_rms_m"], pred["ride_index"]
        ax.plot([xp, 1e3 * meas["travel_rms_m"]], [yp, meas["ride_index"]], ":",
                color=st.colour, lw=1)  # fmt: skip
        ax.plot(xp, yp, st.marker, mfc="none", ms=7, color=st.colour,
                label="design model's prediction (hollow), joined to the measured point"
                if first else None)  # fmt: skip
        first = False


#: The stretch of a random road the time history shows, s after the lead-in.
HISTORY_WINDOW_S = 4.0


def history_figure(sc, names, runs, tr, look, command_unit: str = "A",
                   sets: dict[str, list[str]] | None = None) -> str | None:  # fmt: skip
    """A time history of a random road (its first seed, :data:`HISTORY_WINDOW_S` after the
    lead-in): body acceleration, travel and command of passive and of the scenario's best
    controller under the constraint (:func:`best_controller`, a set of agents weighed as
    one); a set is shown by its member nearest its IQM
    (:func:`benchmarks.set_report.representative`); None without both."""
    import matplotlib.pyplot as plt

    from benchmarks.set_report import representative

    best, _ = best_controller(runs, names, sc.name, sets)
    label = best
    if best in (sets or {}):
        member = representative(runs, sets[best], sc.name)
        label = f"{best}, by {member}, its seed nearest the set's IQM"
        best = member
    shown = [n for n in dict.fromkeys(("passive", best)) if n in names]
    if len(shown) < 2:
        return None
    dt = tr.time_s[1] - tr.time_s[0]
    k0 = round(sc.lead_in_s / dt)
    k1 = min(k0 + round(HISTORY_WINDOW_S / dt), tr.time_s.size)
    fig, axes = plt.subplots(3, 1, figsize=(8.5, 6.5), sharex=True, layout="constrained")
    for n in shown:
        car = names.index(n) * len(sc.seeds)  # its first seed
        end = min(k1, _ended(tr, car))
        t = tr.time_s[k0:end]
        kw = look[n].line_kwargs() | {"lw": 1.2}
        axes[0].plot(t, tr.body_accel_m_s2[k0:end, car], label=n, **kw)
        axes[1].plot(t, 1e3 * tr.travel_m[k0:end, car], **kw)
        axes[2].plot(t, tr.command[k0:end, car], **kw)
    axes[0].set_ylabel("body accel., m/s^2")
    axes[1].set_ylabel("travel, mm (+ rebound)")
    axes[2].set_ylabel(f"command, {command_unit}")
    axes[2].set_xlabel("time, s")
    axes[0].set_title(f"{sc.description}, seed {sc.seeds[0]}: passive and the best ({label})",
                      fontsize=10)  # fmt: skip
    _legend_outside(fig, axes[0])
    return _png(fig)


def _sets_shown(names: list[str], sets: dict[str, list[str]] | None):
    """``(sets, shown)``: the sets with a member among ``names``, and what a figure draws:
    every controller of ``names`` but a set's members, and each set once."""
    sets = {k: v for k, v in (sets or {}).items() if set(v) & set(names)}
    return sets, [n for n in candidates(names, sets) if n in names or n in sets]


def _drawn_member(runs: list[dict], n: str, sets: dict[str, list[str]], scenario: str) -> str:
    """The controller a single-road figure draws for ``n``: itself, or for a set the member
    nearest its IQM on ``scenario`` (:func:`benchmarks.set_report.representative`; its first
    member if none was scored there)."""
    from benchmarks.set_report import representative

    if n not in sets:
        return n
    return representative(runs, sets[n], scenario) or sets[n][0]


def bands_axes(rand, names: list[str], runs: list[dict],
               sets: dict[str, list[str]] | None = None):  # fmt: skip
    """The seed's bands of body acceleration, one panel per scenario of ``rand``: a bar per
    controller (its mean over the road seeds); a set of agents (``sets``) one bar, its IQM
    over seeds and roads with its 95 % interval (:mod:`benchmarks.set_report`). The figure."""
    import matplotlib.pyplot as plt

    from benchmarks.set_report import set_interval
    from benchmarks.styles import styles_for

    sets, shown = _sets_shown(names, sets)
    look = styles_for(shown)
    fig, axes = plt.subplots(1, len(rand), figsize=(5.0 * len(rand), 3.6), squeeze=False,
                             layout="constrained")  # fmt: skip
    x = np.arange(len(BANDS))
    width = 0.8 / len(shown)
    for ax, sc in zip(axes[0], rand, strict=True):
        for j, n in enumerate(shown):
            at = x + (j - len(shown) / 2 + 0.5) * width
            if n in sets:
                ci = [set_interval(runs, sets[n], sc.name, f"band_{b}", relative=False)
                      for b in BANDS]  # fmt: skip
                h = [c.iqm if c else np.nan for c in ci]
                err = [[c.iqm - c.low if c else 0.0 for c in ci],
                       [c.high - c.iqm if c else 0.0 for c in ci]]  # fmt: skip
                ax.bar(at, h, width, yerr=err, capsize=2,
                       label=f"{n} (IQM of {len(sets[n])} seeds, 95 % interval)",
                       **look[n].bar_kwargs())  # fmt: skip
                continue
            m = mean_metrics(runs, n, sc.name)
            ax.bar(at, [m.get(f"band_{b}", np.nan) for b in BANDS], width, label=n,
                   **look[n].bar_kwargs())  # fmt: skip
        ax.set_xticks(x, BANDS)
        ax.set_ylabel("body accel. RMS, m/s^2")
        ax.set_title(sc.description)
    _legend_outside(fig, axes[0][0])
    return fig


def psd_axes(sc, tr, names: list[str], sets: dict[str, list[str]] | None = None):
    """The body acceleration's PSD on scenario ``sc`` (Welch, 256 samples, after the first
    second), per controller the mean over its road seeds; a set of agents (``sets``) one
    line, the mean over every member's roads. The figure."""
    import matplotlib.pyplot as plt
    from scipy.signal import welch

    from benchmarks.styles import styles_for

    sets, shown = _sets_shown(names, sets)
    look = styles_for(shown)
    col = {n: j for j, n in enumerate(names)}  # a controller's block of cars in the trace
    fs = 1.0 / (tr.time_s[1] - tr.time_s[0])
    fig, ax = plt.subplots(figsize=(8.5, 3.8), layout="constrained")
    for n in shown:
        psd = []
        for m in sets.get(n, [n]):
            for s in range(len(sc.seeds)):
                car_k = col[m] * len(sc.seeds) + s
                k1 = _ended(tr, car_k)
                if k1 - 100 >= 256:
                    f, p = welch(tr.body_accel_m_s2[100:k1, car_k], fs, nperseg=256)
                    psd.append(p)
        if psd:
            label = f"{n} (mean of {len(sets[n])} seeds)" if n in sets else n
            ax.loglog(f[1:], np.mean(psd, axis=0)[1:], label=label, lw=1.2,
                      **look[n].line_kwargs())  # fmt: skip
    ax.axvspan(0.1, 2.0, color="tab:blue", alpha=0.08)
    ax.axvspan(2.0, 6.0, color="tab:orange", alpha=0.12)
    ax.text(0.5, 0.02, "0-2 Hz: valve follows current", transform=ax.get_xaxis_transform())
    ax.text(2.1, 0.1, "2-6 Hz: spool regulates", transform=ax.get_xaxis_transform())
    ax.set_xlim(0.2, 50)
    ax.set_xlabel("frequency, Hz")
    ax.set_ylabel("body accel. PSD, (m/s^2)^2/Hz")
    ax.set_title(f"{sc.description}, mean over {len(sc.seeds)} seeds")
    if ax.get_lines():  # a run shorter than the PSD's window draws none
        _legend_outside(fig, ax)
    return fig


def figures(suite, names, runs, traces, command_unit: str = "A", car=None,
            linear_body=None, fronts: dict | None = None,
            sets: dict[str, list[str]] | None = None) -> dict[str, str]:  # fmt: skip
    """Base64 PNGs: trade-off, band bars, PSDs, bump traces, transmissibility. A set of
    agents (``sets``) is drawn as one: in the trade-off figure one point
    (:func:`tradeoff_axes`), in the band bars its IQM over seeds and roads with its 95 %
    interval, in the PSD the mean over every member's roads, in a road's trace the member
    nearest its IQM (:func:`benchmarks.set_report.representative`), in the bump traces and
    the sweep's transmissibility the same member (one road each: no IQM to draw).

    ``linear_body`` (optional): a function of frequency (Hz) giving the
    linearised plant's complex z_body / z_road, drawn beside the sweep's estimate.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from benchmarks.styles import styles_for
    from suspension.spectral import h1_estimate, invariant_frequencies_Hz

    sets, shown = _sets_shown(names, sets)
    look = styles_for(names) | styles_for(shown)
    col = {n: j for j, n in enumerate(names)}  # a controller's block of cars in a trace

    figs = {}
    t = tradeoff_figure(suite, names, runs, fronts, sets)
    if t:
        figs["tradeoff"] = t
        figs["front_note"] = front_note(suite, names, runs, fronts)
    rand = [sc for sc in suite if "bands" in sc.figures]
    if rand:
        figs["bands"] = _png(bands_axes(rand, names, runs, sets))
    psd_scenarios = [sc for sc in suite if "psd" in sc.figures]
    if psd_scenarios:
        sc = psd_scenarios[0]
        figs["psd"] = _png(psd_axes(sc, traces[sc.name], names, sets))
    for sc in (s for s in suite if "trace" in s.figures):
        tr = traces[sc.name]
        fig, axes = plt.subplots(3, 1, figsize=(8.5, 6.5), sharex=True, layout="constrained")
        for n in shown:
            member = _drawn_member(runs, n, sets, sc.name)
            j = col[member]
            k1 = _ended(tr, j)
            kw = look[n].line_kwargs() | {"lw": 1.1}
            label = n if member == n else f"{n} ({member}, nearest the set's IQM)"
            axes[0].plot(tr.time_s[:k1], tr.body_accel_m_s2[:k1, j], label=label, **kw)
            axes[1].plot(tr.time_s[:k1], 1e3 * tr.travel_m[:k1, j], **kw)
            axes[2].plot(tr.time_s[:k1], tr.command[:k1, j], **kw)
        axes[0].set_ylabel("body accel., m/s^2")
        axes[1].set_ylabel("travel, mm (+ rebound)")
        axes[2].set_ylabel(f"command, {command_unit}")
        axes[2].set_xlabel("time, s")
        axes[0].set_title(sc.description)
        _legend_outside(fig, axes[0])
        figs[f"trace_{sc.name}"] = _png(fig)
    for sc in [s for s in suite if "tradeoff" in s.figures][:1]:
        history = history_figure(sc, names, runs, traces[sc.name], look, command_unit, sets)
        if history:
            figs[f"trace_{sc.name}"] = history
    for sc in (s for s in suite if "transmissibility" in s.figures):
        tr = traces[sc.name]
        fs = 1.0 / (tr.time_s[1] - tr.time_s[0])
        fig, axes = plt.subplots(1, 2, figsize=(12, 4.0), layout="constrained")
        outputs = (("body", "|z_body / z_road|", "body_accel", "sqrt(kt/mu)"),
                   ("travel", "|travel / z_road|", "travel", "sqrt(kt/(ms+mu))"))  # fmt: skip
        for ax, (what, ylabel, inv_key, inv_txt) in zip(axes, outputs, strict=True):
            for n in shown:
                member = _drawn_member(runs, n, sets, sc.name)
                j = col[member]
                k1 = _ended(tr, j)
                if k1 < tr.time_s.size:
                    continue  # an ended run has no whole sweep
                y = tr.body_m[:k1, j] if what == "body" else tr.travel_m[:k1, j]
                est = h1_estimate(tr.road_m[:k1, j], y, fs)
                keep = (est.frequency_Hz >= 0.5) & (est.frequency_Hz <= 20.0)
                h = np.where(est.trusted(0.9), np.abs(est.response), np.nan)
                ax.loglog(est.frequency_Hz[keep], h[keep], lw=1.1,
                          label=n if member == n else f"{n} ({member})",
                          **look[n].line_kwargs())  # fmt: skip
            if linear_body is not None and what == "body":
                f_lin = np.geomspace(0.5, 20.0, 200)
                ax.loglog(f_lin, np.abs(linear_body(f_lin)), "k--", lw=1,
                          label="linearised (spool centred)")  # fmt: skip
            if car is not None:
                f_inv = invariant_frequencies_Hz(car.car)[inv_key]
                ax.axvline(f_inv, color="grey", lw=0.8, ls=":")
                ax.text(f_inv, 0.03, f" invariant point\n {inv_txt}", fontsize=7,
                        transform=ax.get_xaxis_transform())  # fmt: skip
            ax.axvspan(0.5, 2.0, color="tab:blue", alpha=0.08)
            ax.axvspan(2.0, 6.0, color="tab:orange", alpha=0.12)
            ax.set_xlabel("frequency, Hz")
            ax.set_ylabel(ylabel)
        _legend_outside(fig, axes[0])
        axes[0].set_title(f"H1 (multitaper), coherence >= 0.9 shown; {sc.description}",
                          fontsize=9)  # fmt: skip
        figs["transmissibility"] = _png(fig)
    return figs


FIGURE_TITLES = (("tradeoff", "Trade-off: ride index against RMS travel"),
                 ("bands", "Body acceleration in the seed's bands"),
                 ("psd", "Body acceleration PSD"),
                 ("transmissibility", "Transmissibility from the sine sweep"))  # fmt: skip

TRANSMISSIBILITY_NOTE = (
    "The sweep's transmissibility is an H1 estimate over the whole record (multitaper, "
    "suspension/spectral.py); points whose coherence is below 0.9 are not drawn. The dashed "
    "line is the plant linearised about its rest point, where the spool sits centred in its "
    "overlap: it describes a sweep small enough to keep the spool inside the overlap (a 0.2 mm "
    "sweep agrees with it within 5 % from 0.5 to 15 Hz, tests/test_spectral.py). The "
    "benchmark's 5 mm sweep opens the spool's lands: the valve then regulates and passes "
    "flow, which the linearisation about the centred spool does not have: the body mode is "
    "gone from it, and its coherence falls below 0.9 over much of the band (the regulation is "
    "nonlinear: harmonics, and a ride height that the height hold must chase), so those "
    "points are not drawn (python -m benchmarks.frequency_response plots both sweeps with "
    "their coherence). The dotted lines are the invariant points "
    "(Hedrick and Butsuen 1990) of the body (sqrt(kt/mu)) and of the travel and tyre load "
    "(sqrt(kt/(ms+mu))): no force between body and wheel changes the transmissibility there."
)


# --- the robust table (a suite whose scenarios name a condition) ----------------------------

ROBUST_HEADER = ["controller", "mean ride vs passive", "worst ride vs passive (where)",
                 "worst travel vs passive", "worst handling vs passive",
                 "worst ride height, mm (where)", "ended early"]  # fmt: skip


def robust_scenarios(suite) -> list:
    """The scenarios that name a condition (the robust suite's)."""
    return [sc for sc in suite if getattr(sc, "condition", "")]


def robust_summary(runs: list[dict], names: list[str], suite,
                   sets: dict[str, list[str]] | None = None) -> dict[str, dict]:  # fmt: skip
    """Per controller, over the scenarios with a condition: its ride index, RMS travel and
    handling index each over passive's on the same scenario (the same car and roads, seed
    means), the mean and worst of those ratios, its worst ride height and its runs that
    ended early. ``ok``: no run ended early, and travel and handling within
    :data:`CONSTRAINT_FACTOR` of passive's on every scenario (the best worst case is chosen
    among these). A set of agents (``sets``) is one row: on each scenario the IQM over its
    seeds and roads of each figure over passive's on the same road (its ride height the
    IQM of its members'), every member's runs that ended early counted."""
    from benchmarks.set_report import set_interval

    scs = robust_scenarios(suite)
    sets = sets or {}
    out = {}
    for n in candidates(names, sets):
        n_runs = sum(len(sc.seeds) for sc in scs) * len(sets.get(n, [n]))
        ride, travel, handling, height, ended, where = [], [], [], [], [], []
        for sc in scs:
            ref = stats(runs, "passive", sc.name)
            if n in sets:
                ended += [(sc, r) for m in sets[n] for r in stats(runs, m, sc.name)["failed"]]
                r_ride = set_interval(runs, sets[n], sc.name) if ref["mean"] else None
                if r_ride is None:
                    continue
                where.append(sc)
                ride.append(r_ride.iqm)
                travel.append(set_interval(runs, sets[n], sc.name, "travel_rms_m").iqm)
                handling.append(set_interval(runs, sets[n], sc.name, "handling_index").iqm)
                h = set_interval(runs, sets[n], sc.name, "ride_height_m", relative=False)
                height.append(h.iqm if h is not None else math.nan)
                continue
            s = stats(runs, n, sc.name)
            ended += [(sc, r) for r in s["failed"]]
            if not s["mean"] or not ref["mean"]:
                continue
            where.append(sc)
            ride.append(s["mean"]["ride_index"] / ref["mean"]["ride_index"])
            travel.append(s["mean"]["travel_rms_m"] / ref["mean"]["travel_rms_m"])
            handling.append(s["mean"]["handling_index"] / ref["mean"]["handling_index"])
            height.append(s["mean"].get("ride_height_m", math.nan))
        if not ride:
            out[n] = {"ok": False, "ended": ended, "n_runs": n_runs}
            continue
        w = int(np.argmax(ride))
        h = int(np.nanargmax(np.abs(height))) if not np.all(np.isnan(height)) else 0
        out[n] = {
            "mean_ride": float(np.mean(ride)), "worst_ride": ride[w], "worst_where": where[w],
            "worst_travel": max(travel), "worst_handling": max(handling),
            "worst_height_m": height[h], "height_where": where[h], "ended": ended,
            "n_runs": n_runs,
            "ok": not ended and max(travel) <= CONSTRAINT_FACTOR
            and max(handling) <= CONSTRAINT_FACTOR,
        }  # fmt: skip
    return out


def _where(sc) -> str:
    return f"{sc.condition}, {sc.road_label}" if sc.road_label else sc.condition


def robust_rows(summary: dict[str, dict]) -> list[list[str]]:
    """The robust table's rows (:data:`ROBUST_HEADER`)."""
    rows = []
    for n, s in summary.items():
        ended = s["ended"]
        cell = f"{len(ended)}/{s['n_runs']}"
        if ended:
            conds = sorted({_where(sc) for sc, _ in ended})
            cell = f"**{cell}** ({'; '.join(conds)})"
        if "mean_ride" not in s:
            rows.append([n, "n/a", "n/a", "n/a", "n/a", "n/a", cell])
            continue
        rows.append([n, f"{s['mean_ride']:.3f}",
                     f"{s['worst_ride']:.3f} ({_where(s['worst_where'])})",
                     f"{s['worst_travel']:.2f}", f"{s['worst_handling']:.2f}",
                     f"{1e3 * s['worst_height_m']:+.1f} ({_where(s['height_where'])})",
                     cell])  # fmt: skip
    return rows


def robust_verdict(summary: dict[str, dict]) -> str:
    """The best worst case: the lowest worst ride ratio among the controllers that end no
    run early and keep travel and handling within the constraint on every condition."""
    ok = sorted((s["worst_ride"], n) for n, s in summary.items() if s["ok"] and n != "passive")
    rule = (
        f"no run ended early, RMS travel and handling index at most {CONSTRAINT_FACTOR:g} x "
        "passive's on every condition"
    )
    if not ok:
        return f"Best worst case ({rule}): none."
    worst, n = ok[0]
    return (
        f"Best worst case ({rule}): **{n}** (its worst ride index {worst:.3f} x passive's, "
        f"at {_where(summary[n]['worst_where'])})."
    )


ROBUST_NOTE = (
    "Every controller is designed and tuned on the nominal car (the run's car), then driven "
    "on cars and sensors it was not designed for; the env levels no car (its reference is the "
    "design car's rest: EnvConfig.design_car), so a payload shows in the ride height unless "
    "the controller levels it. Ratios are against passive on the same car and roads (seed "
    "means); worst: over the conditions and roads. Passive itself may end runs early on a "
    "condition (its ratios there are against its scored part). A set of agents is one row: "
    "on each condition the IQM of its seeds' ratios, all its seeds' runs counted."
)
