"""Every metric of a run, declared once: key, label, unit, definition, computation, schema.

A run's metrics (:func:`compute`), the ride-comfort report's summary and detail columns
and its definitions, :mod:`benchmarks.compare`'s keys and the results file's schema
check all come from :data:`METRICS`. Adding a metric is one :class:`Metric` in
:data:`METRICS` (or :func:`register` at run time) with ``since`` one above the present
schema version: the results schema (:func:`schema`) follows, files written before it
lack the metric legitimately, and ``compare`` says so instead of refusing them.

A metric is computed on a :class:`Segment`: the scored samples of one run (after its
lead-in, up to its end; :func:`envs.evaluation.metrics` cuts them).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from suspension.metrics import SEED_BANDS_HZ, band_rms, comfort_label
from suspension.score import REFERENCE_BAND_RMS_M_S2, handling_index, ride_index, travel_use

SCHEMA_PREFIX = "suspension-testbed/ride-comfort/"


@dataclass(frozen=True)
class Segment:
    """The scored samples of one run, each (n,), at the control period ``dt_s``."""

    dt_s: float
    body_accel_m_s2: np.ndarray
    accel_wk_sq: np.ndarray  # the env's online Wk-weighted acceleration, squared, (m/s^2)^2
    travel_m: np.ndarray  # from the static position, positive in rebound
    tyre_load_N: np.ndarray
    power_W: np.ndarray  # the actuator's power draw (the valve's supply draw), W
    pump_power_W: np.ndarray  # the pump's shaft power, W
    strut_power_W: np.ndarray  # net hydraulic power into the strut, W
    coil_power_W: np.ndarray  # the coil's I^2 R, W
    command: np.ndarray  # the actuator's command (A or N)
    static_tyre_load_N: float
    bump_travel_m: float
    rebound_travel_m: float
    #: the forward speed, m/s; None on a road without one (a flat road, a sine sweep)
    speed_m_s: float | None = None

    @property
    def fs_Hz(self) -> float:
        return 1.0 / self.dt_s

    def bands(self) -> dict[str, float]:
        """Body-acceleration RMS in the seed's bands (0-2, 2-6, 6-20 Hz), m/s^2."""
        return {name: float(band_rms(self.body_accel_m_s2, self.fs_Hz, lo, hi))
                for name, (lo, hi) in SEED_BANDS_HZ.items()}  # fmt: skip

    def wk_rms(self) -> float:
        return float(np.sqrt(np.mean(self.accel_wk_sq)))

    def travel_rms(self) -> float:
        return float(np.sqrt(np.mean(self.travel_m**2)))

    def tyre_rms(self) -> float:
        return float(np.sqrt(np.mean((self.tyre_load_N - self.static_tyre_load_N) ** 2)))


@dataclass(frozen=True)
class Metric:
    """One metric (module docstring).

    ``kind`` is ``"number"`` (a float), ``"label"`` (a string, never compared) or
    ``"bands"`` (a dict of the seed's bands, shown and compared per band as
    ``band_<name>``). ``summary`` and ``detail`` put it in the report's summary and
    detail tables, shown times ``scale`` with ``fmt``; ``since`` is the results schema
    version from which every run carries it; an ``optional`` one is None where it does not
    apply.
    """

    key: str
    label: str
    unit: str
    definition: str
    compute: Callable[[Segment], Any]
    kind: str = "number"
    summary: bool = False
    detail: bool = True
    since: int = 1
    scale: float = 1.0
    fmt: str = ".3f"
    #: None where it does not apply to a run (an energy per km on a road without a speed)
    optional: bool = False

    def header(self) -> str:
        return f"{self.label} {self.unit}".strip() if self.unit not in ("", "-") else self.label


