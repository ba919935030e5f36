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

from benchmarks._cli import parse_args, parser, write_json
from suspension.vehicle.frequency_response import (
    TRANSMISSIBILITY_OUTPUTS,
    linear_gains,
    modal_frequencies,
    nonlinear_transmissibility,
    pressure_regulation,
)
from suspension.vehicle.layout import Y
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


#: The sweeps: (label, amplitude m). 0.2 mm stays inside the spool's overlap; 5 mm is the
#: ride-comfort benchmark's.
SWEEPS = (("0.2 mm", 0.2e-3), ("5 mm", 5e-3))
SWEEP_KW = {"f_start_Hz": 0.3, "f_end_Hz": 20.0, "duration_s": 20.0}
SWEEP_TAIL_S = 2.0


def sweep_response(amplitude_m: float):
    """H1 estimate of z_body / z_road of the full-valve car at its static current over a sweep."""
    from envs.vector import ActiveSuspensionVectorEnv
    from suspension.spectral import h1_estimate

    env = ActiveSuspensionVectorEnv(
        1, road="sine_sweep", road_kwargs=SWEEP_KW | {"amplitude_m": amplitude_m},
        episode_s=SWEEP_KW["duration_s"] + SWEEP_TAIL_S,
    )  # fmt: skip
    env.reset(seed=0)
    action = np.array(
        [[env.core.action_map.to_action(env.core.rest_command[0], env.core.rest_command[0])]]
    )
    n = env.core.n_steps
    zr, zb = np.empty(n), np.empty(n)
    for k in range(n):
        info = env.step(action)[4]
        zr[k], zb[k] = env.core.road_ctrl[0, k + 1, 0], info["body_position_m"][0]
    return h1_estimate(zr, zb, 1.0 / env.core.dt)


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
    sweeps, sweep_curves = {}, {}
    for label, amp in SWEEPS:
        log(f"  sweep, {label}")
        est = sweep_response(amp)
        f = est.frequency_Hz
        band = (f >= 0.5) & (f <= 15.0)
        ok = band & est.trusted(0.9)
        g = lin.road_transmissibility(f[ok], Y.BODY_ACCEL) / (2j * np.pi * f[ok]) ** 2
        err = np.abs(est.response[ok]) / np.abs(g) - 1.0
        sweeps[label] = {
            "amplitude_m": amp,
            "points_0_5_to_15Hz": int(band.sum()),
            "points_coherent": int(ok.sum()),
            "points_coherent_below_2Hz": int((ok & (f < 2.0)).sum()),
            "max_rel_err_vs_linear_0_5_to_15Hz": float(np.max(np.abs(err))),
        }
        sweep_curves[label] = est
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
        "sweep": sweeps
        | {
            "sweep": SWEEP_KW | {"tail_s": SWEEP_TAIL_S},
            "estimator": "H1, multitaper, coherence >= 0.9",
        },
    }
    return result, {"f_grid": f_grid, "lin_grid": lin_grid, "f_sine": f_sine, "nl": nl,
                    "sweeps": sweep_curves}  # fmt: skip


def plot_sweeps(curves: dict, result: dict, path: Path) -> Path:
    """The sweeps' H1 estimates beside the linearisation (z_body / z_road), and their coherence.

    Solid where the coherence is at least 0.9; faint where it is not.
    """
    fig, (ax, axc) = plt.subplots(2, 1, figsize=(7, 6), sharex=True,
                                  gridspec_kw={"height_ratios": [2, 1]})  # fmt: skip
    f = curves["f_grid"]
    ax.loglog(f, np.abs(curves["lin_grid"]["body_accel"]) / (2 * np.pi * f) ** 2, "k-", lw=1,
              label="linearisation at rest (spool centred)")  # fmt: skip
    for (label, est), colour in zip(curves["sweeps"].items(), ("tab:blue", "tab:orange"),
                                    strict=False):  # fmt: skip
        keep = (est.frequency_Hz >= 0.5) & (est.frequency_Hz <= 20.0)
        fk, hk, ck = est.frequency_Hz[keep], np.abs(est.response[keep]), est.coherence[keep]
        r = result["sweep"][label]
        ax.loglog(fk, hk, color=colour, alpha=0.3, lw=0.8)
        ax.loglog(fk, np.where(ck >= 0.9, hk, np.nan), color=colour,
                  label=f"{label} sweep: {r['points_coherent']} of {r['points_0_5_to_15Hz']} "
                        "points coherent in 0.5-15 Hz")  # fmt: skip
        axc.semilogx(fk, ck, color=colour, label=label)
    for a in (ax, axc):
        for fv in (2.0, 6.0):
            a.axvline(fv, color="0.6", ls=":", lw=1)
        a.grid(True, which="both", alpha=0.3)
    axc.axhline(0.9, color="k", lw=0.8, ls="--")
    ax.set_xlim(0.4, 20)
    axc.set_ylim(0, 1.02)
    axc.set_xlabel("frequency [Hz]")
    axc.set_ylabel("coherence")
    ax.set_ylabel("|z_body / z_road|")
    ax.set_title("Road sweeps at the static current (H1, multitaper); faint: coherence < 0.9",
                 fontsize=10)  # fmt: skip
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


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
    args = parse_args(parser(__doc__, "write PNG plots to this folder"), argv)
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
    for label, r in result["sweep"].items():
        if isinstance(r, dict) and "amplitude_m" in r:
            print(f"{label} sweep: {r['points_coherent']} of {r['points_0_5_to_15Hz']} points in "
                  f"0.5-15 Hz coherent (>= 0.9), {r['points_coherent_below_2Hz']} below 2 Hz; "
                  f"max {100 * r['max_rel_err_vs_linear_0_5_to_15Hz']:.2f} % from the "
                  "linearisation")  # fmt: skip
    print(f"({result['wall_time_s']:.0f} s)")
    write_json(args.json, result)
    if args.plots:
        args.plots.mkdir(parents=True, exist_ok=True)
        print(f"wrote {plot(curves, result, args.plots / 'transmissibility.png')}")
        print(f"wrote {plot_sweeps(curves, result, args.plots / 'sweep_transmissibility.png')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
