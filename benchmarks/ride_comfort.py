"""Ride-comfort benchmark: controllers x scenarios on the same car, with a report.

Run: ``python -m benchmarks.ride_comfort [--suite quick|standard] [--controllers ...]
[--scenarios ...] [--actuator NAME ...] [--car FILE] [--out DIR]``. With no arguments: the
quick suite on the full valve model, written to ``reports/<timestamp>/``:

- ``results.json``: every run's metrics, the configuration and the versions;
- ``report.md`` and a self-contained ``report.html`` (images embedded): per scenario the
  metric table with each controller's change against passive, the seed paper's bands
  (0-2 Hz: the valve follows the current; 2-6 Hz: the spool regulates by itself) as bar
  charts, body-acceleration PSDs with the bands shaded, the bump's time traces, and each
  controller's transmissibility from the sine sweep;
- ``report.png``: a screenshot of the HTML report taken by headless Chromium, if installed.

With several actuators (``--actuator ideal_force force_lag reduced_valve full_valve``) every
controller meets the same roads on each, and the report opens with a fidelity table: each
controller's change against passive on each actuator, side by side, so that what a
controller gains on an ideal force actuator can be set against what survives a real valve.

Every controller meets the same roads (one batched env per scenario; car c * n + s is
controller c on seed s). Everything is seeded: two runs give the same results.json metrics.
"""

from __future__ import annotations

import argparse
import base64
import io
import json
import platform
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path

import numpy as np

from suspension.actuators import ACTUATORS, make_actuator
from suspension.vehicle.car_file import car_to_dict, load_car
from suspension.vehicle.plant import PlantParams

SCHEMA = "suspension-testbed/ride-comfort/1"
METRIC_KEYS = ("accel_rms_m_s2", "accel_wk_rms_m_s2", "accel_band_rms_m_s2", "travel_rms_m",
               "travel_max_m", "tyre_load_rms_ratio", "energy_J")  # fmt: skip
BANDS = ("0-2Hz", "2-6Hz", "6-20Hz")


@dataclass(frozen=True)
class Scenario:
    """One road condition: env keywords, seeds, duration."""

    name: str
    env: dict
    seeds: tuple[int, ...]
    duration_s: float
    kind: str = "random"  # random | bump | sweep
    description: str = ""
    extra: dict = field(default_factory=dict)


def _iso(cls: str, speed: float, seeds, duration: float = 10.0) -> Scenario:
    return Scenario(
        f"iso_{cls}_{speed:g}", {"road_classes": (cls,), "speed_range_m_s": (speed, speed)},
        tuple(seeds), duration, "random", f"ISO 8608 class {cls} at {speed:g} m/s",
    )  # fmt: skip


def suites() -> dict[str, list[Scenario]]:
    """The benchmark's suites, by name."""
    bump = Scenario("bump", {"road": "bump", "road_kwargs": {"height_m": 0.05, "length_m": 0.5,
                    "speed_m_s": 10.0, "start_s": 1.0}}, (0,), 3.0, "bump",
                    "a 5 cm raised-cosine bump, 0.5 m long, at 10 m/s")  # fmt: skip
    pothole = Scenario("pothole", {"road": "pothole", "road_kwargs": {"depth_m": 0.04,
                       "length_m": 0.5, "speed_m_s": 10.0, "start_s": 1.0}}, (0,), 3.0, "bump",
                       "a 4 cm pothole, 0.5 m long, at 10 m/s")  # fmt: skip
    sweep = Scenario("sine_sweep", {"road": "sine_sweep", "road_kwargs": {"amplitude_m": 0.005,
                     "f_start_Hz": 0.5, "f_end_Hz": 20.0, "duration_s": 20.0}}, (0,), 20.0,
                     "sweep", "a 5 mm sine sweep from 0.5 to 20 Hz over 20 s")  # fmt: skip
    quick = [_iso("C", 20.0, (1, 2, 3)), _iso("B", 30.0, (1, 2)), bump, pothole, sweep]
    standard = [
        _iso("C", 20.0, range(1, 9)), _iso("B", 30.0, range(1, 9)), _iso("D", 15.0, range(1, 9)),
        _iso("A", 40.0, range(1, 5)), bump, pothole, sweep,
    ]  # fmt: skip
    return {"quick": quick, "standard": standard}


def controller_factories() -> dict:
    """Controllers by name (:data:`controllers.CONTROLLERS`): each a callable of an EnvConfig."""
    from controllers import CONTROLLERS

    return dict(CONTROLLERS)


