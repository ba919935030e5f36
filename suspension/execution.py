"""One execution seam for long jobs: independent tasks, run here, on a process pool, or on Ray.

A long job (the ride-comfort scenarios x actuators, ...) is a list of :class:`Task`: the
importable name of a pure function (``"module:function"``) and its keyword arguments, its
result a value the caller merges. :func:`run_tasks` runs them and returns one
:class:`Outcome` per task, in the tasks' order, whatever the order they finished in:

- ``backend="local"`` (the default): one after the other in this process, as before;
  ``workers=N`` (> 1): on a pool of N worker processes on this machine;
- ``backend="ray"``: as Ray tasks (the optional extra ``pip install -e ".[ray]"``), on the
  cluster at ``ray_address`` or, without one, a local cluster started on this machine with
  ``workers`` CPUs (all of them by default). Each task takes one CPU and runs with one numba
  thread (``NUMBA_NUM_THREADS=1`` in the workers' environment), so that two tasks fill two
  cores, and with one BLAS thread, as every run is done wherever it runs
  (:func:`one_blas_thread`: LAPACK's last bits depend on it); a worker imports the project
  once and keeps its compiled
  kernels and identified models for the tasks after (numba's cache on disk, the models' in
  memory).

A task whose worker dies or that raises is retried once (Ray: ``max_retries=1`` with
``retry_exceptions``; the pool: resubmitted once); if it fails again its outcome carries
the error, never a silently missing result. Ctrl-C cancels the tasks still running (Ray:
``ray.cancel(force=True)``) and re-raises. Nothing here imports Ray unless the Ray backend
is asked for; without it installed, that says how to install it.
"""

from __future__ import annotations

import argparse
import importlib
import os
import traceback
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

from suspension.numerics.blas import one_blas_thread

BACKENDS = ("local", "ray")
#: How often a failed task is run again before its outcome is the error.
RETRIES = 1
#: The environment each worker runs with: one numba, OpenMP and BLAS thread per task (a task
#: per CPU; OpenBLAS's idle threads spin, and two workers of two threads each on two cores
#: ran the standard suite 1.5x slower, measured).
WORKER_ENV = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
              "MKL_NUM_THREADS": "1"}  # fmt: skip


def worker_env() -> dict[str, str]:
    """The environment of a task's worker: :data:`WORKER_ENV`."""
    return dict(WORKER_ENV)


RAY_MISSING = ('--backend ray needs Ray, an optional extra: pip install -e ".[ray]" '
               "(or pip install ray)")  # fmt: skip


@dataclass(frozen=True)
class Task:
    """One independent piece of a job: ``fn`` (``"module:function"``) called with ``kwargs``.

    The function must be importable by a worker and a pure function of its arguments
    (configuration, seeds): the same task gives the same result wherever it runs.
    ``label`` names it in progress and errors.
    """

    fn: str
    kwargs: dict = field(default_factory=dict)
    label: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.fn, str) or ":" not in self.fn:
            raise ValueError(f"Task.fn must be 'module:function', got {self.fn!r}")


@dataclass
class Outcome:
    """A task's result (``value``) or, after its retry failed too, its ``error`` (text)."""

    task: Task
    value: Any = None
    error: str | None = None
    attempts: int = 1

    @property
    def ok(self) -> bool:
        return self.error is None

    @property
    def reason(self) -> str:
        """The error's last line (the exception and its message), "" if the task ran."""
        return "" if self.error is None else self.error.strip().splitlines()[-1]


def resolve_fn(name: str) -> Callable:
    """The function named ``"module:function"``."""
    module, _, attr = name.partition(":")
    return getattr(importlib.import_module(module), attr)


def call(fn: str, kwargs: dict) -> Any:
    """Run one task's function (what every backend's worker runs), with one BLAS thread
    (:func:`one_blas_thread`: the same bits wherever it runs)."""
    with one_blas_thread():
        return resolve_fn(fn)(**kwargs)


def _checked(backend: str, workers: int | None) -> None:
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or workers < 1):  # fmt: skip
        raise ValueError(f"workers must be an integer >= 1, got {workers!r}")


def run_tasks(tasks: list[Task], backend: str = "local", workers: int | None = None,
              ray_address: str | None = None,
              on_done: Callable[[int, Outcome], None] | None = None) -> list[Outcome]:  # fmt: skip
    """Run ``tasks`` on ``backend`` (module docstring); their outcomes in the tasks' order.

    ``on_done(index, outcome)`` is called as each task finishes (a progress bar's feed).
    """
    _checked(backend, workers)
    if backend == "ray":
        return _run_ray(tasks, workers, ray_address, on_done)
    if workers is not None and workers > 1:
        return _run_pool(tasks, workers, on_done)
    out = []
    for i, t in enumerate(tasks):
        o = _attempt_here(t)
        out.append(o)
        if on_done:
            on_done(i, o)
    return out


def _attempt_here(t: Task) -> Outcome:
    """Run ``t`` in this process, once more if it raises."""
    error = ""
    for attempt in range(1, RETRIES + 2):
        try:
            return Outcome(t, call(t.fn, t.kwargs), attempts=attempt)
        except KeyboardInterrupt:
            raise
        except Exception:  # a task's failure is its outcome, not the job's end
            error = traceback.format_exc(limit=8)
    return Outcome(t, error=error, attempts=RETRIES + 1)


