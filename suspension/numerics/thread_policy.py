"""Which kernel a batch runs on, threaded or on the calling thread, chosen by measured speed.

On a shared machine a threaded kernel can be many times slower than one
thread: each control period is a fork-join over numba's threads, and when
another process (torch training beside the env, a second job) holds a core,
the join waits for a descheduled thread's next time slice (the README gives
the measured figures: a factor of twenty for the reduced env at N = 256). No
fixed choice is right on both an idle and a busy machine, so
:class:`AdaptiveThreads` measures: it runs the mode it holds, times every
call, and now and then times one call of the other mode; it switches when the
other is faster by :data:`SWITCH_MARGIN`. A probe that loses doubles the
interval to the next one (up to :data:`MAX_PROBE_INTERVAL` calls), so that a
steady machine pays almost nothing for it.

Override with the environment variable ``SUSPENSION_THREADING``:
``auto`` (default), ``threads`` (always threaded) or ``serial`` (always the
calling thread); ``NUMBA_NUM_THREADS`` sets how many threads the threaded
kernels use.
"""

from __future__ import annotations

import os

#: The other mode must be this much faster (per call) to be switched to.
SWITCH_MARGIN = 0.85
#: Calls between probes of the other mode: the first, and the longest after losing ones.
FIRST_PROBE_INTERVAL = 8
MAX_PROBE_INTERVAL = 512
#: Weight of a new timing in the running mean of its mode.
EMA_WEIGHT = 0.2

MODES = ("auto", "threads", "serial")


def threading_mode() -> str:
    """``SUSPENSION_THREADING`` (default ``auto``); ValueError naming the valid values."""
    mode = os.environ.get("SUSPENSION_THREADING", "auto").strip().lower() or "auto"
    if mode not in MODES:
        raise ValueError(f"SUSPENSION_THREADING must be one of {MODES}, got {mode!r}")
    return mode


class AdaptiveThreads:
    """Choose per call between the threaded and the one-thread kernel (module docstring).

    Parameters
    ----------
    mode : {"auto", "threads", "serial"}, optional
        Default :func:`threading_mode`.
    """

    def __init__(self, mode: str | None = None) -> None:
        self.mode = threading_mode() if mode is None else mode
        if self.mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {self.mode!r}")
        self.serial = self.mode == "serial"  # the mode held (auto starts threaded)
        self._mean: dict[bool, float | None] = {False: None, True: None}
        self._interval = FIRST_PROBE_INTERVAL
        self._until_probe = FIRST_PROBE_INTERVAL
        self._probing = False
        self._wins = 0

    def choose(self) -> bool:
        """True to run the next call on the calling thread."""
        if self.mode != "auto":
            return self.serial
        self._until_probe -= 1
        self._probing = self._until_probe <= 0
        return (not self.serial) if self._probing else self.serial

    def record(self, serial: bool, seconds: float) -> None:
        """Record how long the call just made (on ``serial``) took, s; maybe switch."""
        if self.mode != "auto":
            return
        if not self._probing:
            m = self._mean[serial]
            self._mean[serial] = (seconds if m is None
                                  else (1 - EMA_WEIGHT) * m + EMA_WEIGHT * seconds)  # fmt: skip
            return
        self._probing = False
        held = self._mean[self.serial]
        if held is not None and seconds < SWITCH_MARGIN * held:
            self._wins += 1
            if self._wins >= 2:  # confirmed: switch, the probe's time its first mean
                self.serial = not self.serial
                self._mean[self.serial] = seconds
                self._wins = 0
                self._interval = FIRST_PROBE_INTERVAL
            self._until_probe = 1 if self._wins else self._interval  # confirm at once
            return
        self._wins = 0
        self._interval = min(2 * self._interval, MAX_PROBE_INTERVAL)
        self._until_probe = self._interval
