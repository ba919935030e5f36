"""Figures of the valve experiments, drawn like the seed paper's Figs. 5, 6 and 10."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from suspension.rig.experiments import StaticResult, StepResult


def plot_step_pressures(step: StepResult, path: Path) -> Path:
    """Supply P1, return P6 and control P7 pressure after the current step (Fig. 5)."""
    sol = step.solution
    t_ms = (sol.time_s - step.t_step_s) * 1e3
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for name, label in (("P1_Pa", "P1 supply"), ("P6_Pa", "P6 return"), ("P7_Pa", "P7 control")):
        ax.plot(t_ms, sol[name] / 1e6, label=label)
    final = step.final_pressure_Pa / 1e6
    ax.axhspan(0.98 * final, 1.02 * final, color="0.85", label="2 % band of P7")
    ax.axvline(step.settling_time_s * 1e3, color="k", ls=":", lw=1)
    ax.annotate(
        f"settled {step.settling_time_s * 1e3:.0f} ms",
        (step.settling_time_s * 1e3, final),
        xytext=(8, -24),
        textcoords="offset points",
    )
    ax.set_xlabel("time after the current step [ms]")
    ax.set_ylabel("pressure [MPa]")
    ax.set_title(f"Current step 0 -> {step.current_A:.3f} A (cf. Fig. 5)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="center right")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_step_displacements(step: StepResult, path: Path) -> Path:
    """Spool and poppet displacement after the current step (Fig. 6)."""
    sol = step.solution
    t_ms = (sol.time_s - step.t_step_s) * 1e3
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    a1.plot(t_ms, sol["spool_displacement_m"] * 1e3, color="C0")
    a1.set_ylabel("spool x_s [mm]")
    a1.grid(True, alpha=0.3)
    a2.plot(t_ms, sol["poppet_lift_m"] * 1e6, color="C3")
    a2.set_ylabel("poppet x_p [um]")
    a2.set_xlabel("time after the current step [ms]")
    a2.grid(True, alpha=0.3)
    a1.set_title("Spool and poppet displacement (cf. Fig. 6)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_static_characteristic(static: StaticResult, path: Path) -> Path:
    """Control pressure against current, rising and falling branches (Fig. 10)."""
    m = static.measures
    fig, ax = plt.subplots(figsize=(6.5, 4.8))
    ax.plot(static.current_up_A, static.pressure_up_Pa / 1e6, label="current rising")
    ax.plot(static.current_down_A, static.pressure_down_Pa / 1e6, label="current falling")
    ax.axvline(m.dead_zone_A, color="k", ls=":", lw=1, label=f"dead zone {m.dead_zone_A:.3f} A")
    ax.set_xlabel("solenoid current [A]")
    ax.set_ylabel("control pressure P7 [MPa]")
    ax.set_title(
        f"Static characteristic (cf. Fig. 10): hysteresis {m.hysteresis_pct:.2f} %, "
        f"R^2 {m.linearity_r2:.4f}",
        fontsize=10,
    )
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
