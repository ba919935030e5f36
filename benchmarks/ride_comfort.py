"""Ride-comfort benchmark: controllers x scenarios on the same car, with a report.

Run: ``python -m benchmarks.ride_comfort [--suite quick|standard] [--controllers ...]
[--scenarios ...] [--actuator NAME ...] [--car FILE] [--out DIR] [--force]``. With no
arguments: the quick suite on the full valve model, written to ``reports/<timestamp>/``
(never over an existing folder without ``--force``):

- ``results.json``: every run's metrics, the configuration and the versions, and
  ``runs.csv``, every run's metrics one row each (for a spreadsheet or pandas);
- ``report.md`` and a self-contained ``report.html`` (images embedded): a summary per
  scenario (each controller's ride index, handling index, Wk RMS and RMS travel as mean
  +- spread over seeds, runs that ended early, the best controller under a travel and
  tyre-load constraint), the trade-off plot (ride index against RMS travel), the
  definitions of the baselines and columns, then per scenario the detailed table with
  each controller's change against passive, the seed paper's bands (0-2 Hz: the valve
  follows the current; 2-6 Hz: the spool regulates by itself) as bar charts,
  body-acceleration PSDs, the bump's time traces and the transmissibility from the sweep;
- ``report.png``: a screenshot of the HTML report taken by headless Chromium, if installed
  (``SUSPENSION_SCREENSHOT=0``: none).

With several actuators (``--actuator ideal_force force_lag reduced_valve full_valve``) every
controller meets the same roads on each, and the report opens with a fidelity table: each
controller's change against passive on each actuator, side by side, so that what a
controller gains on an ideal force actuator can be set against what survives a real valve.

Every controller meets the same roads (one batched env per scenario; car c * n + s is
controller c on seed s). Everything is seeded: two runs give the same results.json metrics.
``--controllers`` takes built-in names, installed packages' entry points and any
``module:Class`` (:mod:`controllers.registry`). The score is :mod:`suspension.score`.
"""

from __future__ import annotations

import argparse
import base64
import dataclasses
import functools
import json
import os
import platform
import re
import shutil
import subprocess
import sys
import time
from datetime import datetime
from html import escape
from pathlib import Path

import numpy as np

from benchmarks import ride_report as rr
from benchmarks.ride_report import BANDS, mean_metrics  # noqa: F401 (the report's API)
from benchmarks.set_report import SET_HEADER, SET_NOTE, set_rows
from benchmarks.suite_files import (
    Scenario,
    SuiteError,
    builtin_suites,
    load_suite,
    with_overrides,
)
from suspension import metric_table
from suspension.actuators import ACTUATORS, make_actuator
from suspension.execution import (
    Task,
    add_backend_args,
    check_backend_args,
    one_blas_thread,
    run_tasks,
)
from suspension.numerics.first_use import line_open, say, ticking
from suspension.outputs import prepare_output, write_bytes_atomic, write_text_atomic
from suspension.valve.supply import SUPPLY_KINDS
from suspension.vehicle.car_file import actuator_parameters, car_to_dict, load_car
from suspension.vehicle.corner import PlantParams

#: The results file's schema (``suspension.metric_table.schema``: the newest metric's
#: version) and the schemas :mod:`benchmarks.compare` still reads.
SCHEMA = metric_table.schema()
READABLE_SCHEMAS = metric_table.readable_schemas()


def suites() -> dict[str, list[Scenario]]:
    """The built-in suites by name, read from their files (``benchmarks/suites/*.toml``)."""
    return {name: load_suite(path) for name, path in builtin_suites().items()}


class Progress:
    """A one-line progress bar on stderr over runs (controller x scenario x seed).

    :meth:`update` counts runs done; :meth:`partial` redraws it within a batch of runs
    (a scenario's, stepped together) at most every :data:`REDRAW_S` seconds.
    """

    #: The shortest time between two redraws of a partial batch, s.
    REDRAW_S = 1.0

    def __init__(self, total: int, label: str = "") -> None:
        self.total, self.done, self.label, self.t0 = max(total, 1), 0, label, time.perf_counter()
        self._drawn = -np.inf

    def _draw(self, done: float) -> None:
        frac = min(done / self.total, 1.0)
        bar = "#" * int(30 * frac) + "-" * (30 - int(30 * frac))
        el = time.perf_counter() - self.t0
        sys.stderr.write(f"\r[{bar}] {done:6.1f}/{self.total} runs {el:6.1f} s  "
                         f"{self.label:<40}")  # fmt: skip
        sys.stderr.flush()
        line_open(True)

    def partial(self, fraction: float, runs: int, label: str | None = None) -> None:
        """``fraction`` of the next ``runs`` runs are done (a batch on its way)."""
        self.label = label or self.label
        now = time.perf_counter()
        if now - self._drawn >= self.REDRAW_S:
            self._drawn = now
            self._draw(self.done + fraction * runs)

    def update(self, n: int = 1, label: str | None = None) -> None:
        self.done += n
        self.label = label or self.label
        self._draw(self.done)
        if self.done >= self.total:
            sys.stderr.write("\n")
            line_open(False)


def scenario_task(scenario: Scenario, names: list[str], actuator: str,
                  car: PlantParams) -> tuple[list[dict], object]:  # fmt: skip
    """One scenario on one actuator (:func:`run_suite`): its runs and traces. The unit of work
    of a distributed run (:mod:`suspension.execution`, which runs it with one BLAS thread, as
    the local run is), a pure function of its arguments."""
    runs, traces = run_suite([scenario], names, actuator, car)
    return runs, traces[scenario.name]


#: Each scenario's controllers are split into this many tasks (alternating), so that a
#: suite of a few large scenarios still fills the workers.
CONTROLLER_SPLIT = 3


