"""Trained agents shipped with the testbed, each a folder: ``model.zip``,
``obs_normalisation.npz`` (the VecNormalize observation statistics it was trained with)
and ``card.json`` (algorithm, configuration, seed, timesteps, wall time, training roads,
and the quick suite's scores on the full valve as ``ride_comfort`` measured them).

They are controllers by their folder's name (``ride_comfort --controllers ppo sac``;
:mod:`controllers.registry`), written by ``python -m benchmarks.ship_agent``, which records
each file's SHA-256 in ``manifest.json``; a folder is read as data, never unpickled
(:mod:`controllers.rl.agent_files`).
"""

from __future__ import annotations

import json
from pathlib import Path

AGENTS_DIR = Path(__file__).parent


def manifest_path() -> Path:
    return AGENTS_DIR / "manifest.json"


def read_manifest() -> dict[str, dict[str, str]]:
    """``{agent: {file: sha256}}`` of the shipped agents (empty if there is no manifest);
    ValueError naming the file if it is not readable JSON."""
    p = manifest_path()
    if not p.exists():
        return {}
    try:
        m = json.loads(p.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise ValueError(f"{p}: not readable JSON ({e})") from e
    return m if isinstance(m, dict) else {}


def shipped_agents() -> dict[str, Path]:
    """``{name: folder}`` of every shipped agent: a folder here that ``manifest.json`` lists
    (with the SHA-256 of each of its files, checked when it is loaded). A folder dropped here
    without an entry is not a controller."""
    listed = read_manifest()
    return {p.name: p for p in sorted(AGENTS_DIR.iterdir())
            if p.is_dir() and p.name in listed and (p / "card.json").exists()}  # fmt: skip
