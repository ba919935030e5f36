"""``ideal_force``: the sealed strut with a bounded force actuator that has no lag.

What most RL-suspension papers simulate: the commanded force (within the
limit) acts at once. Everything else is :mod:`~suspension.actuators.force_lag`.
"""

from __future__ import annotations

from .force_lag import ForceLag


class IdealForce(ForceLag):
    """:class:`~suspension.actuators.force_lag.ForceLag` without the lag.

    Parameters
    ----------
    force_limit_N : float, optional
        Largest force either way, N; default what the valve can deliver at the strut.
    """

    name = "ideal_force"

    def __init__(self, force_limit_N: float | None = None) -> None:
        super().__init__(bandwidth_Hz=None, force_limit_N=force_limit_N)

    def __repr__(self) -> str:
        return f"IdealForce(force_limit_N={self.force_limit_N})"
