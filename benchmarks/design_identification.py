"""The design models against the full-valve car on random roads with a random current:
``python -m benchmarks.design_identification [--out DIR] [--actuator VALVE]``.

At four schedule points (ISO C at 20 m/s, B at 30 m/s, D at 15 m/s, A at 40 m/s: the
road's severity Gd(n0) x speed over two decades), the car's two-input H1 gains from the
road and from an added random current (25 mA RMS at the coil) to the body acceleration and
the travel (:func:`controllers.random_identification.random_gains`, 16 road seeds of 300 s
each) are set beside

- ``sine-identified``: the regulating design model that lqg and preview are designed on
  (:func:`controllers.design_validation.identify`: six constants fitted to sines);
- ``random, own point``: the six constants fitted to that point's own H1 gains
  (:func:`controllers.random_identification.fit_random`);
- ``random, C 20 m/s``: the fit at C 20 m/s that ``mpc_preview`` designs on
  (:data:`controllers.design_model.RANDOM_IDENTIFIED_DEFAULT_CAR`), at every point;
- ``random, all points``: one set fitted to all four points at once;
- ``random, scheduled on road RMS``: each constant's logarithm interpolated in the log of
  the road's measured RMS between the four points' own fits
  (:func:`controllers.random_identification.scheduled_constants`), at those points and at
  three held out of it (:data:`HELD_OUT`: C at 25 m/s, D at 20 m/s, A at 35 m/s).

Writes ``design_identification.json`` (per model and point: the largest gain error over
0.5-10 Hz where the coherence is at least 0.8, per path, and the constants) and
``design_identification.png`` (the gain ratios, the +-10 % band shaded).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

#: The schedule points: (label, ISO class, speed m/s).
POINTS = (("C 20 m/s", "C", 20.0), ("B 30 m/s", "B", 30.0), ("D 15 m/s", "D", 15.0),
          ("A 40 m/s", "A", 40.0))  # fmt: skip
#: Held out of the schedule (the agents issue's held-out roads): measured, and compared with
#: the schedule's model at their own measured road RMS.
HELD_OUT = (("C 25 m/s", "C", 25.0), ("D 20 m/s", "D", 20.0), ("A 35 m/s", "A", 35.0))
PATHS = (("road", "body_accel"), ("road", "travel"), ("command", "body_accel"),
         ("command", "travel"))  # fmt: skip


def run(actuator: str = "full_valve") -> dict:
    """Every model's errors at every point (module docstring)."""
    from controllers.design_model import RANDOM_IDENTIFIED_DEFAULT_CAR, design_model
    from controllers.design_validation import identify
    from controllers.random_identification import (
        fit_random,
        model_errors,
        random_gains,
        scheduled_constants,
    )
    from suspension.vehicle.corner import PlantParams

    car = PlantParams()
    points = POINTS + HELD_OUT
    measured = {label: random_gains(cls, speed, actuator=actuator) for label, cls, speed in points}
    own = {label: fit_random([measured[label]], car, actuator) for label, _, _ in POINTS}
    schedule = [(measured[label].road_rms_m, own[label]) for label in own]
    everywhere = fit_random([measured[label] for label in own], car, actuator)
    constants = {"sine-identified": {label: identify(car) for label in measured},
                 "random, own point": own,
                 "random, C 20 m/s": dict.fromkeys(measured, RANDOM_IDENTIFIED_DEFAULT_CAR),
                 "random, all points": dict.fromkeys(measured, everywhere),
                 "random, scheduled on road RMS": {
                     label: scheduled_constants(schedule, g.road_rms_m)
                     for label, g in measured.items()}}  # fmt: skip
    out: dict = {"frequencies_Hz": measured[POINTS[0][0]].frequency_Hz.tolist(), "points": {},
                 "models": {}}  # fmt: skip
    for label, g in measured.items():
        out["points"][label] = {
            "road_rms_mm": 1e3 * g.road_rms_m, "coil_rms_mA": 1e3 * g.coil_rms_A, "cars": g.cars,
            "coherence": {k: c.tolist() for k, c in g.coherence.items()}}  # fmt: skip
    for name, per_point in constants.items():
        out["models"][name] = {}
        for label, g in measured.items():
            if label not in per_point:  # a point's own fit: the schedule's points only
                continue
            err = model_errors(design_model(car, **per_point[label]), g, car, actuator)
            paths = {}
            for inp, outp in PATHS:
                e, ok = err[inp][outp], err["trusted"][outp]
                worst = float(np.max(np.abs(e[ok]))) if ok.any() else None
                paths[f"{inp}->{outp}"] = {"ratio_minus_1": e.tolist(), "trusted": ok.tolist(),
                                           "largest_error": worst}  # fmt: skip
            out["models"][name][label] = {"constants": per_point[label], "paths": paths}
    return out


