"""The README's measured tables, from a command: re-measure them, check them, rewrite them.

Run: ``python -m benchmarks.readme_figures --check`` (CI) or ``--write``, optionally with
``--results DIR/results.json`` of a quick-suite main job already run (otherwise the main
job's quick suite is run now, into a temporary folder).

The README and ``docs/measured.md`` (:data:`DOCUMENTS`) hold blocks between
``<!-- readme_figures:NAME -->`` and ``<!-- /readme_figures:NAME -->``; each is generated
here from the quick suite's
``results.json`` (and, for ``hinf``, from the controller built at its defaults):

- ``summary``: per controller, on ISO C at 20 m/s and ISO B at 30 m/s, the ride index,
  handling index, Wk RMS and RMS travel as mean +- spread (sample standard deviation over
  seeds), and the ride index over passive's;
- ``bands``: on ISO C at 20 m/s, the seed's bands, travel, tyre load, Wk and the RMS
  command (with its 6-20 Hz part), each against passive;
- ``hinf``: the H-infinity design's gamma at its defaults.

``--check`` names every figure whose README value differs from the measured one by more
than its seed-to-seed spread (and the printed precision; gamma: 1 %), and exits 1 if
there is one; ``--write`` rewrites the blocks.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import tempfile
from dataclasses import dataclass, replace
from pathlib import Path

from benchmarks.ride_report import stats
from benchmarks.set_report import set_interval

README = Path(__file__).resolve().parent.parent / "README.md"
#: The documents whose blocks are generated here: the README's headline, the rest in
#: docs/measured.md (a block is looked for in each, in this order).
DOCUMENTS = (README, README.parent / "docs" / "measured.md")
SCENARIOS = ("iso_C_20", "iso_B_30")
#: How each controller is named in the README's tables.
LABELS = {
    "sealed": "sealed (ports blocked: the conventional car)",
    "passive": "passive (static current, height hold)",
    "lqg": "lqg (H2 on the score)",
    "preview": "preview (LQ preview, 0.5 s, 50 samples)",
    "mpc": "mpc (lqg constrained, the load estimated)",
    "mpc_preview": "mpc_preview (preview constrained, the load estimated)",
    "ppo_preview": "ppo_preview (0.5 s, 5 samples)",
}
#: gamma's tolerance in --check (relative)
GAMMA_TOLERANCE = 0.01
_NUMBER = re.compile(r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?")


@dataclass(frozen=True)
class Cell:
    """A table cell: its text, and the figures in it with the tolerance of each."""

    text: str
    values: tuple[float, ...] = ()
    tolerances: tuple[float, ...] = ()


def _half_digit(text: str) -> float:
    """Half a unit in the last printed digit of the number ``text``."""
    return 0.5 * 10.0 ** -len(text.split(".")[1]) if "." in text else 0.5


def _pm(s: dict, key: str, scale: float = 1.0, fmt: str = ".3f") -> Cell:
    m, d = scale * s["mean"][key], scale * s["sd"][key]
    txt = f"{m:{fmt}}"
    return Cell(f"{txt} +- {d:{fmt}}", (float(txt),), (d + _half_digit(txt),))


def _ratio(x: float, ref: float, sd: float) -> Cell:
    txt = f"{x / ref:.3f}"
    return Cell(f"{txt}x", (float(txt),), (sd / ref + _half_digit(txt),))


def _pct(x: float, ref: float, sd: float) -> Cell:
    txt = f"{100 * (x / ref - 1):+.1f}"
    return Cell(f"{txt} %", (float(txt),), (100 * sd / ref + _half_digit(txt),))


def _names(runs: list[dict], sets: dict[str, list[str]] | None = None) -> list[str]:
    """The controllers in order of their first run, a set's members given once as the set."""
    member_of = {m: k for k, ms in (sets or {}).items() for m in ms}
    return list(dict.fromkeys(member_of.get(r["controller"], r["controller"]) for r in runs))


def _iqm(runs, members, scenario, key, scale=1.0, fmt=".3f", relative=False) -> Cell:
    """A set's IQM over seeds and roads with its 95 % interval; tolerance half its width."""
    ci = set_interval(runs, members, scenario, key, relative)
    m, lo, hi = (scale * x for x in (ci.iqm, ci.low, ci.high))
    txt = f"{m:{fmt}}"
    return Cell(f"{txt} [{lo:{fmt}}, {hi:{fmt}}]", (float(txt),),
                ((hi - lo) / 2 + _half_digit(txt),))  # fmt: skip


def _set_label(label: str, n: int) -> str:
    """``ppo (5 seeds: IQM [95 % interval])``; a label's own parenthesis takes it in."""
    what = f"{n} seeds: IQM [95 % interval]"
    return label[:-1] + f"; {what})" if label.endswith(")") else f"{label} ({what})"


