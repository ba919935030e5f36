"""Physics and measures of the active-suspension testbed.

Importing the package keys numba's on-disk cache on the sources each compiled function
is built from (:mod:`suspension._kernel_cache`): numba alone keys a function by its own
file only, so a function compiled with an inlined callee from another module would
otherwise keep running the callee's old code after an edit, and an edit elsewhere (a
road, a report) recompiles nothing. Set ``NUMBA_CACHE_DIR`` to use numba's own scheme
in a folder of your choice.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

from suspension import _kernel_cache

try:  # the installed distribution's version (pyproject.toml), else the source tree's
    from importlib.metadata import PackageNotFoundError, version

    __version__: str = version("suspension-testbed")
except PackageNotFoundError:  # run from a checkout that was never installed
    __version__ = "0.1.0"


def source_digest() -> str:
    """A hash of this package's sources."""
    sources = sorted(Path(__file__).parent.rglob("*.py"))
    return hashlib.sha1(b"".join(p.read_bytes() for p in sources)).hexdigest()[:16]


def cache_dir(kind: str, module: str | None = None, compiled_only: bool = False) -> Path:
    """``~/.cache/suspension-testbed/<kind>/<digest>`` (``XDG_CACHE_HOME`` honoured).

    The digest is of the sources of ``module`` and of every project module it imports,
    transitively (:func:`suspension._kernel_cache.sources_digest`: an artefact built by
    Python code there is rebuilt only when they change), or of the whole package if
    ``module`` is None. With ``compiled_only``, of the modules its compiled code can use
    (:func:`suspension._kernel_cache.closure`).
    """
    digest = _kernel_cache.sources_digest([module], compiled_only) if module else source_digest()
    return _kernel_cache.cache_root() / kind / digest


_kernel_cache.install()
