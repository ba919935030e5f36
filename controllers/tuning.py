"""Reproducible tuning of every controller's default gains.

The tuning roads: ISO 8608 class C at 20 m/s, seeds 1000-1003 (not the
benchmark's), 10 s each, the full valve, the first second left out.
The criterion is the benchmark's score (:mod:`suspension.score`): the lowest
ride index such that RMS travel and the handling index (RMS dynamic tyre load)
stay within +15 % of the passive car's (a margin inside the report's +20 %),
with no run ended early.
The tuning functions live beside their controllers (``tune_skyhook`` and
friends in ``classical.py``, ``tune_lqr`` in ``lqr.py``); this module holds the
criterion they share. Run ``python -m controllers.tuning`` to redo them all;
it prints the values that stand as defaults.
"""

from __future__ import annotations

from .classical import Passive, tune_groundhook, tune_hybrid, tune_skyhook
from .evaluation import score
from .lqr import tune_lqr

TUNING_ENV = {"actuator": "full_valve", "road_classes": ("C",), "speed_range_m_s": (20.0, 20.0)}
TUNING_SEEDS = [1000, 1001, 1002, 1003]
TUNING_DURATION_S = 10.0
MARGIN = 1.15


def _admissible(m: dict, passive: dict) -> bool:
    return (not m.get("failed", False)
            and m["travel_rms_m"] <= MARGIN * passive["travel_rms_m"]
            and m["handling_index"] <= MARGIN * passive["handling_index"])  # fmt: skip


def best(candidates: list, key) -> tuple:
    """The parameter of the admissible candidate with the lowest ``key`` (with passive first)."""
    scores = score([Passive()] + [c for _, c in candidates], TUNING_ENV, TUNING_SEEDS,
                   TUNING_DURATION_S)  # fmt: skip
    passive, rest = scores[0], scores[1:]
    ok = [(p, m) for (p, _), m in zip(candidates, rest, strict=True) if _admissible(m, passive)]
    if not ok:
        raise RuntimeError("no candidate keeps travel and tyre load within the margin")
    return min(ok, key=lambda pm: key(pm[1]))


def comfort(m: dict) -> float:
    """The tuning's objective: the ride index (:func:`suspension.score.ride_index`)."""
    return m["ride_index"]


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
