"""The coupled plant: equilibrium, conservation, tyre lift-off, stops, linearisation."""

import dataclasses
import re

import numpy as np
import pytest

from suspension.fluid import P_ATM_PA
from suspension.road import Bump, Pothole
from suspension.valve.model import N_VALVE_FLOWS, QF, VX, bulk_modulus, chamber_volumes, valve_flows
from suspension.valve.supply import SupplyParams, relief_flow
from suspension.vehicle.corner import PlantParams
from suspension.vehicle.corner_physics import cylinder_bulk_modulus, damper_flow
from suspension.vehicle.layout import PP, Y, supply_delivery
from suspension.vehicle.linearize import linearize
from suspension.vehicle.plant import N_INPUTS, N_PLANT_STATES, U, X, tyre_force
from suspension.vehicle.plant_model import Plant
from suspension.vehicle.quarter_car import QuarterCarParams
from suspension.vehicle.strut import StrutParams


@pytest.fixture(scope="module")
def plant():
    return Plant()


@pytest.fixture(scope="module")
def lin(plant):
    return linearize(plant)


def test_static_equilibrium_carries_the_weight(plant):
    eq = plant.equilibrium()
    car = plant.params.car
    y = plant.outputs(eq.state, eq.inputs)
    strut_force = plant.params.strut.piston_area_m2 * eq.strut_pressure_Pa
    assert strut_force == pytest.approx(car.sprung_mass_kg * car.gravity_m_s2, rel=1e-9)
    assert y[Y.TYRE_LOAD] == pytest.approx(car.static_tyre_load_N, rel=1e-9)
    assert y[Y.TRAVEL] == pytest.approx(0.0, abs=1e-12)
    assert y[Y.BODY_ACCEL] == pytest.approx(0.0, abs=1e-9)
    # the strut pressure sits near the valve's 5 MPa mid-range, the current inside its range
    assert 4.0e6 < eq.strut_pressure_Pa < 6.0e6
    assert 0.05 < eq.current_A < 0.7
    # and it is a rest point of the full right-hand side
    dy = plant.rhs(eq.state, eq.inputs)
    assert np.max(np.abs(dy[X.Z_BODY :])) < 1e-6
    assert abs(dy[X.P_CYL]) < 1.0  # Pa/s


@pytest.mark.parametrize("supply", ["production", "accumulator"])
def test_coupled_oil_volume_balance_holds_at_any_state(plant, rng, supply):
    """What the chambers, cylinder and sphere (and a supply accumulator) store is what the
    pump gives less what leaves for tank, at any state (displacement terms cancel)."""
    if supply == "accumulator":
        plant = Plant(PlantParams(supply=SupplyParams.accumulator()))
    vp, pp = plant.vp, plant.pp
    eq = plant.equilibrium()
    for k in range(40):
        y = eq.state.copy()
        y[X.SUPPLY_LOADED] = float(k % 2)
        y[VX.P1 : VX.P6 + 1] += rng.uniform(-2e6, 2e6, 6)
        y[VX.X_S] = rng.uniform(-0.8e-3, 0.8e-3)
        y[VX.V_S] = rng.normal(0, 0.05)
        y[VX.V_P] = rng.normal(0, 0.05)
        y[X.P_CYL] += rng.uniform(-1e6, 1e6)
        y[X.V_GAS] *= rng.uniform(0.8, 1.2)
        y[X.Z_BODY] = rng.uniform(-0.05, 0.05)
        y[X.V_BODY] = rng.normal(0, 0.5)
        y[X.V_WHEEL] = rng.normal(0, 0.5)
        u = np.array([rng.uniform(0, 0.7), 0.0, 0.0])
        dy = plant.rhs(y, u)
        vol = np.empty(6)
        chamber_volumes(y, vp, vol)
        slots = (VX.P1, VX.P2, VX.P3, VX.P4, VX.P5, VX.P6)
        stored = sum(vol[k] / bulk_modulus(y[s], vp) * dy[s] for k, s in enumerate(slots))
        travel = y[X.Z_BODY] - y[X.Z_WHEEL]
        v_cyl = pp[PP.V_CYL] + pp[PP.A_PISTON] * travel
        stored += v_cyl / cylinder_bulk_modulus(y[X.P_CYL], vp, pp) * dy[X.P_CYL]
        stored += pp[PP.A_PISTON] * (y[X.V_BODY] - y[X.V_WHEEL])  # the cylinder's growth
        stored += -dy[X.V_GAS]  # oil into the sphere
        if supply == "accumulator":  # oil into the supply's accumulator: C dP1/dt
            stored += (
                plant.params.supply.accumulator_gas_volume_m3(y[VX.P1])
                / (plant.params.supply.accumulator_polytropic_index * (y[VX.P1] + P_ATM_PA))
                * dy[VX.P1]
            )
        q = np.empty(N_VALVE_FLOWS)
        valve_flows(y, y[X.P_CYL], vp, q)
        net = (
            supply_delivery(
                y[VX.P1], pp, y[X.SUPPLY_LOADED]
            )  # the default corner's compensated pump
            - relief_flow(y[VX.P1], pp[PP.P_CRACK], pp[PP.RELIEF_GAIN])
            - q[QF.Q_O]
            - q[QF.Q_R]
        )
        assert stored == pytest.approx(net, abs=1e-12 * (pp[PP.Q_PUMP] + np.abs(q).sum()))


