"""How long constrained MPC takes a step: ``python -m benchmarks.mpc_timing [--json OUT]``.

One car (the full valve) on ISO 8608 class D at 15 m/s and C at 20 m/s, ``episode_s`` of
road each, driven by ``mpc_preview`` and ``mpc`` (:mod:`controllers.mpc`) and, beside them,
by the LQ laws they constrain (``preview``, ``lqg``) on the same roads: the wall time of
each controller call (estimator, filters, the law), the share of periods whose
unconstrained plan broke a constraint (a quadratic program solved), and the solver's own
time per program (OSQP's, measured around its call: median, 95th percentile, largest). On
a shared machine the medians are the figures to quote.

``--prediction`` instead measures the design model's travel prediction against the travel
measured later (:func:`prediction_errors`): why the constraints act on predictions that do
not come true.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from benchmarks._cli import parse_args, parser, write_json

ROADS = (("D", 15.0), ("C", 20.0))
#: (constrained, the LQ law it constrains)
PAIRS = (("mpc_preview", "preview"), ("mpc", "lqg"))


def _drive(name: str, road_class: str, speed_m_s: float, episode_s: float, seed: int) -> dict:
    from controllers.registry import build
    from envs.active_suspension import ActiveSuspensionEnv
    from envs.termination import END_CAUSES

    preview = {"preview_s": 0.5, "preview_points": 50} if "review" in name else {}
    env = ActiveSuspensionEnv(road_classes=(road_class,), speed_range_m_s=(speed_m_s, speed_m_s),
                              episode_s=episode_s, **preview)  # fmt: skip
    _, ctrl = build(name, env.config)
    obs, _ = env.reset(seed=seed)
    start = np.array([True])
    calls = []
    ended = None
    while True:
        t0 = time.perf_counter()
        action, _ = ctrl.predict(obs[None, :], episode_start=start)
        calls.append(time.perf_counter() - t0)
        start[:] = False
        obs, _, term, trunc, info = env.step(action[0])
        if term or trunc:
            ended = END_CAUSES[int(info["end_cause"])] if term else ""
            break
    law = getattr(ctrl, "law", None)
    out = {"steps": len(calls), "call_median_ms": 1e3 * float(np.median(calls)),
           "call_p95_ms": 1e3 * float(np.percentile(calls, 95)),
           "ended_early": ended or ""}  # fmt: skip
    if law is not None:
        st = np.array(law.solve_times_s) if law.solve_times_s else np.zeros(0)
        out |= {"programs": int(st.size), "program_share": st.size / max(law.steps, 1),
                "fallbacks": law.fallbacks,
                "solve_median_ms": 1e3 * float(np.median(st)) if st.size else 0.0,
                "solve_p95_ms": 1e3 * float(np.percentile(st, 95)) if st.size else 0.0,
                "solve_max_ms": 1e3 * float(st.max()) if st.size else 0.0,
                "iterations_median": float(np.median(law.iterations)) if st.size else 0.0,
                }  # fmt: skip
    return out


def timing(episode_s: float = 30.0, seed: int = 3) -> list[dict]:
    """Every controller of :data:`PAIRS` on every road of :data:`ROADS` (module docstring)."""
    rows = []
    for cls, speed in ROADS:
        for pair in PAIRS:
            for name in pair:
                rows.append({"controller": name, "road": f"{cls} {speed:g} m/s",
                             **_drive(name, cls, speed, episode_s, seed)})  # fmt: skip
    return rows


#: The prediction horizons of :func:`prediction_errors`, control periods.
PREDICTION_STEPS = (10, 25, 50)


def prediction_errors(seeds: tuple[int, ...] = (3, 4), episode_s: float = 10.0) -> list[dict]:
    """How well the design model predicts the travel: ``lqg`` and ``preview`` drive one car
    on each road of :data:`ROADS`, and from each period's design state of the law (its own
    estimate, filters, integral and road ahead) the travel of its LQ plan is predicted as
    :class:`~controllers.mpc.ConstrainedLaw` predicts it (offset included, no learned
    error), then set against the travel measured :data:`PREDICTION_STEPS` periods later,
    after the first second. Returns per road and law the error's bias and RMS (m) at each
    horizon and the measured travel's RMS (m)."""
    from controllers.mpc import HORIZON_STEPS, ConstrainedLaw
    from controllers.registry import build
    from envs.active_suspension import ActiveSuspensionEnv

    rows = []
    for cls, speed in ROADS:
        for lq_name in ("preview", "lqg"):
            preview = {"preview_s": 0.5, "preview_points": 50} if lq_name == "preview" else {}
            env = ActiveSuspensionEnv(road_classes=(cls,), speed_range_m_s=(speed, speed),
                                      episode_s=episode_s, **preview)  # fmt: skip
            _, lq = build(lq_name, env.config)
            law = ConstrainedLaw(lq.design, HORIZON_STEPS, (-1.0, 1.0), (-1.0, 1.0), lq_name)
            said: list[np.ndarray] = []
            feedback = lq._feedback

            def spy(x, w, travel_m, starts, lq=lq, law=law, said=said, feedback=feedback):
                z = np.hstack([x, lq._f, lq._q[:, None]] + ([] if w is None else [w]))
                zs = z / law.t
                said.append(zs[0] @ law.travel_z.T + travel_m[0] - zs[0] @ law.travel_now)
                return feedback(x, w, travel_m, starts)

            lq._feedback = spy
            errors: dict[int, list] = {h: [] for h in PREDICTION_STEPS}
            measured_all = []
            for seed in seeds:
                said.clear()
                obs, _ = env.reset(seed=seed)
                start, measured = np.array([True]), []
                while True:
                    action, _ = lq.predict(obs[None, :], episode_start=start)
                    start[:] = False
                    obs, _, term, trunc, info = env.step(action[0])
                    measured.append(info["travel_m"])
                    if term or trunc:
                        break
                m, p = np.array(measured), np.array(said)
                lead = round(1.0 / env.config.control_period_s)
                for h in PREDICTION_STEPS:
                    k = np.arange(lead, m.size - h + 1)
                    errors[h].append(p[k, h - 1] - m[k + h - 1])
                measured_all.append(m[lead:])
            row = {"road": f"{cls} {speed:g} m/s", "driven_by": lq_name,
                   "travel_rms_m": float(np.std(np.concatenate(measured_all)))}  # fmt: skip
            for h in PREDICTION_STEPS:
                e = np.concatenate(errors[h])
                row[f"bias_{h}_m"] = float(e.mean())
                row[f"rms_{h}_m"] = float(np.sqrt(np.mean(e**2)))
            rows.append(row)
    return rows


