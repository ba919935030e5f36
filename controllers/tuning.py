"""Reproducible tuning of every controller's default gains: a search that converges.

The tuning roads: ISO 8608 class C at 20 m/s, seeds 1000-1007 (not the
benchmark's 1-8), 10 s each, the full valve, the first second left out.
The criterion is the benchmark's score (:mod:`suspension.score`): the lowest
ride index (groundhook, a road-holding controller: the lowest handling index;
hybrid, the compromise of the two: the sum of both over passive's)
with RMS travel and the handling index within +15 % of the passive car's (a
margin inside the report's +20 %) and no run ended early, there or on class D at
15 m/s (seeds 1000-1003, :data:`ROUGH_ENV`). A candidate beyond the
margin pays ``PENALTY`` per unit of its excess, so the search can cross an
inadmissible region and ends on the constraint if that is where the optimum is.

The search (:func:`converge`) is a coordinate search on a log scale: each
parameter in turn is tried at ``x / f^2 .. x f^2`` (one batched run for all of
them, passive first) and moved to the best; while the best is at an edge of
that grid the grid moves on, so no result is left on an edge. A parameter
stops at a bound only if the bound is a physical limit the code names
(:data:`LIMITS`). When a round moves nothing the step ``f`` is refined (square
root) until it is below ``1.1``.
``python -m controllers.tuning [NAMES] [--backend local|ray] [--workers N]`` redoes every
controller (each controller's search one task of :mod:`suspension.execution`, so that
a pool or a Ray cluster runs them side by side) and prints the values that stand as defaults;
``tests/test_tuning.py`` checks that each default is a converged optimum.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from envs.evaluation import score

TUNING_ENV = {"actuator": "full_valve", "road_classes": ("C",), "speed_range_m_s": (20.0, 20.0)}
#: A candidate must also drive these rough roads without a run ending early (class D at
#: 15 m/s, the standard suite's roughest; seeds disjoint from the benchmark's).
ROUGH_ENV = {"actuator": "full_valve", "road_classes": ("D",), "speed_range_m_s": (15.0, 15.0)}
ROUGH_SEEDS = [1000, 1001, 1002, 1003]
TUNING_SEEDS = list(range(1000, 1008))
TUNING_DURATION_S = 10.0
MARGIN = 1.15
PENALTY = 10.0
#: The step below which the search stops (a factor).
FINEST_STEP = 1.1


@dataclass(frozen=True)
class Limit:
    """A parameter's search range, and why its ends are where they are."""

    low: float
    high: float
    why: str


_NO_TRAVEL_WEIGHT = Limit(
    1e-4,
    1.0,
    "travel_ref = 1 m: no travel weight (the stroke is 70 mm; "
    "the height integral and the tuning margin hold the travel)",
)
_NO_TYRE_WEIGHT = Limit(1.0, 1e5, "tyre_ref = 1e5 N: no tyre-load weight (23x the static load)")
#: Bounds that are physical limits, by controller and parameter.
LIMITS = {
    "hybrid": {"alpha": Limit(0.0, 1.0, "alpha = 1 is pure skyhook, alpha = 0 pure groundhook")},
    "lqr": {"travel_ref": _NO_TRAVEL_WEIGHT},
    "lqg": {"travel_ref": _NO_TRAVEL_WEIGHT, "tyre_ref": _NO_TYRE_WEIGHT},
    "hinf": {"travel_ref": _NO_TRAVEL_WEIGHT},
    "preview": {"travel_ref": _NO_TRAVEL_WEIGHT},
    "mpc": {"travel_ref": _NO_TRAVEL_WEIGHT, "tyre_ref": _NO_TYRE_WEIGHT},
    "mpc_preview": {"travel_ref": _NO_TRAVEL_WEIGHT},
}
#: A parameter without a named limit is searched over this many decades either way.
_OPEN = Limit(1e-12, 1e12, "")


def _admissible_excess(m: dict, passive: dict) -> float:
    """How far ``m`` is beyond the margin (0 if within it), inf if a run ended early."""
    if m.get("failed", False):
        return math.inf
    return max(0.0, m["travel_rms_m"] / passive["travel_rms_m"] - MARGIN) + max(
        0.0, m["handling_index"] / passive["handling_index"] - MARGIN
    )