def test_sphere_follows_the_polytropic_gas_law(plant):
    s = plant.params.strut
    for p in (3e6, 5e6, 8e6):
        v = s.gas_volume_at(p)
        y = plant.equilibrium().state.copy()
        y[X.V_GAS] = v
        y[X.P_CYL] = p
        # no pressure drop across the damper: no flow
        assert damper_flow(p, v, plant.vp, plant.pp) == pytest.approx(0.0, abs=1e-12)
    # stiffness against a finite difference of the gas law, N/m
    p0, h = 4.9e6, 1e-9
    v0 = s.gas_volume_at(p0)
    from suspension.vehicle.corner_physics import gas_pressure

    dp_dv = (gas_pressure(v0 + h, plant.pp) - gas_pressure(v0 - h, plant.pp)) / (2 * h)
    assert -dp_dv * s.piston_area_m2**2 == pytest.approx(s.gas_stiffness_N_m(p0), rel=1e-6)


def test_tyre_pushes_and_never_pulls(plant):
    eq = plant.equilibrium()
    y = eq.state.copy()
    car = plant.params.car
    y[X.Z_WHEEL] = car.static_tyre_deflection_m + 0.01  # wheel 1 cm above the road surface
    assert tyre_force(y, 0.0, 0.0, plant.pp) == 0.0
    dy = plant.rhs(y, eq.inputs)
    f_strut = plant.params.strut.piston_area_m2 * y[X.P_CYL]
    assert dy[X.V_WHEEL] == pytest.approx(
        -f_strut / car.unsprung_mass_kg - car.gravity_m_s2, rel=1e-9
    )
    y[X.Z_WHEEL] = -0.01  # pressed 1 cm deeper than static
    assert tyre_force(y, 0.0, 0.0, plant.pp) == pytest.approx(
        car.static_tyre_load_N + car.tyre_stiffness_N_m * 0.01
    )


def test_pothole_at_speed_lifts_the_tyre_off(plant):
    road = Pothole(depth_m=0.06, length_m=0.4, speed_m_s=15.0, start_s=0.1)
    t = np.linspace(0, 0.6, 1201)
    sol = plant.simulate(road, t, max_step_s=1e-3)
    load = sol["tyre_load"]
    assert np.all(load >= 0.0)
    assert np.mean(load == 0.0) > 0.01  # airborne for a while
    assert np.all(np.isfinite(sol.states))


def test_travel_stops_push_back_linearly(plant):
    eq = plant.equilibrium()
    s = plant.params.strut
    y = eq.state.copy()
    y[X.Z_BODY] = -(s.bump_travel_m + 0.01)  # 1 cm into the bump stop
    base = eq.state.copy()
    base[X.Z_BODY] = y[X.Z_BODY] + 0.011  # same pressures, 1 mm short of the stop
    m_s = plant.params.car.sprung_mass_kg
    d_acc = plant.rhs(y, eq.inputs)[X.V_BODY] - plant.rhs(base, eq.inputs)[X.V_BODY]
    assert d_acc == pytest.approx(s.stop_stiffness_N_m * 0.01 / m_s, rel=1e-9)
    y[X.Z_BODY] = s.rebound_travel_m + 0.01
    base[X.Z_BODY] = s.rebound_travel_m - 0.001
    d_acc = plant.rhs(y, eq.inputs)[X.V_BODY] - plant.rhs(base, eq.inputs)[X.V_BODY]
    assert d_acc == pytest.approx(-s.stop_stiffness_N_m * 0.01 / m_s, rel=1e-9)


@pytest.mark.slow
def test_a_large_bump_is_caught_by_the_bump_stop(plant):
    road = Bump(height_m=0.12, length_m=2.0, speed_m_s=8.0, start_s=0.05)
    t = np.linspace(0, 0.6, 601)
    sol = plant.simulate(road, t, max_step_s=1e-3)
    travel = sol["travel"]
    bump = plant.params.strut.bump_travel_m
    assert travel.min() < -bump  # it reaches the stop ...
    assert travel.min() > -bump - 0.03  # ... and the stop holds it


def test_linearisation_matches_directional_finite_differences(plant, lin, rng):
    """A x for random directions x against central differences along x, a different
    difference scheme and step from the column-wise one the linearisation uses."""
    eq = plant.equilibrium()
    for _ in range(10):
        d = rng.normal(size=N_PLANT_STATES) * plant.scale
        # (the control orifice is laminar only below ~20 Pa: stay well inside that)
        for eps in (2e-5, 5e-5):
            fd = (
                plant.rhs(eq.state + eps * d, eq.inputs) - plant.rhs(eq.state - eps * d, eq.inputs)
            ) / (2 * eps)
            np.testing.assert_allclose(lin.A @ d, fd, rtol=2e-3, atol=1e-6 * np.abs(fd).max())
    du = np.array([1e-3, 1e-4, 1e-3])
    fd = (plant.rhs(eq.state, eq.inputs + du) - plant.rhs(eq.state, eq.inputs - du)) / 2
    np.testing.assert_allclose(lin.B @ du, fd, rtol=1e-3, atol=1e-9 * np.abs(fd).max())
    ss = lin.state_space()
    assert ss.ninputs == N_INPUTS and "road_m" in ss.input_labels
    assert "body_accel_m_s2" in ss.output_labels and "P_CYL" in ss.state_labels