def _set_summary_row(runs, name: str, members: list[str]) -> list[Cell]:
    c, b = SCENARIOS
    ratio = [_iqm(runs, members, sc, "ride_index", relative=True) for sc in (c, b)]
    ratio = [replace(r, text=r.text.replace(" [", "x [", 1)) for r in ratio]  # 0.95x [...]
    return [
        Cell(_set_label(LABELS.get(name, name), len(members))),
        _iqm(runs, members, c, "ride_index"), ratio[0], _iqm(runs, members, c, "handling_index"),
        _iqm(runs, members, c, "accel_wk_rms_m_s2"),
        _iqm(runs, members, c, "travel_rms_m", 1e3, ".1f"), _iqm(runs, members, b, "ride_index"),
        ratio[1], _iqm(runs, members, b, "accel_wk_rms_m_s2"),
    ]  # fmt: skip


def summary_block(runs: list[dict], sets: dict[str, list[str]] | None = None
                  ) -> tuple[list[str], list[list[Cell]]]:  # fmt: skip
    """The ``summary`` block's header and rows (module docstring)."""
    c, b = SCENARIOS
    header = ["controller", "ISO C, 20 m/s: ride index", "over passive", "handling index",
              "Wk RMS m/s^2", "RMS travel mm", "ISO B, 30 m/s: ride index", "over passive",
              "Wk RMS m/s^2"]  # fmt: skip
    pc, pb = stats(runs, "passive", c), stats(runs, "passive", b)
    rows = []
    sets = sets or {}
    for n in _names(runs, sets):
        if n in sets:
            rows.append(_set_summary_row(runs, n, sets[n]))
            continue
        sc, sb = stats(runs, n, c), stats(runs, n, b)
        rows.append([
            Cell(LABELS.get(n, n)), _pm(sc, "ride_index"),
            _ratio(sc["mean"]["ride_index"], pc["mean"]["ride_index"], sc["sd"]["ride_index"]),
            _pm(sc, "handling_index"), _pm(sc, "accel_wk_rms_m_s2"),
            _pm(sc, "travel_rms_m", 1e3, ".1f"), _pm(sb, "ride_index"),
            _ratio(sb["mean"]["ride_index"], pb["mean"]["ride_index"], sb["sd"]["ride_index"]),
            _pm(sb, "accel_wk_rms_m_s2"),
        ])  # fmt: skip
    return header, rows


#: The ``bands`` block's columns: (flattened metric key, header, the passive row's format).
BAND_COLS = (("band_0-2Hz", "0-2 Hz body accel.", "{:.3f} m/s^2"),
             ("band_2-6Hz", "2-6 Hz", "{:.3f} m/s^2"), ("band_6-20Hz", "6-20 Hz", "{:.2f} m/s^2"),
             ("travel_rms_m", "RMS travel", "{:.1f} mm"),
             ("tyre_load_rms_ratio", "RMS dyn. tyre load", "{:.3f} of static"),
             ("accel_wk_rms_m_s2", "Wk RMS", "{:.2f} m/s^2"))  # fmt: skip


def bands_block(runs: list[dict], sets: dict[str, list[str]] | None = None
                ) -> tuple[list[str], list[list[Cell]]]:  # fmt: skip
    """The ``bands`` block's header and rows (module docstring)."""
    sc = SCENARIOS[0]
    header = ["controller", *[h for _, h, _ in BAND_COLS], "RMS command mA (6-20 Hz part)"]
    ref = stats(runs, "passive", sc)
    rows = []
    sets = sets or {}
    for n in _names(runs, sets):
        if n in sets:  # the IQM of each member's change against passive on the same road
            row = [Cell(f"{n} (IQM of {len(sets[n])} seeds)")]
            for key, _, _ in BAND_COLS:
                ci = set_interval(runs, sets[n], sc, key, relative=True)
                txt = f"{100 * (ci.iqm - 1):+.1f}"
                row.append(Cell(f"{txt} %", (float(txt),),
                                (50 * (ci.high - ci.low) + _half_digit(txt),)))  # fmt: skip
            i = _iqm(runs, sets[n], sc, "command_rms", 1e3, ".0f")
            i6 = _iqm(runs, sets[n], sc, "command_6_20Hz_rms", 1e3, ".0f")
            row.append(Cell(f"{i.values[0]:.0f} ({i6.values[0]:.0f})", i.values + i6.values,
                            i.tolerances + i6.tolerances))  # fmt: skip
            rows.append(row)
            continue
        s = stats(runs, n, sc)
        row = [Cell(n)]
        for key, _, fmt in BAND_COLS:
            m, d = s["mean"][key], s["sd"][key]
            if n == "passive":
                scale = 1e3 if key == "travel_rms_m" else 1.0
                txt = fmt.format(scale * m)
                num = txt.split()[0]
                row.append(Cell(txt, (float(num),), (scale * d + _half_digit(num),)))
            else:
                row.append(_pct(m, ref["mean"][key], d))
        i, i6 = 1e3 * s["mean"]["command_rms"], 1e3 * s["mean"]["command_6_20Hz_rms"]
        d, d6 = 1e3 * s["sd"]["command_rms"], 1e3 * s["sd"]["command_6_20Hz_rms"]
        # the force actuators' command is in N: the README's block is the full valve's, in A
        row.append(Cell(f"{i:.0f} ({i6:.0f})", (round(i), round(i6)), (d + 0.5, d6 + 0.5)))
        rows.append(row)
    return header, rows