def objectives(controllers: list, key: str = "ride_index") -> list[float]:
    """The penalised criterion of each controller on the tuning roads (module docstring).

    A ``None`` in ``controllers`` (a design that does not exist at its parameters:
    :func:`_build`) scores ``inf``.
    """

    if all(c is None for c in controllers):
        return [math.inf] * len(controllers)
    built = [c for c in controllers if c is not None]
    vals = iter(_objectives(built, key))
    return [math.inf if c is None else next(vals) for c in controllers]


def _build(make: Callable[..., object], params: dict):
    """``make(**params)``, or None if the design does not exist there (ValueError, or a design
    solve that fails its checks: :class:`~controllers.conditioning.DesignError`)."""
    from .conditioning import DesignError

    try:
        return make(**params)
    except (ValueError, DesignError):
        return None


def _objectives(controllers: list, key: str) -> list[float]:
    from .classical import Passive

    env = dict(TUNING_ENV)
    preview = getattr(controllers[0], "preview", None)
    if preview is not None:  # the road ahead, for the preview controller (passive ignores it)
        env |= {"preview_s": preview[0], "preview_points": preview[1]}
    scores = score([Passive(), *controllers], env, TUNING_SEEDS, TUNING_DURATION_S)
    rough_env = ROUGH_ENV | {k: v for k, v in env.items() if k.startswith("preview")}
    rough = score(controllers, rough_env, ROUGH_SEEDS, TUNING_DURATION_S)
    for m, r in zip(scores[1:], rough, strict=True):
        if r.get("failed", False):
            m["failed"] = True
    passive, rest = scores[0], scores[1:]
    out = []
    for m in rest:
        excess = _admissible_excess(m, passive)
        out.append(math.inf if math.isinf(excess) else _criterion(m, passive, key)
                   + PENALTY * excess)  # fmt: skip
    return out


def _criterion(m: dict, passive: dict, key: str) -> float:
    if key == "ride_and_handling":
        return (m["ride_index"] / passive["ride_index"]
                + m["handling_index"] / passive["handling_index"])  # fmt: skip
    return m[key]


@dataclass
class Tuned:
    """The result of :func:`converge`: parameters, criterion, and where each ended."""

    params: dict[str, float]
    objective: float
    #: per parameter: "interior" or the named limit it rests on
    ended: dict[str, str]
    evaluations: int


def converge(make: Callable[..., object], start: dict[str, float], key: str = "ride_index",
             limits: dict[str, Limit] | None = None, factor: float = 2.0,
             max_rounds: int = 12, digits: int = 3) -> Tuned:  # fmt: skip
    """Coordinate search of ``make(**params)``'s criterion from ``start`` (module docstring).

    Values are rounded to ``digits`` significant figures (defaults that read well
    and a search that revisits the same points).
    """
    limits = limits or {}
    p = {k: float(v) for k, v in start.items()}
    best = objectives([_build(make, p)], key)[0]
    n_eval = 1
    f = factor
    for _ in range(max_rounds):
        moved = False
        for name in p:
            lim = limits.get(name, _OPEN)
            while True:
                grid = sorted({_round(min(max(p[name] * f**k, lim.low), lim.high), digits)
                               for k in (-2, -1, 1, 2)} - {p[name]})  # fmt: skip
                if not grid:
                    break
                vals = objectives([_build(make, p | {name: g}) for g in grid], key)
                n_eval += len(grid)
                j = int(np.argmin(vals))
                if not vals[j] < best - 1e-6:
                    break
                p[name], best, moved = grid[j], vals[j], True
                if grid[j] not in (grid[0], grid[-1]):
                    break  # interior of this grid: go on to the next parameter
        if not moved:
            if f <= FINEST_STEP:
                break
            f = math.sqrt(f)
    ended = {}
    for name, val in p.items():
        lim = limits.get(name, _OPEN)
        ended[name] = lim.why if val in (lim.low, lim.high) and lim.why else "interior"
    return Tuned(p, best, ended, n_eval)