def run_distributed(suite, names, refused, actuators, car, progress, backend, workers,
                    address) -> dict:  # fmt: skip
    """Every (actuator, scenario, share of its controllers) as a task on ``backend``
    (:func:`scenario_task`; :data:`CONTROLLER_SPLIT` shares); per actuator ``(runs,
    traces)`` in the suite's and the controllers' order, as :func:`run_suite` gives them
    (each car is independent of the others in its batch, so the split changes no bit). A
    task that failed twice gives its runs as failed, with the error as their end reason."""
    from envs.evaluation import merge

    jobs = []  # (actuator, scenario, the scenario's controllers, this task's indices in them)
    for a in actuators:
        ran = [n for n in names if a not in refused.get(n, {})]
        for sc in suite:
            for k in range(min(CONTROLLER_SPLIT, len(ran))):
                jobs.append((a, sc, ran, list(range(k, len(ran), CONTROLLER_SPLIT))))
    tasks = [Task("benchmarks.ride_comfort:scenario_task",
                  {"scenario": sc, "names": [ran[i] for i in ix], "actuator": a, "car": car},
                  f"{a}: {sc.name}") for a, sc, ran, ix in jobs]  # fmt: skip

    def finished(i: int, outcome) -> None:
        a, sc, _, ix = jobs[i]
        progress.update(len(ix) * len(sc.seeds), f"{a}: {sc.name}"
                        + ("" if outcome.ok else " (FAILED)"))  # fmt: skip

    outcomes = run_tasks(tasks, backend, workers, address, finished)
    done: dict = {a: ([], {}) for a in actuators}
    for a in actuators:
        for sc in suite:
            mine = [(job, o) for job, o in zip(jobs, outcomes, strict=True)
                    if job[0] == a and job[1] is sc]  # fmt: skip
            ran = mine[0][0][2]
            by_name: dict[str, list[dict]] = {}
            parts = []
            for (_, _, _, ix), o in mine:
                if o.ok:
                    runs, traces = o.value
                    parts.append((ix, traces))
                else:
                    why = o.reason
                    say(f"{a}: {sc.name}: a task failed twice: {why}")
                    runs = [{"controller": ran[i], "scenario": sc.name, "seed": int(seed),
                             "actuator": a, "plant_actuator": a, "failed": True,
                             "preview_s": 0.0, "preview_points": 0, "diverged": False,
                             "ended_early_at_s": 0.0, "end_reason": f"task failed twice: {why}",
                             "design_prediction": None, "metrics": None}
                            for i in ix for seed in sc.seeds]  # fmt: skip
                for r in runs:
                    by_name.setdefault(r["controller"], []).append(r)
            done[a][0].extend(r for n in ran for r in by_name.get(n, []))
            if len(parts) == len(mine):  # every share ran: the scenario's traces, merged
                done[a][1][sc.name] = merge(parts, len(sc.seeds))
    return done


def suites_help() -> str:
    """The built-in suites and their scenarios, for ``--help``."""
    parts = []
    for name in builtin_suites():
        try:
            names = [sc.name for sc in load_suite(name)]
        except SuiteError as e:  # a damaged install says so, the help still prints
            parts.append(f"{name} (unreadable: {e})")
            continue
        shown = ", ".join(names[:6]) + (f", ... ({len(names)} in all)" if len(names) > 6 else "")
        parts.append(f"{name}{' (default)' if name == 'quick' else ''}: {shown}")
    return "; ".join(parts)


def _feed(progress: Progress, before: int, k: int, n_names: int, n_runs: int, label: str,
          fraction: float) -> None:  # fmt: skip
    """A scenario's batch of ``k`` of its ``n_names`` controllers, after ``before`` of them,
    ``fraction`` done: that share of its ``n_runs`` runs, on the progress bar."""
    progress.partial((before + fraction * k) / n_names, n_runs, label)


def run_suite(suite: list[Scenario], names: list[str], actuator: str = "full_valve",
              car=None, progress: Progress | None = None) -> tuple[list[dict], dict]:  # fmt: skip
    """Run every scenario on one actuator; return the runs and the traces kept for the figures.

    ``names`` are controller names for :func:`controllers.registry.resolve`
    (built-in, entry point or ``module:Class``); ``car`` is a
    :class:`~suspension.vehicle.corner.PlantParams` (the default corner if None).
    A run whose episode ended early is ``failed``, with when and why; it is
    scored on its own samples only (:func:`envs.evaluation.metrics`).
    """
    from controllers.registry import resolve
    from envs.evaluation import merge, metrics, run

    params = car if car is not None else PlantParams()
    factories = [resolve(n)[1] for n in names]
    # a baseline that is another plant (sealed) names the actuator that is it
    plants = [getattr(f, "runs_on_actuator", None) or actuator for f in factories]
    runs, traces = [], {}
    for sc in suite:
        # a scenario may drive its own car; every controller is designed for the run's car
        p = sc.car if sc.car is not None else params
        if progress:  # designing them can take seconds (an identification: its own lines)
            progress.partial(0.0, len(names) * len(sc.seeds),
                             f"{actuator}: {sc.name}: designing the controllers")  # fmt: skip
        with ticking(f"{actuator}: {sc.name}: designing the controllers"):
            ctrls, groups = controllers_for(sc, factories, names, plants, params)
        parts, before = [], 0
        n_runs, label = len(names) * len(sc.seeds), f"{actuator}: {sc.name}"
        for env_kw, ix in groups:
            feed = (functools.partial(_feed, progress, before, len(ix), len(names), n_runs, label)
                    if progress else None)  # fmt: skip
            parts.append((ix, run([ctrls[i] for i in ix], env_kw, list(sc.seeds),
                                  sc.duration_s, feed)))  # fmt: skip
            before += len(ix)
        tr = merge(parts, len(sc.seeds))
        traces[sc.name] = tr
        for c, name in enumerate(names):
            sees = getattr(ctrls[c], "preview", None)
            predicted = design_prediction(ctrls[c], sc)
            for s, seed in enumerate(sc.seeds):
                k = c * len(sc.seeds) + s
                ended = int(tr.ended_at[k])
                failed = ended < tr.time_s.size
                runs.append({"controller": name, "scenario": sc.name, "seed": int(seed),
                             "actuator": actuator, "plant_actuator": plants[c], "failed": failed,
                             "preview_s": float(sees[0]) if sees else 0.0,
                             "preview_points": int(sees[1]) if sees else 0,
                             "diverged": bool(tr.diverged[k]),
                             "ended_early_at_s": float(tr.time_s[ended - 1]) if failed else None,
                             "end_reason": tr.end_reason[k],
                             "design_prediction": predicted,
                             "metrics": metrics(tr, k, p, skip_s=sc.lead_in_s)})  # fmt: skip
        if progress:
            progress.update(len(names) * len(sc.seeds), f"{actuator}: {sc.name}")
    return runs, traces


