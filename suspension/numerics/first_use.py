"""Say once, on first use, that the compiled kernels are being built and where they go.

numba compiles a kernel the first time it is called and keeps it on disk
(:func:`suspension.cache_dir`); the first call of a fresh install or of
edited sources therefore takes seconds to tens of seconds. :func:`first_use`
runs such a step and, if no earlier run left its marker beside the cache,
prints one line before it, then a line every :data:`TICK_S` seconds while it runs
(:func:`ticking`), and records how long it took.
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Callable
from contextlib import contextmanager
from pathlib import Path

from suspension import cache_dir

#: Whether a progress bar's line is open on stderr (drawn with a carriage return, no newline
#: yet): :func:`say` ends it first, so that a message never runs on after the bar.
_OPEN_LINE = [False]


def line_open(is_open: bool) -> None:
    """A progress bar says whether its line on stderr is open (:data:`_OPEN_LINE`)."""
    _OPEN_LINE[0] = is_open


def say(text: str) -> None:
    """Write ``text`` as a line of its own on stderr (after an open progress bar's line)."""
    sys.stderr.write(("\n" if _OPEN_LINE[0] else "") + text + "\n")
    sys.stderr.flush()
    _OPEN_LINE[0] = False


def first_use(what: str, about_s: float, build: Callable[[], object], module: str | None = None,
              compiled_only: bool = False) -> object:  # fmt: skip
    """Run ``build``; the first time for these sources, say so on stderr.

    Parameters
    ----------
    what : str
        What is done, e.g. ``"compiling full_valve kernels"`` (also the marker's name).
    about_s : float
        The time it takes from empty caches on a 2-core machine, s (measured; README).
    build : callable
        Does the work (compiles, identifies) and returns its result.
    module : str, optional
        The module whose sources (and what they import) the work is built from: the marker
        is keyed on them (:func:`suspension.cache_dir`); default the whole package.
    compiled_only : bool
        The work is a compilation: the marker is keyed on what the module's compiled code
        can use (:func:`suspension._kernel_cache.closure`), not on all it imports.
    """
    folder = cache_dir("first_use", module, compiled_only)
    marker = folder / f"{what.replace(' ', '_')}.built"
    if marker.exists():
        return build()
    say(f"{what}, about {about_s:.0f} s, cached under {folder.parent.parent}")
    t0 = time.perf_counter()
    with ticking(what):
        out = build()
    _write(marker, f"{time.perf_counter() - t0:.1f} s\n")
    return out


#: How often a long step says it is still at work, s.
TICK_S = 10.0


@contextmanager
def ticking(what: str, every_s: float = TICK_S):
    """While the body runs, write ``what: still at it, N s`` to stderr every ``every_s``
    seconds (a daemon thread), so that a long first step never looks hung."""
    done = threading.Event()
    t0 = time.perf_counter()

    def tick() -> None:
        while not done.wait(every_s):
            say(f"  {what}: still at it, {time.perf_counter() - t0:.0f} s")

    thread = threading.Thread(target=tick, daemon=True)
    thread.start()
    try:
        yield
    finally:
        done.set()
        thread.join()


def _write(path: Path, text: str) -> None:
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    except OSError:  # a read-only cache: say it again next time, nothing worse
        pass