def _round(x: float, digits: int) -> float:
    if x == 0:
        return 0.0
    return float(f"{x:.{digits}g}")


#: A model-based candidate must also design on these (their own design model, the force
#: lag's): a default that fails its checks there is no default
#: (``tests/test_controllers.py`` builds every controller on every actuator).
ALSO_DESIGNS_ON = ("ideal_force", "force_lag")


def _designs_everywhere(make: Callable[..., object]) -> Callable[..., object]:
    """``make`` that also builds the candidate on :data:`ALSO_DESIGNS_ON` (a DesignError there
    drops it, as one on the full valve does) and returns the full valve's."""
    from envs.config import EnvConfig

    def build(**k):
        for actuator in ALSO_DESIGNS_ON:
            make(config=EnvConfig(actuator=actuator), **k)
        return make(**k)

    return build


def specs() -> dict:
    """Each tuned controller: ``(factory of the parameters, defaults now, criterion key)``."""
    from . import classical as cl
    from . import hinf, lqg, lqr, mpc

    return {
        "skyhook": (lambda **k: cl.Skyhook(c_sky_N_s_m=k["c_sky"],
                                           height_stiffness_N_m=k["height"]),
                    {"c_sky": cl.SKYHOOK_C_SKY, "height": cl.SKYHOOK_HEIGHT_N_M}, "ride_index"),
        "groundhook": (lambda **k: cl.Groundhook(c_ground_N_s_m=k["c_ground"]),
                       {"c_ground": cl.GROUNDHOOK_C_GROUND}, "handling_index"),
        # the blend of the tuned skyhook and groundhook dampers (scaling both and alpha too
        # would tune one product twice)
        "hybrid": (lambda **k: cl.Hybrid(alpha=k["alpha"], height_stiffness_N_m=k["height"]),
                   {"alpha": cl.HYBRID_ALPHA, "height": cl.HYBRID_HEIGHT_N_M},
                   "ride_and_handling"),
        "lqr": (lambda **k: lqr.LQR(travel_ref_m=k["travel_ref"], current_ref_A=k["current_ref"],
                                    height_ref_m_s=k["height_ref"]),
                {"travel_ref": lqr.LQR_TRAVEL_REF_M, "current_ref": lqr.LQR_CURRENT_REF_A,
                 "height_ref": lqr.LQR_HEIGHT_REF_M_S}, "ride_index"),
        "lqg": _lq_spec(lqg.LQG, lqg.LQG_TRAVEL_REF_M, lqg.LQG_TYRE_REF_N,
                        lqg.LQG_CURRENT_REF_A, lqg.LQG_HEIGHT_REF_M_S, lqg.LQG_BAND_2_6_WEIGHT),
        "hinf": (_designs_everywhere(
                     lambda config=None, **k: hinf.HInfinity(config, travel_ref_m=k["travel_ref"],
                                                             current_ref_A=k["current_ref"],
                                                             height_ref_m_s=k["height_ref"])),
                 {"travel_ref": hinf.HINF_TRAVEL_REF_M, "current_ref": hinf.HINF_CURRENT_REF_A,
                  "height_ref": hinf.HINF_HEIGHT_REF_M_S}, "ride_index"),
        "mpc": _lq_spec(mpc.MPC, mpc.MPC_TRAVEL_REF_M, mpc.MPC_TYRE_REF_N,
                        mpc.MPC_CURRENT_REF_A, mpc.MPC_HEIGHT_REF_M_S, mpc.MPC_BAND_2_6_WEIGHT),
        "preview": _preview_spec(lqg.Preview, lqg.PREVIEW_TRAVEL_REF_M,
                                 lqg.PREVIEW_CURRENT_REF_A, lqg.PREVIEW_HEIGHT_REF_M_S,
                                 lqg.PREVIEW_BAND_2_6_WEIGHT),
        "mpc_preview": _preview_spec(mpc.MPCPreview, mpc.MPC_PREVIEW_TRAVEL_REF_M,
                                     mpc.MPC_PREVIEW_CURRENT_REF_A,
                                     mpc.MPC_PREVIEW_HEIGHT_REF_M_S,
                                     mpc.MPC_PREVIEW_BAND_2_6_WEIGHT),
    }  # fmt: skip


