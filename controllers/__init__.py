"""Classical controllers with stable-baselines3's policy interface.

``predict(obs, state=None, episode_start=None, deterministic=True) -> (action, state)``
and ``reset()``: :class:`~controllers.base.Controller`. The sealed and passive baselines,
skyhook, groundhook and hybrid in :mod:`~controllers.classical`, LQR with a Kalman
estimator in :mod:`~controllers.lqr`, H-infinity in :mod:`~controllers.hinf`, LQG and LQ
preview in :mod:`~controllers.lqg`, their constrained and levelled MPC in
:mod:`~controllers.mpc`;
default gains from :mod:`~controllers.tuning`. Each asks for a strut force, which the
actuator's own map turns into its command, so every controller runs on every actuator.
"""

from .classical import Groundhook, Hybrid, Passive, Sealed, Skyhook
from .hinf import HInfinity
from .lqg import LQG, Preview
from .lqr import LQR
from .mpc import MPC, MPCPreview

#: Controllers by name: each a callable of an EnvConfig to a controller.
CONTROLLERS = {"sealed": Sealed, "passive": Passive, "skyhook": Skyhook,
               "groundhook": Groundhook, "hybrid": Hybrid, "lqr": LQR, "lqg": LQG,
               "hinf": HInfinity, "preview": Preview, "mpc": MPC,
               "mpc_preview": MPCPreview}  # fmt: skip

__all__ = ["CONTROLLERS", "LQG", "LQR", "MPC", "Groundhook", "HInfinity", "Hybrid",
           "MPCPreview", "Passive", "Preview", "Sealed", "Skyhook"]  # fmt: skip
