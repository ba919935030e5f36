"""No free trim: a heavier car than the design is levelled by the controller or not at all.

The env's reference (the delta action's zero, the pressure observation's offset) is the
design car's rest (``EnvConfig.design_car``), what an ECU knows. Every controller is
driven, designed for the nominal car, on the full valve with 25 % more sprung mass over
ISO C at 20 m/s; a controller that declares ``levels_payload`` must keep its mean travel
after 5 s within ``LEVELLED_WITHIN_M`` and end no run early, and one that does not must
fail to (so that the list the report and the README print is measured both ways).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from benchmarks.ride_comfort import run_suite
from benchmarks.suite_files import Scenario
from controllers.base import LEVELLED_WITHIN_M
from controllers.registry import controller_factories
from envs.config import EnvConfig
from envs.core import SuspensionBatch
from suspension.vehicle.corner import PlantParams

NOMINAL = PlantParams()
HEAVY = dataclasses.replace(
    NOMINAL, car=dataclasses.replace(NOMINAL.car, sprung_mass_kg=1.25 * NOMINAL.car.sprung_mass_kg)
)
SEEDS = (1, 2, 3, 4)


def test_the_env_references_the_design_car_not_the_car_driven():
    free = SuspensionBatch(EnvConfig(car=HEAVY), 1)
    ecu = SuspensionBatch(EnvConfig(car=HEAVY, design_car=NOMINAL), 1)
    nominal = SuspensionBatch(EnvConfig(), 1)
    assert ecu.reference_command == nominal.reference_command != free.reference_command
    ecu.reset_cars(np.array([0]))
    free.reset_cars(np.array([0]))
    assert ecu.p_static[0] == NOMINAL.static_pressure_Pa
    # the same heavy car at rest, observed about the nominal pressure: its load shows
    p_obs = ecu.obs[0, 3] * 3e6
    assert p_obs == pytest.approx(HEAVY.static_pressure_Pa - NOMINAL.static_pressure_Pa, rel=0.02)
    assert free.obs[0, 3] == pytest.approx(0.0, abs=0.02)
    # the full state, too, is taken about the design car's rest, not the driven car's
    full = SuspensionBatch(EnvConfig(car=HEAVY, design_car=NOMINAL, full_state=True), 1)
    full.reset_cars(np.array([0]))
    offset = (full.rest[0] - nominal.rest[0]) / full._state_scale
    assert np.abs(offset).max() > 0.1  # the heavy car's rest differs from the nominal's
    np.testing.assert_allclose(full.obs[0, -full.model.n_states :],
                               np.clip(offset, -10.0, 10.0), atol=1e-9)  # fmt: skip


@pytest.fixture(scope="module")
def laden_run():
    sc = Scenario("laden_C_20", {"road_classes": ("C",), "speed_range_m_s": (20.0, 20.0)},
                  SEEDS, 10.0, car=HEAVY)  # fmt: skip
    names = list(controller_factories())
    runs, traces = run_suite([sc], names, "full_valve", NOMINAL)
    return names, runs, traces[sc.name]


def test_the_controllers_that_say_they_level_do_and_the_others_do_not(laden_run):
    names, _, tr = laden_run
    factories = controller_factories()
    k5 = round(5.0 / (tr.time_s[1] - tr.time_s[0]))
    verdict = {}
    for c, name in enumerate(names):
        cars = [c * len(SEEDS) + s for s in range(len(SEEDS))]
        ended = [int(tr.ended_at[k]) < tr.time_s.size for k in cars]
        heights = [float(np.mean(tr.travel_m[k5:, k])) for k in cars]
        levelled = not any(ended) and max(abs(h) for h in heights) <= LEVELLED_WITHIN_M
        says = getattr(factories[name], "levels_payload", False)
        verdict[name] = (says, levelled, sum(ended), np.round(1e3 * np.array(heights), 1))
    wrong = {n: v for n, v in verdict.items() if v[0] != v[1]}
    assert not wrong, f"declared (levels, measured, ended, mm after 5 s): {wrong}"
    assert any(v[0] for v in verdict.values())  # the comparison means something


def test_a_sealed_strut_filled_for_the_design_car_sags_under_a_payload_by_its_gas_law():
    from suspension.actuators import make_actuator

    strut = HEAVY.strut
    y, _ = make_actuator("ideal_force").parked(HEAVY, NOMINAL)
    sag = (strut.gas_volume_at(HEAVY.static_pressure_Pa)
           - strut.gas_volume_at(NOMINAL.static_pressure_Pa)) / strut.piston_area_m2  # fmt: skip
    assert y[2] == pytest.approx(sag, rel=1e-9) and -strut.bump_travel_m < sag < -0.02
    # a valve supplies its oil: it parks any car at its own rest
    full = make_actuator("full_valve")
    assert np.array_equal(full.parked(HEAVY, NOMINAL)[0], full.rest(HEAVY)[0])