def _lq_spec(cls, travel_ref: float, tyre_ref: float, current_ref: float, height_ref: float,
             band_2_6_weight: float) -> tuple:  # fmt: skip
    """An LQ design's tuning spec without preview: ``cls`` (:class:`~controllers.lqg.LQG` or
    :class:`~controllers.mpc.MPC`) at its five weights, from these defaults."""
    return (lambda **k: cls(travel_ref_m=k["travel_ref"], tyre_ref_N=k["tyre_ref"],
                            current_ref_A=k["current_ref"], height_ref_m_s=k["height_ref"],
                            band_2_6_weight=k["band_2_6_weight"]),
            {"travel_ref": travel_ref, "tyre_ref": tyre_ref, "current_ref": current_ref,
             "height_ref": height_ref, "band_2_6_weight": band_2_6_weight},
            "ride_index")  # fmt: skip


def _preview_spec(cls, travel_ref: float, current_ref: float, height_ref: float,
                  band_2_6_weight: float) -> tuple:  # fmt: skip
    """A preview design's tuning spec: ``cls`` (:class:`~controllers.lqg.Preview` or a
    subclass) on the tuning roads with the road ahead, its four weights from these defaults."""
    return (lambda **k: cls(_preview_config(), travel_ref_m=k["travel_ref"],
                            current_ref_A=k["current_ref"], height_ref_m_s=k["height_ref"],
                            band_2_6_weight=k["band_2_6_weight"]),
            {"travel_ref": travel_ref, "current_ref": current_ref, "height_ref": height_ref,
             "band_2_6_weight": band_2_6_weight}, "ride_index")  # fmt: skip


def _preview_config():
    from envs.config import EnvConfig

    from .lqg import PREVIEW_HORIZON_S, PREVIEW_POINTS

    return EnvConfig.from_kwargs(**TUNING_ENV, preview_s=PREVIEW_HORIZON_S,
                                 preview_points=PREVIEW_POINTS)  # fmt: skip


def tune(name: str, **kw) -> Tuned:
    """Converge controller ``name``'s parameters from its present defaults."""
    make, start, key = specs()[name]
    return converge(make, start, key, LIMITS.get(name), **kw)


def tune_task(name: str) -> dict:
    """:func:`tune` of one controller as a task of the execution seam
    (:mod:`suspension.execution`): its :class:`Tuned` as a plain record. Each controller's
    search is sequential (a coordinate search: each grid's candidates are one batched run),
    the controllers are independent of each other; the seam runs it with one BLAS thread."""
    from dataclasses import asdict

    return asdict(tune(name))


def main(argv: list[str] | None = None) -> list[dict]:
    import argparse

    from suspension.execution import Task, add_backend_args, check_backend_args, run_tasks

    ap = argparse.ArgumentParser(prog="python -m controllers.tuning", description=__doc__)
    ap.add_argument("names", nargs="*", default=list(specs()), help="controllers to tune")
    add_backend_args(ap, "the controllers' searches (one task each)")
    args = ap.parse_args(argv)
    check_backend_args(ap, args)
    names = args.names
    bad = [n for n in names if n not in specs()]
    if bad:
        ap.error(f"no tuning for {bad}: the tuned controllers are {sorted(specs())}")

    def show(i: int, o) -> None:
        if not o.ok:
            print(f"{names[i]}: the search failed twice: {o.reason}",
                  flush=True)  # fmt: skip
            return
        t = o.value
        print(f"{names[i]}: {t['params']}  criterion {t['objective']:.4f}  "
              f"({t['evaluations']} candidates; ended: {t['ended']})", flush=True)  # fmt: skip

    tasks = [Task("controllers.tuning:tune_task", {"name": n}, n) for n in names]
    outcomes = run_tasks(tasks, args.backend, args.workers, args.ray_address, show)
    return [o.value if o.ok else {"name": n, "error": o.error}
            for n, o in zip(names, outcomes, strict=True)]  # fmt: skip


if __name__ == "__main__":
    main()
