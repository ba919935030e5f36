"""The reduced valve against the full one it was identified from, and its kernel."""

import numpy as np
import pytest

from suspension.integrator import STATUS_NON_FINITE
from suspension.plant import PP, X, Y
from suspension.plant_model import Plant
from suspension.reduced_plant import strut_pressure
from suspension.reduced_valve import ReducedValveParams, rig_step_response
from suspension.response_measures import settling_time
from suspension.road import Bump, Sinusoid
from suspension.simulator import BatchSimulator
from suspension.valve_model import VX
from suspension.valve_steady_state import valve_flow_curve, valve_steady_state


@pytest.fixture(scope="module")
def plant():
    return Plant()


@pytest.fixture(scope="module")
def rv(plant):
    return ReducedValveParams.from_full(plant.params)


def test_set_pressure_matches_full_steady_states_between_table_points(plant, rv):
    eq = plant.equilibrium()
    for i in (0.1, 0.2875, 0.4125, 0.6):  # halfway between table currents
        x = valve_steady_state(plant.vp, plant.pp, i, None, eq.state[:13])
        assert rv.set_pressure_Pa(i) == pytest.approx(x[VX.P3], rel=0.01)


def test_dead_zone_survives(rv):
    p = np.asarray(rv.table_set_pressures_Pa)
    assert p[0] == pytest.approx(p[1], rel=1e-3)  # flat below the dead zone
    assert p[2] > p[1] * 1.1


def test_regulation_law_follows_full_flow_at_loads_not_fitted(plant, rv):
    eq = plant.equilibrium()
    p_set = rv.set_pressure_Pa(eq.current_A)
    offsets = np.array([-1.2e6, -0.3e6, 0.3e6, 1.2e6])  # between the fitted points
    q_full = valve_flow_curve(plant.vp, plant.pp, eq.current_A, eq.strut_pressure_Pa + offsets,
                              eq.state[:13])  # fmt: skip
    q_red = np.array([rv.flow_m3_s(p_set - (eq.strut_pressure_Pa + o)) for o in offsets])
    np.testing.assert_allclose(q_red, q_full, rtol=0.15)
    assert np.all(np.sign(q_red) == np.sign(q_full))


def test_strut_pressure_balances_the_flows(plant, rng):
    from suspension.plant import damper_flow, gas_pressure

    for _ in range(200):
        q = rng.normal(0.0, 1e-4)
        v_gas = plant.pp[PP.V_ACC] * rng.uniform(0.3, 0.9)
        rate = rng.normal(0.0, 0.3)
        p = strut_pressure(q, v_gas, rate, plant.vp, plant.pp)
        if p <= -0.1e6:
            continue  # cavitating: floored
        q_d = q - plant.pp[PP.A_PISTON] * rate
        assert damper_flow(p, v_gas, plant.vp, plant.pp) == pytest.approx(q_d, rel=1e-9, abs=1e-15)
        assert (p > gas_pressure(v_gas, plant.pp)) == (q_d > 0)


def test_step_response_settles_within_10_percent_of_the_full_valve(rig, rv):
    from suspension.valve_experiments import step_response

    i_step = 0.362  # the valve-validation step (5 MPa)
    full = step_response(rig, i_step).settling_time_s
    t, p7 = rig_step_response(rv, rig, i_step)
    reduced = settling_time(t, p7, 0.05)
    assert reduced == pytest.approx(full, rel=0.10)


def test_reduced_plant_rests_at_its_equilibrium(plant):
    sim = BatchSimulator(plant, 1, valve_model="reduced")
    for _ in range(100):
        tt = sim.road_sample_times()
        sim.advance(np.array([sim.rest_current_A]), np.zeros_like(tt), np.zeros_like(tt))
    out = sim.outputs(np.array([sim.rest_current_A]), np.zeros(1), np.zeros(1))[0]
    assert abs(out[Y.TRAVEL]) < 1e-6
    assert abs(out[Y.BODY_ACCEL]) < 1e-6


def _drive(plant, road, h, duration_s, n_cars=1):
    sim = BatchSimulator(plant, n_cars, valve_model="reduced", control_period_s=0.01,
                         physics_step_s=h)  # fmt: skip
    cur = np.full(n_cars, sim.rest_current_A)
    for _ in range(round(duration_s / 0.01)):
        tt = sim.road_sample_times()
        sim.advance(cur, road.elevation(tt), road.rate(tt))
    return sim


def test_rk4_converges_at_fourth_order(plant):
    """Halving the step divides the error by 16 once the step resolves the spool's lag."""
    road = Sinusoid.at_frequency(0.01, 3.0, 20.0)
    hs = (5e-4, 2.5e-4, 1.25e-4, 3.125e-5)
    ys = [_drive(plant, road, h, 0.5).y[0].copy() for h in hs]
    slots = [X.Z_BODY, X.Z_WHEEL, X.V_GAS]
    e = [np.linalg.norm((ys[k][slots] - ys[-1][slots]) / np.abs(ys[-1][slots]).max())
         for k in range(3)]  # fmt: skip
    orders = [np.log2(e[k] / e[k + 1]) for k in range(2)]
    assert all(3.5 < q < 4.6 for q in orders), orders


def test_batched_equals_scalar(plant):
    road = Bump(0.03, 0.5, 10.0, 0.05)
    one = _drive(plant, road, 1e-3, 0.3)
    many = _drive(plant, road, 1e-3, 0.3, n_cars=3)
    for b in range(3):
        np.testing.assert_array_equal(many.y[b], one.y[0])


def test_a_diverging_car_is_reported_and_the_others_go_on(plant):
    sim = BatchSimulator(plant, 3, valve_model="reduced")
    sim.y[1, X.V_BODY] = np.nan
    tt = sim.road_sample_times()
    sim.advance(np.full(3, sim.rest_current_A), np.zeros_like(tt), np.zeros_like(tt))
    assert list(np.flatnonzero(sim.failed())) == [1]
    assert sim.status[1, 0] == STATUS_NON_FINITE
    ((car, text),) = sim.failures()
    assert car == 1 and "V_BODY" in text
