"""Offset-free control: a load and an actuator offset estimated, and the car levelled on them.

A design model is the nominal car at its rest (:mod:`~controllers.design_model`): what an
ECU knows. The car driven differs from it by two constant (slowly drifting) disturbances
that a linear law with a slow travel integral leaves to sag the car:

- ``load_N``: a force on the body, positive downwards (a payload: 25 % more sprung mass
  is about 1 kN);
- ``actuator_offset`` (a valve's only): the valve acting as if its coil carried more
  current than the one measured, A: its mean set pressure off the model's, as under heavy
  excitation, where the spool's overlap and its asymmetric lands rectify the flow and the
  car sinks (docs/measured.md). A force actuator's offset would load the car as a load
  does, with nothing measured to tell them apart: it has the load only.

Both are states of an augmented model (:func:`augmented`), random walks in the Kalman
filter (:class:`~controllers.estimation.KalmanEstimator` with ``disturbances``): the
strut pressure sensor sees the load (the pressure that carries it) and the coil current
sensor separates the two (an offset moves the pressure the current gives, a load the
pressure itself). The law then steers about the steady state that the estimated
disturbances leave with the travel at zero (:class:`SteadyTarget`, the standard
offset-free target: Muske and Badgwell, J. Process Control 12, 2002; Pannocchia and
Rawlings, AIChE J. 49, 2003):

``[A B; C_s 0] [x_ss; u_ss] = [-E d; 0]``

(``C_s`` the travel row, ``E`` the disturbances' columns): the command ``u_ss`` that
holds the estimated load at zero travel, and the states ``x_ss`` it holds them at.

The target may steer on the estimate low-passed (:class:`LowpassedDisturbance`, a
controller's ``target_lowpass_s``): the estimate follows the filter's own bandwidth,
and in the ride bands what it follows is not a load but the valve's amplitude-dependent
gain, which the target would feed back as a second, unshaped law. On ISO C at 20 m/s (8
seeds) mpc steered on the raw estimate rides 0.915x passive, on the estimate low-passed
by 1, 3 or 10 s 0.871x, 0.869x and 0.868x (the plain lqg law, no load estimate: 0.863x),
and still levels a car 25 % heavier (docs/measured.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .design_model import DesignModel

#: The disturbance states, in order (a force actuator's design model: the first only).
DISTURBANCES = ("load_N", "actuator_offset")
#: Their magnitudes for conditioning: a quarter of the static load; an eighth of the
#: valve's current range.
DISTURBANCE_MAGNITUDE = {"load_N": 1.0e3, "actuator_offset": 0.1}
#: The default time in which each disturbance is expected to drift by its magnitude, s:
#: its random walk's intensity is magnitude^2 / this (the filter's bandwidth on it).
DISTURBANCE_DRIFT_S = 2.0


def disturbances_of(model: DesignModel) -> tuple[str, ...]:
    """The disturbances estimated for ``model``: a valve's both, a force actuator's load."""
    return DISTURBANCES if model.states[0] == "dI" else DISTURBANCES[:1]


def disturbance_columns(model: DesignModel) -> np.ndarray:
    """``E`` (n, k): each disturbance's effect on the state derivatives (module docstring)."""
    n, names = model.A.shape[0], disturbances_of(model)
    e = np.zeros((n, len(names)))
    e[model.index("v_body"), 0] = -1.0 / model.sprung_mass_kg
    if len(names) > 1:
        # the coil current's effect on the valve (not on its own lag: that is measured)
        e[:, 1] = model.A[:, 0]
        e[0, 1] = 0.0
    return e


def disturbance_magnitudes(model: DesignModel) -> np.ndarray:
    """The conditioning magnitudes of ``model``'s disturbances (:func:`disturbances_of`)."""
    return np.array([DISTURBANCE_MAGNITUDE[k] for k in disturbances_of(model)])


def augmented(model: DesignModel, drift_s: float = DISTURBANCE_DRIFT_S):
    """``(A, B, G, C, qn_d, t_d)``: ``model`` with its k disturbances
    (:func:`disturbances_of`) as constant states driven by white noise (columns of ``G``
    after the road's), the measurements unchanged; ``qn_d`` the noises' intensities
    (magnitude^2 / ``drift_s``), ``t_d`` the magnitudes."""
    if isinstance(drift_s, (bool, str)) or not (np.isfinite(drift_s) and drift_s > 0):
        raise ValueError(f"disturbance drift_s must be finite and > 0 s, got {drift_s!r}")
    n, k = model.A.shape[0], len(disturbances_of(model))
    a = np.zeros((n + k, n + k))
    a[:n, :n] = model.A
    a[:n, n:] = disturbance_columns(model)
    b = np.vstack([model.B, np.zeros((k, 1))])
    g = np.zeros((n + k, 1 + k))
    g[:n, :1] = model.G
    g[n:, 1:] = np.eye(k)
    c = np.hstack([model.C, np.zeros((model.C.shape[0], k))])
    t_d = disturbance_magnitudes(model)
    return a, b, g, c, np.square(t_d) / drift_s, t_d


