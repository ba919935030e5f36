"""The action contract: how a normalised action in [-1, 1] becomes the actuator's command.

Two modes (``EnvConfig.action_mode``):

- ``"delta"`` (the default): the action is the command's offset from the car's rest
  command (the static current that holds the car at its ride height, or zero force),
  ``command = rest + action * delta_range``, clipped to the actuator's range. Action 0
  is passive. ``delta_range`` defaults to the actuator's own
  (:meth:`~suspension.actuators.base.Actuator.default_delta`: 0.25 A on the valves, what
  every classical controller of this project stays within on the quick suite, a 5 cm bump
  included, where LQR asks for 0.21 A; half the span elsewhere, the whole limit for a
  force, since the force actuators rest at zero force).
- ``"absolute"``: the command's whole range, ``-1`` its low end and ``+1`` its high end
  (for the valves 0 to 0.8 A, where the rest point is action -0.14).

The observation's ``actuator_state`` slot is normalised the same way, so that a policy
sees its own command and the actuator's state on one scale. :class:`ActionMap` is the
one home of both scalings; the env and :class:`controllers.base.Controller` use it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from suspension.actuators import Command
from suspension.actuators.valve_force_map import DEFAULT_DELTA_CURRENT_A  # noqa: F401 (API)

ACTION_MODES = ("delta", "absolute")


@dataclass(frozen=True)
class ActionMap:
    """Normalised action <-> command, for one action mode (module docstring)."""

    command: Command
    mode: str
    delta: float  # half-range of the delta action, in the command's unit

    @classmethod
    def for_command(cls, command: Command, mode: str = "delta", delta_range: float | None = None,
                    default_delta: float | None = None) -> ActionMap:  # fmt: skip
        """The map of ``mode`` for ``command``; ``delta_range`` None for ``default_delta``
        (the actuator's :meth:`~suspension.actuators.base.Actuator.default_delta`; half the
        span if not given)."""
        if mode not in ACTION_MODES:
            raise ValueError(f"action_mode must be one of {ACTION_MODES}, got {mode!r}")
        span = command.high - command.low
        if delta_range is None:
            delta = default_delta if default_delta is not None else 0.5 * span
        else:
            delta = float(delta_range)
        if not (np.isfinite(delta) and 0.0 < delta <= span):
            raise ValueError(
                f"delta_range must lie in (0, {span:g}] {command.unit} (the command's range), "
                f"got {delta_range!r}"
            )
        return cls(command, mode, delta)

    def to_command(self, action, rest) -> np.ndarray:
        """The command of normalised ``action`` for cars resting at ``rest`` (their unit)."""
        a = np.asarray(action, dtype=float)
        if self.mode == "absolute":
            return self.command.from_action(a)
        c = np.asarray(rest, dtype=float) + a * self.delta
        return np.clip(c, self.command.low, self.command.high)

    def to_action(self, command, rest) -> np.ndarray:
        """The normalised action of ``command`` for cars resting at ``rest``, in [-1, 1]."""
        if self.mode == "absolute":
            return self.command.to_action(command)
        c = np.asarray(command, dtype=float)
        return np.clip((c - np.asarray(rest, dtype=float)) / self.delta, -1.0, 1.0)

    def state_normalisation(self, rest: np.ndarray) -> tuple[np.ndarray, float, float]:
        """``(offset, gain, shift)`` with ``obs = (state - offset) * gain - shift`` (per car)."""
        if self.mode == "absolute":
            low, high = self.command.low, self.command.high
            return np.full_like(rest, low, dtype=float), 2.0 / (high - low), 1.0
        return np.asarray(rest, dtype=float), 1.0 / self.delta, 0.0


def checked_actions(actions, n_cars: int) -> np.ndarray:
    """``actions`` as ``n_cars`` finite real values, or ValueError naming the shape or type.

    Takes ``(n_cars,)`` or ``(n_cars, 1)`` (one car: also a scalar or ``(1, 1)``); refuses any
    other shape (a ``(1, 2)`` action for two cars is not reshaped), and booleans, complex
    numbers and strings, which are not normalised commands.
    """
    a = np.asarray(actions)
    if a.dtype.kind not in "iuf":
        raise ValueError(f"actions must be real numbers (normalised commands in [-1, 1]), got "
                         f"dtype {a.dtype} ({np.asarray(actions).ravel()[:3]!r}...)")  # fmt: skip
    ok = {(n_cars,), (n_cars, 1)} | ({(), (1, 1)} if n_cars == 1 else set())
    if a.shape not in ok:
        want = f"({n_cars},) or ({n_cars}, 1)" + (" or a scalar" if n_cars == 1 else "")
        raise ValueError(f"actions must have shape {want}, got {a.shape}")
    return a.astype(float).reshape(n_cars)
