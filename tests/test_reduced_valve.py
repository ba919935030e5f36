"""The reduced valve against the full one it was identified from, and its kernel."""

import dataclasses

import numpy as np
import pytest

from suspension.reduced.plant import (
    NP,
    NV,
    PILOT_PLAY,
    SPOOL,
    damper_pressure_drop,
    orifice_pressure_drop,
    pilot_play,
    reduced_rhs,
    spool_speed,
    spool_stage,
    strut_pressure,
)
from suspension.reduced.valve import ReducedValveParams, rig_step_response
from suspension.rig.response_measures import settling_time
from suspension.road import Bump, Sinusoid
from suspension.simulator import BatchSimulator
from suspension.valve.model import VP, VX
from suspension.valve.steady_state import valve_steady_state
from suspension.valve.supply import SupplyParams
from suspension.vehicle.integrator import STATUS_NON_FINITE
from suspension.vehicle.layout import PP, Y
from suspension.vehicle.plant import X
from suspension.vehicle.plant_model import Plant


@pytest.fixture(scope="module")
def plant():
    return Plant()


@pytest.fixture(scope="module")
def rv(plant):
    return ReducedValveParams.from_full(plant.params)


def test_set_pressure_matches_full_steady_states_between_table_points(plant, rv):
    eq = plant.equilibrium()
    for i in (0.1, 0.2875, 0.4125, 0.6):  # halfway between table currents
        x = valve_steady_state(plant.vp, plant.params.supply, i, None, eq.state[:13])
        assert rv.set_pressure_Pa(i) == pytest.approx(x[VX.P3], rel=0.01)


def test_dead_zone_survives(rv):
    p = np.asarray(rv.table_set_pressures_Pa)
    assert p[0] == pytest.approx(p[1], rel=1e-3)  # flat below the dead zone
    assert p[2] > p[1] * 1.1


def test_static_flow_and_spool_position_follow_the_full_valves_steady_states(plant, rv):
    """Nothing of the spool stage is fitted: its steady flow is the full valve's within 2 %."""
    from suspension.valve.steady_state import valve_rates

    eq = plant.equilibrium()
    p_set = rv.set_pressure_Pa(eq.current_A)
    x_block = valve_steady_state(plant.vp, plant.params.supply, eq.current_A, None, eq.state[:13])
    for errors in ([0.1e6, 0.3e6, 1.0e6], [-0.1e6, -0.3e6, -1.0e6]):
        x = x_block
        for e in errors:  # each steady state from the last, away from the blocked port
            x = valve_steady_state(plant.vp, plant.params.supply, eq.current_A, p_set - e, x)
            q_full = valve_rates(x, eq.current_A, p_set - e, plant.vp, plant.params.supply)[1]
            q_red = rv.flow_m3_s(e, eq.current_A, plant.vp)
            assert q_red == pytest.approx(q_full, rel=0.02), e
            x_red = rv.static_spool_position_m(e, eq.current_A, plant.vp)
            # within 12 um: at 1 MPa the full valve's supply sags 0.2 MPa, the reduced one's not
            assert x_red == pytest.approx(x[VX.X_S], abs=12e-6), e


def test_spool_stage_slopes_match_finite_differences(plant, rv):
    packed = rv.pack()
    p_set = rv.set_pressure_Pa(0.34)
    for x in (-0.45e-3, -0.25e-3, -0.1e-3, 0.0, 0.15e-3, 0.23e-3, 0.32e-3):
        _, _, dq, ds, _ = spool_stage(x, p_set, packed, plant.vp)
        d = 1e-9
        hi = spool_stage(x + d, p_set, packed, plant.vp)
        lo = spool_stage(x - d, p_set, packed, plant.vp)
        assert dq == pytest.approx((hi[0] - lo[0]) / (2 * d), rel=1e-4, abs=1e-9)
        assert ds == pytest.approx((hi[1] - lo[1]) / (2 * d), rel=1e-4)


