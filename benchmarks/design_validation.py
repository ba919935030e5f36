"""The controllers' design models against the full nonlinear plant, with sines that open the lands.

Run: ``python -m benchmarks.design_validation [--out DIR] [--actuator VALVE]``. Drives the
full-valve car (``--actuator full_valve:dither_A=0.1``: with its driver's dither) with road
sines (5 mm, the identification's amplitude, and 15 mm) and with current sines about the
static current (the identification's: 60 mA at the coil from 1.4 Hz up, less below; and
half of it; a level road), 0.5-10 Hz, passive's height hold closed around the
car and around the models alike
(:func:`controllers.design_validation.sine_gains`), and sets each describing function
beside the two regulating design models (:func:`controllers.design_model.design_model_for`):
``derived`` (the reduced valve's secant at 0.3 MPa, LQR's) and ``identified`` (its six
constants fitted to the 5 mm and the identification's current runs; LQG's and preview's).
Writes ``design_validation.png`` (body acceleration: gain ratio nonlinear / model and
phase difference, the +-10 % band shaded) and ``design_validation.json`` (per model,
run and output, the largest gain error in 0.5-10 Hz and the band where it is within 10 %).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from controllers.design_choice import design_model_for
from controllers.design_validation import (
    IDENTIFICATION,
    height_hold_gains,
    identification_command_amplitude,
    linear_gains,
    sine_gains,
)
from suspension.actuators import make_actuator
from suspension.outputs import check_output_args, write_text_atomic
from suspension.vehicle.corner import PlantParams

FREQUENCIES_HZ = IDENTIFICATION["frequencies_Hz"]
MODELS = ("derived", "identified")


def runs() -> dict[str, tuple[str, object]]:
    """Run label: (input, amplitude per frequency)."""
    f = np.array(FREQUENCIES_HZ)
    ident = identification_command_amplitude(f)
    return {"road 5 mm": ("road", 0.005), "road 15 mm": ("road", 0.015),
            "current (identification's)": ("command", ident),
            "current, half of it": ("command", 0.5 * ident)}  # fmt: skip


def run(car: PlantParams | None = None, actuator: str = "full_valve") -> dict:
    """Gain ratios (nonlinear over model) and phase differences (deg), per model, run, output.

    ``actuator``: the nonlinear car's valve (``full_valve`` with a driver's dither, say:
    ``full_valve:dither_A=0.1``); the design models are the plain valve's either way.
    """
    car = car if car is not None else PlantParams()
    f = np.array(FREQUENCIES_HZ)
    valve = make_actuator("full_valve")
    if make_actuator(actuator).capabilities.design_model != "valve":
        raise ValueError(f"actuator must be a valve (a 'valve' design model), got {actuator!r}")
    models = {m: design_model_for(valve, car, 0.01, m) for m in MODELS}
    hold = height_hold_gains(actuator, car)
    out: dict = {m: {} for m in MODELS}
    for label, (inp, amp) in runs().items():
        try:
            g = sine_gains(f, inp, amp, actuator=actuator, car=car)
        except RuntimeError as e:  # the car reached its stops: no gain to compare
            print(f"{label}: {e}")
            continue
        for m, model in models.items():
            lin = linear_gains(model, f, inp, hold)
            out[m][label] = {
                k: {"ratio": (np.abs(g[k]) / np.abs(lin[k])).tolist(),
                    "phase_deg": np.degrees(np.angle(g[k] / lin[k])).tolist()}
                for k in ("body_accel", "pressure_dev")
            }  # fmt: skip
    return out


def summary(result: dict) -> dict:
    """Largest gain error (fraction) in 0.5-10 Hz and the frequencies within 10 %."""
    out = {}
    for m, rs in result.items():
        for label, r in rs.items():
            for k, v in r.items():
                err = np.abs(np.array(v["ratio"]) - 1.0)
                ok = [f for f, e in zip(FREQUENCIES_HZ, err, strict=True) if e <= 0.1]
                out.setdefault(m, {}).setdefault(label, {})[k] = {
                    "largest_gain_error": float(err.max()),
                    "within_10_percent_Hz": ok,
                }
    return out


def plot(result: dict, path: Path, title: str = "Full-valve") -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(11, 6.5), sharex=True, layout="constrained")
    pairs = (("road 5 mm", "road 15 mm"), ("current (identification's)", "current, half of it"))
    for col, inputs in enumerate(pairs):
        ax_g, ax_p = axes[0][col], axes[1][col]
        ax_g.axhspan(0.9, 1.1, color="0.88", label="+-10 %")
        for m, style in zip(MODELS, ("--", "-"), strict=True):
            for label, color in zip(inputs, ("C0", "C3"), strict=True):
                if label not in result[m]:
                    continue
                r = result[m][label]["body_accel"]
                kw = {"color": color, "ls": style, "marker": "o", "label": f"{label}, {m}"}
                ax_g.semilogx(FREQUENCIES_HZ, r["ratio"], **kw)
                ax_p.semilogx(FREQUENCIES_HZ, r["phase_deg"], **kw)
        ax_g.set_title(f"body acceleration from the {'road' if col == 0 else 'current'}: "
                       "nonlinear / design model", fontsize=10)  # fmt: skip
        ax_g.set_ylabel("gain ratio")
        ax_p.set_ylabel("phase difference, deg")
        ax_p.set_xlabel("frequency, Hz")
        ax_g.legend(fontsize=7)
        for ax in (ax_g, ax_p):
            ax.grid(alpha=0.3, which="both")
    fig.suptitle(f"{title} car (describing functions) against the regulating design models")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.design_validation",
                                 description=__doc__)  # fmt: skip
    ap.add_argument("--out", type=Path, default=Path("reports/design_validation"))
    ap.add_argument("--actuator", default="full_valve",
                    help="the nonlinear car's valve, e.g. full_valve:dither_A=0.1,dither_Hz=40 "
                         "(the driver's dither; default full_valve)")  # fmt: skip
    args = check_output_args(ap, ap.parse_args(argv))
    result = run(actuator=args.actuator)
    summ = summary(result)
    write_text_atomic(
        args.out / "design_validation.json",
        json.dumps({"frequencies_Hz": FREQUENCIES_HZ, "runs": result, "summary": summ}, indent=1),
    )
    plot(result, args.out / "design_validation.png",
         "Full-valve" if args.actuator == "full_valve" else args.actuator)  # fmt: skip
    for m, rs in summ.items():
        for label, r in rs.items():
            a = r["body_accel"]
            print(f"{m:>10} {label:>13}: largest gain error {100 * a['largest_gain_error']:4.0f} %,"
                  f" within 10 % at {a['within_10_percent_Hz']} Hz")  # fmt: skip
    print(f"wrote {args.out}/design_validation.png, design_validation.json")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
