"""What the valve driver's dither does to the valve: ``python -m benchmarks.dither [--json OUT]``.

``python -m benchmarks.dither --ride DIR/results.json`` instead tables a main job run on the
full valve without and with a dither (``--actuator full_valve full_valve:dither_A=0.1``):
every controller's ride index on both, the 6-20 Hz command, the valve's power and the runs
that ended early (:func:`ride_table`).

The full-valve car stands on a level road, loaded, and its current command is a slow sine
about the rest current (1 Hz: inside the band where the valve follows the current). The
strut pressure's answer at that frequency, divided by the signal's amplitude, is the
valve's describing-function gain, MPa/A, with its phase. A linear valve has one gain at
every amplitude. The pilot's friction (0.45 N on the poppet, the solenoid force of 6 mA)
and the solenoid's dead zone make the real one amplitude-dependent: a signal of a few mA
leaves the poppet stuck. The driver's dither (:mod:`suspension.valve.driver`) should
make the gain at small signals that of the large ones: this measures by how much, for
several dither settings, and the dither's own ripple in the strut pressure and the shift
of its mean.

Each case is one car, 6 s of simulated time at a 10 ms control period, the first 2 s
discarded (the coil's 78 ms lag and the spool long settled; 4 whole cycles analysed).
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np

from benchmarks._cli import parse_args, parser, write_json

#: The signal amplitudes, A.
SIGNALS_A = (0.002, 0.005, 0.01, 0.02, 0.05)
#: The dither settings, ``(amplitude A, frequency Hz)``; (0, -) is none.
DITHERS = ((0.0, 40.0), (0.05, 40.0), (0.1, 40.0), (0.2, 40.0), (0.06, 25.0), (0.25, 100.0))
SIGNAL_HZ = 1.0
PERIOD_S = 0.01
SETTLE_S = 2.0
DURATION_S = 6.0


def actuator_name(amplitude_A: float, frequency_Hz: float) -> str:
    """The actuator string of a dither setting (``full_valve`` with none)."""
    if amplitude_A == 0.0:
        return "full_valve"
    return f"full_valve:dither_A={amplitude_A:g},dither_Hz={frequency_Hz:g}"


def pressure_response(actuator: str, signal_A: float, signal_Hz: float = SIGNAL_HZ) -> dict:
    """The strut pressure's answer to a current sine of ``signal_A`` about rest.

    Returns ``gain_MPa_A`` and ``phase_deg`` (of the pressure against the current's sine, at
    ``signal_Hz``), ``ripple_kPa`` (the pressure's RMS left after the mean and that
    component are taken out: the dither's own ripple, and any sticking) and
    ``mean_shift_kPa`` (its mean against the rest pressure).
    """
    from suspension.simulator import BatchSimulator
    from suspension.vehicle.layout import Y

    sim = BatchSimulator(actuator, 1, control_period_s=PERIOD_S)
    n = round(DURATION_S / PERIOD_S)
    road = np.zeros((1, sim.n_road_samples))
    p_rest = sim.rest_state[sim.model.slot("P_CYL")]
    t = (np.arange(n) + 1) * PERIOD_S
    p = np.empty(n)
    for k in range(n):
        cmd = np.array(
            [sim.rest_command + signal_A * math.sin(2 * math.pi * signal_Hz * k * PERIOD_S)]
        )
        sim.advance(cmd, road, road)
        p[k] = sim.outputs(cmd, np.zeros(1), np.zeros(1))[0, Y.STRUT_PRESSURE]
    if sim.failures():
        raise RuntimeError(f"{actuator}: the car failed: {sim.failures()}")
    # the command of period k is held from k T to (k + 1) T: its sine's phase is k T's
    late = t >= SETTLE_S
    tt, pp = t[late], p[late]
    phasor = (
        2.0 * np.mean((pp - pp.mean()) * np.exp(-2j * np.pi * signal_Hz * (tt - PERIOD_S))) * 1j
    )
    fitted = pp.mean() + np.imag(phasor * np.exp(2j * np.pi * signal_Hz * (tt - PERIOD_S)))
    return {
        "gain_MPa_A": float(abs(phasor) / signal_A / 1e6),
        "phase_deg": float(np.degrees(np.angle(phasor))),
        "ripple_kPa": float(np.sqrt(np.mean((pp - fitted) ** 2)) / 1e3),
        "mean_shift_kPa": float((pp.mean() - p_rest) / 1e3),
    }


def study() -> list[dict]:
    """Every dither setting against every signal amplitude (:func:`pressure_response`)."""
    from suspension.valve.driver import Dither
    from suspension.vehicle.corner import PlantParams

    tau = PlantParams().valve.solenoid.time_constant_s
    rows = []
    for a, f in DITHERS:
        name = actuator_name(a, f)
        at_coil = Dither(a, f).at_coil_A(tau)
        for s in SIGNALS_A:
            rows.append({"actuator": name, "dither_A": a, "dither_Hz": f if a else None,
                         "dither_at_coil_mA": at_coil * 1e3, "signal_mA": s * 1e3,
                         **pressure_response(name, s)})  # fmt: skip
    return rows


def table(rows: list[dict]) -> str:
    """A markdown table: one line per dither setting, the gain and phase at each signal."""
    signals = sorted({r["signal_mA"] for r in rows})
    head = ("| dither (driver; at the coil) | "
            + " | ".join(f"{s:g} mA" for s in signals) + " | ripple | mean shift |")  # fmt: skip
    lines = [head, "|---" * (len(signals) + 3) + "|"]
    for name in dict.fromkeys(r["actuator"] for r in rows):
        rs = {r["signal_mA"]: r for r in rows if r["actuator"] == name}
        r0 = next(iter(rs.values()))
        label = ("none" if not r0["dither_A"] else
                 f"{r0['dither_A'] * 1e3:g} mA at {r0['dither_Hz']:g} Hz; "
                 f"{r0['dither_at_coil_mA']:.1f} mA")  # fmt: skip
        cells = [f"{rs[s]['gain_MPa_A']:.2f} MPa/A, {rs[s]['phase_deg']:+.0f} deg" for s in signals]
        worst = max(rs.values(), key=lambda r: abs(r["mean_shift_kPa"]))
        lines.append(f"| {label} | " + " | ".join(cells)
                     + f" | {max(r['ripple_kPa'] for r in rs.values()):.1f} kPa"
                     + f" | {worst['mean_shift_kPa']:+.1f} kPa |")  # fmt: skip
    return "\n".join(lines)


#: The ride table's scenarios.
RIDE_SCENARIOS = ("iso_C_20", "iso_B_30")


def ride_table(results: dict) -> str:
    """A markdown table of every controller without and with the dither, from a main job's
    ``results.json`` run on ``full_valve`` and one dithered full valve (``--actuator
    full_valve full_valve:dither_A=...``): the ride index (seed means) on
    :data:`RIDE_SCENARIOS`, its change, the 6-20 Hz coil command, the valve's power and the
    runs of the whole suite that ended early. An agent set (``config.agent_sets``) is one
    row: each figure the IQM over its seeds and roads (:mod:`benchmarks.set_report`), every
    member's early ends counted."""
    from benchmarks.ride_report import candidates, stats
    from benchmarks.set_report import set_interval

    acts = results["config"]["actuators"]
    if len(acts) != 2 or not all(make_actuator_name(a) == "full_valve" for a in acts):
        raise ValueError(f"need a run on two full valves (without and with a dither), got {acts}")
    off, on = sorted(acts, key=len)
    runs = {a: [r for r in results["runs"] if r["actuator"] == a] for a in acts}
    sets = results["config"].get("agent_sets") or {}
    names = candidates(list(dict.fromkeys(r["controller"] for r in runs[off])), sets)

    def figure(x: str, n: str, sc: str, key: str) -> float | None:
        if n in sets:
            ci = set_interval(runs[x], sets[n], sc, key, relative=False)
            return None if ci is None else ci.iqm
        return stats(runs[x], n, sc)["mean"].get(key)

    head = ["controller"]
    for sc in RIDE_SCENARIOS:
        head += [f"{sc}: ride index", "dithered", "change"]
    head += ["6-20 Hz command mA", "valve power W", "ended early (of runs)"]
    lines = ["| " + " | ".join(head) + " |", "|---" * len(head) + "|"]
    for n in names:
        cells = [f"{n} (IQM of {len(sets[n])} seeds)" if n in sets else n]
        for sc in RIDE_SCENARIOS:
            a, b = (figure(x, n, sc, "ride_index") for x in (off, on))
            if a is None or b is None:
                cells += ["-", "-", "-"]
                continue
            cells += [f"{a:.3f}", f"{b:.3f}", f"{100 * (b / a - 1):+.1f} %"]
        sc = RIDE_SCENARIOS[0]
        i6 = [1e3 * figure(x, n, sc, "command_6_20Hz_rms") for x in (off, on)]
        cells.append(f"{i6[0]:.0f} / {i6[1]:.0f}")
        power = [figure(x, n, sc, "valve_power_W") for x in (off, on)]
        cells.append(f"{power[0]:.0f} / {power[1]:.0f}")
        who = set(sets.get(n, [n]))
        mine = {x: [r for r in runs[x] if r["controller"] in who] for x in (off, on)}
        early = [sum(r["ended_early_at_s"] is not None for r in mine[x]) for x in (off, on)]
        cells.append(f"{early[0]} / {early[1]} (of {len(mine[off])})")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def make_actuator_name(actuator: str) -> str:
    """The registry name of an actuator string (``full_valve:dither_A=0.1`` -> ``full_valve``)."""
    return actuator.partition(":")[0]


def main(argv: list[str] | None = None) -> list[dict] | str:
    ap = parser(__doc__, "unused")
    ap.add_argument("--ride", type=Path, metavar="RESULTS_JSON",
                    help="instead: the ride table of a main job's results.json run on full_valve "
                         "and a dithered full valve")  # fmt: skip
    args = parse_args(ap, argv)
    if args.ride is not None:
        text = ride_table(json.loads(args.ride.read_text()))
        print(text)
        return text
    rows = study()
    print(table(rows))
    write_json(args.json, {"signal_Hz": SIGNAL_HZ, "rows": rows})
    return rows


if __name__ == "__main__":
    main(sys.argv[1:])