def test_linear_modes_match_the_closed_form_estimates(plant, lin):
    from suspension.vehicle.frequency_response import modal_frequencies

    f_body, f_wheel = modal_frequencies(lin)
    k = plant.params.strut.gas_stiffness_N_m(plant.params.static_pressure_Pa)
    car = plant.params.car
    assert f_body == pytest.approx(car.body_mode_estimate_Hz(k), rel=0.05)
    assert f_wheel == pytest.approx(car.wheel_hop_estimate_Hz(k), rel=0.05)
    assert 1.0 < f_body < 1.5 and 10.0 < f_wheel < 13.0


def test_blocked_valve_passes_no_flow(plant):
    blocked = Plant(plant.params, valve_connected=False)
    eq = plant.equilibrium()
    y = eq.state.copy()
    y[X.P_CYL] += 1e6
    assert blocked.outputs(y, eq.inputs)[Y.VALVE_FLOW] == 0.0
    assert plant.outputs(y, eq.inputs)[Y.VALVE_FLOW] < 0.0  # connected: back into the valve


@pytest.mark.parametrize(
    ("cls", "field", "bad"),
    [
        (QuarterCarParams, "sprung_mass_kg", -400.0),
        (QuarterCarParams, "unsprung_mass_kg", 0.0),
        (QuarterCarParams, "tyre_stiffness_N_m", -1.0),
        (StrutParams, "piston_diameter_m", 0.0),
        (StrutParams, "accumulator_volume_m3", -1e-3),
        (StrutParams, "stop_stiffness_N_m", float("nan")),
    ],
)
def test_bad_plant_parameters_are_refused_by_name(cls, field, bad):
    with pytest.raises(ValueError, match=rf"{cls.__name__}\.{field}"):
        cls(**{field: bad})


def test_inconsistent_plant_is_refused():
    with pytest.raises(ValueError, match="static strut pressure"):
        PlantParams(strut=StrutParams(precharge_Pa=6e6))
    with pytest.raises(ValueError, match="cylinder_volume_m3 must exceed"):
        StrutParams(cylinder_volume_m3=1e-5)
    heavy = dataclasses.replace(QuarterCarParams(), sprung_mass_kg=1200.0)
    with pytest.raises(ValueError, match="relief valve's cracking pressure"):
        PlantParams(car=heavy)


def test_simulate_refuses_a_current_outside_the_rated_range(plant):
    with pytest.raises(ValueError, match=r"current must lie in \[0, 0.8\]"):
        plant.simulate(None, np.array([0.0, 0.1]), current=1.5)
    assert U.CURRENT == 0


@pytest.mark.parametrize(
    "toml, field",
    [
        ("[car]\ntyre_stiffness_N_m = 220.0\n", r"tyre_stiffness_N_m must lie in \[50000"),
        ("[car]\ntyre_stiffness_N_m = 1.0\n", r"tyre_stiffness_N_m must lie in \[50000"),
        ("[car]\nsprung_mass_kg = 4.0e4\n", r"QuarterCarParams\.sprung_mass_kg must lie in"),
        ("[car]\nsprung_mass_kg = 1900.0\ntyre_stiffness_N_m = 6.0e4\n", r"static deflection"),
        ("[strut]\npiston_diameter_m = 32.0\n", r"StrutParams\.piston_diameter_m must lie in"),
        ("[strut]\nbump_travel_m = 0.5\n", r"StrutParams\.bump_travel_m must lie in"),
        ("[supply]\npump_flow_m3_s = 12.0\n", r"SupplyParams\.pump_flow_m3_s must lie in"),
        ("[strut]\nprecharge_Pa = 9.0e6\n", r"static strut pressure"),
    ],
    ids=["kN/m typed as N/m", "1 N/m", "40 t corner", "tyre too soft for its load",
         "32 m bore", "0.5 m to the bump stop", "12 m^3/s pump (L/min)",
         "precharge above the static pressure"],
)  # fmt: skip
def test_an_implausible_car_is_refused_before_any_run(tmp_path, capsys, toml, field):
    """The issue's car (a 220 N/m tyre) ran to exit 0 with passive's ride index 0.038."""
    from benchmarks import ride_comfort

    car = tmp_path / "car.toml"
    car.write_text(toml)
    out = tmp_path / "run"
    with pytest.raises(SystemExit) as e:
        ride_comfort.main(["--car", str(car), "--out", str(out)])
    assert e.value.code == 2
    assert re.search(field, capsys.readouterr().err)
    assert not out.exists()  # refused before anything was run or written