def design_prediction(controller, sc: Scenario) -> dict | None:
    """What a model-based controller's own design model predicts for it on the scenario's
    road: the ride index and RMS travel of its full-state design
    (:meth:`controllers.h2.ShapedDesign.predicted`) where the law it runs is that design's
    (``predicts_with_design``: lqg, preview), for a random road of one class and speed;
    None for another controller, another road, or an unstable prediction. Set beside the
    measured point, it is the design model's error where the H2 envelope is drawn."""
    from controllers.estimation import road_velocity_intensity
    from controllers.h2 import ShapedDesign

    design = getattr(controller, "design", None)
    classes, speeds = sc.env.get("road_classes", ()), sc.env.get("speed_range_m_s", ())
    if (
        not getattr(controller, "predicts_with_design", False)
        or not isinstance(design, ShapedDesign)
        or sc.kind != "random"
        or len(classes) != 1
        or len(set(speeds)) != 1
    ):
        return None
    try:
        p = design.predicted(road_velocity_intensity(classes[0], speeds[0]))
    except RuntimeError:  # its loop is unstable on the design model
        return None
    return {"ride_index": p["ride_index"], "travel_rms_m": p["travel_rms_m"]}


def with_supply(car: PlantParams, kind: str) -> PlantParams:
    """``car`` with its supply's kind set to ``kind`` (one of
    :data:`~suspension.valve.supply.SUPPLY_KINDS`), its other supply parameters kept."""
    return dataclasses.replace(car, supply=dataclasses.replace(car.supply, kind=kind))


def controllers_for(sc: Scenario, factories: list, names: list[str], plants: list[str],
                    params: PlantParams) -> tuple[list, list[tuple[dict, list[int]]]]:  # fmt: skip
    """The controllers built for scenario ``sc``, and the envs that drive them.

    Every controller is designed for ``params`` (the run's car: what its ECU knows); the
    envs drive the scenario's own car if it has one (``design_car`` the run's car, so the
    env levels nothing for it) and ``params`` otherwise.

    Returns the controllers (in ``names``' order) and ``(env keywords, indices)`` per
    env: one env per plant and road preview that a controller asks for (its
    ``runs_on_actuator`` and ``preview`` attributes), so that the sealed strut and a
    controller reading 50 preview samples meet the same roads as the rest (a road
    depends on the seed alone, whatever the preview).
    """
    from envs.config import EnvConfig

    def config(env_kw: dict):
        return EnvConfig.from_kwargs(**(env_kw | {"episode_s": sc.duration_s}))

    driven = {"car": params} if sc.car is None else {"car": sc.car, "design_car": params}
    base = [{"actuator": a} | driven | sc.env for a in plants]
    from controllers.registry import checked

    ctrls = [checked(n, f(config(kw))) for n, f, kw in zip(names, factories, base, strict=True)]
    groups: dict[tuple, list[int]] = {}
    kws: dict[tuple, dict] = {}
    for i, c in enumerate(ctrls):
        preview = getattr(c, "preview", None)
        kw = base[i]
        if preview is not None:  # the env observes the road ahead; the roads do not change
            kw = kw | {"preview_s": float(preview[0]), "preview_points": int(preview[1])}
            ctrls[i] = factories[i](config(kw))
        key = (plants[i], None if preview is None else tuple(preview))
        groups.setdefault(key, []).append(i)
        kws[key] = kw
    return ctrls, [(kws[k], ix) for k, ix in groups.items()]


def versions() -> dict:
    import control
    import gymnasium
    import numba
    import scipy

    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True,
                                cwd=Path(__file__).parent, check=False).stdout.strip()  # fmt: skip
    except OSError:
        commit = ""
    import suspension

    return {"suspension-testbed": suspension.__version__,
            "python": platform.python_version(), "numpy": np.__version__,
            "scipy": scipy.__version__, "numba": numba.__version__,
            "control": control.__version__, "gymnasium": gymnasium.__version__,
            "git_commit": commit}  # fmt: skip


def _md_table(header, rows) -> list[str]:
    return ["| " + " | ".join(header) + " |", "|" + "---|" * len(header),
            *("| " + " | ".join(r) + " |" for r in rows)]  # fmt: skip


def _shade(cell: str) -> str:
    """A change's cell coloured (lower is better): green below -5 %, red above +5 %."""
    cell = _md_bold(cell)
    try:
        x = float(cell.replace("%", "").replace("(failed)", "").strip())
    except ValueError:
        colour = "#f8d7d7" if "FAILED" in cell or "failed" in cell else ""
        return f"<td style='background:{colour}'>{cell}</td>" if colour else f"<td>{cell}</td>"
    colour = "#d9f2d9" if x < -5 else "#f8d7d7" if x > 5 else ""
    return f"<td style='background:{colour}'>{cell}</td>" if colour else f"<td>{cell}</td>"


#: A detail cell: a value and its change in brackets.
_VALUE_AND_CHANGE = re.compile(r"^(\S+) \((.+)\)$")


def _html_table(header, rows, shade: bool = False) -> str:
    def cell(c: str) -> str:
        if shade or "FAILED" in c:
            return _shade(c)
        m = _VALUE_AND_CHANGE.match(c)
        if m:  # the value, and its change on a line of its own: neither wraps inside
            return f"<td>{_md_bold(m[1])}<br><span class='chg'>{_md_bold(m[2])}</span></td>"
        return f"<td>{_md_bold(c)}</td>"

    return ("<table><tr>" + "".join(f"<th>{escape(h)}</th>" for h in header) + "</tr>"
            + "".join("<tr>" + "".join(cell(c) for c in r) + "</tr>" for r in rows)
            + "</table>")  # fmt: skip


def _md_bold(text: str) -> str:
    """Markdown's **bold** as HTML, the text escaped (a controller or car file named
    ``<script>`` is shown, never run)."""
    parts = escape(text).split("**")
    return "".join(f"<b>{p}</b>" if i % 2 else p for i, p in enumerate(parts))


