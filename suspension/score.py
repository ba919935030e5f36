"""The testbed's one score: a ride index, a handling index and the travel used.

Defined here once and used by the ride-comfort benchmark, its report,
``benchmarks.compare`` and the controllers' tuning. Lower is better for every one.

* ``ride_index``: the body acceleration's RMS in the seed paper's two bands
  (0-2 Hz, where the valve follows the controller's current; 2-6 Hz, where the
  spool regulates the pressure by itself), each divided by its reference
  (:data:`REFERENCE_BAND_RMS_M_S2`), combined as the root of their mean square.
  Passive on the reference road scores 1.0 by construction.
* ``handling_index``: the RMS dynamic tyre load over the static load (road
  holding: 0 is a constant contact force; about 0.33 is where the tyre starts to
  leave the road at the troughs of a Gaussian load).
* ``travel_use``: the RMS suspension travel over the travel available (the
  smaller of the bump and rebound travel to the stops).

The ISO 2631-1 Wk-weighted RMS stays beside them in every table: it is what a
seated passenger feels, but about three quarters of it comes from 6-20 Hz,
where no controller of this slow-active system acts.
"""

from __future__ import annotations

import math

from suspension import _validate as v

#: Band RMS of the body acceleration, m/s^2, of the reference: passive (the full
#: valve at its static current with the height hold, ``controllers.Passive``) on
#: ISO 8608 class C at 20 m/s, the default car, the benchmark's seeds 1-8, 10 s
#: each with the first second left out, mean over the seeds (seed-to-seed spread
#: 0.0135 and 0.0212). Measured with ``envs.evaluation.run`` at commit
#: bdbf4ba (2026-12-16); ``tests/test_score.py`` re-measures it.
REFERENCE_BAND_RMS_M_S2 = {"0-2Hz": 0.2901, "2-6Hz": 0.5187}
#: The bands of the ride index, Hz.
RIDE_BANDS = tuple(REFERENCE_BAND_RMS_M_S2)


def ride_index(band_rms_m_s2: dict[str, float]) -> float:
    """Ride index: root mean square of the two bands' RMS over their references.

    Parameters
    ----------
    band_rms_m_s2 : dict
        Body-acceleration RMS, m/s^2, by band name; must hold ``"0-2Hz"`` and
        ``"2-6Hz"`` (other bands are ignored).

    Returns
    -------
    float
        Dimensionless, >= 0; 1.0 for passive on the reference road.
    """
    missing = [b for b in RIDE_BANDS if b not in band_rms_m_s2]
    if missing:
        raise ValueError(f"band_rms_m_s2 must hold the bands {list(RIDE_BANDS)}, missing {missing}")
    ratios = [
        v.non_negative(f"band_rms_m_s2[{b!r}]", band_rms_m_s2[b]) / REFERENCE_BAND_RMS_M_S2[b]
        for b in RIDE_BANDS
    ]
    return math.sqrt(sum(r * r for r in ratios) / len(ratios))


def handling_index(tyre_load_rms_N: float, static_load_N: float) -> float:
    """RMS dynamic tyre load over the static load (dimensionless, >= 0)."""
    return v.non_negative("tyre_load_rms_N", tyre_load_rms_N) / v.positive(
        "static_load_N", static_load_N
    )


def travel_use(travel_rms_m: float, bump_travel_m: float, rebound_travel_m: float) -> float:
    """RMS travel over the travel available to the nearer stop (dimensionless, >= 0)."""
    avail = min(v.positive("bump_travel_m", bump_travel_m),
                v.positive("rebound_travel_m", rebound_travel_m))  # fmt: skip
    return v.non_negative("travel_rms_m", travel_rms_m) / avail


#: The score's keys in a run's metrics, with their labels and units for reports.
SCORE_KEYS = {
    "ride_index": "ride index (-, lower is better; passive on class C at 20 m/s = 1)",
    "handling_index": "handling index: RMS dynamic tyre load / static load (-)",
    "travel_use": "RMS travel / travel to the nearer stop (-)",
}