def test_spool_speed_solves_its_orifice_droop_and_stiction_balance(plant, rv):
    """``u|u|/k^2 + (r_l + R) u + h(u) = E'`` with ``u = A_s v``; ``dv/dE`` by differences."""
    vp = plant.vp
    packed = rv.pack()
    a_eq = 1.0 / np.sqrt(1.0 / vp[VP.A_FEEDBACK] ** 2 + 1.0 / vp[VP.A_PILOT] ** 2)
    k = vp[VP.OR_CD] * a_eq * np.sqrt(2.0 / vp[VP.RHO])
    r_l = np.sqrt(vp[VP.DPCR_FEEDBACK] + vp[VP.DPCR_PILOT]) / k
    f_s = vp[VP.SP_FR_FC] / vp[VP.SP_AREA]
    r, r_stuck, f = rv.pilot_droop_Pa_s_m3, rv.pilot_stuck_droop_Pa_s_m3, rv.pilot_friction_Pa
    seen = set()
    for z in (-3e-7, 0.0, 1e-7):
        for e in (-2e6, -1e5, -3e3, 50.0, 8e3, 4e5, 3e6):
            v, dv = spool_speed(e, z, packed, vp)
            u = v * vp[VP.SP_AREA]
            h = np.clip((r_stuck - r) * (u - z), -f, f)
            seen.add(abs(h) < f)
            e_net = e - f_s * e / np.hypot(e, f_s)
            lhs = u * abs(u) / k**2 + (r_l + r) * u + h
            assert lhs == pytest.approx(e_net, rel=1e-9, abs=1e-6), (z, e)
            d = 1e-3 * max(abs(e), 1e3)
            fd = (spool_speed(e + d, z, packed, vp)[0] - spool_speed(e - d, z, packed, vp)[0]) / (
                2 * d
            )
            assert dv == pytest.approx(fd, rel=1e-3), (z, e)
    assert seen == {True, False}  # both the stuck and the sliding poppet were exercised


def test_pilot_play_moves_only_when_the_draw_leaves_its_band(rv):
    packed = rv.pack()
    w = rv.pilot_friction_Pa / (rv.pilot_stuck_droop_Pa_s_m3 - rv.pilot_droop_Pa_s_m3)
    assert pilot_play(0.0, 0.5 * w, packed) == 0.0  # stuck
    assert pilot_play(0.0, 3 * w, packed) == pytest.approx(2 * w)  # slid: the draw on the edge
    assert pilot_play(2 * w, w, packed) == 2 * w  # reversed: stuck again
    assert pilot_play(2 * w, -w, packed) == pytest.approx(0.0, abs=1e-20)


def test_pilot_play_explains_the_full_valves_pilot_pressure_on_a_road(plant, rv):
    """``P2 - p_set = -R u - h(u)`` against the full model's own P2 and spool velocity.

    Nothing of it is fitted to a road (both droops are steady states of the
    pilot stage); over 1.5 s of ISO C it takes out over 75 % of the RMS of
    the full pilot's departure from its set pressure, twice what the best
    single droop (a least-squares line) does.
    """
    from suspension.road import FadeIn, RandomRoad

    road = FadeIn(RandomRoad("C", 20.0, 40.0, 0.05, 7), 0.3)
    sim = BatchSimulator("full_valve", 1, car=plant.params, control_period_s=2e-3)
    cur = np.array([sim.rest_command])
    rows = []
    for _ in range(750):
        tt = sim.road_sample_times()
        sim.advance(cur, road.elevation(tt), road.rate(tt))
        rows.append(sim.y[0, [VX.P2, VX.I_SOL, VX.V_S]].copy())
    p2, i_sol, v_s = np.array(rows).T
    dp2 = p2 - rv.set_pressure_Pa(i_sol)
    u = plant.vp[VP.SP_AREA] * v_s
    packed = rv.pack()
    k_play = rv.pilot_stuck_droop_Pa_s_m3 - rv.pilot_droop_Pa_s_m3
    z, pred = 0.0, []
    for uk in u:
        z = pilot_play(z, uk, packed)
        h = np.clip(k_play * (uk - z), -rv.pilot_friction_Pa, rv.pilot_friction_Pa)
        pred.append(-rv.pilot_droop_Pa_s_m3 * uk - h)
    resid = np.std(dp2 - np.array(pred))
    r_line = -(dp2 @ u) / (u @ u)
    assert resid < 0.25 * np.std(dp2)
    assert resid < 0.5 * np.std(dp2 + r_line * u)
    assert rv.pilot_friction_Pa == pytest.approx(0.45 / 4.91e-6)  # F_c over the seat area


def test_orifice_pressure_drop_inverts_the_orifice_law():
    from suspension.fluid import orifice_flow

    cd, area, rho, c = 0.7, 3e-6, 850.0, 2e4
    k = cd * area * np.sqrt(2.0 / rho)
    for q in (-3e-4, -1e-6, 0.0, 2e-8, 5e-5):
        dp, slope = orifice_pressure_drop(q, k, c)
        assert orifice_flow(cd, area, dp, rho, c) == pytest.approx(q, rel=1e-10, abs=1e-18)
        d = 1e-3 * max(abs(q), 1e-8)
        fd = (orifice_pressure_drop(q + d, k, c)[0] - orifice_pressure_drop(q - d, k, c)[0]) / (
            2 * d
        )
        assert slope == pytest.approx(fd, rel=1e-5)