@dataclass(frozen=True)
class SteadyTarget:
    """The steady state and command that hold estimated disturbances at zero travel.

    ``target(d)`` for ``d`` (N, k) gives ``(x_ss (N, n), u_ss (N,))``, linear in ``d``
    (module docstring); the square system is solved once, in scaled units, and checked.
    """

    states_per_disturbance: np.ndarray  # (k, n): x_ss = d @ this
    command_per_disturbance: np.ndarray  # (k,): u_ss = d @ this

    @classmethod
    def of(cls, model: DesignModel, state_magnitudes: np.ndarray,
           command_magnitude: float, who: str = "offset-free target") -> SteadyTarget:  # fmt: skip
        n = model.A.shape[0]
        travel = model.C[1]
        m = np.zeros((n + 1, n + 1))
        m[:n, :n], m[:n, n:] = model.A, model.B
        m[n, :n] = travel
        scale = np.append(np.asarray(state_magnitudes, float), command_magnitude)
        ms = m * scale[None, :]  # the unknowns in their magnitudes
        rows = np.abs(ms).max(axis=1)
        ms /= rows[:, None]
        cond = np.linalg.cond(ms)
        if not np.isfinite(cond) or cond > 1e10:
            raise ValueError(f"{who}: no steady state holds the travel at zero under a "
                             f"load (condition number {cond:.3g} of the target's "
                             "equations)")  # fmt: skip
        e = disturbance_columns(model)
        rhs = np.zeros((n + 1, e.shape[1]))
        rhs[:n] = -e
        sol = np.linalg.solve(ms, rhs / rows[:, None]) * scale[:, None]
        resid = np.abs(m @ sol - rhs).max(axis=0)
        size = (np.abs(m) @ np.abs(sol) + np.abs(rhs)).max(axis=0)  # per disturbance
        if not np.all(resid <= 1e-9 * size):
            raise ValueError(f"{who}: the target's solve is inaccurate (residual {resid!r})")
        return cls(sol[:n].T.copy(), sol[n].copy())

    def target(self, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return d @ self.states_per_disturbance, d @ self.command_per_disturbance


#: For this long after an episode starts the target steers on the estimate itself, s: a
#: car that starts 25 % heavier than the design sinks to the bump stop within 0.6 s on class
#: D at 15 m/s (passive: all its runs end), and the low-passed estimate levels it too late
#: (mpc: 1 of 5 such runs ended with 1 s of warm-up or none, none with 2 or 4 s; on the
#: nominal car on ISO C at 20 m/s 2 s costs 0.6 % of ride index, 4 s 1.7 %;
#: docs/measured.md). A levelling ECU likewise levels fast at standstill and slowly on the
#: move
TARGET_WARM_S = 2.0


class LowpassedDisturbance:
    """The estimated disturbances through a first-order low-pass of ``tau_s`` (backward
    Euler at the control period ``dt_s``), one state per car, restarted from the estimate
    itself where an episode starts and following it for the first ``warm_s`` of the
    episode (:data:`TARGET_WARM_S`; module docstring)."""

    def __init__(self, tau_s: float, dt_s: float, warm_s: float = TARGET_WARM_S,
                 who: str = "controller") -> None:  # fmt: skip
        if isinstance(tau_s, (bool, str)) or not (np.isfinite(tau_s) and tau_s > 0):
            raise ValueError(f"{who}: target_lowpass_s must be finite and > 0 s, got {tau_s!r}")
        if isinstance(warm_s, (bool, str)) or not (np.isfinite(warm_s) and warm_s >= 0):
            raise ValueError(f"{who}: the target's warm_s must be finite and >= 0 s, got "
                             f"{warm_s!r}")  # fmt: skip
        self.tau_s, self.warm_s, self.dt_s = float(tau_s), float(warm_s), float(dt_s)
        self.alpha = dt_s / (tau_s + dt_s)
        self._d = np.zeros((0, 0))
        self._age_s = np.zeros(0)

    def __call__(self, d: np.ndarray, episode_start: np.ndarray) -> np.ndarray:
        if self._d.shape != d.shape:
            self._d, self._age_s = d.copy(), np.zeros(d.shape[0])
        self._age_s[episode_start] = 0.0
        self._d[episode_start] = d[episode_start]
        warming = (self._age_s < self.warm_s - 1e-9)[:, None]
        self._d = np.where(warming, d, self._d + self.alpha * (d - self._d))
        self._age_s += self.dt_s
        return self._d.copy()

    def reset(self) -> None:
        self._d, self._age_s = np.zeros((0, 0)), np.zeros(0)
