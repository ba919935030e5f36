"""Newton's method with backtracking, for the equilibria of the models."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from suspension.numerics.blas import one_blas_thread
from suspension.numerics.reference_solver import fd_jacobian


def newton_solve(
    residual: Callable[[np.ndarray], np.ndarray],
    x0: np.ndarray,
    scale: np.ndarray,
    *,
    max_iterations: int = 40,
    what: str = "equilibrium",
) -> np.ndarray:
    """Solve ``residual(x) = 0`` to ``max |residual| < 1``.

    The residual must be weighted so that 1 is the tolerance of each
    equation (a flow imbalance, a net force, a rate). The Jacobian is by
    central differences with steps following ``scale``; each Newton step is
    the least-squares (minimum-norm) solution of the linearised system, so
    that a free coordinate keeps its initial value, and is halved until the
    residual falls.

    Raises
    ------
    RuntimeError
        If it has not converged after ``max_iterations`` steps.
    """
    with one_blas_thread():  # the same last bits on every machine (suspension.numerics.blas)
        return _newton(residual, x0, scale, max_iterations, what)


def _newton(residual, x0, scale, max_iterations: int, what: str) -> np.ndarray:
    x = np.asarray(x0, dtype=float).copy()
    r = residual(x)
    for _ in range(max_iterations):
        if np.max(np.abs(r)) < 1.0:
            return x
        jac = fd_jacobian(lambda _t, u: residual(u), 0.0, x, scale)
        # Least squares: where the model leaves a coordinate free (the ride height
        # of a levelled car: any travel is at rest with the right amount of oil),
        # its column vanishes and the minimum-norm step keeps the guess's value.
        # Columns scaled by the states' typical sizes, so that the rank decision and
        # the minimum norm compare like with like.
        step = scale * np.linalg.lstsq(jac * scale, -r, rcond=1e-12)[0]
        for _ in range(30):
            x_new = x + step
            r_new = residual(x_new)
            if np.max(np.abs(r_new)) < np.max(np.abs(r)):
                break
            step *= 0.5
        x, r = x_new, r_new
    if np.max(np.abs(r)) < 1.0:
        return x
    worst = int(np.argmax(np.abs(r)))
    raise RuntimeError(
        f"{what} did not converge in {max_iterations} Newton steps: scaled residual "
        f"{np.max(np.abs(r)):.3g} in equation {worst}"
    )
