"""Well-posed, scaled and checked design solves: Riccati equations and their results.

The design models (:mod:`~controllers.design_model`) are in raw SI units: a gas
volume of 1e-5 m^3 beside a pressure error of 1e5 Pa puts entries from 1e-10 to
4e8 in one matrix, and the valve's travel is a neutral mode (a pressure valve
holds no height: the travel appears in no equation, an eigenvalue at 0 that the
road does not excite). At that scale and with that mode, whether a Riccati or
H-infinity solver returns a result, and which, is a matter of the linear-algebra
library's rounding (a fresh install failed ``control.lqe`` at 2 ms where another
machine passed it). So every design here

1. works in **scaled states** ``x = T x~`` (``T`` the diagonal of the states'
   physical magnitudes, :func:`state_scales`, independent of the control period),
   inputs over their references and outputs over theirs, so that the matrices'
   entries are of order one;
2. has a **well-posed noise model**: the Kalman filter's process noise includes a
   small disturbance of every state (:data:`STATE_DISTURBANCE`, in units of the
   state's magnitude), so that no mode (the neutral travel mode) is one the noise
   cannot reach, which the Riccati equation's stabilising solution needs;
3. **checks what it returns where it is made** (:func:`checked_stable`,
   :func:`checked_covariance`): gains finite, the closed loop stable, the
   covariance symmetric positive (semi-)definite; a failure raises :class:`DesignError`
   naming the controller and the check.
"""

from __future__ import annotations

import numpy as np
from scipy import linalg

#: Physical magnitudes of the design models' states (design_model.STATES and FORCE_STATES;
#: the unit is the state's own): what one scaled unit of each stands for.
STATE_MAGNITUDE = {
    "dI": 0.1,  # A: an eighth of the valve's current range
    "dF": 1.0e3,  # N: a quarter of the static load
    "e": 1.0e5,  # Pa: a typical pressure error of the spool's regulation
    "dV_gas": 1.0e-5,  # m^3: the piston area (about 1e-3 m^2) times 10 mm of travel
    "travel": 0.01,  # m
    "v_body": 0.1,  # m/s
    "tyre_defl": 2.0e-3,  # m: about 400 N of dynamic tyre load
    "v_wheel": 0.3,  # m/s
}
#: The regularising process noise of every state in the Kalman filter, as a two-sided
#: intensity in (state magnitude)^2 per s: 1e-6 of a magnitude squared per second, far
#: below what the road drives (module docstring, point 2).
STATE_DISTURBANCE = 1.0e-6


class DesignError(RuntimeError):
    """A design solve that failed one of its checks; the message names the controller."""


def state_scales(states: tuple[str, ...]) -> np.ndarray:
    """The magnitudes of :data:`STATE_MAGNITUDE` for ``states``, in order."""
    unknown = [s for s in states if s not in STATE_MAGNITUDE]
    if unknown:
        raise ValueError(f"no physical magnitude for the design states {unknown}; add them to "
                         "controllers.conditioning.STATE_MAGNITUDE")  # fmt: skip
    return np.array([STATE_MAGNITUDE[s] for s in states])


def filter_scales(a: np.ndarray, b: np.ndarray, input_scale: float) -> np.ndarray:
    """RMS of a stable filter's states under white input of unit intensity times ``input_scale``."""
    x = linalg.solve_continuous_lyapunov(a, -b @ b.T)
    return np.sqrt(np.clip(np.diag(x), 1e-300, None)) * input_scale


