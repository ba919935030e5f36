"""Constrained MPC (controllers/mpc.py): exact where no constraint is active, the optimum of
an independently solved program where one is, offset-free in the travel."""

import numpy as np
import pytest
from scipy.optimize import minimize

from controllers.lqg import LQG
from controllers.mpc import MPC, MPCPreview
from envs.config import EnvConfig


@pytest.fixture(scope="module")
def mpc():
    return MPC()


def test_the_horizons_cost_is_the_lq_value_plus_the_corrections(mpc):
    """The identity the program rests on, checked by simulating the design plant: for any
    plan, sum z' Q z + u' R u over the horizon plus z_N' P z_N equals z_0' P z_0 plus
    r_v sum (u_k + K z_k)^2; and the predicted travel and commands of the LQ plan are the
    simulated ones."""
    law = mpc.law
    rng = np.random.default_rng(2)
    z0 = rng.normal(size=law.t.size)
    u = rng.normal(size=law.N)
    z, cost, corrections, travel = z0.copy(), 0.0, [], []
    for k in range(law.N):
        corrections.append(u[k] + law.k[0] @ z)
        cost += z @ law.q @ z + law.r * u[k] ** 2
        z = law.a @ z + law.b[:, 0] * u[k]
        travel.append(law.travel_now @ z)
    cost += z @ law.P @ z
    identity = z0 @ law.P @ z0 + law.r_v * np.sum(np.square(corrections))
    assert cost == pytest.approx(identity, rel=1e-9)
    v = np.array(corrections)
    np.testing.assert_allclose(law.travel_z @ z0 + law.travel_v @ v, travel, rtol=1e-9,
                               atol=1e-12 * np.max(np.abs(travel)))  # fmt: skip
    np.testing.assert_allclose(law.command_z @ z0 + law.command_v @ v, u, rtol=1e-9, atol=1e-12)
    preview = MPCPreview(EnvConfig(preview_s=0.5, preview_points=50))
    assert preview.law.travel_z.shape == (50, 62)  # 12 design states and 50 road velocities


@pytest.mark.parametrize("drift_s", [None, MPC.default_load_drift_s])
def test_inside_its_constraints_mpc_is_lqg(drift_s):
    """On the same sensor readings, a small state: every plan inside the stops and the command
    range, so MPC commands what LQG commands, with the load estimated (the default) or not."""
    rng = np.random.default_rng(4)
    lowpass = None if drift_s is None else MPC.default_target_lowpass_s
    lqg = LQG(load_drift_s=drift_s, target_lowpass_s=lowpass, **MPC.default_weights)
    mpc = MPC(load_drift_s=drift_s)
    n_obs = mpc.observation_slots
    for k in range(40):
        obs = (0.02 * rng.normal(size=(3, n_obs))).astype(np.float32)
        start = np.full(3, k == 0)
        a, _ = lqg.predict(obs, episode_start=start)
        b, _ = mpc.predict(obs, episode_start=start)
        np.testing.assert_allclose(b, a, rtol=1e-9, atol=1e-12)
    assert mpc.law.solve_times_s == [] and mpc.law.steps == 120


def test_a_loaded_car_is_levelled_by_the_nominal_design():
    """25 % more sprung mass than the design's, at the design car's reference (what an ECU
    knows), on ISO C at 20 m/s: mpc and mpc_preview estimate the load and hold the mean
    travel over 5-10 s within LEVELLED_WITHIN_M (tests/test_levelling.py's window; over
    3 s the road's long waves move it by +-5 mm), ending no run; lqg, the same design without
    the estimate, sinks (tests/test_levelling.py: it does not level)."""
    import dataclasses

    from benchmarks.ride_comfort import run_suite
    from benchmarks.suite_files import Scenario
    from controllers.base import LEVELLED_WITHIN_M
    from suspension.vehicle.corner import PlantParams

    nominal = PlantParams()
    heavy = dataclasses.replace(nominal, car=dataclasses.replace(
        nominal.car, sprung_mass_kg=1.25 * nominal.car.sprung_mass_kg))  # fmt: skip
    seeds = (1, 2)
    sc = Scenario("laden_C_20", {"road_classes": ("C",), "speed_range_m_s": (20.0, 20.0)},
                  seeds, 10.0, car=heavy)  # fmt: skip
    names = ["mpc", "mpc_preview", "lqg"]
    _, traces = run_suite([sc], names, "full_valve", nominal)
    tr = traces[sc.name]
    k5 = round(5.0 / (tr.time_s[1] - tr.time_s[0]))
    for c, name in enumerate(names):
        for k in range(c * len(seeds), (c + 1) * len(seeds)):
            height = float(np.mean(tr.travel_m[k5:, k]))
            if name == "lqg":
                assert height < -3 * LEVELLED_WITHIN_M, (name, height)
            else:
                assert int(tr.ended_at[k]) == tr.time_s.size, name
                assert abs(height) <= LEVELLED_WITHIN_M, (name, height)