def _run_pool(tasks: list[Task], workers: int,
              on_done: Callable[[int, Outcome], None] | None) -> list[Outcome]:  # fmt: skip
    """The tasks on a pool of ``workers`` processes (spawned: no state leaks in)."""
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, wait
    from concurrent.futures.process import BrokenProcessPool

    out: list[Outcome | None] = [None] * len(tasks)
    attempts = [0] * len(tasks)
    pending = list(range(len(tasks)))
    while pending:
        with ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn"),
                                 initializer=_pool_init,
                                 initargs=(worker_env(),)) as pool:  # fmt: skip
            futures = {}
            for i in pending:
                attempts[i] += 1
                futures[pool.submit(call, tasks[i].fn, tasks[i].kwargs)] = i
            pending = []
            try:
                for f in wait(futures).done:
                    i = futures[f]
                    try:
                        out[i] = Outcome(tasks[i], f.result(), attempts=attempts[i])
                    except (Exception, BrokenProcessPool):
                        if attempts[i] <= RETRIES:
                            pending.append(i)
                            continue
                        out[i] = Outcome(tasks[i], error=traceback.format_exc(limit=8),
                                         attempts=attempts[i])  # fmt: skip
                    if on_done:
                        on_done(i, out[i])
            except KeyboardInterrupt:
                pool.shutdown(wait=False, cancel_futures=True)
                raise
    return [o for o in out if o is not None]


def _pool_init(env: dict[str, str]) -> None:
    os.environ.update(env)


@contextmanager
def ray_session(workers: int | None = None, address: str | None = None) -> Iterator[Any]:
    """Ray, connected: to the cluster at ``address``, or a local cluster of ``workers`` CPUs
    (all of them by default) started here and shut down on leaving; the ``ray`` module.
    Already connected (``ray.init`` called by the caller), it is used as it is. Workers get
    :data:`WORKER_ENV`. RuntimeError saying how to install Ray when it is not."""
    try:
        import ray
    except ImportError:
        raise RuntimeError(RAY_MISSING) from None
    started = False
    if not ray.is_initialized():
        kw: dict[str, Any] = {"runtime_env": {"env_vars": worker_env()},
                              "include_dashboard": False, "log_to_driver": False}  # fmt: skip
        if address:
            kw["address"] = address
        elif workers:
            kw["num_cpus"] = workers
        ray.init(**kw)
        started = True
    try:
        yield ray
    finally:
        if started:
            ray.shutdown()


def _run_ray(tasks: list[Task], workers: int | None, address: str | None,
             on_done: Callable[[int, Outcome], None] | None) -> list[Outcome]:  # fmt: skip
    """The tasks as Ray tasks (module docstring)."""
    with ray_session(workers, address) as ray:
        remote = ray.remote(num_cpus=1, max_retries=RETRIES, retry_exceptions=True)(call)
        refs = {remote.remote(t.fn, t.kwargs): i for i, t in enumerate(tasks)}
        out: list[Outcome | None] = [None] * len(tasks)
        left = list(refs)
        try:
            while left:
                done, left = ray.wait(left, num_returns=1)
                for ref in done:
                    i = refs[ref]
                    try:
                        out[i] = Outcome(tasks[i], ray.get(ref))
                    except Exception as e:  # the retry failed too: the outcome is the error
                        out[i] = Outcome(tasks[i], error=f"{type(e).__name__}: {e}",
                                         attempts=RETRIES + 1)  # fmt: skip
                    if on_done:
                        on_done(i, out[i])
        except KeyboardInterrupt:
            for ref in left:
                ray.cancel(ref, force=True)
            raise
    return [o for o in out if o is not None]


# --- the command line every long job shares -------------------------------------------------


def add_backend_args(ap: argparse.ArgumentParser, what: str = "the tasks") -> None:
    """``--backend local|ray``, ``--workers N`` and ``--ray-address ADDR`` on ``ap``."""
    ap.add_argument("--backend", choices=BACKENDS, default="local",
                    help=f"where {what} run (suspension/execution.py): local (default: this "
                         "process, or --workers N processes) or ray (a local Ray cluster, or "
                         "the one at --ray-address; pip install -e \".[ray]\")")  # fmt: skip
    ap.add_argument(
        "--workers",
        type=int,
        default=None,
        help="local: a pool of N worker processes; ray: the local cluster's CPUs",
    )
    ap.add_argument(
        "--ray-address",
        default=None,
        help="join the Ray cluster at this address (ray start --head prints it)",
    )


def check_backend_args(ap: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """``ap.error`` on a ``--workers`` below 1, or ``--backend ray`` without Ray installed
    (saying how to install it); ``--ray-address`` only with ``--backend ray``."""
    if args.workers is not None and args.workers < 1:
        ap.error(f"--workers must be at least 1, got {args.workers}")
    if args.ray_address is not None and args.backend != "ray":
        ap.error("--ray-address joins a Ray cluster: give --backend ray with it")
    if args.backend == "ray":
        try:
            import ray  # noqa: F401
        except ImportError:
            ap.error(RAY_MISSING)


def die_once(marker: str, value: Any) -> Any:
    """A failure drill for the seam's tests: the first call (no file at ``marker``) creates
    the file and kills its own worker process; the retry returns ``value``."""
    if not os.path.exists(marker):
        with open(marker, "w") as f:
            f.write(str(os.getpid()))
        os._exit(1)
    return value