class Progress:
    """A one-line progress bar on stderr."""

    def __init__(self, total: int, label: str = "") -> None:
        self.total, self.done, self.label, self.t0 = max(total, 1), 0, label, time.perf_counter()

    def update(self, n: int = 1, label: str | None = None) -> None:
        self.done += n
        self.label = label or self.label
        frac = self.done / self.total
        bar = "#" * int(30 * frac) + "-" * (30 - int(30 * frac))
        el = time.perf_counter() - self.t0
        sys.stderr.write(f"\r[{bar}] {100 * frac:5.1f} % {el:6.1f} s  {self.label:<40}")
        sys.stderr.flush()
        if self.done >= self.total:
            sys.stderr.write("\n")


def run_suite(suite: list[Scenario], names: list[str], actuator: str = "full_valve",
              car=None, progress: Progress | None = None) -> tuple[list[dict], dict]:  # fmt: skip
    """Run every scenario on one actuator; return the runs and the traces kept for the figures.

    ``car`` is a :class:`~suspension.vehicle.plant.PlantParams` (the default corner if None).
    """
    from controllers.evaluation import metrics, run
    from envs.config import EnvConfig

    factories = controller_factories()
    params = car if car is not None else PlantParams()
    load = params.car.static_tyre_load_N
    runs, traces = [], {}
    for sc in suite:
        env_kw = {"actuator": actuator, "car": params} | sc.env
        config = EnvConfig.from_kwargs(**(env_kw | {"episode_s": sc.duration_s}))
        ctrls = [factories[n](config) for n in names]
        tr = run(ctrls, env_kw, list(sc.seeds), sc.duration_s)
        traces[sc.name] = tr
        for c, name in enumerate(names):
            for s, seed in enumerate(sc.seeds):
                car = c * len(sc.seeds) + s
                ended = int(tr.ended_at[car])
                runs.append({"controller": name, "scenario": sc.name, "seed": int(seed),
                             "actuator": actuator,
                             "diverged": bool(tr.diverged[car]),
                             "ended_early_at_s": (None if ended >= tr.time_s.size
                                                  else float(tr.time_s[ended - 1])),
                             "metrics": metrics(tr, car, load, skip_s=0.5 if sc.kind != "random"
                                                else 1.0)})  # fmt: skip
        if progress:
            progress.update(1, f"{actuator}: {sc.name}")
    return runs, traces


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
    return {"python": platform.python_version(), "numpy": np.__version__,
            "scipy": scipy.__version__, "numba": numba.__version__,
            "control": control.__version__, "gymnasium": gymnasium.__version__,
            "git_commit": commit}  # fmt: skip


def mean_metrics(runs: list[dict], controller: str, scenario: str) -> dict:
    """Seed-mean of each metric (bands flattened as ``band_<name>``)."""
    ms = [r["metrics"] for r in runs if r["controller"] == controller and r["scenario"] == scenario]
    out = {}
    for k in METRIC_KEYS:
        if k == "accel_band_rms_m_s2":
            for b in BANDS:
                out[f"band_{b}"] = float(np.mean([m[k][b] for m in ms]))
        else:
            out[k] = float(np.mean([m[k] for m in ms]))
    return out


# --- figures -------------------------------------------------------------------------


def _png(fig) -> str:
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90, bbox_inches="tight")
    plt.close(fig)
    return base64.b64encode(buf.getvalue()).decode()


