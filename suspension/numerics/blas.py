"""One BLAS thread for the solves whose last bits must not depend on the machine.

The last bits of a LAPACK solve depend on the BLAS library's thread count: the full
valve's static current, a Newton solve through ``lstsq``, moves by 5e-12 A between one and
two OpenBLAS threads (measured), and a car's run from a rest state that differs in its last
bits differs by up to 0.3 % in its ride index after 10 s (the valve's friction makes the
plant that sensitive). The equilibria (:func:`~suspension.numerics.newton.newton_solve`) and
the reference solves (:func:`~suspension.numerics.reference_solver.solve_stiff`) therefore
run with one BLAS thread, on every machine and in every process, whatever its history (a
cached rest state is the same wherever it was computed), and so does every benchmark run
(:mod:`suspension.execution`).
"""

from __future__ import annotations


def one_blas_thread():
    """A context in which numpy's BLAS and LAPACK run on one thread, in this process
    (threadpoolctl: numpy's thread count can otherwise be set only at start-up; about
    0.4 ms to enter)."""
    from threadpoolctl import threadpool_limits

    return threadpool_limits(limits=1, user_api="blas")
