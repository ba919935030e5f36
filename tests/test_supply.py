"""The supplies: each pump's delivery law, and its power against an independent balance.

The pump's shaft power (``Y.PUMP_POWER``) comes from the supply's own law (delivery at the
supply pressure over the efficiency); the valve's draw (``Y.HYDRAULIC_POWER``) from the
valve's flows, and the relief's spill from the relief law. Conservation of flow in the
supply chamber ties them: the pump delivers what the valve takes plus what the relief spills
(the chamber's compression stores next to nothing over a run). The accumulator circuit
stores what the pump charges less what the valve draws: its gas's closed-form energy
change (:meth:`SupplyParams.accumulator_energy_J`) is checked against the two, integrated
step by step on the compiled kernels.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from envs.vector import ActiveSuspensionVectorEnv
from suspension.rig.test_rig import RigParams
from suspension.simulator import BatchSimulator
from suspension.valve.supply import (
    FIXED_PUMP,
    PRESSURE_COMPENSATED,
    RELIEF_SMOOTHING_PA,
    SupplyParams,
    accumulator_compliance,
    pump_delivery,
    pump_delivery_slope,
    relief_flow,
    unloader_loaded,
)
from suspension.vehicle.corner import PlantParams
from suspension.vehicle.layout import Y
from suspension.vehicle.plant import X

PC = SupplyParams.production()


def test_pump_delivery_laws_and_slopes():
    q, pc, band = PC.pump_flow_m3_s, PC.compensator_pressure_Pa, PC.compensator_band_Pa
    for p in (0.0, 5e6, 12e6):
        assert pump_delivery(p, q, FIXED_PUMP, pc, band, 1.0) == q
    # 0.1 MPa from a corner the smoothing (eps = 5 kPa) is off by g eps^2 / (4 d) at most
    tail = q / band * RELIEF_SMOOTHING_PA**2 / (4 * 0.1e6)

    def pc_delivery(p):
        return pump_delivery(p, q, PRESSURE_COMPENSATED, pc, band, 1.0)

    assert pc_delivery(pc - band - 0.1e6) == pytest.approx(q, abs=tail)
    assert pc_delivery(pc - band / 2) == pytest.approx(q / 2, rel=1e-3)
    assert pc_delivery(pc + 0.1e6) == pytest.approx(0.0, abs=tail)
    for p in (pc - band - 3e3, pc - band / 3, pc - 2e3, pc + 1e3):
        h = 10.0
        fd = (
            pump_delivery(p + h, q, 1, pc, band, 1.0) - pump_delivery(p - h, q, 1, pc, band, 1.0)
        ) / (2 * h)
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


ACC = SupplyParams.accumulator()


def test_accumulator_gas_law_and_compliance():
    """The compliance is the gas law's -dV/dp, its slope the compliance's (central
    differences), and the stored energy's derivative is the pressure times the oil taken in."""
    v0, p_pre, n = ACC.accumulator_volume_m3, ACC.accumulator_precharge_abs_Pa, 1.4
    for p in (8.0e6, 9.2e6, 10.0e6):
        h = 1e3
        c, dc = accumulator_compliance(p, v0, p_pre, n)
        dv = (ACC.accumulator_gas_volume_m3(p + h) - ACC.accumulator_gas_volume_m3(p - h)) / 2 / h
        assert c == pytest.approx(-dv, rel=1e-7)
        c_up = accumulator_compliance(p + h, v0, p_pre, n)[0]
        c_dn = accumulator_compliance(p - h, v0, p_pre, n)[0]
        assert dc == pytest.approx((c_up - c_dn) / (2 * h), rel=1e-6)
        de = (ACC.accumulator_energy_J(p + h) - ACC.accumulator_energy_J(p - h)) / (2 * h)
        assert de == pytest.approx(p * c, rel=1e-6)  # dE = p dV_oil = p C dp
    assert accumulator_compliance(ACC.accumulator_precharge_Pa - 1e3, v0, p_pre, n) == (0.0, 0.0)
    assert ACC.accumulator_energy_J(ACC.accumulator_precharge_Pa) == pytest.approx(0.0, abs=1e-9)
    iso = dataclasses.replace(ACC, accumulator_polytropic_index=1.0)
    de = (iso.accumulator_energy_J(9e6 + 1e3) - iso.accumulator_energy_J(9e6 - 1e3)) / 2e3
    assert de == pytest.approx(9e6 * accumulator_compliance(9e6, v0, p_pre, 1.0)[0], rel=1e-6)
    # the unloading valve's hysteresis
    assert unloader_loaded(0.0, 8.4e6, 8.5e6, 10e6) == 1.0
    assert unloader_loaded(1.0, 9.0e6, 8.5e6, 10e6) == 1.0
    assert unloader_loaded(0.0, 9.0e6, 8.5e6, 10e6) == 0.0
    assert unloader_loaded(1.0, 10.1e6, 8.5e6, 10e6) == 0.0
    with pytest.raises(ValueError, match="cut_in_pressure_Pa"):
        SupplyParams.accumulator(cut_in_pressure_Pa=7e6)  # below the precharge
    with pytest.raises(ValueError, match="cut_out_pressure_Pa"):
        SupplyParams.accumulator(cut_out_pressure_Pa=10.4e6)  # above the relief's cracking
    with pytest.raises(ValueError, match="accumulator"):
        RigParams(supply=ACC)


