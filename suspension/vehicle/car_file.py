"""A car (the corner's strut, quarter car and supply) from a JSON or TOML file, and back.

The file holds up to three tables, each with fields of one parameter class,
SI units in the field names; what a table leaves out keeps its default::

    [car]                        # QuarterCarParams
    sprung_mass_kg = 420.0
    [strut]                      # StrutParams
    precharge_Pa = 3.0e6
    [supply]                     # SupplyParams
    pump_flow_m3_s = 2.5e-4
    kind = "fixed_pump"          # the rig's; the default corner's is "pressure_compensated"

An ``[actuator.NAME]`` table sets the parameters of actuator ``NAME``
(:func:`actuator_parameters`; ``[actuator.semi_active]`` ``c_max_N_s_m = 3000.0``), used
when that actuator is run on this car. The valve is the seed paper's
(:meth:`~suspension.valve.params.ValveParams.seed_paper`) but for what ``[valve.PART]``
tables change, one per part of :class:`~suspension.valve.params.ValveParams`
(``[valve.solenoid]`` ``time_constant_s = 0.1``; ``[valve.spool]`` ``overlap_m = 3e-4``).
An unknown table or field is a ValueError naming it and the ones allowed; a
bad value is the parameter class's own ValueError.
"""

from __future__ import annotations

import dataclasses
import json
import tomllib
from pathlib import Path

from suspension.valve.params import ValveParams
from suspension.valve.supply import SupplyParams
from suspension.vehicle.corner import PlantParams
from suspension.vehicle.quarter_car import QuarterCarParams
from suspension.vehicle.strut import StrutParams

#: The corner a car file's tables change.
DEFAULT = PlantParams()
#: The tables of a car file and the parameter class of each.
SECTIONS: dict[str, type] = {"car": QuarterCarParams, "strut": StrutParams, "supply": SupplyParams}


def car_from_dict(d: dict) -> PlantParams:
    """A :class:`~suspension.vehicle.corner.PlantParams` from a dict of the file's tables."""
    if not isinstance(d, dict):
        raise ValueError(f"a car must be a table of {sorted(SECTIONS)}, got {type(d).__name__}")
    unknown = sorted(set(d) - set(SECTIONS) - {"actuator", "valve"})
    if unknown:
        raise ValueError(f"car: unknown table(s) {unknown}; the tables are "
                         f"{sorted([*SECTIONS, 'actuator', 'valve'])}")  # fmt: skip
    parts = {}
    for name, cls in SECTIONS.items():
        fields = d.get(name, {})
        if not isinstance(fields, dict):
            raise ValueError(f"car: [{name}] must be a table, got {type(fields).__name__}")
        allowed = {f.name for f in dataclasses.fields(cls) if f.init}
        bad = sorted(set(fields) - allowed)
        if bad:
            raise ValueError(
                f"car: [{name}] has unknown field(s) {bad}; it takes {sorted(allowed)}"
            )
        # what a table leaves out keeps the default corner's value (its supply's kind too)
        parts[name] = dataclasses.replace(getattr(DEFAULT, name), **fields)
    return PlantParams(valve=valve_from_dict(d.get("valve", {})), **parts)


def valve_from_dict(tables: dict) -> ValveParams:
    """The seed paper's valve with the fields each ``[valve.PART]`` table gives changed."""
    seed = ValveParams.seed_paper()
    if not isinstance(tables, dict):
        raise ValueError(f"car: [valve] must hold [valve.PART] tables, got {tables!r}")
    parts = {f.name: getattr(seed, f.name) for f in dataclasses.fields(seed)
             if dataclasses.is_dataclass(getattr(seed, f.name))}  # fmt: skip
    changed = {}
    for part, fields in tables.items():
        if part not in parts:
            raise ValueError(f"car: unknown table [valve.{part}]; the valve's parts are "
                             f"{sorted(parts)}")  # fmt: skip
        if not isinstance(fields, dict):
            raise ValueError(f"car: [valve.{part}] must be a table, got {type(fields).__name__}")
        allowed = {f.name for f in dataclasses.fields(parts[part]) if f.init}
        bad = sorted(set(fields) - allowed)
        if bad:
            raise ValueError(
                f"car: [valve.{part}] has unknown field(s) {bad}; it takes {sorted(allowed)}"
            )
        changed[part] = dataclasses.replace(parts[part], **fields)
    return dataclasses.replace(seed, **changed) if changed else seed


def valve_changes(valve: ValveParams) -> dict:
    """The ``[valve.PART]`` tables that turn the seed paper's valve into ``valve`` (only the
    fields that differ)."""
    seed = ValveParams.seed_paper()
    out = {}
    for f in dataclasses.fields(seed):
        a, b = getattr(seed, f.name), getattr(valve, f.name)
        if dataclasses.is_dataclass(a) and a != b:
            out[f.name] = {g.name: getattr(b, g.name) for g in dataclasses.fields(a)
                           if g.init and getattr(a, g.name) != getattr(b, g.name)}  # fmt: skip
    return out


def actuator_parameters(path: str | Path) -> dict[str, dict[str, float]]:
    """The ``[actuator.NAME]`` tables of a car file: ``{name: {parameter: value}}``, each
    checked by building the actuator (ValueError naming the file and what is wrong)."""
    from suspension.actuators import make_actuator

    p = Path(path)
    text = p.read_text(encoding="utf-8")
    d = json.loads(text) if p.suffix == ".json" else tomllib.loads(text)
    tables = d.get("actuator", {}) if isinstance(d, dict) else {}
    if not isinstance(tables, dict) or not all(isinstance(t, dict) for t in tables.values()):
        raise ValueError(f"car file {str(p)!r}: [actuator] must hold [actuator.NAME] tables")
    for name, params in tables.items():
        try:
            make_actuator(name, **params)
        except (ValueError, TypeError) as e:
            raise ValueError(f"car file {str(p)!r}: [actuator.{name}]: {e}") from None
    return tables


def car_to_dict(params: PlantParams) -> dict:
    """The file's tables of a car (every field, defaults included; the valve's only where it
    differs from the seed paper's)."""
    out = {name: dataclasses.asdict(getattr(params, name)) for name in SECTIONS}
    changes = valve_changes(params.valve)
    if changes:
        out["valve"] = changes
    return out


def load_car(path: str | Path) -> PlantParams:
    """Read a car from a ``.json`` or ``.toml`` file (module docstring)."""
    p = Path(path)
    if not p.is_file():
        what = "is a folder, not a file" if p.is_dir() else "does not exist"
        raise ValueError(f"car file {str(p)!r} {what}")
    if p.suffix not in (".json", ".toml"):
        raise ValueError(f"car file must end in .json or .toml, got {p.name!r}")
    try:
        text = p.read_text(encoding="utf-8")
        d = json.loads(text, parse_constant=_no_constant) if p.suffix == ".json" else (
            tomllib.loads(text))  # fmt: skip
    except (OSError, UnicodeDecodeError, ValueError) as e:  # JSON and TOML errors among them
        raise ValueError(
            f"car file {str(p)!r} is not readable {p.suffix[1:].upper()} ({e})"
        ) from None
    return car_from_dict(d)


def _no_constant(name: str):
    """JSON's NaN and Infinity are no car parameter."""
    raise ValueError(f"{name} is not a number a car can have")


def save_car(params: PlantParams, path: str | Path) -> None:
    """Write a car as JSON (every field), to be read back by :func:`load_car`."""
    Path(path).write_text(json.dumps(car_to_dict(params), indent=2) + "\n")
