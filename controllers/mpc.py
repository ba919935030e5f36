"""Constrained model predictive control on the score's design: ``mpc`` and ``mpc_preview``.

Each period the controller minimises, over the next ``N`` commands, the same cost the LQ
design of :mod:`~controllers.h2` minimises over an infinite horizon (the score's bands as
shaping filters, travel, tyre load, ride height, command: ``sum z' Q z + u' R u`` on the
discretised design plant, :class:`~controllers.h2.ShapedDesign`), with the LQ design's
own value function ``z' P z`` as the terminal cost, subject to

- the suspension travel predicted over the horizon within the stops less a margin
  (``travel_margin_m``), softened by a slack with an exact (linear) penalty so that the
  problem stays feasible after a disturbance the model did not foresee;
- the command within the actuator's range.

The travel's prediction is offset-free: the design model's travel plus the present gap
between the measured travel and the model's estimate of it, held over the horizon (a
constant output disturbance: a changed load), plus the model's own prediction error at
each step of the horizon, learned online (each period the measured travel against what
was predicted for it 1..N periods before, averaged with ``bias_rate``): the linear
model does not know the valve's ride height sagging under heavy excitation.

Both are offset-free in the command as well (:mod:`~controllers.offset_free`): the
estimator also estimates the car's load and the valve's offset (random walks,
:data:`LOAD_DRIFT_S`), and the law steers about the steady state that holds them at zero
travel, the plan's command range taken about its steady command. So a car heavier or
lighter than the design's is levelled from the nominal reference point, and the valve's
sag under heavy excitation is undone (``tests/test_mpc.py``; docs/measured.md). ``mpc``
steers on that estimate low-passed (:data:`TARGET_LOWPASS_S`, after a warm-up at the
episode's start: :class:`~controllers.offset_free.LowpassedDisturbance`): steered on the
raw estimate, the target fed the valve's amplitude-dependent gain back as a second law and
cost 6 % of ride index on ISO C at 20 m/s.
Without an active constraint the optimum's first move is the LQ law itself (the terminal
cost makes the finite horizon exact: ``tests/test_mpc.py`` holds them equal), so each
period first computes the unconstrained optimum for every car (one matrix product) and
solves the quadratic program (OSQP; Stellato et al., Math. Prog. Comp. 12, 2020) only for
the cars whose unconstrained plan breaks a constraint. The solver's time per program is
kept (:attr:`ConstrainedLaw.solve_times_s`); a program the solver does not solve falls
back to the unconstrained plan clipped to the command's range, counted in
:attr:`ConstrainedLaw.fallbacks`.

``mpc`` has the LQG's estimator and design; ``mpc_preview`` also the road ahead as a
known disturbance (the preview's road velocities are states of the design, shifted one
per period, so the horizon's prediction knows them). Each designs on its parent's model:
``mpc`` on lqg's sine-identified one, ``mpc_preview`` on preview's, fitted to the car's
two-input H1 gains on ISO C at 20 m/s (``design_regulation="random"``).
"""

from __future__ import annotations

import time
from typing import ClassVar

import numpy as np
from scipy import linalg, sparse

from .lqg import LQG, Preview