def _accumulator_run(model: str, duration_s: float):
    """One car on ``model`` with the accumulator circuit, a 1.5 Hz current sine about its
    rest on a level road, stepped one physics step per call; the supply's signals."""
    car = PlantParams(supply=ACC)
    h = 4e-4 if model == "full_valve" else 5e-3
    sim = BatchSimulator(model, 1, car=car, control_period_s=h, physics_step_s=h)
    sim.reset()
    ns = sim.n_road_samples
    zero_road, zero = np.zeros((1, ns)), np.zeros(1)
    n = round(duration_s / h)
    p1, loaded, draw, pump = (np.empty(n + 1) for _ in range(4))
    out = sim.outputs(np.array([sim.rest_command]), zero, zero)
    p1[0], loaded[0] = out[0, Y.SUPPLY_PRESSURE], sim.y[0, X.SUPPLY_LOADED]
    draw[0], pump[0] = out[0, Y.HYDRAULIC_POWER], out[0, Y.PUMP_POWER]
    for k in range(n):
        cmd = np.array([sim.rest_command + 0.08 * np.sin(2 * np.pi * 1.5 * k * h)])
        sim.advance(cmd, zero_road, zero_road)
        out = sim.outputs(cmd, zero, zero)
        p1[k + 1], loaded[k + 1] = out[0, Y.SUPPLY_PRESSURE], sim.y[0, X.SUPPLY_LOADED]
        draw[k + 1], pump[k + 1] = out[0, Y.HYDRAULIC_POWER], out[0, Y.PUMP_POWER]
    assert not sim.failed().any()
    return h, p1, loaded, draw, pump


@pytest.mark.parametrize(("model", "tol"), [("full_valve", 5e-4), ("reduced_valve", 3e-3)])
def test_accumulator_stores_the_charge_less_the_draw(model, tol):
    """Energy: the gas's closed-form energy change equals what the pump charged (its delivery
    at the line pressure, less the relief's spill) less what the valve drew, integrated by
    the trapezoidal rule with the unloading valve's state of each step; the circuit cycles
    between its cut-in and cut-out pressures; the pump's shaft power is the charge over the
    efficiency while loaded, its flow against the unloaded pressure while not. Measured:
    7e-5 of the energy turned over on the full valve (0.4 ms steps), 9e-4 on the reduced
    one (its 5 ms RK4 steps against the trapezoid's)."""
    h, p1, loaded, draw, pump = _accumulator_run(model, 8.0 if model == "full_valve" else 12.0)
    state = loaded[:-1]  # the unloading valve's state through each step (switched after it)

    def charging(p, on):
        return p * np.array([ACC.net_flow_m3_s(x, bool(s)) for x, s in zip(p, on, strict=True)])

    charge = float(np.sum(0.5 * h * (charging(p1[:-1], state) + charging(p1[1:], state))))
    drawn = float(np.sum(0.5 * h * (draw[:-1] + draw[1:])))
    stored = ACC.accumulator_energy_J(p1[-1]) - ACC.accumulator_energy_J(p1[0])
    switches = int(np.sum(np.abs(np.diff(loaded))))
    assert switches >= 3, switches  # it charged and unloaded, more than once
    assert ACC.cut_in_pressure_Pa - 0.1e6 < p1.min() and p1.max() < ACC.cut_out_pressure_Pa + 0.1e6
    assert abs(stored - (charge - drawn)) < tol * (charge + drawn), (stored, charge, drawn)
    on = loaded > 0.5
    q, eff = ACC.pump_flow_m3_s, ACC.pump_efficiency
    assert pump[on] == pytest.approx(p1[on] * q / eff, rel=1e-12)
    assert pump[~on] == pytest.approx(np.full((~on).sum(), ACC.unloaded_pressure_Pa * q / eff))
    # and it costs far less than the fixed pump's ~2.1 kW
    assert np.mean(pump) < 0.3 * 2.0e3
