"""Trained agents shipped with the testbed, each a folder: ``model.zip``,
``obs_normalisation.npz`` (the VecNormalize observation statistics it was trained with)
and ``card.json`` (algorithm, configuration, seed, timesteps, wall time, training roads,
and the quick suite's scores on the full valve as ``ride_comfort`` measured them).

They are controllers by their folder's name (``ride_comfort --controllers ppo sac``;
:mod:`controllers.registry`), written by ``python -m controllers.rl.ship``, which records
each file's SHA-256 in ``manifest.json``; a folder is read as data, never unpickled
(:mod:`controllers.rl.agent_files`).
"""

from __future__ import annotations

from pathlib import Path

AGENTS_DIR = Path(__file__).parent


def shipped_agents() -> dict[str, Path]:
    """``{name: folder}`` of every shipped agent: a folder here that ``manifest.json`` lists
    (with the SHA-256 of each of its files, checked when it is loaded). A folder dropped here
    without an entry is not a controller."""
    from controllers.rl.agent_files import read_manifest

    listed = read_manifest()
    return {p.name: p for p in sorted(AGENTS_DIR.iterdir())
            if p.is_dir() and p.name in listed and (p / "card.json").exists()}  # fmt: skip
