"""Trained agents shipped with the testbed, each a folder: ``model.zip``,
``obs_normalisation.npz`` (the VecNormalize observation statistics it was trained with)
and ``card.json`` (algorithm, configuration, seed, timesteps, wall time, training roads,
and the quick suite's scores on the full valve as ``ride_comfort`` measured them).

They are controllers by their folder's name (``ride_comfort --controllers ppo sac``;
:mod:`controllers.registry`), written by ``python -m controllers.rl.ship``.
"""

from __future__ import annotations

from pathlib import Path

AGENTS_DIR = Path(__file__).parent


def shipped_agents() -> dict[str, Path]:
    """``{name: folder}`` of every shipped agent (a folder here holding a ``card.json``)."""
    return {p.name: p for p in sorted(AGENTS_DIR.iterdir())
            if p.is_dir() and (p / "card.json").exists()}  # fmt: skip
