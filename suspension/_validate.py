"""Validation of parameters where they enter.

Every check raises :class:`ValueError` whose message names the parameter and
the range it must lie in, so that a wrong value is found where it was typed,
not as a NaN a thousand integrator steps later.
"""

from __future__ import annotations

import math
from dataclasses import fields
from typing import Any

import numpy as np


def finite(name: str, value: float) -> float:
    """Return ``value`` as float if it is a finite real number, else raise naming ``name``.

    A bool or a string is not taken for a number (``"400"`` and ``True`` are refused).
    """
    if isinstance(value, (bool, np.bool_, str, bytes)):
        raise ValueError(f"{name} must be a real number, got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return v


def positive(name: str, value: float) -> float:
    """Require a finite value > 0."""
    v = finite(name, value)
    if v <= 0.0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    return v


def non_negative(name: str, value: float) -> float:
    """Require a finite value >= 0."""
    v = finite(name, value)
    if v < 0.0:
        raise ValueError(f"{name} must be >= 0, got {value!r}")
    return v


def in_range(
    name: str, value: float, lo: float, hi: float, lo_open: bool = False, hi_open: bool = False
) -> float:
    """Require ``lo <= value <= hi`` (either end open on request)."""
    v = finite(name, value)
    too_low = v <= lo if lo_open else v < lo
    too_high = v >= hi if hi_open else v > hi
    if too_low or too_high:
        lb = "(" if lo_open else "["
        rb = ")" if hi_open else "]"
        raise ValueError(f"{name} must lie in {lb}{lo:g}, {hi:g}{rb}, got {value!r}")
    return v


def one_of(name: str, value: Any, choices: tuple) -> Any:
    """``value`` if it is one of ``choices``, else ValueError naming ``name`` and them."""
    if not isinstance(value, str) or value not in choices:
        raise ValueError(f"{name} must be one of {choices}, got {value!r}")
    return value


def check_dataclass(obj: Any, rules: dict[str, tuple]) -> None:
    """Apply ``rules`` (field -> (checker, *args)) to a dataclass instance.

    Every field must have a rule: a field added without one is a programming
    error caught by the tests, not an unchecked parameter.
    """
    names = {f.name for f in fields(obj)}
    missing = names - rules.keys()
    if missing:
        raise TypeError(f"{type(obj).__name__}: no validation rule for {sorted(missing)}")
    prefix = type(obj).__name__
    for name, (checker, *args) in rules.items():
        checker(f"{prefix}.{name}", getattr(obj, name), *args)


def signal(name: str, x: Any) -> np.ndarray:
    """A 1-D float array of at least two finite samples, or ValueError naming ``name``."""
    a = np.asarray(x, dtype=float)
    if a.ndim != 1 or a.size < 2:
        raise ValueError(f"{name} must be a 1-D array of at least 2 samples, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} contains NaN or infinite values")
    return a
