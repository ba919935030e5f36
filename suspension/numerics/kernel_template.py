"""Compile one generic kernel per model, with the model's functions bound in, cached on disk.

A generic stepper (:mod:`~suspension.numerics.rk4`, :mod:`~suspension.numerics.ros2`) is written
once, as plain Python functions that call the model's functions by global name
(``rhs``, ``jac``, ``project``, ...). :func:`instantiate` makes, for one model,
a copy of each such function whose globals hold that model's compiled
functions, renames it after the model, and compiles it with numba. The model's
functions are then called directly (numba inlines and optimises across them;
nothing is converted per call), and numba's on-disk cache keeps each model's
copy apart (its name is part of the cache entry's name), keyed on the modules of the
templates and of the bound functions and on the bound constants
(:mod:`suspension._kernel_cache`).

Why not first-class functions (``numba.types.FunctionType`` arguments): every
call from Python then converts each function argument and every call inside
goes through a C wrapper, which cost more than a control period's work for one
car (the README gives the measured figures). Why not closures: numba does not
reuse their cached code across processes.
"""

from __future__ import annotations

import hashlib
import types as pytypes
from collections.abc import Callable

import numpy as np
from numba import njit, prange

from suspension._kernel_cache import KEY_GLOBAL
from suspension.numerics.kernel_status import STATUS_CODE, STATUS_OK


def _dependencies(templates: list[Callable], bindings: dict) -> tuple[tuple[str, ...], str]:
    """What a kernel is built from, for its cache key (:mod:`suspension._kernel_cache`): the
    modules of its templates and bound functions, and a digest of its bound constants
    (numba freezes global arrays into the compiled code)."""
    modules = {fn.__module__ for fn in templates}
    h = hashlib.sha1()
    for name in sorted(bindings):
        value = bindings[name]
        func = getattr(value, "py_func", value)
        if callable(func) and hasattr(func, "__module__"):
            modules.add(func.__module__)
            modules.update(getattr(func, "__globals__", {}).get(KEY_GLOBAL, ((), ""))[0])
        else:
            arr = np.asarray(value)
            h.update(name.encode() + str(arr.dtype).encode() + str(arr.shape).encode())
            h.update(arr.tobytes())
    return tuple(sorted(modules)), h.hexdigest()[:16]


def instantiate(
    templates: list[Callable], bindings: dict, tag: str, parallel: frozenset[str] = frozenset()
) -> dict[str, object]:
    """Compile copies of ``templates`` with ``bindings`` among their globals; by template name.

    Parameters
    ----------
    templates : list of functions
        The generic functions, in any order; each may call the others and the
        bound names by their global names (the template's ``_name`` is bound
        as ``name`` is: a leading underscore is dropped).
    bindings : dict
        Global name -> object (the model's compiled functions, its constant arrays).
    tag : str
        The model's name, a Python identifier: each copy is named
        ``<template name>__<tag>`` (numba's cache entries are named after it).
    parallel : set of str
        Names of the templates to compile with ``parallel=True``.
    """
    if not tag.isidentifier():
        raise ValueError(f"tag must be a Python identifier, got {tag!r}")
    namespace: dict = {}
    for fn in templates:  # each template sees its own module's names
        namespace.update(fn.__globals__)
    namespace.update(bindings)
    namespace[KEY_GLOBAL] = _dependencies(templates, bindings)
    out: dict[str, object] = {}
    for fn in templates:
        name = f"{fn.__name__.lstrip('_')}__{tag}"
        code = fn.__code__.replace(co_name=name, co_qualname=name)
        copy = pytypes.FunctionType(code, namespace, name, fn.__defaults__)
        copy.__doc__ = fn.__doc__
        key = fn.__name__.lstrip("_")
        out[key] = njit(cache=True, parallel=key in parallel)(copy)
        namespace[key] = out[key]  # the other copies call this one
    return out


# --- templates shared by every stepper: the loop over cars around ``rollout_one`` -------


def _rollout_batch(y, command, road_m, road_rate_m_s, p, h, t0, status) -> None:
    """Every OK car, over numba's threads (``rollout_one`` bound per stepper and model)."""
    for b in prange(y.shape[0]):
        if status[b, STATUS_CODE] == STATUS_OK:
            rollout_one(  # noqa: F821
                y[b], command[b], road_m[b], road_rate_m_s[b], p[b], h, t0[b], status[b]
            )


def _rollout_serial(y, command, road_m, road_rate_m_s, p, h, t0, status) -> None:
    """Every OK car, on the calling thread."""
    for b in range(y.shape[0]):
        if status[b, STATUS_CODE] == STATUS_OK:
            rollout_one(  # noqa: F821
                y[b], command[b], road_m[b], road_rate_m_s[b], p[b], h, t0[b], status[b]
            )


#: The loops over cars: add to a stepper's templates; they call its ``rollout_one``.
ROLLOUT_LOOPS = [_rollout_batch, _rollout_serial]
#: Of those, the one compiled with ``parallel=True``.
PARALLEL_LOOP = frozenset({"rollout_batch"})