_REF = REFERENCE_BAND_RMS_M_S2
METRICS: list[Metric] = [
    Metric("ride_index", "ride index", "-",
           "body-acceleration RMS in 0-2 Hz and 2-6 Hz, each over its reference (passive on "
           f"ISO 8608 class C at 20 m/s: {_REF['0-2Hz']} and {_REF['2-6Hz']} m/s^2), root mean "
           "square of the two; lower is better, 1.0 = passive on the reference road "
           "(suspension/score.py)",
           lambda s: ride_index(s.bands()), summary=True, detail=False, since=2),
    Metric("handling_index", "handling index", "-",
           "RMS dynamic tyre load over the static load; lower is better",
           lambda s: handling_index(s.tyre_rms(), s.static_tyre_load_N), summary=True,
           detail=False, since=2),
    Metric("accel_band_rms_m_s2", "accel", "m/s^2",
           "body-acceleration RMS in 0-2 Hz (the valve follows the current), 2-6 Hz (the spool "
           "regulates), 6-20 Hz (wheel hop; no controller acts)",
           Segment.bands, kind="bands", fmt=".4g"),
    Metric("accel_rms_m_s2", "RMS accel", "m/s^2", "body-acceleration RMS, unweighted",
           lambda s: float(np.sqrt(np.mean(s.body_accel_m_s2**2))), detail=False),
    Metric("accel_wk_rms_m_s2", "Wk RMS", "m/s^2",
           "ISO 2631-1 Wk-weighted RMS body acceleration (seated, vertical), from the env's "
           "online filter at the 100 Hz control rate (bilinear, gain within 1 % of the "
           "standard's to 10 Hz, -7 % at 16 Hz, -13 % at 20 Hz). About three quarters of it "
           "comes from 6-20 Hz, where no controller of this slow-active system acts: a comfort "
           "controller that halves 0-2 Hz moves it by a few per cent",
           Segment.wk_rms, summary=True),
    Metric("vdv_m_s1_75", "VDV", "m/s^1.75",
           "vibration dose value of the Wk-weighted acceleration (ISO 2631-1 6.3.2)",
           lambda s: float((np.sum(s.accel_wk_sq**2) * s.dt_s) ** 0.25), since=3, fmt=".4g"),
    Metric("travel_rms_m", "RMS travel", "mm",
           "suspension travel from the static position (positive in rebound), RMS",
           Segment.travel_rms, summary=True, scale=1e3, fmt=".1f"),
    Metric("travel_use", "travel use", "-",
           "RMS travel over the travel to the nearer stop (70 mm bump, 80 mm rebound on the "
           "default car)",
           lambda s: travel_use(s.travel_rms(), s.bump_travel_m, s.rebound_travel_m),
           summary=True, detail=False, since=2),
    Metric("travel_max_m", "max travel", "mm", "the largest |travel| from the static position",
           lambda s: float(np.max(np.abs(s.travel_m))), scale=1e3, fmt=".1f"),
    Metric("ride_height_m", "ride height", "mm",
           "mean travel: the ride height's offset from the level the car is designed for "
           "(negative: lower; a payload the controller does not level shows here)",
           lambda s: float(np.mean(s.travel_m)), scale=1e3, fmt=".1f", since=4),
    Metric("comfort_label", "comfort (ISO 2631)", "",
           "ISO 2631-1 Annex C reaction to the Wk RMS",
           lambda s: comfort_label(s.wk_rms()), kind="label", summary=True, detail=False,
           since=3),
    Metric("tyre_load_rms_ratio", "dynamic tyre load", "-",
           "RMS dynamic tyre load over the static load (the handling index, here with its "
           "change against passive)",
           lambda s: s.tyre_rms() / s.static_tyre_load_N, fmt=".4g"),
    Metric("pump_power_W", "pump power", "W",
           "the pump's mean shaft power, supply pressure x delivery / efficiency (a fixed pump "
           "delivers its whole flow at the relief whatever the valve takes; a pressure-"
           "compensated one what the valve draws; a force actuator: its positive power over "
           "the same efficiency)",
           lambda s: float(np.mean(s.pump_power_W)), summary=True, fmt=".0f", since=4),
    Metric("valve_power_W", "valve draw", "W",
           "mean power the valve draws from the supply, P1 (Q_in + Q_pilot) (a force or "
           "damper actuator: its mean F x travel rate)",
           lambda s: float(np.mean(s.power_W)), fmt=".0f", since=4),
    Metric("strut_power_W", "net strut power", "W",
           "mean net hydraulic power into the strut, P_cyl Q_c (negative: the strut returns "
           "more than it takes); a force or damper actuator: its mean F x travel rate",
           lambda s: float(np.mean(s.strut_power_W)), fmt=".1f", since=4),
    Metric("coil_power_W", "coil power", "W", "the coil's mean electrical power, I^2 R",
           lambda s: float(np.mean(s.coil_power_W)), fmt=".2f", since=4),
    Metric("command_rms", "RMS command", "A or N",
           "the actuator's command about its mean (coil current, or force)",
           lambda s: float(np.std(s.command)), since=3, fmt=".4g"),
    Metric("command_6_20Hz_rms", "its 6-20 Hz part", "A or N",
           "the command's RMS in 6-20 Hz: chatter there helps no ride band and wears the valve",
           lambda s: float(band_rms(s.command, s.fs_Hz, 6.0, 20.0)), since=3, fmt=".4g"),
]  # fmt: skip


