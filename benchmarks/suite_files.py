"""Suites as data: a suite is a TOML file of scenarios, the built-in ones in ``suites/``.

A suite file (``benchmarks/suites/quick.toml`` is the model) holds an optional
``description`` and ``[[scenario]]`` tables, each with

- ``name`` (unique in the suite), ``description``;
- ``seeds``: road seeds, integers >= 0;
- ``duration_s``: the run's length, a whole number of control periods;
- ``lead_in_s``: seconds left out of the score at the start (default 1 s on a random
  road, 0.5 s on a fixed one), below ``duration_s``;
- ``figures``: any of :data:`FIGURES` (default by the road: random roads the trade-off,
  bands and PSD, a bump or pothole its trace, a sweep the transmissibility);
- ``env``: the env's keywords (:class:`envs.config.EnvConfig`: ``road``, ``road_kwargs``,
  ``road_classes``, ``speed_range_m_s``, ...), checked by the env's own validation when
  the file is read, so a bad suite is refused before anything runs;
- ``condition`` and ``road_label`` (optional): what the scenario varies from the design car
  or sensors (``"payload +25 %"``) and the road it shares with the other conditions (``"C at
  20 m/s"``): a suite with conditions gets the report's robust table (the built-in
  ``robust.toml``);
- ``car`` (optional): a car file (:mod:`suspension.vehicle.car_file`), relative to the
  suite file, that this scenario drives instead of the run's car (a laden car, a soft tyre);
  every controller is still designed for the run's car, what its ECU knows, and the env
  levels nothing for it (``EnvConfig.design_car``): the scenario measures how a controller
  holds on a car it was not designed for.

:func:`load_suite` reads one (a built-in name or a path); :func:`builtin_suites` gives the
built-in ones by name; :func:`with_overrides` applies ``--seeds``, ``--speeds`` and
``--road-classes``. Every refusal is a :class:`SuiteError` naming the file, the scenario
and the field.
"""

from __future__ import annotations

import dataclasses
import tomllib
from dataclasses import dataclass
from pathlib import Path

SUITES_DIR = Path(__file__).parent / "suites"
#: The figures a scenario can ask for.
FIGURES = ("tradeoff", "bands", "psd", "trace", "transmissibility")
_FIELDS = {
    "name",
    "description",
    "seeds",
    "duration_s",
    "lead_in_s",
    "figures",
    "env",
    "car",
    "condition",
    "road_label",
}


class SuiteError(ValueError):
    """A suite file that cannot be run, named with what is wrong."""


@dataclass(frozen=True)
class Scenario:
    """One road condition: env keywords, seeds, duration, scoring lead-in and figures.

    ``kind`` is the road's (``"random"``, or the fixed road's name's family: ``"bump"``
    for a bump or pothole, ``"sweep"``); ``lead_in_s`` and ``figures`` default by it.
    """

    name: str
    env: dict
    seeds: tuple[int, ...]
    duration_s: float
    kind: str = "random"
    description: str = ""
    lead_in_s: float | None = None
    figures: tuple[str, ...] | None = None
    #: the car this scenario drives (None: the run's car, ``--car``)
    car: object = None
    #: the car file it came from, as the suite file names it
    car_file: str | None = None
    #: what this scenario varies from the design (``"payload +25 %"``; "" for none): the
    #: report's robust table holds one row per controller and condition
    condition: str = ""
    #: the road condition it shares with other conditions' scenarios (``"C at 20 m/s"``)
    road_label: str = ""

    def __post_init__(self) -> None:
        if self.lead_in_s is None:
            object.__setattr__(self, "lead_in_s", 1.0 if self.kind == "random" else 0.5)
        if self.figures is None:
            default = {"random": ("tradeoff", "bands", "psd"), "bump": ("trace",),
                       "sweep": ("transmissibility",)}.get(self.kind, ())  # fmt: skip
            object.__setattr__(self, "figures", default)


def _kind(env: dict) -> str:
    road = env.get("road", "random")
    if road == "random":
        return "random"
    return "sweep" if "sweep" in str(road) else "bump"


def builtin_suites() -> dict[str, Path]:
    """The built-in suite files by name (``quick``, ``standard``)."""
    return {p.stem: p for p in sorted(SUITES_DIR.glob("*.toml"))}


def load_suite(name_or_path: str | Path) -> list[Scenario]:
    """The scenarios of a built-in suite (by name) or of a suite file (a path)."""
    builtin = builtin_suites()
    path = builtin.get(str(name_or_path)) or Path(name_or_path)
    if not path.is_file():
        raise SuiteError(f"unknown suite {str(name_or_path)!r}: give a suite file or one of "
                         f"{sorted(builtin)}")  # fmt: skip
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as e:
        raise SuiteError(f"suite {path}: not a readable TOML file ({e})") from None
    bad = sorted(set(data) - {"description", "scenario"})
    if bad:
        raise SuiteError(f"suite {path}: unknown key(s) {bad}; a suite has description and "
                         "[[scenario]] tables")  # fmt: skip
    tables = data.get("scenario")
    if not isinstance(tables, list) or not tables:
        raise SuiteError(f"suite {path}: no [[scenario]] table")
    suite = [_scenario(path, i, t) for i, t in enumerate(tables)]
    names = [s.name for s in suite]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise SuiteError(f"suite {path}: scenario name(s) {dup} used twice")
    return suite


