"""Reference solutions with scipy's stiff integrators.

This is the slow, trusted path: an implicit Runge-Kutta (Radau IIA, order 5)
or BDF method with error control and a Jacobian, calling the same compiled
right-hand sides as every other integrator in the project. It is what
faster integrators are checked against.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence

import numpy as np
from scipy.integrate import solve_ivp

from suspension.numerics.blas import one_blas_thread

RhsFn = Callable[[float, np.ndarray], np.ndarray]


def fd_jacobian(fun: RhsFn, t: float, y: np.ndarray, scale: np.ndarray, step: float = 1e-6,
                relative: bool = True) -> np.ndarray:  # fmt: skip
    """Central-difference Jacobian ``d fun / d y``.

    The step of state ``j`` is ``step max(|y_j|, scale_j)`` (``relative``), so that
    states of very different magnitude (metres of micrometres, pascals of
    megapascals) are each perturbed in proportion to their own size; or
    ``step scale_j`` when not ``relative`` (a linearisation about an equilibrium).
    """
    n = y.size
    jac = np.empty((n, n))
    yp = y.copy()
    for j in range(n):
        h = step * (max(abs(y[j]), scale[j]) if relative else scale[j])
        yp[j] = y[j] + h
        fp = fun(t, yp)
        yp[j] = y[j] - h
        fm = fun(t, yp)
        yp[j] = y[j]
        jac[:, j] = (fp - fm) / (2.0 * h)
    return jac


def solve_stiff(
    fun: RhsFn,
    y0: np.ndarray,
    t_eval: np.ndarray,
    scale: np.ndarray,
    *,
    breakpoints: Sequence[float] = (),
    rtol: float = 1e-6,
    atol_fraction: float = 1e-4,
    method: str = "Radau",
    jac: Callable[[float, np.ndarray], np.ndarray] | None = None,
    max_step: float = np.inf,
) -> np.ndarray:
    """Integrate ``dy/dt = fun(t, y)`` and return the states at ``t_eval``.

    Parameters
    ----------
    fun : callable
        Right-hand side ``fun(t, y) -> dy/dt``.
    y0 : ndarray
        State at ``t_eval[0]``.
    t_eval : ndarray
        Increasing output times, s.
    scale : ndarray
        Typical magnitude of each state; the absolute tolerance is
        ``atol_fraction * scale`` and the finite-difference step follows it.
    breakpoints : sequence of float
        Times where the input is discontinuous (a current step): the
        integration is restarted there instead of stepping across.
    rtol, atol_fraction, method, max_step
        Passed to :func:`scipy.integrate.solve_ivp`.
    jac : callable, optional
        Jacobian ``jac(t, y)``; central differences of ``fun`` by default.

    Returns
    -------
    ndarray, shape (n_states, len(t_eval))

    Raises
    ------
    RuntimeError
        If the solver fails or the solution leaves the finite numbers.
    """
    t_eval = np.asarray(t_eval, dtype=float)
    if jac is None:

        def jac(t: float, y: np.ndarray) -> np.ndarray:
            return fd_jacobian(fun, t, y, scale)

    atol = atol_fraction * np.asarray(scale, dtype=float)
    edges = [t_eval[0], *sorted(b for b in breakpoints if t_eval[0] < b < t_eval[-1]), t_eval[-1]]
    out = np.empty((y0.size, t_eval.size))
    y = np.asarray(y0, dtype=float).copy()
    for k, (ta, tb) in enumerate(itertools.pairwise(edges)):
        last = k == len(edges) - 2
        mask = (t_eval >= ta) & ((t_eval <= tb) if last else (t_eval < tb))
        with one_blas_thread():  # the same last bits on every machine (numerics.blas)
            sol = solve_ivp(
                fun,
                (ta, tb),
                y,
                method=method,
                jac=jac,
                rtol=rtol,
                atol=atol,
                dense_output=True,
                max_step=max_step,
            )
        if sol.status != 0:
            raise RuntimeError(f"reference solve failed on [{ta}, {tb}] s: {sol.message}")
        if mask.any():
            out[:, mask] = sol.sol(t_eval[mask])
        y = sol.y[:, -1]
    if not np.all(np.isfinite(out)):
        raise RuntimeError("reference solve produced non-finite states")
    return out
