"""Reproducible tuning of every controller's default gains.

The tuning roads: ISO 8608 class C at 20 m/s, seeds 1000-1003 (not the
benchmark's), 10 s each, the full valve model, the first second left out.
The criterion is the benchmark's: the lowest 0-2 Hz band RMS of body
acceleration such that RMS travel and RMS dynamic tyre load stay within
+15 % of the passive car's (a margin inside the report's +20 %).
Run ``python -m controllers.tuning`` to redo it; it prints the values that
stand as defaults in ``classical.py`` and ``lqr.py``.
"""

from __future__ import annotations

import itertools

from .classical import Groundhook, Hybrid, Passive, Skyhook
from .evaluation import score
from .lqr import LQR

TUNING_ENV = {"valve_model": "full", "road_classes": ("C",), "speed_range_m_s": (20.0, 20.0)}
TUNING_SEEDS = [1000, 1001, 1002, 1003]
TUNING_DURATION_S = 10.0
MARGIN = 1.15


def _admissible(m: dict, passive: dict) -> bool:
    return (m["travel_rms_m"] <= MARGIN * passive["travel_rms_m"]
            and m["tyre_load_rms_ratio"] <= MARGIN * passive["tyre_load_rms_ratio"])  # fmt: skip


def _best(candidates: list, key) -> tuple:
    scores = score([Passive()] + [c for _, c in candidates], TUNING_ENV, TUNING_SEEDS,
                   TUNING_DURATION_S)  # fmt: skip
    passive, rest = scores[0], scores[1:]
    ok = [(p, m) for (p, _), m in zip(candidates, rest, strict=True) if _admissible(m, passive)]
    if not ok:
        raise RuntimeError("no candidate keeps travel and tyre load within the margin")
    return min(ok, key=lambda pm: key(pm[1]))


def comfort(m: dict) -> float:
    return m["accel_band_rms_m_s2"]["0-2Hz"]


def tune_skyhook(
    c_grid=(4e3, 6e3, 9e3, 12e3, 16e3), height_grid=(4e3, 1e4, 2e4, 4e4)
) -> tuple[float, float]:
    """Skyhook's ``(c_sky, height stiffness)`` (N s/m, N/m) of the criterion above.

    A stiffer height hold lets a larger ``c_sky`` keep the travel in bounds.
    """
    cands = [((c, k), Skyhook(c_sky_N_s_m=c, height_stiffness_N_m=k))
             for c, k in itertools.product(c_grid, height_grid)]  # fmt: skip
    return _best(cands, comfort)[0]


def tune_groundhook(grid=(500.0, 1e3, 2e3, 4e3, 8e3)) -> float:
    """The groundhook damping (N s/m) with the lowest dynamic tyre load."""
    return _best([(c, Groundhook(c_ground_N_s_m=c)) for c in grid],
                 lambda m: m["tyre_load_rms_ratio"])[0]  # fmt: skip


def tune_hybrid(c_sky: float, c_ground: float, height: float,
                grid=(0.5, 0.7, 0.8, 0.9)) -> float:  # fmt: skip
    """The hybrid's ``alpha`` with the lowest 0-2 Hz comfort band (tuned dampers)."""
    cands = [(a, Hybrid(c_sky_N_s_m=c_sky, c_ground_N_s_m=c_ground, alpha=a,
                        height_stiffness_N_m=height)) for a in grid]  # fmt: skip
    return _best(cands, comfort)[0]


def tune_lqr(height_grid=(0.02, 0.05, 0.1), current_grid=(0.3, 1.0)) -> tuple[float, float]:
    """LQR's ``(height_ref_m_s, current_ref_A)`` of the criterion above."""
    cands = [((h, i), LQR(height_ref_m_s=h, current_ref_A=i))
             for h, i in itertools.product(height_grid, current_grid)]  # fmt: skip
    return _best(cands, comfort)[0]


def main() -> None:
    c_sky, height = tune_skyhook()
    print(f"SKYHOOK_C_SKY = {c_sky}\nSKYHOOK_HEIGHT_N_M = {height}")
    c_ground = tune_groundhook()
    print(f"GROUNDHOOK_C_GROUND = {c_ground}")
    print(f"HYBRID_ALPHA = {tune_hybrid(c_sky, c_ground, height)}")
    h, i = tune_lqr()
    print(f"LQR_HEIGHT_REF_M_S = {h}\nLQR_CURRENT_REF_A = {i}")


if __name__ == "__main__":
    main()
