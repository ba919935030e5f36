"""Classical controllers with stable-baselines3's policy interface.

``predict(obs, state=None, episode_start=None, deterministic=True) -> (action, state)``
and ``reset()``: :class:`~controllers.base.Controller`. Passive, skyhook, groundhook
and hybrid in :mod:`~controllers.classical`, LQR with a Kalman estimator in
:mod:`~controllers.lqr`, H-infinity (optional, needs slycot) in :mod:`~controllers.hinf`;
default gains from :mod:`~controllers.tuning`. Each asks for a strut force, which the
actuator's own map turns into its command, so every controller runs on every actuator.
"""

from .classical import Groundhook, Hybrid, Passive, Skyhook
from .lqr import LQR

#: Controllers by name: each a callable of an EnvConfig to a controller.
CONTROLLERS = {"passive": Passive, "skyhook": Skyhook, "groundhook": Groundhook,
               "hybrid": Hybrid, "lqr": LQR}  # fmt: skip

__all__ = ["CONTROLLERS", "LQR", "Groundhook", "Hybrid", "Passive", "Skyhook"]