def write_reports(out: Path, suite, names, runs, figs, config) -> None:
    """report.md and report.html: summary, definitions, fidelity (several actuators), details.

    ``figs`` maps each actuator to its figures (:func:`benchmarks.ride_report.figures`).
    """
    actuators = config["actuators"]
    several = len(actuators) > 1
    title = f"# Ride-comfort report ({config['suite']} suite, {', '.join(actuators)})"
    intro = (f"Written {config['written']}; controllers: {', '.join(names)}; car: "
             f"{config['car']}. Values are means +- spread (sample standard deviation) over "
             "seeds; every controller meets the same roads.")  # fmt: skip
    not_run = [f"on {a}: " + "; ".join(why for why in per.values())
               for a, per in config.get("not_run", {}).items() if per]  # fmt: skip
    if not_run:
        intro += " Not run (the actuator lacks what they need): " + " | ".join(not_run) + "."
    md = [title, "", intro, ""]
    html = ["<!doctype html><html><head><meta charset='utf-8'><title>Ride-comfort report</title>",
            "<style>body{font-family:sans-serif;max-width:1150px;margin:2em auto}"
            "table{border-collapse:collapse;font-size:13px}td,th{border:1px solid #ccc;"
            "padding:3px 6px;text-align:right;white-space:nowrap}th{background:#eee}"
            "td:first-child{text-align:left}.chg{color:#555;font-size:11px}"
            "th{white-space:normal;vertical-align:bottom}"
            ".note{font-size:13px;color:#333}</style></head><body>",
            f"<h1>{escape(title[2:])}</h1><p>{escape(intro)}</p>"]  # fmt: skip
    # --- summary
    md += ["## Summary", ""]
    html.append("<h2>Summary</h2>")
    n_failed = sum(r["failed"] for r in runs)
    if n_failed:
        line = (f"**{n_failed} of {len(runs)} runs ended early** and count as failed for their "
                "controller and scenario (the ended early column says when and why).")  # fmt: skip
        md += [line, ""]
        html.append(f"<p style='color:#a00'>{_md_bold(line)}</p>")
    for a in actuators:
        ra = [r for r in runs if r["actuator"] == a]
        if rr.robust_scenarios(suite):
            summary = rr.robust_summary(ra, names, suite, config.get("agent_sets", {}))
            rows, verdict = rr.robust_rows(summary), rr.robust_verdict(summary)
            head = f"{a}: robustness over {len(rr.robust_scenarios(suite))} scenarios"
            md += [f"### {head}", "", verdict, "", rr.ROBUST_NOTE, "",
                   *_md_table(rr.ROBUST_HEADER, rows), ""]  # fmt: skip
            html.append(
                f"<h3>{escape(head)}</h3><p>{_md_bold(verdict)}</p><p class='note'>"
                f"{escape(rr.ROBUST_NOTE)}</p>" + _html_table(rr.ROBUST_HEADER, rows)
            )
        sets_here = config.get("agent_sets", {})
        for sc in suite:
            best, why = rr.best_controller(ra, names, sc.name, sets_here)
            verdict = (f"Best under the constraint (RMS travel and handling index at most "
                       f"{rr.CONSTRAINT_FACTOR:g} x passive's, no run ended early): "
                       + (f"**{best}** ({why})." if best else f"none ({why})."))  # fmt: skip
            seen = rr.preview_of_runs(ra, best, sc.name, sets_here)
            if best and seen:  # it read the road ahead: name the best of those that did not
                blind = [n for n in rr.candidates(names, sets_here)
                         if not rr.preview_of_runs(ra, n, sc.name, sets_here)]  # fmt: skip
                b2, why2 = rr.best_controller(
                    ra, blind, sc.name, {k: v for k, v in sets_here.items() if k in blind}
                )
                who = set(sets_here.get(best, [best]))
                pts = max(
                    (
                        r.get("preview_points", 0)
                        for r in ra
                        if r["controller"] in who and r["scenario"] == sc.name
                    ),
                    default=0,
                )
                verdict = verdict[:-1] + (
                    f", with {seen:g} s of road preview ({pts} samples); without preview: "
                    + (f"**{b2}** ({why2})." if b2 else f"none ({why2}).")
                )
            head = f"{a}: {sc.name}: {sc.description} ({len(sc.seeds)} seed(s))"
            rows = rr.summary_rows(ra, names, sc.name)
            md += [f"### {head}", "", verdict, "", *_md_table(rr.summary_header(), rows), ""]
            html.append(f"<h3>{escape(head)}</h3><p>{_md_bold(verdict)}</p>"
                        + _html_table(rr.summary_header(), rows))  # fmt: skip
        sets = {k: v for k, v in config.get("agent_sets", {}).items()
                if any(r["controller"] in v for r in ra)}  # fmt: skip
        if sets:
            rows = set_rows(ra, sets, [sc.name for sc in suite])
            head = f"{a}: agent sets over their training seeds"
            md += [f"### {head}", "", SET_NOTE, "", *_md_table(SET_HEADER, rows), ""]
            html.append(f"<h3>{escape(head)}</h3><p class='note'>{escape(SET_NOTE)}</p>"
                        + _html_table(SET_HEADER, rows))  # fmt: skip
        fa = figs[a]
        if "tradeoff" in fa:
            name = f"{a}_tradeoff" if several else "tradeoff"
            write_bytes_atomic(out / f"{name}.png", base64.b64decode(fa["tradeoff"]))
            md += [f"### {a}: trade-off, ride index against RMS travel", "",
                   f"![trade-off]({name}.png)", "", fa["front_note"], ""]  # fmt: skip
            html.append(
                f"<h3>{a}: trade-off, ride index against RMS travel (bars: spread "
                f"over seeds)</h3><img src='data:image/png;base64,{fa['tradeoff']}'>"
                f"<p class='note'>{escape(fa['front_note'])}</p>"
            )
    # --- definitions
    md += ["## Definitions", "", "Baselines: " + rr.BASELINES, "", "Columns:", ""]
    md += [f"- **{n}** ({u}): {d}" if u else f"- **{n}**: {d}" for n, u, d in rr.definitions()]
    md.append("")
    html.append("<h2>Definitions</h2><p class='note'>Baselines: " + _md_bold(rr.BASELINES)
                + "</p><ul class='note'>"
                + "".join(f"<li><b>{n}</b>{f' ({u})' if u else ''}: {d}</li>"
                          for n, u, d in rr.definitions()) + "</ul>")  # fmt: skip
    if several:
        header, rows = rr.fidelity_rows(runs, names, suite, actuators)
        fid = ("Each controller's change against passive on each actuator. ideal_force and "
               "force_lag: the sealed strut with a force actuator beside it (no lag; a 10 Hz "
               "lag); their passive is the sealed strut with the height hold at zero force. "
               "reduced_valve and full_valve: the pressure-control valve; their passive is the "
               "valve at its static current with the height hold.")  # fmt: skip
        md += ["## Fidelity: what survives a real actuator", "", fid, "",
               *_md_table(header, rows), ""]  # fmt: skip
        html.append(f"<h2>Fidelity: what survives a real actuator</h2><p>{fid} Green: "
                    "more than 5 % better than passive; red: more than 5 % worse.</p>"
                    + _html_table(header, rows, shade=True))  # fmt: skip
    # --- details
    md += ["## Details", ""]
    html.append("<h2>Details</h2>")
    for a in actuators:
        ra = [r for r in runs if r["actuator"] == a]
        fa = figs[a]
        pre = f"{a}: " if several else ""
        for sc in suite:
            rows = rr.table_rows(ra, names, sc.name)
            md += [f"### {pre}{sc.name}: {sc.description} ({len(sc.seeds)} seed(s), "
                   f"{sc.duration_s:g} s)", "", *_md_table(rr.detail_header(), rows),
                   ""]  # fmt: skip
            html.append(f"<h3>{escape(f'{pre}{sc.name}: {sc.description}')}</h3>"
                        + _html_table(rr.detail_header(), rows))  # fmt: skip
            key = f"trace_{sc.name}"
            if key in fa:
                name = f"{a}_{key}" if several else key
                write_bytes_atomic(out / f"{name}.png", base64.b64decode(fa[key]))
                md += [f"![{name}]({name}.png)", ""]
                html.append(f"<img src='data:image/png;base64,{fa[key]}'>")
        for key, label in rr.FIGURE_TITLES:
            if key in fa and key != "tradeoff":
                name = f"{a}_{key}" if several else key
                note = rr.TRANSMISSIBILITY_NOTE if key == "transmissibility" else ""
                html.append(f"<h3>{pre}{label}</h3><img src='data:image/png;base64,{fa[key]}'>"
                            + (f"<p class='note'>{note}</p>" if note else ""))  # fmt: skip
                write_bytes_atomic(out / f"{name}.png", base64.b64decode(fa[key]))
                md += [f"### {pre}{label}", "", f"![{label}]({name}.png)", ""]
                if note:
                    md += [note, ""]
    html.append("</body></html>")
    write_text_atomic(out / "report.md", "\n".join(md))
    write_text_atomic(out / "report.html", "\n".join(html))


