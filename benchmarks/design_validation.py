"""The controllers' design model against the full nonlinear plant, with sines that open the lands.

Run: ``python -m benchmarks.design_validation [--out DIR]``. Drives the full-valve car
with road sines of 5 and 20 mm (the coil current held) and with current sines of 0.1
and 0.2 A about the static current (a level road), 0.5-10 Hz
(:func:`controllers.design_validation.sine_gains`), and compares each describing
function with the design model of the model-based controllers
(:func:`controllers.design_model.design_model`: the reduced valve linearised in its
regulating regime). Writes ``design_validation.png`` (gain ratio and phase
difference per frequency, the +-10 % band shaded) and ``design_validation.json``
(the largest gain error in 0.5-10 Hz per input, amplitude and output).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from controllers.design_model import design_model
from controllers.design_validation import linear_gains, sine_gains

FREQUENCIES_HZ = (0.5, 0.8, 1.2, 2.0, 3.0, 4.0, 6.0, 8.0, 10.0)
RUNS = (("road", 0.005, "m"), ("road", 0.02, "m"), ("command", 0.1, "A"), ("command", 0.2, "A"))


def run() -> dict:
    """Gain ratios (nonlinear over design model) and phase differences, per run and output."""
    f = np.array(FREQUENCIES_HZ)
    model = design_model()
    out = {}
    for inp, amp, unit in RUNS:
        g = sine_gains(f, inp, amp)
        lin = linear_gains(model, f, inp)
        out[f"{inp} {amp:g} {unit}"] = {
            k: {"ratio": (np.abs(g[k]) / np.abs(lin[k])).tolist(),
                "phase_deg": np.degrees(np.angle(g[k] / lin[k])).tolist()}
            for k in ("body_accel", "pressure_dev")
        }  # fmt: skip
    return out


def plot(result: dict, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(10, 6.5), sharex=True, layout="constrained")
    for col, out in enumerate(("body_accel", "pressure_dev")):
        ax_g, ax_p = axes[0][col], axes[1][col]
        ax_g.axhspan(0.9, 1.1, color="0.9", label="+-10 %")
        for name, r in result.items():
            ax_g.semilogx(FREQUENCIES_HZ, r[out]["ratio"], "o-", label=name)
            ax_p.semilogx(FREQUENCIES_HZ, r[out]["phase_deg"], "o-", label=name)
        ax_g.set_title(f"{out}: nonlinear / design model", fontsize=10)
        ax_g.set_ylabel("gain ratio")
        ax_p.set_ylabel("phase difference, deg")
        ax_p.set_xlabel("frequency, Hz")
        for ax in (ax_g, ax_p):
            ax.grid(alpha=0.3, which="both")
    axes[0][0].legend(fontsize=7)
    fig.suptitle("Full-valve car (describing functions) against the regulating design model")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.design_validation",
                                 description=__doc__)  # fmt: skip
    ap.add_argument("--out", type=Path, default=Path("reports/design_validation"))
    args = ap.parse_args(argv)
    result = run()
    args.out.mkdir(parents=True, exist_ok=True)
    worst = {name: {k: float(np.max(np.abs(np.array(v["ratio"]) - 1.0))) for k, v in r.items()}
             for name, r in result.items()}  # fmt: skip
    (args.out / "design_validation.json").write_text(
        json.dumps(
            {"frequencies_Hz": FREQUENCIES_HZ, "runs": result, "largest_gain_error": worst},
            indent=1,
        )
    )
    plot(result, args.out / "design_validation.png")
    for name, w in worst.items():
        print(f"{name:>14}: largest gain error 0.5-10 Hz: "
              + ", ".join(f"{k} {100 * v:.0f} %" for k, v in w.items()))  # fmt: skip
    print(f"wrote {args.out}/design_validation.png, design_validation.json")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