def _per_distance(power: Callable[[Segment], np.ndarray]) -> Callable[[Segment], float | None]:
    """The energy per distance of a power signal, J/m (= kJ/km): its mean over the speed;
    None where the road has no speed."""

    def per_distance(s: Segment) -> float | None:
        if s.speed_m_s is None:
            return None
        return float(np.mean(power(s))) / s.speed_m_s

    return per_distance


#: The energy per km of each power above, from schema 5: (key, label, what it is, signal).
_ENERGIES = (
    ("pump_energy_kJ_km", "pump energy", "the pump's shaft energy", lambda s: s.pump_power_W),
    ("valve_energy_kJ_km", "valve draw energy", "the energy the valve draws from the supply",
     lambda s: s.power_W),
    ("strut_energy_kJ_km", "net strut energy", "the net hydraulic energy into the strut",
     lambda s: s.strut_power_W),
    ("coil_energy_kJ_km", "coil energy", "the coil's electrical energy",
     lambda s: s.coil_power_W),
)  # fmt: skip
METRICS += [
    Metric(key, label, "kJ/km",
           f"{what} per distance driven: its mean power over the speed (kJ/km = J/m; none on "
           "a road without a speed, a sine sweep)",
           _per_distance(signal), detail=key == "pump_energy_kJ_km", fmt=".2f", since=5,
           optional=True)
    for key, label, what, signal in _ENERGIES
]  # fmt: skip


def register(metric: Metric) -> None:
    """Add ``metric`` (a user's own) to :data:`METRICS`; ValueError if its key is taken."""
    if any(m.key == metric.key for m in METRICS):
        raise ValueError(f"metric {metric.key!r} is declared already")
    if metric.kind not in ("number", "label", "bands"):
        raise ValueError(f"metric kind must be number, label or bands, got {metric.kind!r}")
    METRICS.append(metric)


def metric(key: str) -> Metric:
    for m in METRICS:
        if m.key == key:
            return m
    raise KeyError(f"no metric {key!r}; the metrics are {[m.key for m in METRICS]}")


def schema_version() -> int:
    """The results schema's version: the newest metric's ``since``."""
    return max(m.since for m in METRICS)


def schema() -> str:
    """The results schema of a run written now (``suspension-testbed/ride-comfort/N``)."""
    return f"{SCHEMA_PREFIX}{schema_version()}"


def readable_schemas() -> tuple[str, ...]:
    """Every schema a results file may have and still be read (1 to the present one)."""
    return tuple(f"{SCHEMA_PREFIX}{n}" for n in range(1, schema_version() + 1))


def version_of(schema_name: str) -> int:
    """The version number of a readable schema name."""
    return int(schema_name[len(SCHEMA_PREFIX) :])


def compute(segment: Segment) -> dict[str, Any]:
    """Every metric of one run's scored samples, by key."""
    return {m.key: m.compute(segment) for m in METRICS}


def flat(metrics: dict) -> dict[str, float]:
    """A run's numeric metrics, bands flattened as ``band_<name>`` (labels left out)."""
    out: dict[str, float] = {}
    for m in METRICS:
        if m.key not in metrics:
            continue
        x = metrics[m.key]
        if x is None:  # not defined for this run (an energy per km without a speed)
            continue
        if m.kind == "bands":
            out.update({f"band_{b}": float(v) for b, v in x.items()})
        elif m.kind == "number":
            out[m.key] = float(x)
    return out


def columns(table: str) -> list[tuple[str, str, Metric]]:
    """The report's columns of ``table`` ("summary" or "detail"): ``(flat key, header,
    metric)``, bands one column each."""
    out = []
    for m in METRICS:
        if not getattr(m, table):
            continue
        if m.kind == "bands":
            out += [(f"band_{b}", f"{b.replace('Hz', ' Hz')} {m.label} {m.unit}", m)
                    for b in SEED_BANDS_HZ]  # fmt: skip
        else:
            out.append((m.key, m.header(), m))
    return out