def _program(law, travel, command):
    """The least-norm correction with hard travel and command constraints, by scipy's SLSQP
    (not OSQP's ADMM)."""
    lo, hi = law.travel_bounds_m
    ulo, uhi = law.u_bounds
    tv, cv = law.travel_v[: law.K], law.command_v  # the travel over the constraint's periods
    travel = travel[: law.K]
    cons = [{"type": "ineq", "fun": lambda v: travel + tv @ v - lo, "jac": lambda v: tv},
            {"type": "ineq", "fun": lambda v: hi - travel - tv @ v, "jac": lambda v: -tv},
            {"type": "ineq", "fun": lambda v: command + cv @ v - ulo, "jac": lambda v: cv},
            {"type": "ineq", "fun": lambda v: uhi - command - cv @ v,
             "jac": lambda v: -cv}]  # fmt: skip
    res = minimize(lambda v: 0.5 * law.r_v * v @ v, np.zeros(law.N), jac=lambda v: law.r_v * v,
                   constraints=cons, method="SLSQP",
                   options={"ftol": 1e-15, "maxiter": 1000})  # fmt: skip
    assert res.success, res.message
    return res.x


def test_an_active_travel_constraint_gives_the_programs_optimum(mpc):
    """A car moving towards its bump stop: the LQ plan runs past the constraint; the law's
    first move is that of the program solved independently, not the LQ move."""
    law = mpc.law
    z = np.zeros((1, law.t.size))
    for name, value in (("travel", -0.03), ("v_body", -0.3)):
        z[0, mpc.model.index(name)] = value
    zs = z[0] / law.t
    measured = np.array([zs @ law.travel_now])
    travel, command = law.travel_z @ zs, law.command_z @ zs
    assert np.min(travel) < law.travel_bounds_m[0]  # the LQ plan breaks it
    solved = len(law.solve_times_s)
    u0 = law.first_moves(z, measured)[0] / law.u_ref
    v = _program(law, travel, command)
    assert u0 == pytest.approx(command[0] + v[0], rel=1e-3, abs=1e-4)
    assert abs(v[0]) > 0.05  # not the LQ move
    assert len(law.solve_times_s) == solved + 1 and law.fallbacks == 0


def test_the_travel_prediction_is_offset_free(mpc):
    """A car moving down at 0.15 m/s, its plan inside the constraint by the model's travel;
    measured 15 mm lower than the model's estimate (a heavier car, say), the constraint binds
    and the first move pushes up harder."""
    law = mpc.law
    z = np.zeros((1, law.t.size))
    z[0, mpc.model.index("travel")] = -0.02
    z[0, mpc.model.index("v_body")] = -0.15
    travel = (z / law.t) @ law.travel_now
    solved = len(law.solve_times_s)
    free = law.first_moves(z, travel)[0]
    assert len(law.solve_times_s) == solved  # no constraint active: the LQ move
    sagged = law.first_moves(z, travel - 0.015)[0]
    assert len(law.solve_times_s) == solved + 1
    assert sagged > free + 0.01 * law.u_ref


def test_a_systematic_prediction_error_is_learned_and_reset(mpc):
    """A car the model expects to fall (its body moving down) that stays where it is, period
    after period: the learned error converges to minus the model's predicted change at every
    step of the horizon, so that the corrected prediction is the travel measured; an
    episode's start forgets it."""
    from controllers.mpc import ConstrainedLaw

    law = ConstrainedLaw(mpc.design, 20, (-0.055, 0.065), (-0.3, 0.4), bias_rate=0.2)
    z = np.zeros((1, law.t.size))
    z[0, mpc.model.index("v_body")] = -0.05
    zs = z[0] / law.t
    measured = np.array([-0.01])
    for _ in range(200):
        law.first_moves(z, measured, np.array([False]))
    change = law.travel_z @ zs - zs @ law.travel_now  # the model's predicted change, v = 0
    np.testing.assert_allclose(law.bias[0], -change, rtol=1e-6, atol=1e-9)
    assert np.max(np.abs(change)) > 0.005  # a real error, mm-sized
    law.first_moves(z, measured, np.array([True]))
    assert np.all(law.bias == 0.0)


BAD = [
    ({"horizon": 0}, "horizon"),
    ({"travel_margin_m": 0.2}, "travel_margin_m"),
    ({"bias_rate": 2.0}, "bias_rate"),
    ({"load_drift_s": 0.0}, "drift_s"),
    ({"target_lowpass_s": 0.0}, "target_lowpass_s"),
    ({"target_lowpass_s": float("nan")}, "target_lowpass_s"),
    ({"target_lowpass_s": True}, "target_lowpass_s"),
    ({"load_drift_s": None, "target_lowpass_s": 3.0}, "target_lowpass_s"),
]


@pytest.mark.parametrize(("kw", "name"), BAD)
def test_bad_parameters_are_refused(kw, name):
    with pytest.raises(ValueError, match=name):
        MPC(**kw)