def figures(suite, names, runs, traces, command_unit: str = "A") -> dict[str, str]:
    """Base64 PNGs: band bars, PSDs, bump traces, transmissibility."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from scipy.signal import csd, welch

    figs = {}
    rand = [sc for sc in suite if sc.kind == "random"]
    if rand:
        fig, axes = plt.subplots(1, len(rand), figsize=(4.2 * len(rand), 3.2), squeeze=False)
        for ax, sc in zip(axes[0], rand, strict=True):
            x = np.arange(len(BANDS))
            for j, n in enumerate(names):
                m = mean_metrics(runs, n, sc.name)
                ax.bar(x + (j - len(names) / 2 + 0.5) * 0.8 / len(names),
                       [m[f"band_{b}"] for b in BANDS], 0.8 / len(names), label=n)  # fmt: skip
            ax.set_xticks(x, BANDS)
            ax.set_ylabel("body accel. RMS, m/s^2")
            ax.set_title(sc.description)
        axes[0][0].legend(fontsize=8)
        figs["bands"] = _png(fig)
        sc = rand[0]
        tr = traces[sc.name]
        fs = 1.0 / (tr.time_s[1] - tr.time_s[0])
        fig, ax = plt.subplots(figsize=(7, 3.6))
        for j, n in enumerate(names):
            psd = []
            for s in range(len(sc.seeds)):
                f, p = welch(tr.body_accel_m_s2[100:, j * len(sc.seeds) + s], fs, nperseg=256)
                psd.append(p)
            ax.loglog(f[1:], np.mean(psd, axis=0)[1:], label=n)
        ax.axvspan(0.1, 2.0, color="tab:blue", alpha=0.08)
        ax.axvspan(2.0, 6.0, color="tab:orange", alpha=0.12)
        ax.text(0.5, 0.02, "0-2 Hz: valve follows current", transform=ax.get_xaxis_transform())
        ax.text(2.1, 0.1, "2-6 Hz: spool regulates", transform=ax.get_xaxis_transform())
        ax.set_xlim(0.2, 50)
        ax.set_xlabel("frequency, Hz")
        ax.set_ylabel("body accel. PSD, (m/s^2)^2/Hz")
        ax.set_title(f"{sc.description}, mean over {len(sc.seeds)} seeds")
        ax.legend(fontsize=8)
        figs["psd"] = _png(fig)
    for sc in (s for s in suite if s.kind == "bump"):
        tr = traces[sc.name]
        fig, axes = plt.subplots(3, 1, figsize=(7, 6), sharex=True)
        for j, n in enumerate(names):
            axes[0].plot(tr.time_s, tr.body_accel_m_s2[:, j], label=n)
            axes[1].plot(tr.time_s, 1e3 * tr.travel_m[:, j])
            axes[2].plot(tr.time_s, tr.command[:, j])
        axes[0].set_ylabel("body accel., m/s^2")
        axes[1].set_ylabel("travel, mm")
        axes[2].set_ylabel(f"command, {command_unit}")
        axes[2].set_xlabel("time, s")
        axes[0].set_title(sc.description)
        axes[0].legend(fontsize=8)
        figs[f"trace_{sc.name}"] = _png(fig)
    for sc in (s for s in suite if s.kind == "sweep"):
        tr = traces[sc.name]
        fs = 1.0 / (tr.time_s[1] - tr.time_s[0])
        fig, ax = plt.subplots(figsize=(7, 3.6))
        for j, n in enumerate(names):
            zr, zb = tr.road_m[:, j], tr.body_m[:, j]
            f, pxy = csd(zr, zb, fs, nperseg=512)
            _, pxx = welch(zr, fs, nperseg=512)
            keep = (f >= 0.5) & (f <= 20)
            ax.loglog(f[keep], np.abs(pxy[keep] / pxx[keep]), label=n)
        ax.axvspan(0.5, 2.0, color="tab:blue", alpha=0.08)
        ax.axvspan(2.0, 6.0, color="tab:orange", alpha=0.12)
        ax.set_xlabel("frequency, Hz")
        ax.set_ylabel("|z_body / z_road|")
        ax.set_title(f"transmissibility, {sc.description}")
        ax.legend(fontsize=8)
        figs["transmissibility"] = _png(fig)
    return figs


# --- report --------------------------------------------------------------------------


def _pct(x: float, ref: float) -> str:
    return "" if ref == 0 else f"{100 * (x / ref - 1):+.1f} %"


def table_rows(runs, names, scenario) -> list[list[str]]:
    cols = ["band_0-2Hz", "band_2-6Hz", "band_6-20Hz", "accel_wk_rms_m_s2", "travel_rms_m",
            "travel_max_m", "tyre_load_rms_ratio", "energy_J"]  # fmt: skip
    ref = mean_metrics(runs, "passive", scenario) if "passive" in names else None
    rows = []
    for n in names:
        m = mean_metrics(runs, n, scenario)
        cells = [n]
        for c in cols:
            v = m[c]
            txt = f"{v:.4g}"
            if ref is not None and n != "passive":
                txt += f" ({_pct(v, ref[c])})"
            cells.append(txt)
        rows.append(cells)
    return rows


HEADER = ["controller", "0-2 Hz accel", "2-6 Hz accel", "6-20 Hz accel", "Wk accel RMS",
          "travel RMS", "travel max", "tyre load RMS / static", "energy"]  # fmt: skip
UNITS = ["", "m/s^2", "m/s^2", "m/s^2", "m/s^2", "m", "m", "-", "J"]


def band_statement(runs, names, scenario) -> list[str]:
    """What each controller does in the seed's two bands, in words."""
    if "passive" not in names:
        return []
    ref = mean_metrics(runs, "passive", scenario)
    out = []
    for n in names:
        if n == "passive":
            continue
        m = mean_metrics(runs, n, scenario)
        out.append(f"{n}: 0-2 Hz {_pct(m['band_0-2Hz'], ref['band_0-2Hz'])}, "
                   f"2-6 Hz {_pct(m['band_2-6Hz'], ref['band_2-6Hz'])}, travel RMS "
                   f"{_pct(m['travel_rms_m'], ref['travel_rms_m'])}, tyre load RMS "
                   f"{_pct(m['tyre_load_rms_ratio'], ref['tyre_load_rms_ratio'])}")  # fmt: skip
    return out