def main(argv: list[str] | None = None) -> list[dict]:
    ap = parser(__doc__, "unused")
    ap.add_argument("--prediction", action="store_true",
                    help="instead: the design model's travel prediction error "
                         "(prediction_errors)")  # fmt: skip
    args = parse_args(ap, argv)
    if args.prediction:
        rows = prediction_errors()
        print(
            "| road | driven by | "
            + " | ".join(f"{h / 100:g} s ahead: bias, RMS mm" for h in PREDICTION_STEPS)
            + " | travel RMS mm |"
        )
        print("|---" * (len(PREDICTION_STEPS) + 3) + "|")
        for r in rows:
            cells = [f"{1e3 * r[f'bias_{h}_m']:+.0f}, {1e3 * r[f'rms_{h}_m']:.0f}"
                     for h in PREDICTION_STEPS]  # fmt: skip
            print(f"| {r['road']} | {r['driven_by']} | " + " | ".join(cells)
                  + f" | {1e3 * r['travel_rms_m']:.0f} |")  # fmt: skip
        write_json(args.json, {"rows": rows})
        return rows
    rows = timing()
    print("| road | controller | call median ms | call p95 ms | programs (share) | "
          "solve median ms | solve p95 ms | solve max ms | ended early |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        prog = (f"{r['programs']} ({100 * r['program_share']:.0f} %)" if "programs" in r
                else "-")  # fmt: skip
        solve = [f"{r[k]:.2f}" if k in r else "-"
                 for k in ("solve_median_ms", "solve_p95_ms", "solve_max_ms")]  # fmt: skip
        print(f"| {r['road']} | {r['controller']} | {r['call_median_ms']:.2f} | "
              f"{r['call_p95_ms']:.2f} | {prog} | {' | '.join(solve)} | "
              f"{r['ended_early'] or 'no'} |")  # fmt: skip
    write_json(args.json, {"rows": rows})
    return rows


if __name__ == "__main__":
    main(sys.argv[1:])