#: The screenshot's width, CSS pixels; its height is the page's (:func:`page_height`).
SCREENSHOT_WIDTH_PX = 1200
#: A page taller than this is cut there, px: a guard against a runaway page, far above a
#: real report's (the four-actuator quick report is 43 763 px, shot whole in 28 s).
SCREENSHOT_MAX_HEIGHT_PX = 200_000
_HEIGHT_PROBE = (
    "<script>window.addEventListener('load', () => { document.title = 'page-height:' + "
    "document.documentElement.scrollHeight; });</script>"
)


def _chromium(exe: str, profile: str, *args: str, timeout_s: float = 120.0) -> str:
    """Run headless Chromium with the flags this machine needs; its stdout ("" on a hang)."""
    cmd = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
           "--no-first-run", "--disable-background-networking", "--disable-component-update",
           "--disable-sync", f"--user-data-dir={profile}", "--hide-scrollbars", *args]  # fmt: skip
    try:
        return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout_s,
                              check=False).stdout  # fmt: skip
    except subprocess.TimeoutExpired:
        return ""


def page_height(html: Path, exe: str | None = None) -> int | None:
    """The height of ``html`` laid out at :data:`SCREENSHOT_WIDTH_PX`, CSS px (Chromium
    loads a copy that writes its scroll height into its title once loaded); None without
    Chromium or if it did not answer."""
    import re
    import tempfile

    exe = exe or shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        return None
    with tempfile.TemporaryDirectory() as tmp:
        probe = Path(tmp) / "probe.html"
        probe.write_text(html.read_text().replace("</body>", _HEIGHT_PROBE + "</body>", 1))
        dom = _chromium(exe, str(Path(tmp) / "profile"), "--virtual-time-budget=10000",
                        f"--window-size={SCREENSHOT_WIDTH_PX},800", "--dump-dom",
                        probe.resolve().as_uri())  # fmt: skip
    m = re.search(r"page-height:(\d+)", dom)
    return int(m.group(1)) if m else None


def screenshot(html: Path, png: Path) -> bool:
    """A PNG of the whole of ``html`` (its full height, :func:`page_height`) rendered by
    headless Chromium; False if Chromium is not installed or gave no image."""
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        return False
    import tempfile

    height = min(page_height(html, exe) or 5600, SCREENSHOT_MAX_HEIGHT_PX)
    part = png.with_name(f".{png.name}.part.png")
    with tempfile.TemporaryDirectory() as profile:
        _chromium(exe, profile, f"--window-size={SCREENSHOT_WIDTH_PX},{height}",
                  f"--screenshot={part}", html.resolve().as_uri(),
                  timeout_s=120.0 + height / 200.0)  # fmt: skip
    if not (part.exists() and part.stat().st_size > 0):
        part.unlink(missing_ok=True)
        return False
    os.replace(part, png)  # whole or not at all, as the reports
    return True