#: The default horizon, control periods (0.5 s at 10 ms).
HORIZON_STEPS = 50
#: The default margin of the travel's constraint inside each stop, m.
TRAVEL_MARGIN_M = 0.015
#: The travel is constrained over the first 25 periods of the horizon (0.25 s): further
#: ahead the design model's travel prediction errs by several times the travel's RMS on
#: class D (``python -m benchmarks.mpc_timing --prediction``; docs/measured.md)
CONSTRAINT_STEPS = 25
#: How fast the travel's prediction error is learned, per period (a time constant of 0.1 s):
#: on class D the design model's prediction is biased upwards, growing with the horizon
#: (the valve's ride height sags under heavy excitation; the linear model expects the
#: height hold to lift it; docs/measured.md)
BIAS_RATE = 0.1
#: The slack's penalty per mm of travel past the constraint, linear and quadratic, in the
#: scaled design cost (a plan's correction costs r_v = 0.015 per command reference squared
#: and period): the linear one 50 times the constraint's multiplier in the tests' cases, so
#: that the slack stays 0 wherever the constraint can be met (an exact penalty)
SLACK_LINEAR = 1.0
#: The load and the actuator offset are estimated as random walks that drift by their
#: magnitude in this time, s (:mod:`~controllers.offset_free`), and the car levelled on them:
#: on the standard suite (8 seeds) 10, 20 and 50 s ride within a few % of each other;
#: 20 s ends no run of the robust suite, 50 s one of mpc's (docs/measured.md)
LOAD_DRIFT_S = 20.0
#: mpc's LQ weights, from controllers.tuning (``python -m controllers.tuning mpc``: tuned
#: with the load estimated, its target low-passed and the constraints on, on lqg's
#: sine-identified model; 189 candidates in 10 min on one worker). Before the target's
#: low-pass mpc had lqg's weights (0.915x passive on C at 20 m/s): tuned then, it went to
#: no travel or tyre weight, 0.867x on C but 1.25x passive's travel on D at 15 m/s and one
#: robust run ended (docs/measured.md)
MPC_TRAVEL_REF_M = 0.115
MPC_TYRE_REF_N = 5.0e4
MPC_CURRENT_REF_A = 0.735
MPC_HEIGHT_REF_M_S = 0.209
MPC_BAND_2_6_WEIGHT = 0.595
#: mpc_preview's, from controllers.tuning (``python -m controllers.tuning mpc_preview``:
#: tuned with the load estimated and the constraints on, on the random-excitation model;
#: 20 min beside preview's and lqg's on 2 workers)
MPC_PREVIEW_TRAVEL_REF_M = 0.0874
MPC_PREVIEW_CURRENT_REF_A = 0.0707
MPC_PREVIEW_HEIGHT_REF_M_S = 216.0  # next to no height integral: the load estimate levels
MPC_PREVIEW_BAND_2_6_WEIGHT = 4.76
SLACK_QUADRATIC = 1.0
#: mpc steers on its load estimate low-passed by this, s (1, 3 and 10 s ride within 0.3 %
#: of each other on ISO C at 20 m/s, 0.915x passive unfiltered: docs/measured.md);
#: mpc_preview on the estimate itself (low-passed by 1 or 3 s it rode 0.367x against 0.309x)
TARGET_LOWPASS_S = 3.0


