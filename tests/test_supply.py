"""The supplies: each pump's delivery law, and its power against an independent flow balance.

The pump's shaft power (``Y.PUMP_POWER``) comes from the supply's own law (delivery at the
supply pressure over the efficiency); the valve's draw (``Y.HYDRAULIC_POWER``) from the
valve's flows, and the relief's spill from the relief law. Conservation of flow in the
supply chamber ties them: the pump delivers what the valve takes plus what the relief spills
(the chamber's compression stores next to nothing over a run).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from envs.vector import ActiveSuspensionVectorEnv
from suspension.valve.supply import (
    FIXED_PUMP,
    PRESSURE_COMPENSATED,
    RELIEF_SMOOTHING_PA,
    SupplyParams,
    pump_delivery,
    pump_delivery_slope,
    relief_flow,
)
from suspension.vehicle.corner import PlantParams
from suspension.vehicle.layout import Y

PC = SupplyParams.production()


def test_pump_delivery_laws_and_slopes():
    q, pc, band = PC.pump_flow_m3_s, PC.compensator_pressure_Pa, PC.compensator_band_Pa
    for p in (0.0, 5e6, 12e6):
        assert pump_delivery(p, q, FIXED_PUMP, pc, band) == q
    # 0.1 MPa from a corner the smoothing (eps = 5 kPa) is off by g eps^2 / (4 d) at most
    tail = q / band * RELIEF_SMOOTHING_PA**2 / (4 * 0.1e6)
    assert pump_delivery(pc - band - 0.1e6, q, PRESSURE_COMPENSATED, pc, band) == pytest.approx(
        q, abs=tail)  # fmt: skip
    assert pump_delivery(pc - band / 2, q, PRESSURE_COMPENSATED, pc, band) == pytest.approx(
        q / 2, rel=1e-3)  # fmt: skip
    assert pump_delivery(pc + 0.1e6, q, PRESSURE_COMPENSATED, pc, band) == pytest.approx(
        0.0, abs=tail)  # fmt: skip
    for p in (pc - band - 3e3, pc - band / 3, pc - 2e3, pc + 1e3):
        h = 10.0
        fd = (pump_delivery(p + h, q, 1, pc, band) - pump_delivery(p - h, q, 1, pc, band)) / (2 * h)
        assert pump_delivery_slope(p, q, 1, pc, band) == pytest.approx(fd, rel=1e-5, abs=1e-16)
    with pytest.raises(ValueError, match="kind"):
        SupplyParams(kind="windmill")
    with pytest.raises(ValueError, match="compensator_pressure_Pa"):
        SupplyParams(kind="pressure_compensated", compensator_pressure_Pa=10.4e6)


def _run(supply: SupplyParams, n: int = 150):
    car = dataclasses.replace(PlantParams(), supply=supply)
    env = ActiveSuspensionVectorEnv(2, car=car, road_classes=("C",),
                                    speed_range_m_s=(20.0, 20.0), episode_s=2.0)  # fmt: skip
    env.reset(seed=[1, 2])
    rng = np.random.default_rng(0)
    pump, valve, spill = [], [], []
    for _ in range(n):
        _, _, _, _, info = env.step(rng.uniform(-0.5, 0.5, (2, 1)).astype(np.float32))
        p1 = env.core._out[:, Y.SUPPLY_PRESSURE]
        pump.append(info["pump_power_W"] * supply.pump_efficiency)
        valve.append(info["hydraulic_power_W"])
        spill.append([p * relief_flow(p, supply.relief_cracking_pressure_Pa,
                                      supply.relief_gain_m3_s_Pa) for p in p1])  # fmt: skip
    return np.mean(pump), np.mean(valve), np.mean(spill)


@pytest.mark.parametrize("supply", [SupplyParams(), PC], ids=["fixed_pump", "pressure_compensated"])
def test_the_pumps_power_is_the_valves_draw_plus_the_reliefs_spill(supply):
    pump, valve, spill = _run(supply)
    assert pump == pytest.approx(valve + spill, rel=0.01)
    if supply.kind == "fixed_pump":  # at the relief whatever the valve takes: ~2.1 kW
        assert 2.0e3 < pump < 2.2e3 and spill > 0.7 * pump
    else:  # it delivers what the valve draws; the relief stays shut
        assert spill < 1e-3 * pump and pump < 0.3 * 2.0e3
