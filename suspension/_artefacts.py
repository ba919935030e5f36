"""Cached artefacts that heal: sealed with a digest, written atomically, rebuilt when damaged.

Every file the testbed caches (numba's compiled kernels, the step matrix's sparsity plan,
the reduced valve's identification) is written as ``MAGIC + sha256(payload) + payload``
to a temporary file that then replaces the target (a kill leaves the old file or none,
never half of one). Where it is read the digest is checked: a file that is garbage, empty,
truncated, has a flipped byte or was edited is a :class:`DamagedArtefactError`, thrown away and
rebuilt, with one line on stderr that says so. A cache that cannot be written (read-only,
full) is said once and the run goes on without writing it.
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

MAGIC = b"suspension-testbed artefact 1\n"
_DIGEST = 32
_said: set[str] = set()


class DamagedArtefactError(ValueError):
    """A cached file whose seal does not hold."""


def note(message: str) -> None:
    """One line on stderr, once per message in a process."""
    if message not in _said:
        _said.add(message)
        sys.stderr.write(f"suspension-testbed: {message}\n")
        sys.stderr.flush()


def seal(payload: bytes) -> bytes:
    return MAGIC + hashlib.sha256(payload).digest() + payload


def unseal(raw: bytes, path: Path | str) -> bytes:
    """The payload of a sealed file's bytes, or DamagedArtefactError naming ``path``."""
    head = len(MAGIC)
    if not raw.startswith(MAGIC) or len(raw) < head + _DIGEST:
        raise DamagedArtefactError(f"{path}: not a sealed cache file (garbage, empty or truncated)")
    digest, payload = raw[head : head + _DIGEST], raw[head + _DIGEST :]
    if hashlib.sha256(payload).digest() != digest:
        raise DamagedArtefactError(f"{path}: its content does not match its digest (damaged)")
    return payload


def read_sealed(path: Path) -> bytes:
    """The payload of the sealed file at ``path``; FileNotFoundError if there is none."""
    return unseal(Path(path).read_bytes(), path)


def write_sealed(path: Path, payload: bytes) -> bool:
    """Seal and write ``payload`` atomically; False (said once) if the folder cannot be written."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
        try:
            with os.fdopen(fd, "wb") as f:
                f.write(seal(payload))
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
    except OSError as e:
        note(f"cannot write the cache file {path} ({e.strerror or e}): it is rebuilt next run")
        return False
    return True


def discard(path: Path, why: str) -> None:
    """Remove a damaged cache file (if it can be) and say it is rebuilt."""
    try:
        Path(path).unlink(missing_ok=True)
    except OSError:
        pass
    note(f"{why}; rebuilding it")


def cached_json(path: Path, compute: Callable[[], Any], what: str) -> Any:
    """``compute()``'s JSON value, kept sealed at ``path``: read back where it is sound; else
    computed (a damaged file discarded, saying ``what`` it was) and written."""
    try:
        return json.loads(read_sealed(path))
    except FileNotFoundError:
        pass
    except (DamagedArtefactError, ValueError, OSError) as e:
        discard(path, f"{what} {path} is unreadable ({e})")
    value = compute()
    write_sealed(path, json.dumps(value).encode())
    return value