class ConstrainedLaw:
    """The condensed quadratic program of a :class:`~controllers.h2.ShapedDesign` over
    ``horizon`` periods, and its solution per car (module docstring).

    Parameters
    ----------
    design : ShapedDesign
        The discretised design plant and its LQ gain.
    horizon : int
        Periods predicted, >= 1.
    travel_bounds_m : (float, float)
        The travel's constraint, m (negative: bump).
    command_bounds : (float, float)
        The command's range less the design's rest command.
    who : str
        The controller, named in errors.
    bias_rate : float
        How fast the travel's prediction error is learned, per period, in [0, 1].
    constraint_steps : int, optional
        The travel is constrained over the first this many periods (default: all).
    """

    def __init__(self, design, horizon: int, travel_bounds_m: tuple[float, float],
                 command_bounds: tuple[float, float], who: str = "mpc",
                 bias_rate: float = 0.0, constraint_steps: int | None = None) -> None:  # fmt: skip
        if isinstance(horizon, bool) or not isinstance(horizon, (int, np.integer)) or horizon < 1:
            raise ValueError(f"{who}: horizon must be an integer >= 1, got {horizon!r}")
        lo, hi = travel_bounds_m
        if not lo < 0.0 < hi:
            raise ValueError(f"{who}: the travel's constraint must contain 0, got [{lo:g}, "
                             f"{hi:g}] m (a margin as large as a stop's travel?)")  # fmt: skip
        self.who, self.N = who, int(horizon)
        k_c = self.N if constraint_steps is None else constraint_steps
        if (isinstance(k_c, bool) or not isinstance(k_c, (int, np.integer))
                or not 1 <= k_c <= self.N):  # fmt: skip
            raise ValueError(f"{who}: constraint_steps must be an integer in [1, horizon "
                             f"{self.N}], got {constraint_steps!r}")  # fmt: skip
        #: the periods over which the travel is constrained (the first K of the horizon)
        self.K = int(k_c)
        t = np.asarray(design.magnitudes, dtype=float)
        u_ref = float(design.weights.command_ref)
        self.t, self.u_ref = t, u_ref
        a = design.Ad / t[:, None] * t[None, :]  # scaled: z = diag(t) z~, u = u_ref u~
        b = design.Bd / t[:, None] * u_ref
        q = design.Q * t[:, None] * t[None, :]
        r = float(np.atleast_2d(design.R)[0, 0]) * u_ref**2
        k = design.K * t[None, :] / u_ref
        acl = a - b @ k
        #: the LQ design's value function z~' P z~ (scaled), the horizon's terminal cost
        self.P = linalg.solve_discrete_lyapunov(acl.T, q + k.T @ k * r)
        self.P = 0.5 * (self.P + self.P.T)
        #: the plans are u = -K z + v: the cost over the horizon is z0' P z0 +
        #: r_v sum v_k^2 exactly (P the Riccati solution), so the program in v is a
        #: least-norm correction of the LQ plan, conditioned as well as a program can be
        self.r_v = float(r + b[:, 0] @ self.P @ b[:, 0])
        self.a, self.b, self.q, self.r, self.k = a, b, q, r, k
        n, N = a.shape[0], self.N
        gam = np.zeros((N, n, N))  # z_{i+1} = Acl^{i+1} z0 + sum_j Acl^{i-j} B v_j
        phi = np.empty((N + 1, n, n))
        phi[0] = np.eye(n)
        for i in range(N):
            gam[i] = acl @ gam[i - 1] if i else 0.0
            gam[i, :, i] = b[:, 0]
            phi[i + 1] = acl @ phi[i]
        c = design.travel_row * t
        self.travel_now = c
        #: the predicted travel of periods 1..N: travel_z z~ + travel_v v (+ the offset)
        self.travel_z = np.stack([c @ phi[i + 1] for i in range(N)])
        self.travel_v = np.stack([c @ gam[i] for i in range(N)])
        #: the plan's commands of periods 0..N-1: command_z z~ + command_v v
        self.command_z = np.stack([-k[0] @ phi[i] for i in range(N)])
        self.command_v = np.eye(N)
        for i in range(1, N):
            self.command_v[i] -= k[0] @ gam[i - 1]
        self.travel_bounds_m = (float(lo), float(hi))
        self.u_bounds = (command_bounds[0] / u_ref, command_bounds[1] / u_ref)
        self._solver = None
        if not 0.0 <= bias_rate <= 1.0:
            raise ValueError(f"{who}: bias_rate must lie in [0, 1], got {bias_rate!r}")
        #: how fast the prediction error is learned, per period (0: not at all)
        self.bias_rate = float(bias_rate)
        #: the learned prediction error of the travel, m, per car and horizon step
        self.bias = np.zeros((0, N))
        self._past = np.full((N, 0, N), np.nan)  # the predictions of the last N periods
        #: the solver's time of every program solved, s; programs it failed (fell back)
        self.solve_times_s: list[float] = []
        self.iterations: list[int] = []  #: the solver's iterations per program
        self.fallbacks = 0
        self.steps = 0

    def _setup(self):
        import osqp

        N, K = self.N, self.K
        eye_n = sparse.identity(N, format="csc")
        eye_k = sparse.identity(K, format="csc")
        p = sparse.block_diag([self.r_v * eye_n, SLACK_QUADRATIC * eye_k], format="csc")
        tv = sparse.csc_matrix(1e3 * self.travel_v[:K])  # travel rows in mm, as the slack
        a = sparse.vstack([sparse.hstack([tv, eye_k]), sparse.hstack([tv, -eye_k]),
                           sparse.hstack([sparse.csc_matrix(self.command_v),
                                          sparse.csc_matrix((N, K))]),
                           sparse.hstack([sparse.csc_matrix((K, N)), eye_k])],
                          format="csc")  # fmt: skip
        inf_k, inf_n = np.full(K, np.inf), np.full(N, np.inf)
        solver = osqp.OSQP()
        solver.setup(P=sparse.triu(p, format="csc"), q=np.zeros(N + K), A=a,
                     l=np.concatenate([-inf_k, -inf_k, -inf_n, np.zeros(K)]),
                     u=np.concatenate([inf_k, inf_k, inf_n, inf_k]), rho=0.1, eps_abs=1e-3,
                     eps_rel=1e-3, max_iter=10000, polishing=True, verbose=False,
                     warm_starting=True)  # fmt: skip
        # tolerances of 1e-3 (of a command reference), then the active set's polish, which
        # solves it exactly: on class D at 15 m/s a median of 75 iterations, 0.9 ms, where
        # 1e-4 took 200 and 1e-6 thousands once the slack was active (benchmarks.mpc_timing;
        # the same trajectory, period for period)
        self._solver = solver

    def _learn(self, travel_m: np.ndarray, starts: np.ndarray | None) -> np.ndarray:
        """The prediction error per horizon step, learned: each period, the measured travel
        against what was predicted for now 1..N periods ago, averaged over time with
        :attr:`bias_rate` (B, N); reset for the cars that start now."""
        B, N = travel_m.size, self.N
        if self._past.shape[1] != B:
            self._past = np.full((N, B, N), np.nan)
            self.bias = np.zeros((B, N))
        if starts is not None and np.any(starts):
            self._past[:, starts] = np.nan
            self.bias[starts] = 0.0
        said = self._past[np.arange(N), :, np.arange(N)].T  # (B, N): for now, h periods ago
        known = np.isfinite(said)
        err = np.where(known, travel_m[:, None] - np.where(known, said, 0.0), 0.0)
        self.bias += self.bias_rate * known * (err - self.bias)
        return self.bias

    def first_moves(self, z: np.ndarray, travel_m: np.ndarray,
                    starts: np.ndarray | None = None,
                    command_offset: np.ndarray | None = None) -> np.ndarray:  # fmt: skip
        """The first command (less rest) of every car's optimal plan; ``z`` (B, n) the design
        states, ``travel_m`` (B,) the measured travel, ``starts`` (B,) the cars whose
        episode starts now (their learned prediction error is reset), ``command_offset``
        (B,) what the command is taken about beside the rest (an offset-free target's
        steady command: the plan's range is the command's less it; None: 0)."""
        zs = z / self.t
        offset = travel_m - zs @ self.travel_now
        own = zs @ self.travel_z.T + offset[:, None]  # the model's, of the LQ plan (v = 0)
        travel = own + self._learn(travel_m, starts)
        command = zs @ self.command_z.T
        lo, hi = self.travel_bounds_m
        # the plan's range, about the steady command
        off = 0.0 if command_offset is None else np.asarray(command_offset, float) / self.u_ref
        ulo = np.broadcast_to(self.u_bounds[0] - off, travel_m.shape)
        uhi = np.broadcast_to(self.u_bounds[1] - off, travel_m.shape)
        near = travel[:, : self.K]
        bad = np.any((near < lo) | (near > hi), axis=1)
        bad |= np.any((command < ulo[:, None]) | (command > uhi[:, None]), axis=1)
        self.steps += z.shape[0]
        first = command[:, 0].copy()
        for i in np.flatnonzero(bad):
            v = self._solve(travel[i], command[i], (ulo[i], uhi[i]))
            first[i] += v[0]
            own[i] += self.travel_v @ v
        self._past = np.roll(self._past, 1, axis=0)
        self._past[0] = own  # the model's own prediction of the plan taken
        return np.clip(first, ulo, uhi) * self.u_ref

    def _solve(self, travel: np.ndarray, command: np.ndarray,
               command_bounds: tuple[float, float]) -> np.ndarray:  # fmt: skip
        """The corrections v of the plan whose LQ part gives ``travel`` and ``command``
        over the horizon within ``command_bounds`` (scaled; 0 if the solver fails:
        counted)."""
        if self._solver is None:
            self._setup()
        N, K = self.N, self.K
        lo, hi = self.travel_bounds_m
        ulo, uhi = command_bounds
        inf = np.full(K, np.inf)
        near = travel[:K]
        q = np.concatenate([np.zeros(N), np.full(K, SLACK_LINEAR)])
        lower = np.concatenate([1e3 * (lo - near), -inf, ulo - command, np.zeros(K)])
        upper = np.concatenate([inf, 1e3 * (hi - near), uhi - command, inf])
        s = self._solver
        s.update(q=q, l=lower, u=upper)
        t0 = time.perf_counter()
        res = s.solve(raise_error=False)
        self.solve_times_s.append(time.perf_counter() - t0)
        self.iterations.append(int(res.info.iter))
        x = res.x
        if (
            res.info.status not in ("solved", "solved inaccurate")
            or x is None
            or not np.all(np.isfinite(x))
        ):
            self.fallbacks += 1
            return np.zeros(N)
        return x[:N].copy()


