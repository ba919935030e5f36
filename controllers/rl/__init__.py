"""RL agents as controllers: the training command and the saved policy.

``python -m controllers.rl.train`` trains on the batched env (:mod:`.train`);
:class:`SB3Policy` loads what it saved and has the controller interface
(``ride_comfort --agent DIR``). stable-baselines3 and torch are imported only when an
agent is trained or loaded.
"""

from .policy import ALGOS, SB3Policy

__all__ = ["ALGOS", "SB3Policy"]
