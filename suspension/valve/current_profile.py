"""Solenoid current commands as piecewise-linear schedules."""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from suspension import _validate as v
from suspension.valve.params import SolenoidParams


@dataclass(frozen=True)
class CurrentProfile:
    """A piecewise-linear current command ``i(t)``, held constant outside its knots.

    A step is two knots at the same time: the value before and the value after.
    The knots are the breakpoints at which a reference solve restarts.

    Parameters
    ----------
    times_s : sequence of float
        Non-decreasing knot times, s.
    currents_A : sequence of float
        Current at each knot, A.
    """

    times_s: tuple[float, ...]
    currents_A: tuple[float, ...]

    def __post_init__(self) -> None:
        t = tuple(v.finite(f"CurrentProfile.times_s[{k}]", x) for k, x in enumerate(self.times_s))
        c = tuple(
            v.finite(f"CurrentProfile.currents_A[{k}]", x) for k, x in enumerate(self.currents_A)
        )
        if len(t) != len(c) or len(t) == 0:
            raise ValueError(
                "CurrentProfile.times_s and currents_A must be non-empty and of equal length, "
                f"got {len(t)} and {len(c)}"
            )
        if any(b < a for a, b in itertools.pairwise(t)):
            raise ValueError("CurrentProfile.times_s must be non-decreasing")
        object.__setattr__(self, "times_s", t)
        object.__setattr__(self, "currents_A", c)

    @classmethod
    def step(cls, t_step_s: float, before_A: float, after_A: float) -> CurrentProfile:
        """A step from ``before_A`` to ``after_A`` at ``t_step_s``."""
        return cls((t_step_s, t_step_s), (before_A, after_A))

    @classmethod
    def triangle(cls, peak_A: float, ramp_time_s: float, t_start_s: float = 0.0) -> CurrentProfile:
        """0 -> ``peak_A`` -> 0, each ramp lasting ``ramp_time_s``."""
        v.positive("ramp_time_s", ramp_time_s)
        return cls(
            (t_start_s, t_start_s + ramp_time_s, t_start_s + 2.0 * ramp_time_s), (0.0, peak_A, 0.0)
        )

    def check_rated(self, solenoid: SolenoidParams) -> None:
        """Raise ValueError if any knot lies outside the solenoid's rated range."""
        for k, c in enumerate(self.currents_A):
            solenoid.check_current(f"CurrentProfile.currents_A[{k}]", c)

    @property
    def breakpoints_s(self) -> tuple[float, ...]:
        """Knot times, where the command's slope or value jumps."""
        return tuple(sorted(set(self.times_s)))

    def __call__(self, t_s: float) -> float:
        """The command at time ``t_s`` (right-continuous at a step)."""
        t = self.times_s
        if t_s < t[0]:
            return self.currents_A[0]
        if t_s >= t[-1]:
            return self.currents_A[-1]
        # Right-continuous: the last knot with time <= t_s, then interpolate to the next.
        k = int(np.searchsorted(t, t_s, side="right")) - 1
        t0, t1 = t[k], t[k + 1]
        c0, c1 = self.currents_A[k], self.currents_A[k + 1]
        if t1 == t0:
            return c1
        return c0 + (c1 - c0) * (t_s - t0) / (t1 - t0)