class _Constrained:
    """What ``mpc`` and ``mpc_preview`` add to their LQ parents: the constrained law, its
    parameters (:class:`MPC`'s) before the parent's."""

    #: the load and the actuator's offset estimated and levelled on (``load_drift_s`` of
    #: :class:`~controllers.lqg.LQG`; :mod:`~controllers.offset_free`), by default
    default_load_drift_s: float | None = LOAD_DRIFT_S
    #: the load estimate low-passed by this before the target steers on it, s (None: not;
    #: :class:`~controllers.offset_free.LowpassedDisturbance`)
    default_target_lowpass_s: float | None = None
    #: the LQ weights, by the parent's parameter names (its own tuned defaults)
    default_weights: ClassVar[dict[str, float]] = {}

    def __init__(self, config=None, horizon: int = HORIZON_STEPS,
                 travel_margin_m: float = TRAVEL_MARGIN_M, bias_rate: float = BIAS_RATE,
                 constraint_steps: int = CONSTRAINT_STEPS, **kw) -> None:  # fmt: skip
        kw.setdefault("load_drift_s", self.default_load_drift_s)
        if kw["load_drift_s"] is not None:
            kw.setdefault("target_lowpass_s", self.default_target_lowpass_s)
        for k, v in self.default_weights.items():
            kw.setdefault(k, v)
        super().__init__(config, **kw)
        self._constrain(horizon, travel_margin_m, bias_rate, constraint_steps)

    def _constrain(self, horizon: int, travel_margin_m: float, bias_rate: float,
                   constraint_steps: int) -> None:  # fmt: skip
        if isinstance(travel_margin_m, (bool, str)) or not (0.0 <= travel_margin_m < 0.1):
            raise ValueError(f"{self.name}: travel_margin_m must lie in [0, 0.1) m, got "
                             f"{travel_margin_m!r}")  # fmt: skip
        strut = self.car.strut
        i0 = self.model.rest_command
        self.law = ConstrainedLaw(
            self.design, horizon,
            (-(strut.bump_travel_m - travel_margin_m), strut.rebound_travel_m - travel_margin_m),
            (self.command.low - i0, self.command.high - i0), who=self.name, bias_rate=bias_rate,
            constraint_steps=min(constraint_steps, horizon) if isinstance(horizon, int)
            else constraint_steps,
        )  # fmt: skip

    def _feedback(self, x, w, travel_m, starts, u_ss):
        parts = [x, self._f, self._q[:, None]] + ([] if w is None else [w])
        return self.law.first_moves(np.hstack(parts), travel_m, starts, u_ss)


