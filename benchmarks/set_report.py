"""The report's rows of an agent set: its members over their training seeds.

A set (:func:`controllers.registry.expand`: ``ppo`` is ``ppo@1`` ... ``ppo@5``) is
reported per scenario as the interquartile mean over training seeds and roads of each
member's figure over passive's on the same road, with its 95 % stratified bootstrap
interval (:mod:`benchmarks.intervals`), beside each seed's own mean, and how many of its
runs ended early (a run that ended early is scored up to its end, and counted).
"""

from __future__ import annotations

import numpy as np

from benchmarks.intervals import SetInterval, stratified_interval
from suspension import metric_table

#: The set table's figures: (metric key, column label); each over passive's on the same road
#: but the 6-20 Hz command, in mA.
SET_METRICS = (
    ("ride_index", "ride index over passive"),
    ("travel_rms_m", "RMS travel over passive"),
    ("handling_index", "handling index over passive"),
    ("command_6_20Hz_rms", "6-20 Hz command, mA"),
)
#: Figures given as they are, not over passive's: the factor to the column's unit.
ABSOLUTE = {"command_6_20Hz_rms": 1e3}
SET_HEADER = ["set", "scenario", "seeds", *(label for _, label in SET_METRICS),
              "each seed's ride index over passive", "ended early"]  # fmt: skip
SET_NOTE = (
    "An agent set's figures over its training seeds: the interquartile mean (IQM) over seeds "
    "and roads of each member's figure over passive's on the same road, and its 95 % "
    "stratified bootstrap interval (roads as strata, seeds resampled within each: the "
    "method of rliable, by scipy.stats.bootstrap); then each seed's mean over the roads."
)


def scores(runs: list[dict], members: list[str], scenario: str, key: str,
           relative: bool | None = None) -> np.ndarray:  # fmt: skip
    """``(members, road seeds)``: each member's ``key`` (a flattened metric: ``band_0-2Hz``)
    over passive's on the same road seed (``relative``; by default all but the
    :data:`ABSOLUTE` keys), else as it is (SI units), on the road seeds that every member
    (and, relative, passive) was scored on."""

    def by_seed(controller: str) -> dict[int, float]:
        flat = {r["seed"]: metric_table.flat(r["metrics"]) for r in runs
                if r["controller"] == controller and r["scenario"] == scenario
                and r["metrics"] is not None}  # fmt: skip
        return {k: m[key] for k, m in flat.items() if m.get(key) is not None}

    relative = key not in ABSOLUTE if relative is None else relative
    ref = by_seed("passive")
    per = [by_seed(m) for m in members]
    seeds = sorted(set(ref).intersection(*per)) if relative else sorted(set.intersection(
        *(set(p) for p in per)))  # fmt: skip
    out = [[(p[k] / ref[k] if relative else p[k]) for k in seeds] for p in per]
    return np.array(out, dtype=float).reshape(len(members), len(seeds))


def set_interval(runs: list[dict], members: list[str], scenario: str, key: str = "ride_index",
                 relative: bool | None = None) -> SetInterval | None:  # fmt: skip
    """The set's IQM and interval of ``key`` on ``scenario`` (:func:`scores`), or None with
    nothing scored."""
    s = scores(runs, members, scenario, key, relative)
    return stratified_interval(s) if s.size else None


def representative(runs: list[dict], members: list[str], scenario: str) -> str | None:
    """The member whose mean ride index on ``scenario`` lies nearest the set's IQM (the seed a
    trace of the set shows: its best seed would be a draw, not the set), or None."""
    s = scores(runs, members, scenario, "ride_index", relative=False)
    if not s.size:
        return None
    centre = stratified_interval(s).iqm
    return members[int(np.argmin(np.abs(s.mean(axis=1) - centre)))]


def set_rows(runs: list[dict], sets: dict[str, list[str]], scenarios: list[str]) -> list[list[str]]:
    """Per set and scenario: the seeds, each :data:`SET_METRICS` figure's IQM [interval], each
    seed's ride index over passive, and the runs that ended early."""
    rows = []
    for name, members in sets.items():
        for sc in scenarios:
            ran = [r for r in runs if r["controller"] in members and r["scenario"] == sc]
            if not ran:
                continue
            cells = [name, sc, str(len(members))]
            ride = None
            for key, _ in SET_METRICS:
                ci = set_interval(runs, members, sc, key)
                if ci is not None and key in ABSOLUTE:  # in the column's unit
                    k = ABSOLUTE[key]
                    ci = SetInterval(k * ci.iqm, k * ci.low, k * ci.high,
                                     tuple(k * x for x in ci.per_seed))  # fmt: skip
                cells.append(ci.cell(".1f" if key in ABSOLUTE else ".3f") if ci else "n/a")
                ride = ci if key == "ride_index" else ride
            cells.append(", ".join(f"{x:.3f}" for x in ride.per_seed) if ride else "n/a")
            ended = sum(r["failed"] for r in ran)
            cells.append(f"{ended}/{len(ran)}" if not ended else f"**{ended}/{len(ran)}**")
            rows.append(cells)
    return rows