def _scenario(path: Path, i: int, t) -> Scenario:
    where = f"suite {path}, scenario {i + 1}"
    if not isinstance(t, dict):
        raise SuiteError(f"{where}: not a table")
    bad = sorted(set(t) - _FIELDS)
    if bad:
        raise SuiteError(f"{where}: unknown field(s) {bad}; the fields are {sorted(_FIELDS)}")
    for key in ("name", "seeds", "duration_s"):
        if key not in t:
            raise SuiteError(f"{where}: missing {key}")
    name = t["name"]
    if not isinstance(name, str) or not name.strip():
        raise SuiteError(f"{where}: name must be a non-empty string, got {name!r}")
    where = f"suite {path}, scenario {name!r}"
    seeds = t["seeds"]
    ok = [isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in seeds] if (
        isinstance(seeds, list)) else []  # fmt: skip
    if not ok or not all(ok):
        raise SuiteError(f"{where}: seeds must be a non-empty list of integers >= 0, got "
                         f"{seeds!r}")  # fmt: skip
    env = t.get("env", {})
    if not isinstance(env, dict):
        raise SuiteError(f"{where}: env must be a table of the env's keywords, got {env!r}")
    env = {k: tuple(x) if isinstance(x, list) else x for k, x in env.items()}
    figures = t.get("figures")
    if figures is not None:
        if not isinstance(figures, list) or any(f not in FIGURES for f in figures):
            raise SuiteError(f"{where}: figures must be a list of {list(FIGURES)}, got "
                             f"{figures!r}")  # fmt: skip
        figures = tuple(figures)
    car, car_file = None, t.get("car")
    if car_file is not None:
        from suspension.vehicle.car_file import load_car

        if not isinstance(car_file, str):
            raise SuiteError(f"{where}: car must be the path of a car file, got {car_file!r}")
        try:
            car = load_car(path.parent / car_file)
        except ValueError as e:
            raise SuiteError(f"{where}: car: {e}") from None
    for key in ("condition", "road_label"):
        if not isinstance(t.get(key, ""), str):
            raise SuiteError(f"{where}: {key} must be a string, got {t[key]!r}")
    sc = Scenario(name, env, tuple(seeds), t["duration_s"], _kind(env),
                  str(t.get("description", "")), t.get("lead_in_s"), figures, car,
                  car_file, t.get("condition", ""), t.get("road_label", ""))  # fmt: skip
    check(sc, where)
    return sc


def check(sc: Scenario, where: str) -> None:
    """Refuse a scenario the env would refuse, or whose lead-in leaves nothing to score."""
    from envs.config import EnvConfig

    for key, x in (("duration_s", sc.duration_s), ("lead_in_s", sc.lead_in_s)):
        if isinstance(x, bool) or not isinstance(x, (int, float)) or not x >= 0:
            raise SuiteError(f"{where}: {key} must be a number >= 0, got {x!r}")
    if not sc.lead_in_s < sc.duration_s:
        raise SuiteError(f"{where}: lead_in_s ({sc.lead_in_s}) must be below duration_s "
                         f"({sc.duration_s})")  # fmt: skip
    try:
        car = {"car": sc.car} if sc.car is not None else {}
        EnvConfig.from_kwargs(**(sc.env | car | {"episode_s": float(sc.duration_s)}))
    except (ValueError, TypeError) as e:
        raise SuiteError(f"{where}: env: {e}") from None


def with_overrides(suite: list[Scenario], seeds: list[int] | None = None,
                   speeds: list[float] | None = None,
                   road_classes: list[str] | None = None) -> list[Scenario]:  # fmt: skip
    """``suite`` with ``--seeds`` (every random-road scenario's seeds), and with
    ``--speeds`` or ``--road-classes``: its random-road scenarios replaced by one per class
    and speed (each of the suite's own where not given), each like the suite's first
    random-road scenario; the fixed roads kept."""
    rand = [s for s in suite if s.kind == "random"]
    if (speeds or road_classes) and not rand:
        raise SuiteError("--speeds and --road-classes need a suite with a random-road scenario")
    if speeds or road_classes:
        proto = rand[0]
        classes = road_classes or list(dict.fromkeys(
            c for s in rand for c in s.env.get("road_classes", ("A", "B", "C", "D"))))  # fmt: skip
        vs = speeds or list(dict.fromkeys(s.env["speed_range_m_s"][0] for s in rand))
        rand = [dataclasses.replace(proto, name=f"iso_{c}_{v:g}",
                                    description=f"ISO 8608 class {c} at {v:g} m/s",
                                    env=proto.env | {"road_classes": (c,),
                                                     "speed_range_m_s": (v, v)})
                for c in classes for v in vs]  # fmt: skip
        suite = rand + [s for s in suite if s.kind != "random"]
    if seeds:
        suite = [dataclasses.replace(s, seeds=tuple(seeds)) if s.kind == "random" else s
                 for s in suite]  # fmt: skip
    for s in suite:
        check(s, f"scenario {s.name!r}")
    return suite
