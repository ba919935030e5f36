"""LU factorisation of the step matrix on its fixed sparsity pattern.

The plant's Jacobian is sparse (about a fifth of its 19 x 19 entries can be
nonzero) and its pattern does not change: which state drives which rate is
fixed by the physics. The step matrix ``W = I - gamma h J`` has the same
pattern plus the diagonal. So the elimination is planned once, in Python
(:func:`plan_elimination`: which rows each pivot touches and which columns,
fill-in included), and carried out in the kernel (:func:`sparse_lu_factor`,
:func:`sparse_lu_solve`) on a dense array, touching only the planned
entries.

No pivoting: ``W`` of a passive, dissipative plant at a small step is close to
the identity in the sense that matters (every diagonal entry is at least one
plus a damping term, and the couplings of a position to its velocity enter
with the step squared), and the kernel checks each pivot: if one is smaller
than :data:`MIN_PIVOT` in magnitude it reports failure, and the caller falls
back to the dense factorisation with partial pivoting.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

#: A pivot smaller than this in magnitude hands the step to dense pivoted LU.
MIN_PIVOT = 1e-6


class EliminationPlan(NamedTuple):
    """Index arrays of a no-pivot elimination on a fixed pattern.

    For pivot ``k``: rows ``lower_rows[lower_ptr[k]:lower_ptr[k+1]]`` (below
    the diagonal, nonzero in column ``k``) and columns
    ``upper_cols[upper_ptr[k]:upper_ptr[k+1]]`` (right of the diagonal,
    nonzero in row ``k``), both after fill-in. The same arrays drive the
    triangular solves: ``L[i, k]`` for ``i`` in ``lower_rows`` of ``k``, and
    ``U[k, j]`` for ``j`` in ``upper_cols`` of ``k``.
    """

    lower_ptr: np.ndarray
    lower_rows: np.ndarray
    upper_ptr: np.ndarray
    upper_cols: np.ndarray

    @property
    def n_multiply_adds(self) -> int:
        """Multiply-adds of one factorisation."""
        lo = np.diff(self.lower_ptr)
        up = np.diff(self.upper_ptr)
        return int(np.sum(lo * up))


def plan_elimination(pattern: np.ndarray) -> EliminationPlan:
    """Plan Gaussian elimination without pivoting on a structural pattern.

    Parameters
    ----------
    pattern : ndarray of bool, shape (n, n)
        True where the matrix may be nonzero. The diagonal is added.

    Returns
    -------
    EliminationPlan
        The rows and columns each pivot touches, fill-in included.
    """
    s = np.array(pattern, dtype=bool)
    if s.ndim != 2 or s.shape[0] != s.shape[1]:
        raise ValueError(f"pattern must be a square matrix, got shape {s.shape}")
    n = s.shape[0]
    s |= np.eye(n, dtype=bool)
    lower_ptr, lower_rows, upper_ptr, upper_cols = [0], [], [0], []
    for k in range(n):
        rows = [i for i in range(k + 1, n) if s[i, k]]
        cols = [j for j in range(k + 1, n) if s[k, j]]
        for i in rows:
            for j in cols:
                s[i, j] = True  # fill-in
        lower_rows += rows
        upper_cols += cols
        lower_ptr.append(len(lower_rows))
        upper_ptr.append(len(upper_cols))
    as_int = lambda a: np.array(a, dtype=np.int64)  # noqa: E731
    return EliminationPlan(
        as_int(lower_ptr), as_int(lower_rows), as_int(upper_ptr), as_int(upper_cols)
    )


@njit(cache=True)
def sparse_lu_factor(
    a: np.ndarray,
    lower_ptr: np.ndarray,
    lower_rows: np.ndarray,
    upper_ptr: np.ndarray,
    upper_cols: np.ndarray,
) -> bool:
    """In-place LU of ``a`` (unit lower L below, U on and above the diagonal) on a plan.

    Returns False, leaving ``a`` half factored, if a pivot is smaller than
    :data:`MIN_PIVOT` in magnitude.
    """
    n = a.shape[0]
    for k in range(n):
        piv = a[k, k]
        if not abs(piv) >= MIN_PIVOT:  # also catches NaN
            return False
        inv = 1.0 / piv
        for r in range(lower_ptr[k], lower_ptr[k + 1]):
            i = lower_rows[r]
            f = a[i, k] * inv
            a[i, k] = f
            for c in range(upper_ptr[k], upper_ptr[k + 1]):
                j = upper_cols[c]
                a[i, j] -= f * a[k, j]
    return True


@njit(cache=True)
def sparse_lu_solve(
    lu: np.ndarray,
    lower_ptr: np.ndarray,
    lower_rows: np.ndarray,
    upper_ptr: np.ndarray,
    upper_cols: np.ndarray,
    b: np.ndarray,
) -> None:
    """Solve ``A x = b`` in place in ``b`` from :func:`sparse_lu_factor`'s result."""
    n = lu.shape[0]
    for k in range(n):  # forward: column-oriented with L
        bk = b[k]
        if bk != 0.0:
            for r in range(lower_ptr[k], lower_ptr[k + 1]):
                i = lower_rows[r]
                b[i] -= lu[i, k] * bk
    for k in range(n - 1, -1, -1):  # backward: row-oriented with U
        s = b[k]
        for c in range(upper_ptr[k], upper_ptr[k + 1]):
            j = upper_cols[c]
            s -= lu[k, j] * b[j]
        b[k] = s / lu[k, k]