def test_regulating_rate_is_the_slope_of_the_spools_rate(plant):
    """``reduced_rhs`` returns ``lambda = -d(dx_s/dt)/dx_s`` (unfiltered): finite differences."""
    sim = BatchSimulator("reduced_valve", 1, car=plant.params)
    y0 = sim.rest_state.copy()
    dy = np.empty_like(y0)
    for x, rate in ((0.26e-3, 0.2), (-0.3e-3, -0.4), (0.05e-3, 0.1), (0.22e-3, -0.3)):
        y0[SPOOL] = x
        y0[X.V_BODY] = rate
        rv = sim.packed[0][0][NV + NP :]
        lam = reduced_rhs(y0.copy(), sim.rest_command, 0.0, 0.0, rv, plant.vp, plant.pp, 0.0, dy)
        rates = []
        for d in (1e-9, -1e-9):
            y = y0.copy()
            y[SPOOL] = x + d
            reduced_rhs(y, sim.rest_command, 0.0, 0.0, rv, plant.vp, plant.pp, 0.0, dy)
            rates.append(dy[SPOOL])
        assert lam == pytest.approx(-(rates[0] - rates[1]) / 2e-9, rel=1e-4, abs=1e-3)


def test_stiff_filter_bounds_the_regulating_mode_and_vanishes_for_small_steps(plant, rv):
    """At the default step the filtered rate keeps ``h lambda_eff <= 2``; at small steps it is off.

    The case: the spool at rest where it regulates a 0.3 MPa error (land 1
    open, the unbalanced pressure zero) with the poppet sliding, the strut's
    gas set to match.
    """
    from suspension.fluid import P_ATM_PA

    pp = plant.pp
    sim = BatchSimulator("reduced_valve", 1, car=plant.params)
    i0 = sim.rest_command
    f = rv.pilot_friction_Pa
    w = f / (rv.pilot_stuck_droop_Pa_s_m3 - rv.pilot_droop_Pa_s_m3)
    x = rv.static_spool_position_m(0.3e6 + f, i0, plant.vp)  # the poppet sliding open: +f
    q = spool_stage(x, rv.set_pressure_Pa(i0), sim.packed[0][0][NV + NP :], plant.vp)[0]
    p_gas = rv.set_pressure_Pa(i0) - 0.3e6 - damper_pressure_drop(q, plant.vp, pp)
    y = sim.rest_state.copy()
    y[SPOOL] = x
    y[PILOT_PLAY] = 3 * w  # the draw below the play's band: sliding
    y[X.V_GAS] = pp[PP.V_ACC] * (pp[PP.P_PRE_ABS] / (p_gas + P_ATM_PA)) ** (1.0 / pp[PP.N_GAS])
    dy_plain, dy_filtered = np.empty_like(y), np.empty_like(y)
    y[SPOOL] = x + 2e-6  # a little past its rest: closing again
    args = (i0, 0.0, 0.0, sim.packed[0][0][NV + NP :], plant.vp, pp)
    lam = reduced_rhs(y.copy(), *args, 0.0, dy_plain)
    h = sim.physics_step_s
    assert dy_plain[SPOOL] < 0.0
    assert h * lam > 2.0  # RK4 alone would be at the edge of its stability (2.78)
    reduced_rhs(y.copy(), *args, h, dy_filtered)
    ratio = dy_filtered[SPOOL] / dy_plain[SPOOL]
    assert 0.0 < ratio < 1.0
    assert h * lam * ratio <= 2.0
    reduced_rhs(y.copy(), *args, 0.2 / lam, dy_filtered)
    assert dy_filtered[SPOOL] == dy_plain[SPOOL]


def test_reduced_model_follows_the_full_one_on_a_road_it_was_not_identified_on(plant):
    """Strut pressure within 10 % of its range of the full kernel's over 3 s of ISO C."""
    from suspension.road import FadeIn, RandomRoad

    road = FadeIn(RandomRoad("C", 20.0, 80.0, 0.05, 7), 0.5)
    p = {}
    for model in ("full_valve", "reduced_valve"):
        sim = BatchSimulator(model, 1, car=plant.params, control_period_s=0.01)
        cur = np.array([sim.rest_command])
        out = []
        for _ in range(300):
            tt = sim.road_sample_times()
            sim.advance(cur, road.elevation(tt), road.rate(tt))
            te = sim.t.copy()
            out.append(sim.outputs(cur, road.elevation(te), road.rate(te))[0, Y.STRUT_PRESSURE])
        p[model] = np.array(out)
    err = np.abs(p["reduced_valve"] - p["full_valve"]) / np.ptp(p["full_valve"])
    assert err.max() < 0.10
    assert np.sqrt(np.mean(err**2)) < 0.02


def test_strut_pressure_balances_the_flows(plant, rng):
    from suspension.vehicle.corner_physics import damper_flow, gas_pressure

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