#: The console summary's columns: (header, flattened metric key, scale, format).
CONSOLE_COLUMNS = (("ride index", "ride_index", 1.0, ".3f"),
                   ("handling", "handling_index", 1.0, ".3f"),
                   ("Wk RMS m/s^2", "accel_wk_rms_m_s2", 1.0, ".3f"),
                   ("travel RMS mm", "travel_rms_m", 1e3, ".1f"),
                   ("pump W", "pump_power_W", 1.0, ".0f"))  # fmt: skip
#: A controller's name longer than this is cut in the middle on the console (the report
#: and results.json keep it whole).
CONSOLE_NAME_WIDTH = 28


def _short(name: str, width: int = CONSOLE_NAME_WIDTH) -> str:
    """``name`` cut in the middle to ``width`` characters (an agent's long folder path)."""
    if len(name) <= width:
        return name
    keep = width - 3
    return name[: keep // 2] + "..." + name[len(name) - (keep - keep // 2) :]


def console_table(runs, names, sc) -> list[str]:
    """The console summary of one scenario: each controller's summary figures as mean +-
    spread over seeds, and how many runs ended early, in columns sized to their content."""
    header = ["controller", *(h for h, *_ in CONSOLE_COLUMNS), "ended early"]
    rows = []
    for n in names:
        s = rr.stats(runs, n, sc.name)
        m, sd = s["mean"], s["sd"]
        cells = [_short(n)]
        for _, key, scale, fmt in CONSOLE_COLUMNS:
            if key not in m:
                cells.append("n/a")
            elif s["n"] > 1:
                cells.append(f"{scale * m[key]:{fmt}} +- {scale * sd[key]:{fmt}}")
            else:
                cells.append(f"{scale * m[key]:{fmt}}")
        rows.append([*cells, f"{len(s['failed'])}/{s['n']}"])
    widths = [max(len(r[k]) for r in [header, *rows]) for k in range(len(header))]
    line = lambda r: "  ".join(  # noqa: E731
        c.ljust(w) if k == 0 else c.rjust(w) for k, (c, w) in enumerate(zip(r, widths, strict=True))
    )
    return [line(header), "  ".join("-" * w for w in widths), *(line(r) for r in rows)]


def print_table(runs, names, suite, actuator: str = "") -> None:
    for sc in suite:
        print(f"\n{actuator + ': ' if actuator else ''}{sc.name}: {sc.description}")
        for text in console_table(runs, names, sc):
            print("  " + text)


#: The columns of runs.csv that say which run a row is, before its metrics.
CSV_RUN_COLUMNS = ("controller", "scenario", "seed", "actuator", "failed", "ended_early_at_s",
                   "end_reason")  # fmt: skip


def runs_csv(runs: list[dict]) -> str:
    """Every run's metrics as CSV, one row per run: which run it is (:data:`CSV_RUN_COLUMNS`),
    then every metric of the metric table (bands flattened as ``band_<name>``, labels as
    text) in SI units as results.json holds them; empty where a run has none."""
    import csv
    import io

    keys: list[str] = []
    for r in runs:
        for k in metric_table.flat(r["metrics"] or {}) | {
            m.key: 0 for m in metric_table.METRICS if m.kind == "label"
        }:
            if k not in keys:
                keys.append(k)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow([*CSV_RUN_COLUMNS, *keys])
    for r in runs:
        m = r["metrics"] or {}
        values = metric_table.flat(m) | {k: v for k, v in m.items() if isinstance(v, str)}
        w.writerow([*("" if r.get(c) is None else r.get(c) for c in CSV_RUN_COLUMNS),
                    *(repr(values[k]) if isinstance(values.get(k), float) else values.get(k, "")
                      for k in keys)])  # fmt: skip
    return buf.getvalue()


def write_json_atomic(path: Path, data: dict) -> None:
    """Write ``data`` as JSON to ``path`` through a temporary file and a rename."""
    write_text_atomic(path, json.dumps(data, indent=1, default=list))


def refusals(names: list[str], actuators: list[str]) -> dict[str, dict[str, str]]:
    """``{controller: {actuator: why}}``: the controllers that cannot drive an actuator, by
    what they need of it (:func:`controllers.base.unmet`: capabilities, never names). A
    baseline that runs on its own plant (``sealed``) is never refused."""
    from controllers.base import unmet
    from controllers.registry import resolve

    out: dict[str, dict[str, str]] = {}
    for n in names:
        _, f = resolve(n)
        if getattr(f, "runs_on_actuator", None):
            continue
        for a in actuators:
            why = unmet(n, getattr(f, "requires", ()), a)
            if why:
                out.setdefault(n, {})[a] = why
    return out


def _split(values: list[str] | None) -> list[str]:
    return [x for part in values or [] for x in part.split(",") if x]


def _ints(ap: argparse.ArgumentParser, flag: str, values: list[str] | None) -> list[int] | None:
    if values is None:
        return None
    try:
        out = [int(x) for x in _split(values)]
    except ValueError:
        ap.error(f"{flag} must be integers >= 0, got {values}")
    if not out or any(x < 0 for x in out):
        ap.error(f"{flag} must be integers >= 0, got {values}")
    return out


def _floats(ap: argparse.ArgumentParser, flag: str,
            values: list[str] | None) -> list[float] | None:  # fmt: skip
    if values is None:
        return None
    try:
        out = [float(x) for x in _split(values)]
    except ValueError:
        ap.error(f"{flag} must be numbers, got {values}")
    if not out:
        ap.error(f"{flag} names none")
    return out


def main(argv: list[str] | None = None) -> Path:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument(
        "--suite",
        default="quick",
        help="a built-in suite or a suite file (benchmarks/suite_files.py; examples/my_suite"
        ".toml): " + suites_help(),
    )
    ap.add_argument(
        "--seeds",
        nargs="+",
        default=None,
        help="road seeds of every random-road scenario (integers >= 0)",
    )
    ap.add_argument(
        "--speeds",
        nargs="+",
        default=None,
        help="speeds, m/s: the random-road scenarios become one per class and speed",
    )
    ap.add_argument("--road-classes", nargs="+", default=None,
                    help="ISO 8608 classes: the random-road scenarios become one per class and "
                         "speed")  # fmt: skip
    ap.add_argument(
        "--controllers",
        nargs="+",
        default=None,
        help="controllers to compare (default: every named one): built-in names (sealed, "
        "passive, skyhook, groundhook, hybrid, lqr, lqg, hinf, preview), the shipped agents "
        "(ppo, ppo_preview, sac), installed packages' entry points (group "
        "suspension_testbed.controllers) or module:Class for your own (controllers.registry)",
    )
    ap.add_argument("--scenarios", nargs="+", default=None,
                    help="a subset of the suite's scenarios (default: all)")  # fmt: skip
    ap.add_argument(
        "--actuator",
        nargs="+",
        default=["full_valve"],
        help=f"actuator model(s), one or several of {sorted(ACTUATORS)} (default: full_valve), "
        "each with its parameters if wanted (semi_active:c_max_N_s_m=3000,time_constant_s=0.02)"
        "; with several, the report adds the fidelity table",
    )
    ap.add_argument("--car", type=Path, default=None,
                    help="a car file (.json or .toml: see suspension.vehicle.car_file); "
                         "default corner")  # fmt: skip
    ap.add_argument("--supply", choices=SUPPLY_KINDS, default=None,
                    help="the car's hydraulic supply (suspension.valve.supply): the rig's "
                         "fixed_pump, a pressure_compensated pump, or an accumulator charged "
                         "by a pump through an unloading valve; default: the car's own (the "
                         "car file's [supply] kind, else the default corner's)")  # fmt: skip
    ap.add_argument("--agent", nargs="+", type=Path, default=[],
                    help="agents: folders saved by python -m controllers.rl.train (a --seeds run's "
                         "folder is a set, each seed run), rl-zoo3 run folders, "
                         "stable-baselines3 model files")  # fmt: skip
    ap.add_argument("--valve-model", default=None, help=argparse.SUPPRESS)
    ap.add_argument(
        "--out",
        type=Path,
        default=None,
        help="output folder (default reports/<date-time with microseconds>)",
    )
    ap.add_argument(
        "--force",
        action="store_true",
        help="write into an existing output folder that holds a results.json",
    )
    add_backend_args(ap, "the runs")
    args = ap.parse_args(argv)
    check_backend_args(ap, args)
    if args.valve_model is not None:
        ap.error("--valve-model is gone: use --actuator full_valve or --actuator reduced_valve")
    # "a,b" names two; "name:key=value,key=value" is one with its parameters
    parts = [[p] if ":" in p else _split([p]) for p in args.actuator]
    actuators = list(dict.fromkeys(x for part in parts for x in part))
    if not actuators:
        ap.error(f"--actuator names none; actuators are {sorted(ACTUATORS)}")
    for a in actuators:
        try:
            make_actuator(a)
        except ValueError as e:
            ap.error(f"--actuator: {e}")
    try:
        car = load_car(args.car) if args.car is not None else PlantParams()
        own = actuator_parameters(args.car) if args.car is not None else {}
    except (ValueError, OSError) as e:
        ap.error(f"--car: {e}")
    if args.supply is not None:
        car = with_supply(car, args.supply)
    # an actuator named bare takes the car file's [actuator.NAME] parameters
    actuators = [a if ":" in a or a not in own
                 else f"{a}:" + ",".join(f"{k}={x}" for k, x in own[a].items())
                 for a in actuators]  # fmt: skip
    try:
        suite = with_overrides(load_suite(args.suite), _ints(ap, "--seeds", args.seeds),
                               _floats(ap, "--speeds", args.speeds),
                               _split(args.road_classes) or None)  # fmt: skip
    except SuiteError as e:
        ap.error(f"--suite: {e}")
    if args.supply is not None:  # a scenario's own car runs on the same supply
        suite = [dataclasses.replace(sc, car=with_supply(sc.car, args.supply))
                 if sc.car is not None else sc for sc in suite]  # fmt: skip
    from controllers.registry import every_named_controller, expand, resolve

    if args.controllers is not None and not _split(args.controllers):
        ap.error("--controllers names none: give at least one, or leave it out for every one")
    asked = _split(args.controllers) or every_named_controller()
    names, sets = [], {}
    for spec in [*asked, *(f"agent:{a}" for a in args.agent)]:
        try:
            group, members = expand(spec)  # a set of agents: each member a controller
        except ValueError as e:
            ap.error(str(e))
        names += members
        if group is not None:
            sets[group] = members
    names = list(dict.fromkeys(names))
    say(
        f"ride-comfort: the {args.suite} suite, {len(names)} controllers, on "
        f"{', '.join(actuators)}: loading the controllers"
    )
    with ticking("loading the controllers"):
        for n in names:
            try:
                resolve(n)
            except ValueError as e:
                ap.error(str(e))
    if "passive" not in names:
        names = ["passive", *names]  # the reference every change is measured against
    with ticking("checking which controllers each actuator can run"):
        refused = refusals(names, actuators)
    named = (set(_split(args.controllers)) | {f"agent:{a}" for a in args.agent}
             | {m for members in sets.values() for m in members})  # fmt: skip
    for n, per in refused.items():
        if n in named and len(per) == len(actuators):
            ap.error(next(iter(per.values())))
    for a in actuators:
        for n in [n for n in names if a in refused.get(n, {})]:
            print(f"not run on {a}: {refused[n][a]}", file=sys.stderr)
    if args.scenarios is not None:
        wanted = _split(args.scenarios)
        valid = [sc.name for sc in suite]
        bad = [n for n in wanted if n not in valid]
        if bad or not wanted:
            ap.error(f"unknown scenario(s) {bad}; the {args.suite} suite has {valid}")
        suite = [sc for sc in suite if sc.name in wanted]
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S-%f")
    out = args.out or Path("reports") / stamp
    if (out / "results.json").exists() and not args.force:
        ap.error(f"--out {out} holds a results.json already: give another folder, or --force")
    problem = prepare_output(out, "folder")
    if problem:
        ap.error(f"--out {out}: {problem}")
    t0 = time.perf_counter()
    progress = Progress(sum(len(names) * len(sc.seeds) for sc in suite) * len(actuators),
                        "starting")  # fmt: skip
    runs, figs = [], {}
    distributed = args.backend == "ray" or (args.workers or 1) > 1
    if distributed:
        done = run_distributed(suite, names, refused, actuators, car, progress, args.backend,
                               args.workers, args.ray_address)  # fmt: skip
    for a in actuators:
        ran = [n for n in names if a not in refused.get(n, {})]
        if distributed:
            ra, traces = done[a]
        else:
            with one_blas_thread():  # as a task on a worker does: the same bits
                ra, traces = run_suite(suite, ran, a, car, progress)
        runs += ra
        fronts = h2_fronts(suite, a, car)
        say(f"{a}: drawing the figures")
        with ticking(f"{a}: drawing the figures"):
            drawn = [sc for sc in suite if sc.name in traces]  # a failed task has none
            figs[a] = rr.figures(drawn, ran, ra, traces, make_actuator(a).command(car).unit,
                                 car, _linear_body(a, car), fronts, sets)  # fmt: skip
    scenarios = [{"name": s.name, "description": s.description, "env": s.env,
                  "seeds": list(s.seeds), "duration_s": s.duration_s, "lead_in_s": s.lead_in_s,
                  "figures": list(s.figures), "car_file": s.car_file,
                  "car_params": car_to_dict(s.car) if s.car is not None else None,
                  "condition": s.condition, "road_label": s.road_label}
                 for s in suite]  # fmt: skip
    config = {"schema": metric_table.schema(), "suite": args.suite, "actuators": actuators,
              "car": str(args.car) if args.car is not None else "default corner",
              "car_params": car_to_dict(car), "controllers": names, "written": stamp,
              "not_run": {a: {n: refused[n][a] for n in refused if a in refused[n]}
                          for a in actuators},
              "scenarios": scenarios, "agent_sets": sets}  # fmt: skip
    # results.json last: a folder holds one only when its reports are whole (each file is
    # written atomically), so a run killed on the way can be run again without --force
    say("writing the report (tables, then the screenshot if Chromium is installed)")
    with ticking("writing the report"):
        write_reports(out, suite, names, runs, figs, config)
        write_text_atomic(out / "runs.csv", runs_csv(runs))
        wanted = os.environ.get("SUSPENSION_SCREENSHOT", "1") != "0"  # 0: none (the tests)
        shot = screenshot(out / "report.html", out / "report.png") if wanted else False
    write_json_atomic(
        out / "results.json",
        {"schema": metric_table.schema(), "runs": runs, "config": config, "versions": versions()},
    )
    for a in actuators:
        print_table([r for r in runs if r["actuator"] == a], names, suite,
                    a if len(actuators) > 1 else "")  # fmt: skip
    if shot:
        how = ", report.png (Chromium screenshot)"
    else:
        how = " (no screenshot: SUSPENSION_SCREENSHOT=0)" if not wanted else (
            " (no Chromium: no screenshot)")  # fmt: skip
    print(f"\nwrote {out}/results.json, runs.csv, report.md, report.html{how} in "
          f"{time.perf_counter() - t0:.0f} s")  # fmt: skip
    return out


def h2_fronts(suite: list[Scenario], actuator: str, car: PlantParams,
              preview_s: float = 0.5) -> dict:  # fmt: skip
    """Per random-road scenario, the H2 envelopes of the design model without and with
    ``preview_s`` of road preview (:func:`controllers.h2.cached_envelope`: the best a
    full-state linear controller reaches at each RMS travel over all weights, its RMS
    command at most half the actuator's delta range), as (RMS travel, ride index) points."""
    from controllers.design_choice import design_model_for
    from controllers.estimation import road_velocity_intensity
    from controllers.h2 import cached_envelope
    from controllers.lqg import DESIGN_REGULATION, PREVIEW_DESIGN_REGULATION
    from envs.config import EnvConfig

    dt = EnvConfig().control_period_s
    model_of = make_actuator(actuator)
    if model_of.capabilities.design_model is None:
        return {}  # no linear model to bound it with
    # each front on the model its controllers design on (lqg's; preview's)
    models = {0: design_model_for(model_of, car, dt, DESIGN_REGULATION),
              1: design_model_for(model_of, car, dt, PREVIEW_DESIGN_REGULATION)}  # fmt: skip
    limit = envelope_command_limit(actuator, car)
    cmd = model_of.command(car)
    scale = (cmd.high - cmd.low) / car.valve.solenoid.rated_current_A
    out = {}
    for sc in suite:
        classes, speeds = sc.env.get("road_classes", ()), sc.env.get("speed_range_m_s", ())
        if sc.kind != "random" or len(classes) != 1 or len(set(speeds)) != 1:
            continue
        q = road_velocity_intensity(classes[0], speeds[0])
        out[sc.name] = {
            label: [(p["travel_rms_m"], p["ride_index"])
                    for p in cached_envelope(models[steps > 0], dt, q, limit, steps, scale)]
            for label, steps in ((f"H2 envelope (full state, RMS command <= {limit:.3g} "
                                  f"{cmd.unit})", 0),
                                 (f"with {preview_s:g} s preview", round(preview_s / dt)))
        }  # fmt: skip
    return out


def envelope_command_limit(actuator: str, car: PlantParams) -> float:
    """The RMS command the envelope allows: half the actuator's default delta range (a
    Gaussian command of that RMS stays inside the range 95 % of the time), command unit."""
    return 0.5 * make_actuator(actuator).default_delta(car)


def _linear_body(actuator: str, car: PlantParams):
    """z_body / z_road of the plant linearised at rest (valve actuators), or None."""
    if make_actuator(actuator).capabilities.commands != "pressure":
        return None  # the linearised plant is the valve's
    from suspension.vehicle.layout import Y
    from suspension.vehicle.linearize import linearize
    from suspension.vehicle.plant_model import Plant

    lin = linearize(Plant(car))

    def body(f_Hz: np.ndarray) -> np.ndarray:
        return lin.road_transmissibility(f_Hz, Y.BODY_ACCEL) / (2j * np.pi * f_Hz) ** 2

    return body


def cli() -> int:
    """The console command ``suspension-bench`` (pyproject's scripts): :func:`main` on
    the command line's arguments, exit status 0 (its errors exit with their own)."""
    main()
    return 0


if __name__ == "__main__":
    main()