def _finite(who: str, what: str, arr: np.ndarray) -> np.ndarray:
    arr = np.asarray(arr, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise DesignError(f"{who}: {what} is not finite")
    return arr


def checked_covariance(who: str, p: np.ndarray, what: str = "the Riccati solution",
                       definite: bool = False) -> np.ndarray:  # fmt: skip
    """``p`` if finite, symmetric and positive semi-definite (to rounding; ``definite``:
    positive definite), else DesignError."""
    p = _finite(who, what, p)
    scale = max(float(np.max(np.abs(p))), 1e-300)
    if np.max(np.abs(p - p.T)) > 1e-6 * scale:
        raise DesignError(f"{who}: {what} is not symmetric")
    lam = np.linalg.eigvalsh(0.5 * (p + p.T))
    if lam.min() < -1e-8 * scale or (definite and lam.min() <= 0.0):
        kind = "definite" if definite else "semi-definite"
        raise DesignError(f"{who}: {what} is not positive {kind} "
                          f"(eigenvalue {lam.min():.3g} of largest {scale:.3g})")  # fmt: skip
    return p


def checked_stable(who: str, a_closed: np.ndarray, discrete: bool, what: str) -> np.ndarray:
    """The eigenvalues of ``a_closed``, which must lie inside the unit circle (``discrete``) or in
    the open left half-plane; DesignError otherwise."""
    lam = np.linalg.eigvals(_finite(who, what, a_closed))
    worst = np.max(np.abs(lam)) if discrete else np.max(lam.real)
    if (discrete and worst >= 1.0) or (not discrete and worst >= 0.0):
        where = "spectral radius" if discrete else "largest real part"
        raise DesignError(f"{who}: {what} is not stable ({where} {worst:.6g})")
    return lam


def scale_system(t: np.ndarray, a: np.ndarray, *inputs: np.ndarray) -> tuple[np.ndarray, ...]:
    """``x = diag(t) x~``: ``(T^-1 A T, T^-1 B1, T^-1 B2, ...)``."""
    out = [a * t[None, :] / t[:, None]]
    out += [b / t[:, None] for b in inputs]
    return tuple(out)


def zoh(a: np.ndarray, b: np.ndarray, dt: float, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Zero-order-hold discretisation of ``dx/dt = A x + B u`` over ``dt`` s, computed in scaled
    states ``x = diag(t) x~`` (the matrix exponential of a matrix of order-one entries)."""
    a_s, b_s = scale_system(t, a, b)
    n, m = b_s.shape
    e = linalg.expm(np.block([[a_s, b_s], [np.zeros((m, n + m))]]) * dt)
    ad_s, bd_s = e[:n, :n], e[:n, n:]
    return ad_s * t[:, None] / t[None, :], bd_s * t[:, None]


def lq_gain(who: str, a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray,
            t: np.ndarray, u_scale: float,
            discrete: bool) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """The LQ state-feedback gain ``K`` (``u = -K x``) and the closed loop's eigenvalues.

    Solved in scaled coordinates ``x = T x~``, ``u = u_scale u~`` (module docstring), the
    Riccati solution and the closed loop checked; ``K`` is returned in the raw units.
    """
    a_s, b_s = scale_system(t, a, b)
    b_s = b_s * u_scale
    q_s = q * t[:, None] * t[None, :]
    r_s = np.atleast_2d(r) * u_scale**2
    try:
        if discrete:
            p = linalg.solve_discrete_are(a_s, b_s, q_s, r_s)
            k_s = np.linalg.solve(r_s + b_s.T @ p @ b_s, b_s.T @ p @ a_s)
        else:
            p = linalg.solve_continuous_are(a_s, b_s, q_s, r_s)
            k_s = np.linalg.solve(r_s, b_s.T @ p)
    except (np.linalg.LinAlgError, ValueError) as e:
        raise DesignError(
            f"{who}: the LQ Riccati equation has no stabilising solution ({e})"
        ) from e
    checked_covariance(who, p, "the LQ Riccati solution")
    k_s = _finite(who, "the LQ gain", k_s)
    lam = checked_stable(who, a_s - b_s @ k_s, discrete, "the LQ closed loop")
    return k_s * u_scale / t[None, :], lam


def kalman_gain(who: str, a: np.ndarray, g: np.ndarray, c: np.ndarray, qn: np.ndarray,
                rn: np.ndarray, t: np.ndarray, y_scale: np.ndarray) -> np.ndarray:  # fmt: skip
    """The steady-state Kalman gain ``L`` of ``dx/dt = A x + G w``, ``y = C x + v``.

    ``qn`` (of ``w``) and ``rn`` (of ``v``) are continuous intensities; every state also
    receives :data:`STATE_DISTURBANCE` (module docstring, point 2). Solved in scaled states
    and measurements (``y = diag(y_scale) y~``), the error covariance and the filter's
    own dynamics ``A - L C`` checked; ``L`` is returned in the raw units.
    """
    a_s, g_s = scale_system(t, a, g)
    c_s = c * t[None, :] / y_scale[:, None]
    r_s = rn / y_scale[:, None] / y_scale[None, :]
    w_s = g_s @ qn @ g_s.T + STATE_DISTURBANCE * np.eye(a.shape[0])
    try:
        p = linalg.solve_continuous_are(a_s.T, c_s.T, w_s, r_s)
    except (np.linalg.LinAlgError, ValueError) as e:
        raise DesignError(f"{who}: the Kalman filter's Riccati equation has no stabilising "
                          f"solution ({e})") from e  # fmt: skip
    checked_covariance(who, p, "the Kalman filter's error covariance", definite=True)
    l_s = _finite(who, "the Kalman gain", np.linalg.solve(r_s, c_s @ p).T)
    checked_stable(who, a_s - l_s @ c_s, False, "the Kalman filter")
    return l_s * t[:, None] / y_scale[None, :]