def plot(result: dict, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    f = np.array(result["frequencies_Hz"])
    models = list(result["models"])
    points = POINTS + HELD_OUT
    fig, axes = plt.subplots(len(models), len(points), figsize=(3.4 * len(points),
                             2.9 * len(models)), sharex=True, sharey=True,
                             layout="constrained")  # fmt: skip
    for r, name in enumerate(models):
        for c, (label, _, _) in enumerate(points):
            ax = axes[r][c]
            if label not in result["models"][name]:
                ax.set_axis_off()
                continue
            ax.axhspan(0.9, 1.1, color="0.88")
            for k, (key, p) in enumerate(result["models"][name][label]["paths"].items()):
                ratio = 1.0 + np.array(p["ratio_minus_1"])
                ok = np.array(p["trusted"])
                ax.semilogx(f, ratio, color=f"C{k}", alpha=0.35)
                ax.semilogx(f[ok], ratio[ok], "o-", color=f"C{k}", label=key, ms=4)
            held = " (held out)" if label in dict((p[0], p) for p in HELD_OUT) else ""
            ax.set_title(f"{name}:\n{label}{held}", fontsize=8)
            ax.grid(alpha=0.3, which="both")
            if c == 0:
                ax.set_ylabel("|car| / |model|")
            if r == len(models) - 1:
                ax.set_xlabel("frequency, Hz")
    axes[0][-1].legend(fontsize=7, loc="upper right")
    for ax in axes.flat:
        ax.set_ylim(0.4, 1.8)
    fig.suptitle("Full-valve car (two-input H1 on random road and current; points with "
                 "coherence >= 0.8 marked) against the regulating design models; "
                 "grey: +-10 %")  # fmt: skip
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def main(argv: list[str] | None = None) -> int:
    from suspension.outputs import check_output_args, write_text_atomic

    ap = argparse.ArgumentParser(prog="python -m benchmarks.design_identification",
                                 description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    ap.add_argument("--out", type=Path, default=Path("reports/design_identification"))
    ap.add_argument(
        "--actuator",
        default="full_valve",
        help="the car's valve, e.g. full_valve:dither_A=0.1 (default full_valve)",
    )
    args = check_output_args(ap, ap.parse_args(argv))
    result = run(args.actuator)
    write_text_atomic(args.out / "design_identification.json", json.dumps(result, indent=1))
    plot(result, args.out / "design_identification.png")
    for name, per in result["models"].items():
        for label, r in per.items():
            errs = ", ".join(f"{k} -" if p["largest_error"] is None
                             else f"{k} {100 * p['largest_error']:.0f} %"
                             for k, p in r["paths"].items())  # fmt: skip
            print(f"{name:>18} {label}: {errs}")
    for label, p in result["points"].items():
        print(f"{label}: road {p['road_rms_mm']:.1f} mm RMS, coil {p['coil_rms_mA']:.1f} mA RMS, "
              f"{p['cars']} cars")  # fmt: skip
    print(f"wrote {args.out}/design_identification.png, design_identification.json")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