def hinf_block() -> tuple[list[str], list[list[Cell]]]:
    """The ``hinf`` block: gamma of the H-infinity design at its defaults."""
    from controllers.hinf import HInfinity

    h = HInfinity()
    g = f"{h.gamma:.4f}"
    return ["design", "gamma", "its closed loop's largest gain, measured"], [[
        Cell("hinf at its defaults (full valve, 10 ms)"),
        Cell(g, (float(g),), (GAMMA_TOLERANCE * h.gamma,)),
        Cell(f"{h.measured_gain:.4f}", (h.measured_gain,), (GAMMA_TOLERANCE * h.gamma,)),
    ]]  # fmt: skip


def markdown(header: list[str], rows: list[list[Cell]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(c.text for c in r) + " |" for r in rows]
    return "\n".join(lines)


def _block_re(name: str) -> re.Pattern:
    start, end = f"<!-- readme_figures:{name} -->", f"<!-- /readme_figures:{name} -->"
    return re.compile(rf"({start}\n)(.*?)(^{end})", re.S | re.M)


def _parse_rows(table: str) -> list[list[str]]:
    lines = [ln.strip() for ln in table.strip().splitlines() if ln.strip().startswith("|")]
    return [[c.strip() for c in ln.strip("|").split("|")] for ln in lines[2:]]


def differences(name: str, readme_table: str, header, rows) -> list[str]:
    """Each figure of ``readme_table`` beyond its tolerance from ``rows``, as a sentence."""
    old = _parse_rows(readme_table)
    if [r[0] for r in old] != [r[0].text for r in rows]:
        return [f"{name}: the README's rows {[r[0] for r in old]} are not the measured "
                f"{[r[0].text for r in rows]}"]  # fmt: skip
    out = []
    for o, r in zip(old, rows, strict=True):
        if len(o) != len(r):
            out.append(f"{name}: {r[0].text}: {len(o)} columns in the README, {len(r)} measured")
            continue
        for col, (txt, cell) in enumerate(zip(o, r, strict=True)):
            was = [float(x) for x in _NUMBER.findall(txt.replace("*", ""))]
            for k, (v, tol) in enumerate(zip(cell.values, cell.tolerances, strict=True)):
                # "m +- d" cells hold one value, the mean: the spread is not compared
                if k >= len(was) or abs(was[k] - v) > tol:
                    out.append(f"{name}: {r[0].text} / {header[col]}: README {txt!r}, "
                               f"measured {cell.text!r} (tolerance {tol:.3g})")  # fmt: skip
    return out


def blocks(results: dict) -> dict[str, tuple[list[str], list[list[Cell]]]]:
    runs = [r for r in results["runs"] if r["actuator"] == "full_valve"]
    if results["config"].get("suite") != "quick":
        raise ValueError("the README's figures are the quick suite's: give a quick-suite "
                         "results.json")  # fmt: skip
    sets = results["config"].get("agent_sets", {})
    return {"summary": summary_block(runs, sets), "bands": bands_block(runs, sets),
            "hinf": hinf_block()}  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.readme_figures",
                                 description=__doc__.split("\n\n")[0])  # fmt: skip
    mode = ap.add_mutually_exclusive_group(required=True)
    mode.add_argument("--check", action="store_true", help="name every figure that differs")
    mode.add_argument("--write", action="store_true", help="rewrite the README's blocks")
    ap.add_argument(
        "--results",
        type=Path,
        default=None,
        help="a quick-suite results.json (default: run the main job's quick suite)",
    )
    ap.add_argument("--readme", type=Path, nargs="+", default=list(DOCUMENTS),
                    help=argparse.SUPPRESS)  # fmt: skip
    args = ap.parse_args(argv)
    if args.results is None:
        from benchmarks import ride_comfort

        out = Path(tempfile.mkdtemp(prefix="readme_figures_")) / "run"
        ride_comfort.main(["--out", str(out)])
        args.results = out / "results.json"
    try:
        results = json.loads(args.results.read_text())
        made = blocks(results)
    except (OSError, ValueError, KeyError) as e:
        ap.error(f"--results {args.results}: {e}")
    texts = {path: path.read_text() for path in args.readme}
    problems = []
    for name, (header, rows) in made.items():
        where = next((p for p, t in texts.items() if _block_re(name).search(t)), None)
        if where is None:
            names = ", ".join(str(p) for p in args.readme)
            problems.append(f"{name}: no block <!-- readme_figures:{name} --> in {names}")
            continue
        text = texts[where]
        m = _block_re(name).search(text)
        if args.write:
            texts[where] = text[: m.start(2)] + markdown(header, rows) + "\n" + text[m.end(2) :]
        else:
            problems += differences(name, m.group(2), header, rows)
    if args.write:
        for path, text in texts.items():
            path.write_text(text)
        print(f"wrote {len(made)} blocks into {', '.join(str(p) for p in args.readme)}")
    for p in problems:
        print(p)
    if args.check:
        print(f"readme_figures: {len(problems)} figure(s) differ from the README"
              if problems else "readme_figures: every README figure holds")  # fmt: skip
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
