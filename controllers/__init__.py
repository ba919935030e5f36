"""Classical controllers with stable-baselines3's policy interface.

``predict(obs, state=None, episode_start=None, deterministic=True) -> (action, state)``
and ``reset()``: :class:`~controllers.base.Controller`. Passive, skyhook, groundhook
and hybrid in :mod:`~controllers.classical`, LQR with a Kalman estimator in
:mod:`~controllers.lqr`, H-infinity (optional, needs slycot) in :mod:`~controllers.hinf`;
default gains from :mod:`~controllers.tuning`.
"""

from .classical import Groundhook, Hybrid, Passive, Skyhook
from .lqr import LQR

__all__ = ["LQR", "Groundhook", "Hybrid", "Passive", "Skyhook"]