#: The fidelity table's metrics: (key of mean_metrics, label).
FIDELITY_METRICS = (("band_0-2Hz", "0-2 Hz accel"), ("band_2-6Hz", "2-6 Hz accel"),
                    ("accel_wk_rms_m_s2", "Wk accel RMS"), ("travel_rms_m", "travel RMS"),
                    ("tyre_load_rms_ratio", "tyre load RMS"))  # fmt: skip


def fidelity_rows(runs, names, suite, actuators) -> tuple[list[str], list[list[str]]]:
    """Each controller's change against passive on each actuator, side by side.

    One row per scenario, controller and metric of :data:`FIDELITY_METRICS`; one
    column per actuator.
    """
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
                    ref = mean_metrics(ra, "passive", sc.name)[key]
                    cells.append(_pct(mean_metrics(ra, n, sc.name)[key], ref))
                rows.append(cells)
    return header, rows


def _md_table(header, rows) -> list[str]:
    return ["| " + " | ".join(header) + " |", "|" + "---|" * len(header),
            *("| " + " | ".join(r) + " |" for r in rows)]  # fmt: skip


def _shade(cell: str) -> str:
    """A change's cell coloured (lower is better): green below -5 %, red above +5 %."""
    try:
        x = float(cell.replace("%", "").strip())
    except ValueError:
        return f"<td>{cell}</td>"
    colour = "#d9f2d9" if x < -5 else "#f8d7d7" if x > 5 else ""
    return f"<td style='background:{colour}'>{cell}</td>" if colour else f"<td>{cell}</td>"


def _html_table(header, rows, shade: bool = False) -> str:
    cell = _shade if shade else (lambda c: f"<td>{c}</td>")
    return ("<table><tr>" + "".join(f"<th>{h}</th>" for h in header) + "</tr>"
            + "".join("<tr>" + "".join(cell(c) for c in r) + "</tr>" for r in rows)
            + "</table>")  # fmt: skip


FIGURE_TITLES = (("bands", "Body acceleration in the seed's bands"),
                 ("psd", "Body acceleration PSD"),
                 ("transmissibility", "Transmissibility from the sine sweep"))  # fmt: skip


