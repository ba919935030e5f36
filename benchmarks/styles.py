"""One look per controller, the same in every figure and every run: colour, line and marker.

The report's figures tell controllers apart by a :class:`Style` each: the named controllers
have fixed ones (:data:`NAMED`: passive black, the model-based family in reds, the agents in
greens, a preview variant dashed beside its blind parent), and any other name (a user's
``module:Class``, an agent folder) gets one drawn from a hash of its name, so that it too
looks the same in every run. Within one report no two controllers share a style
(:func:`styles_for` moves a hashed name that collides to the next free combination), and
twenty or more stay distinguishable: colour, line style and marker vary together.
"""

from __future__ import annotations

import hashlib
import itertools
from dataclasses import dataclass


@dataclass(frozen=True)
class Style:
    """How one controller is drawn: a Matplotlib colour, line style and marker."""

    colour: str
    line: str
    marker: str

    def line_kwargs(self) -> dict:
        """For ``ax.plot`` of a line (a PSD, a time history)."""
        return {"color": self.colour, "ls": self.line}

    def point_kwargs(self) -> dict:
        """For a point (the trade-off plot): the marker in the colour."""
        return {"color": self.colour, "marker": self.marker}

    def bar_kwargs(self) -> dict:
        """For a bar: the colour, and a hatch for the dashed and dotted styles."""
        hatch = {"-": None, "--": "//", "-.": "..", ":": "xx"}[self.line]
        return {"color": self.colour, "hatch": hatch, "edgecolor": "white" if hatch else None}


#: The named controllers' looks (a related pair shares its colour: blind solid, preview dashed).
NAMED: dict[str, Style] = {
    "passive": Style("black", "-", "o"),
    "sealed": Style("0.55", "--", "s"),
    "skyhook": Style("tab:blue", "-", "^"),
    "groundhook": Style("tab:brown", "-", "v"),
    "hybrid": Style("tab:cyan", "-", "D"),
    "lqr": Style("tab:orange", "-", "s"),
    "lqg": Style("tab:red", "-", "P"),
    "preview": Style("tab:red", "--", "*"),
    "hinf": Style("tab:purple", "-", "X"),
    "mpc": Style("tab:pink", "-", "p"),
    "mpc_preview": Style("tab:pink", "--", "<"),
    "ppo": Style("tab:green", "-", "o"),
    "ppo_preview": Style("tab:green", "--", "*"),
    "sac": Style("tab:olive", "-", "h"),
}

_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown",
            "tab:pink", "tab:olive", "tab:cyan", "navy", "darkgoldenrod", "teal")  # fmt: skip
_LINES = ("-", "--", "-.", ":")
_MARKERS = ("o", "s", "^", "v", "D", "P", "X", "*", "h", "<", ">", "p")
#: Every combination a hashed name may get (none a named controller's).
POOL: tuple[Style, ...] = tuple(
    s
    for s in (Style(c, ln, m) for c, ln, m in itertools.product(_COLOURS, _LINES, _MARKERS))
    if s not in set(NAMED.values())
)


def style_of(name: str) -> Style:
    """The look of ``name`` on its own: its named style, or one hashed from the name."""
    if name in NAMED:
        return NAMED[name]
    k = int.from_bytes(hashlib.sha1(name.encode()).digest()[:8], "big")
    return POOL[k % len(POOL)]


def styles_for(names: list[str]) -> dict[str, Style]:
    """A distinct look for each of ``names``: :func:`style_of`, a hashed name that meets a
    look already taken moved to the next free one of :data:`POOL` (in sorted-name order,
    so that the same set of names always gets the same looks)."""
    out: dict[str, Style] = {}
    taken: set[Style] = set()
    for n in names:
        if n in NAMED:
            out[n] = NAMED[n]
            taken.add(NAMED[n])
    for n in sorted(set(names) - set(out)):
        s = style_of(n)
        if s in taken:
            start = POOL.index(s)
            s = next(POOL[(start + i) % len(POOL)] for i in range(1, len(POOL) + 1)
                     if POOL[(start + i) % len(POOL)] not in taken)  # fmt: skip
        out[n] = s
        taken.add(s)
    return {n: out[n] for n in names}
