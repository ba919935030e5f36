"""Transmissibility of the passive car and the seed's 2-6 Hz regulation claim.

The passive car is the plant with the valve at its static current. Its road
transmissibility to body acceleration, suspension travel and tyre load is
computed from the linearisation and from small-amplitude (0.2 mm) sine runs
of the nonlinear model; the two must agree. Then the seed paper's claim,
measured: the 2-6 Hz strut-pressure ripple on an ISO 8608 class C road at
20 m/s with the valve regulating, over the same with the valve's ports blocked.

Usage::

    python -m benchmarks.frequency_response --json OUT.json --plots DIR
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from benchmarks._cli import parser, write_json
from suspension.vehicle.frequency_response import (
    TRANSMISSIBILITY_OUTPUTS,
    linear_gains,
    modal_frequencies,
    nonlinear_transmissibility,
    pressure_regulation,
)
from suspension.vehicle.linearize import linearize
from suspension.vehicle.plant_model import Plant

SINE_FREQUENCIES_HZ = (
    0.5,
    0.8,
    1.0,
    1.2,
    1.5,
    2.0,
    3.0,
    4.0,
    6.0,
    8.0,
    10.0,
    11.5,
    13.0,
    16.0,
    20.0,
)
UNITS = {"body_accel": "(m/s^2)/m", "travel": "m/m", "tyre_load": "N/m"}


def run(log=print) -> tuple[dict, dict]:
    plant = Plant()
    eq = plant.equilibrium()
    lin = linearize(plant)
    f_body, f_wheel = modal_frequencies(lin)
    f_grid = np.logspace(np.log10(0.3), np.log10(30.0), 400)
    lin_grid = linear_gains(lin, f_grid)
    f_sine = np.array(SINE_FREQUENCIES_HZ)
    lin_sine = linear_gains(lin, f_sine)
    nl = {out.name.lower(): [] for out in TRANSMISSIBILITY_OUTPUTS}
    for f in f_sine:
        log(f"  sine run at {f:5.2f} Hz")
        r = nonlinear_transmissibility(plant, float(f))
        for k, g in r.gains.items():
            nl[k].append(g)
    rel_err = {
        k: float(np.max(np.abs(np.array(nl[k]) - lin_sine[k]) / np.abs(lin_sine[k]))) for k in nl
    }
    body_disp = np.abs(lin_grid["body_accel"]) / (2 * np.pi * f_grid) ** 2
    low = f_grid < 3.0
    log("  regulation: ISO C road at 20 m/s, valve regulating and blocked")
    reg = pressure_regulation(plant)
    result = {
        "equilibrium": {
            "current_A": eq.current_A,
            "strut_pressure_Pa": eq.strut_pressure_Pa,
        },
        "passive": {
            "body_resonance_Hz": f_body,
            "wheel_hop_Hz": f_wheel,
            "body_displacement_peak_Hz": float(f_grid[low][np.argmax(body_disp[low])]),
            "tyre_load_peak_Hz": float(
                f_grid[f_grid > 5][np.argmax(np.abs(lin_grid["tyre_load"][f_grid > 5]))]
            ),
            "linear_vs_nonlinear_max_rel_err": max(rel_err.values()),
            "linear_vs_nonlinear_rel_err": rel_err,
            "sine_amplitude_m": 0.2e-3,
            "sine_frequencies_Hz": f_sine.tolist(),
            "nonlinear_gain": {k: np.abs(v).tolist() for k, v in nl.items()},
            "linear_gain": {k: np.abs(v).tolist() for k, v in lin_sine.items()},
        },
        "regulation": {
            "pressure_ripple_ratio_2_6Hz": reg.ratio,
            "pressure_ripple_regulating_Pa": reg.ripple_regulating_Pa,
            "pressure_ripple_blocked_Pa": reg.ripple_blocked_Pa,
            "body_accel_2_6Hz_regulating_m_s2": reg.body_accel_2_6Hz_regulating_m_s2,
            "body_accel_2_6Hz_blocked_m_s2": reg.body_accel_2_6Hz_blocked_m_s2,
            "road": "ISO 8608 class C, 20 m/s, 10 s, seed 1",
        },
    }
    return result, {"f_grid": f_grid, "lin_grid": lin_grid, "f_sine": f_sine, "nl": nl}


def plot(curves: dict, result: dict, path: Path) -> Path:
    fig, axes = plt.subplots(3, 1, figsize=(7, 9), sharex=True)
    for ax, out in zip(axes, TRANSMISSIBILITY_OUTPUTS, strict=True):
        k = out.name.lower()
        ax.loglog(curves["f_grid"], np.abs(curves["lin_grid"][k]), label="linearisation")
        ax.loglog(curves["f_sine"], np.abs(curves["nl"][k]), "o", label="nonlinear, 0.2 mm sine")
        ax.set_ylabel(f"|{k}/road| [{UNITS[k]}]")
        ax.grid(True, which="both", alpha=0.3)
        for f in (2.0, 6.0):
            ax.axvline(f, color="0.6", ls=":", lw=1)
    axes[0].legend()
    pas = result["passive"]
    axes[0].set_title(
        f"Passive car, valve at its static current: body {pas['body_resonance_Hz']:.2f} Hz, "
        f"wheel hop {pas['wheel_hop_Hz']:.1f} Hz",
        fontsize=10,
    )
    axes[-1].set_xlabel("frequency [Hz]")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def main(argv: list[str] | None = None) -> int:
    args = parser(__doc__, "write PNG plots to this folder").parse_args(argv)
    t0 = time.perf_counter()
    result, curves = run()
    result["wall_time_s"] = time.perf_counter() - t0
    pas, reg = result["passive"], result["regulation"]
    print(
        f"equilibrium: {result['equilibrium']['current_A']:.4f} A, "
        f"{result['equilibrium']['strut_pressure_Pa'] / 1e6:.3f} MPa"
    )
    print(f"body resonance   {pas['body_resonance_Hz']:.3f} Hz   (band 0.8-1.8)")
    print(f"wheel hop        {pas['wheel_hop_Hz']:.2f} Hz    (band 8-16)")
    per_output = ", ".join(f"{k} {v:.4f}" for k, v in pas["linear_vs_nonlinear_rel_err"].items())
    print(
        f"linear vs nonlinear, max relative error {pas['linear_vs_nonlinear_max_rel_err']:.4f} "
        f"({per_output})"
    )
    print(
        "2-6 Hz strut-pressure ripple: regulating "
        f"{reg['pressure_ripple_regulating_Pa'] / 1e3:.1f} kPa, blocked "
        f"{reg['pressure_ripple_blocked_Pa'] / 1e3:.1f} kPa, ratio "
        f"{reg['pressure_ripple_ratio_2_6Hz']:.3f}"
    )
    print(
        f"2-6 Hz body acceleration:     regulating {reg['body_accel_2_6Hz_regulating_m_s2']:.3f},"
        f" blocked {reg['body_accel_2_6Hz_blocked_m_s2']:.3f} m/s^2"
    )
    print(f"({result['wall_time_s']:.0f} s)")
    write_json(args.json, result)
    if args.plots:
        args.plots.mkdir(parents=True, exist_ok=True)
        print(f"wrote {plot(curves, result, args.plots / 'transmissibility.png')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