def write_reports(out: Path, suite, names, runs, figs, config) -> None:
    """report.md and report.html: the fidelity table (several actuators), then each actuator's.

    ``figs`` maps each actuator to its figures (:func:`figures`).
    """
    actuators = config["actuators"]
    several = len(actuators) > 1
    title = (f"# Ride-comfort report ({config['suite']} suite, "
             f"{', '.join(actuators)})")  # fmt: skip
    md = [title, "",
          f"Written {config['written']}; controllers: {', '.join(names)}; car: {config['car']}. "
          "Changes are against passive on the same actuator, means over seeds. Bands: 0-2 Hz, "
          "where the valve follows the controller's current; 2-6 Hz, where the spool regulates "
          "the pressure by itself.", ""]  # fmt: skip
    html = ["<!doctype html><html><head><meta charset='utf-8'><title>Ride-comfort report</title>",
            "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto}"
            "table{border-collapse:collapse;font-size:13px}td,th{border:1px solid #ccc;"
            "padding:3px 6px;text-align:right}th{background:#eee}td:first-child{text-align:left}"
            "</style></head><body>", f"<h1>{title[2:]}</h1><p>{md[2]}</p>"]  # fmt: skip
    if several:
        header, rows = fidelity_rows(runs, names, suite, actuators)
        intro = ("Each controller's change against passive on each actuator. ideal_force and "
                 "force_lag: the sealed strut with a force actuator beside it (no lag; a 10 Hz "
                 "lag); their passive is the sealed strut with the height hold at zero force. "
                 "reduced_valve and full_valve: the pressure-control valve; their passive is the "
                 "valve at its static current with the height hold.")  # fmt: skip
        md += [
            "## Fidelity: what survives a real actuator",
            "",
            intro,
            "",
            *_md_table(header, rows),
            "",
        ]
        html.append(f"<h2>Fidelity: what survives a real actuator</h2><p>{intro} Green: "
                    "more than 5 % better than passive; red: more than 5 % worse.</p>"
                    + _html_table(header, rows, shade=True))  # fmt: skip
    for a in actuators:
        ra = [r for r in runs if r["actuator"] == a]
        fa = figs[a]
        pre = f"{a}: " if several else ""
        if several:
            md += [f"## {a}", ""]
            html.append(f"<h2>{a}</h2>")
        for sc in suite:
            rows = table_rows(ra, names, sc.name)
            md += [f"### {pre}{sc.name}: {sc.description} ({len(sc.seeds)} seed(s), "
                   f"{sc.duration_s:g} s)", "",
                   *_md_table([f"{h} {u}".strip() for h, u in zip(HEADER, UNITS, strict=True)],
                              rows)]  # fmt: skip
            html.append(
                f"<h3>{pre}{sc.name}: {sc.description}</h3>"
                + _html_table([f"{h}<br>{u}" for h, u in zip(HEADER, UNITS, strict=True)], rows)
            )
            stm = band_statement(ra, names, sc.name)
            if stm:
                md += [""] + [f"- {s}" for s in stm]
                html.append("<ul>" + "".join(f"<li>{s}</li>" for s in stm) + "</ul>")
            md.append("")
            key = f"trace_{sc.name}"
            if key in fa:
                html.append(f"<img src='data:image/png;base64,{fa[key]}'>")
        for key, label in FIGURE_TITLES:
            if key in fa:
                name = f"{a}_{key}" if several else key
                html.append(f"<h3>{pre}{label}</h3><img src='data:image/png;base64,{fa[key]}'>")
                (out / f"{name}.png").write_bytes(base64.b64decode(fa[key]))
                md += [f"### {pre}{label}", "", f"![{label}]({name}.png)", ""]
        for key in fa:
            if key.startswith("trace_"):
                name = f"{a}_{key}" if several else key
                (out / f"{name}.png").write_bytes(base64.b64decode(fa[key]))
                md += [f"![{name}]({name}.png)", ""]
    html.append("</body></html>")
    (out / "report.md").write_text("\n".join(md))
    (out / "report.html").write_text("\n".join(html))


def screenshot(html: Path, png: Path) -> bool:
    """A PNG of ``html`` rendered by headless Chromium; False if Chromium is not installed."""
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        return False
    import tempfile

    with tempfile.TemporaryDirectory() as profile:
        cmd = [
            exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
            "--no-first-run", "--disable-background-networking", "--disable-component-update",
            "--disable-sync", f"--user-data-dir={profile}", "--hide-scrollbars",
            "--window-size=1200,5600", f"--screenshot={png}", html.resolve().as_uri(),
        ]  # fmt: skip
        subprocess.run(cmd, capture_output=True, timeout=120, check=False)
    return png.exists() and png.stat().st_size > 0


def print_table(runs, names, suite, actuator: str = "") -> None:
    for sc in suite:
        print(f"\n{actuator + ': ' if actuator else ''}{sc.name}: {sc.description}")
        print("  " + " | ".join(f"{h:>14}" for h in ["controller", "0-2 Hz", "2-6 Hz", "travel RMS",
                                                     "tyre RMS"]))  # fmt: skip
        ref = mean_metrics(runs, "passive", sc.name) if "passive" in names else None
        for n in names:
            m = mean_metrics(runs, n, sc.name)
            cells = [n]
            for k in ("band_0-2Hz", "band_2-6Hz", "travel_rms_m", "tyre_load_rms_ratio"):
                cells.append(f"{m[k]:.4g}" + (f" {_pct(m[k], ref[k])}" if ref and n != "passive"
                                              else ""))  # fmt: skip
            print("  " + " | ".join(f"{c:>14}" for c in cells))