class MPC(_Constrained, LQG):
    """Constrained MPC on LQG's design and estimator (module docstring).

    Parameters
    ----------
    horizon : int
        Periods predicted (default :data:`HORIZON_STEPS`).
    travel_margin_m : float
        The travel's constraint inside each stop, m, in [0, 0.1).
    bias_rate : float
        How fast the travel's prediction error is learned, per period, in [0, 1] (0: the
        model's prediction as it is).
    constraint_steps : int
        The travel is constrained over the first this many periods of the horizon
        (default :data:`CONSTRAINT_STEPS`; at most ``horizon``).
    **kw
        As :class:`~controllers.lqg.LQG`.
    """

    name = "mpc"
    levels_payload = True  # the estimated load (tests/test_mpc.py, tests/test_levelling.py)
    default_target_lowpass_s = TARGET_LOWPASS_S
    default_weights: ClassVar[dict[str, float]] = {
        "travel_ref_m": MPC_TRAVEL_REF_M, "tyre_ref_N": MPC_TYRE_REF_N,
        "current_ref_A": MPC_CURRENT_REF_A, "height_ref_m_s": MPC_HEIGHT_REF_M_S,
        "band_2_6_weight": MPC_BAND_2_6_WEIGHT,
    }  # fmt: skip


class MPCPreview(_Constrained, Preview):
    """Constrained MPC with the road ahead (module docstring); parameters as :class:`MPC`
    and :class:`~controllers.lqg.Preview`."""

    name = "mpc_preview"
    levels_payload = True
    default_weights: ClassVar[dict[str, float]] = {
        "travel_ref_m": MPC_PREVIEW_TRAVEL_REF_M, "current_ref_A": MPC_PREVIEW_CURRENT_REF_A,
        "height_ref_m_s": MPC_PREVIEW_HEIGHT_REF_M_S,
        "band_2_6_weight": MPC_PREVIEW_BAND_2_6_WEIGHT,
    }  # fmt: skip
