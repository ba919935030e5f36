"""Labelled simulation results: named signals with units."""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Trajectory(Mapping[str, np.ndarray]):
    """Time histories of named signals, each with its unit.

    Behaves as a read-only mapping ``name -> array`` over the signals; the
    time base is :attr:`time_s`.

    Parameters
    ----------
    time_s : ndarray, shape (n,)
        Sample times, s.
    signals : dict of str to ndarray
        Each an array of shape (n,).
    units : dict of str to str
        The unit of each signal, as SI symbols.
    """

    time_s: np.ndarray
    signals: dict[str, np.ndarray]
    units: dict[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        n = len(self.time_s)
        for name, sig in self.signals.items():
            if np.shape(sig) != (n,):
                raise ValueError(
                    f"signal {name!r} has shape {np.shape(sig)}, expected ({n},) like time_s"
                )
            if name not in self.units:
                raise ValueError(f"signal {name!r} has no unit")

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.signals[name]
        except KeyError:
            raise KeyError(f"no signal {name!r}; signals are {sorted(self.signals)}") from None

    def __iter__(self) -> Iterator[str]:
        return iter(self.signals)

    def __len__(self) -> int:
        return len(self.signals)

    def unit(self, name: str) -> str:
        """The unit of signal ``name``."""
        self[name]
        return self.units[name]

    def to_dict(self) -> dict[str, list[float]]:
        """Plain lists, for JSON."""
        out = {"time_s": self.time_s.tolist()}
        out.update({k: v.tolist() for k, v in self.signals.items()})
        return out