def main(argv: list[str] | None = None) -> Path:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--suite", default="quick", help="quick (default) or standard")
    ap.add_argument(
        "--controllers",
        nargs="+",
        default=None,
        help="controllers to compare (default: every one of controllers.CONTROLLERS: passive, "
        "skyhook, groundhook, hybrid, lqr)",
    )
    ap.add_argument(
        "--scenarios",
        nargs="+",
        default=None,
        help="a subset of the suite's scenarios (default: all)",
    )
    ap.add_argument(
        "--actuator",
        nargs="+",
        default=["full_valve"],
        help=f"actuator model(s), one or several of {sorted(ACTUATORS)} (default: full_valve); "
        "with several, the report adds the fidelity table",
    )
    ap.add_argument(
        "--car",
        type=Path,
        default=None,
        help="a car file (.json or .toml: see suspension.vehicle.car_file); default corner",
    )
    ap.add_argument("--valve-model", default=None, help=argparse.SUPPRESS)
    ap.add_argument("--out", type=Path, default=None, help="output folder (reports/<timestamp>)")
    args = ap.parse_args(argv)
    if args.valve_model is not None:
        ap.error("--valve-model is gone: use --actuator full_valve or --actuator reduced_valve")
    actuators = [a for part in args.actuator for a in part.split(",") if a]
    bad = [a for a in actuators if a not in ACTUATORS]
    if bad:
        ap.error(f"unknown actuator(s) {bad}; actuators are {sorted(ACTUATORS)}")
    actuators = list(dict.fromkeys(actuators))
    try:
        car = load_car(args.car) if args.car is not None else PlantParams()
    except ValueError as e:
        ap.error(str(e))
    all_suites = suites()
    if args.suite not in all_suites:
        ap.error(f"unknown suite {args.suite!r}; suites are {sorted(all_suites)}")
    factories = controller_factories()  # after parsing: --help need not import control
    names = args.controllers or list(factories)
    names = [n for part in names for n in part.split(",") if n]
    if "hinf" in names:
        from controllers.hinf import skip_message

        print(skip_message(), file=sys.stderr)
        names = [n for n in names if n != "hinf"]
    unknown = [n for n in names if n not in factories]
    if unknown:
        ap.error(f"unknown controller(s) {unknown}; controllers are {sorted(factories)}")
    if "passive" not in names:
        names = ["passive", *names]  # the reference every change is measured against
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    out = args.out or Path("reports") / stamp
    out.mkdir(parents=True, exist_ok=True)
    suite = all_suites[args.suite]
    if args.scenarios:
        wanted = [n for part in args.scenarios for n in part.split(",") if n]
        valid = [sc.name for sc in suite]
        bad = [n for n in wanted if n not in valid]
        if bad:
            ap.error(f"unknown scenario(s) {bad}; the {args.suite} suite has {valid}")
        suite = [sc for sc in suite if sc.name in wanted]
    t0 = time.perf_counter()
    progress = Progress(len(suite) * len(actuators), "starting")
    runs, figs = [], {}
    for a in actuators:
        ra, traces = run_suite(suite, names, a, car, progress)
        runs += ra
        figs[a] = figures(suite, names, ra, traces, make_actuator(a).command(car).unit)
    scenarios = [{"name": s.name, "description": s.description, "env": s.env,
                  "seeds": list(s.seeds), "duration_s": s.duration_s} for s in suite]  # fmt: skip
    config = {"schema": SCHEMA, "suite": args.suite, "actuators": actuators,
              "car": str(args.car) if args.car is not None else "default corner",
              "car_params": car_to_dict(car), "controllers": names, "written": stamp,
              "scenarios": scenarios}  # fmt: skip
    (out / "results.json").write_text(json.dumps(
        {"schema": SCHEMA, "runs": runs, "config": config, "versions": versions()}, indent=1,
        default=list))  # fmt: skip
    write_reports(out, suite, names, runs, figs, config)
    shot = screenshot(out / "report.html", out / "report.png")
    for a in actuators:
        print_table([r for r in runs if r["actuator"] == a], names, suite,
                    a if len(actuators) > 1 else "")  # fmt: skip
    print(f"\nwrote {out}/results.json, report.md, report.html"
          + (", report.png (Chromium screenshot)" if shot else " (no Chromium: no screenshot)")
          + f" in {time.perf_counter() - t0:.0f} s")  # fmt: skip
    return out


if __name__ == "__main__":
    main()