def test_after_a_bump_the_reduced_car_drifts_as_the_full_one(plant):
    """At a constant current, the pilot's stiction holds the valve off its set pressure.

    After a 5 cm bump at 10 m/s the full valve's poppet sticks, its spool
    stays a little open and the car sinks; the reduced valve's play does the
    same. Travel 2 s after the bump within 10 % (of the full car's). On the rig's fixed
    pump, whose supply stays at the relief as the reduced valve's does; on the default
    corner's compensated pump the full valve's supply droops with its draw, which the
    reduced valve does not follow (README, "Not done yet": -56 mm against -70 mm).
    """
    road = Bump(0.05, 0.5, 10.0, 0.5)
    travel = {}
    car = dataclasses.replace(plant.params, supply=SupplyParams())
    for model in ("full_valve", "reduced_valve"):
        sim = BatchSimulator(model, 1, car=car, control_period_s=0.01)
        cur = np.array([sim.rest_command])
        for _ in range(250):
            tt = sim.road_sample_times()
            sim.advance(cur, road.elevation(tt), road.rate(tt))
        travel[model] = sim.outputs(cur, np.zeros(1), np.zeros(1))[0, Y.TRAVEL]
    assert travel["full_valve"] < -0.03  # the premise: the full car has sunk by centimetres
    assert travel["reduced_valve"] == pytest.approx(travel["full_valve"], rel=0.10)


def test_step_response_settles_within_10_percent_of_the_full_valve(rig, rv):
    from suspension.rig.experiments import step_response

    i_step = 0.362  # the valve-validation step (5 MPa)
    full = step_response(rig, i_step).settling_time_s
    t, p7 = rig_step_response(rv, rig, i_step)
    reduced = settling_time(t, p7, 0.05)
    assert reduced == pytest.approx(full, rel=0.10)


def test_reduced_plant_rests_at_its_equilibrium(plant):
    sim = BatchSimulator("reduced_valve", 1, car=plant.params)
    for _ in range(100):
        tt = sim.road_sample_times()
        sim.advance(np.array([sim.rest_command]), np.zeros_like(tt), np.zeros_like(tt))
    out = sim.outputs(np.array([sim.rest_command]), np.zeros(1), np.zeros(1))[0]
    assert abs(out[Y.TRAVEL]) < 1e-6
    assert abs(out[Y.BODY_ACCEL]) < 1e-6


def _drive(plant, road, h, duration_s, n_cars=1):
    sim = BatchSimulator("reduced_valve", n_cars, car=plant.params, control_period_s=0.01,
                         physics_step_s=h)  # fmt: skip
    cur = np.full(n_cars, sim.rest_command)
    for _ in range(round(duration_s / 0.01)):
        tt = sim.road_sample_times()
        sim.advance(cur, road.elevation(tt), road.rate(tt))
    return sim


def test_rk4_converges_at_fourth_order(plant):
    """Halving the step divides the error by 16 once the step resolves the spool.

    On this gentle road the spool stays in its overlap: no land edge (where
    the areas are only once differentiable) is crossed, the regulating mode
    is not excited and ``h lambda`` stays below the stiff filter's
    threshold: plain RK4 on a smooth right-hand side.
    """
    road = Sinusoid.at_frequency(0.001, 1.0, 20.0)
    hs = (2e-3, 1e-3, 5e-4, 3.125e-5)
    ys = [_drive(plant, road, h, 0.5).y[0].copy() for h in hs]
    assert abs(ys[-1][SPOOL]) < plant.vp[VP.SP_OVERLAP]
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
    sim = BatchSimulator("reduced_valve", 3, car=plant.params)
    sim.y[1, X.V_BODY] = np.nan
    tt = sim.road_sample_times()
    sim.advance(np.full(3, sim.rest_command), np.zeros_like(tt), np.zeros_like(tt))
    assert list(np.flatnonzero(sim.failed())) == [1]
    assert sim.status[1, 0] == STATUS_NON_FINITE
    ((car, text),) = sim.failures()
    assert car == 1 and "V_BODY" in text


@pytest.mark.slow
def test_a_corrupt_identification_cache_is_rebuilt_not_fatal(tmp_path, monkeypatch):
    import hashlib
    import json

    import suspension.reduced.valve as rvm
    from suspension.vehicle.corner import PlantParams

    params = PlantParams()
    good = rvm.identify_reduced_valve(params)
    monkeypatch.setattr(rvm, "cache_dir", lambda name, module=None: tmp_path / name)
    key = hashlib.sha1(repr(params).encode()).hexdigest()[:16]
    path = tmp_path / "reduced_valve" / f"{key}.json"
    path.parent.mkdir(parents=True)
    for garbage in ("{not json", '{"table_currents_A": [1, 2]}', "\x00\xff"):
        path.write_text(garbage)
        rvm.identify_reduced_valve.cache_clear()
        assert rvm.identify_reduced_valve(params) == good
        from suspension._artefacts import read_sealed

        assert "table_currents_A" in json.loads(read_sealed(path))  # replaced by a good one
    rvm.identify_reduced_valve.cache_clear()
