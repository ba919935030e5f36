"""Physics and measures of the active-suspension testbed.

Importing the package points numba's on-disk cache at a folder keyed by a
hash of this package's sources. numba keys a cached function by its own
file only, so a function compiled with an inlined callee from another
module would otherwise keep running the callee's old code after an edit.
Set ``NUMBA_CACHE_DIR`` to choose the folder yourself.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path


def source_digest() -> str:
    """A hash of this package's sources: what every on-disk cache is keyed by."""
    sources = sorted(Path(__file__).parent.rglob("*.py"))
    return hashlib.sha1(b"".join(p.read_bytes() for p in sources)).hexdigest()[:16]


def cache_dir(kind: str) -> Path:
    """``~/.cache/suspension-testbed/<kind>/<source digest>`` (``XDG_CACHE_HOME`` honoured)."""
    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    return base / "suspension-testbed" / kind / source_digest()


def _configure_numba_cache() -> None:
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    from numba.core import config

    config.CACHE_DIR = str(cache_dir("numba"))


_configure_numba_cache()
