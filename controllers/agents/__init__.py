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
#: The file of a shipped agent set, listing its members.
SET_FILE = "set.json"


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
    (with the SHA-256 of each of its files, checked when it is loaded), and each member of a
    shipped set (:func:`shipped_sets`) as ``SET@SEED``. A folder dropped here without an
    entry is not a controller."""
    listed = read_manifest()
    singles = {p.name: p for p in sorted(AGENTS_DIR.iterdir())
               if p.is_dir() and p.name in listed and (p / "card.json").exists()}  # fmt: skip
    members = {m: f for per in shipped_sets().values() for m, f in per.items()}
    return singles | members


def shipped_sets() -> dict[str, dict[str, Path]]:
    """``{set: {"SET@SEED": folder}}``: the shipped agent sets, a folder here with a
    :data:`SET_FILE` (``{"members": [{"seed": k, "folder": "seed_k"}, ...]}``, as
    ``controllers.rl.train --seeds`` writes its ``seeds.json``), each member an agent folder
    inside it that the manifest lists as ``SET/seed_k``."""
    listed = read_manifest()
    out: dict[str, dict[str, Path]] = {}
    for p in sorted(AGENTS_DIR.iterdir()):
        if not (p.is_dir() and p.name in listed and (p / SET_FILE).is_file()):
            continue
        for m in read_set(p / SET_FILE):
            folder = p / m["folder"]
            if f"{p.name}/{m['folder']}" in listed and (folder / "card.json").exists():
                out.setdefault(p.name, {})[f"{p.name}@{m['seed']}"] = folder
    return out


def read_set(path: Path) -> list[dict]:
    """The members of a set file (``set.json`` or a training run's ``seeds.json``): a list of
    ``{"seed": int, "folder": name}``; ValueError naming the file otherwise."""
    try:
        members = json.loads(Path(path).read_text())["members"]
        ok = isinstance(members, list) and all(
            isinstance(m.get("seed"), int) and isinstance(m.get("folder"), str)
            and "/" not in m["folder"] and m["folder"] not in ("", ".", "..")
            for m in members
        )  # fmt: skip
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, KeyError, TypeError,
            AttributeError) as e:  # fmt: skip
        raise ValueError(f"{path}: not a set file ({type(e).__name__}: {e})") from e
    if not ok or not members:
        raise ValueError(f"{path}: 'members' must list {{'seed': int, 'folder': name}}")
    return members
