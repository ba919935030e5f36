"""The compiled ROS2 kernel: against the reference, its order, batch = scalar, divergence."""

import math

import numpy as np
import pytest

from suspension.road import Bump, FadeIn, RandomRoad, Sinusoid
from suspension.valve.model import VX
from suspension.vehicle.fixed_step import (
    DEFAULT_PHYSICS_STEP_S,
    SimulationDivergedError,
    road_samples,
    rollout,
    substeps,
)
from suspension.vehicle.integrator import (
    STATUS_NON_FINITE,
    STATUS_OK,
    STATUS_PRESSURE_RANGE,
    describe_status,
    empty_status,
    lu_factor,
    lu_solve,
    rollout_batch,
    step_matrix_plan,
)
from suspension.vehicle.plant import N_PLANT_STATES, X, state_names
from suspension.vehicle.plant_model import Plant

PLAN = tuple(step_matrix_plan())


@pytest.fixture(scope="module")
def plant():
    return Plant()


def test_lu_solves_like_numpy(rng):
    a = rng.normal(size=(19, 19)) + 5 * np.eye(19)
    b = rng.normal(size=19)
    lu, piv, x = a.copy(), np.empty(19, dtype=np.int64), b.copy()
    assert lu_factor(lu, piv)
    lu_solve(lu, piv, x)
    np.testing.assert_allclose(x, np.linalg.solve(a, b), rtol=1e-12)
    assert not lu_factor(np.zeros((3, 3)), np.empty(3, dtype=np.int64))


def assert_kernel_matches_reference(plant, road, duration_s, h=1e-4):
    """Kernel at ``h`` against Radau at rtol 1e-8: each signal within 1 % of its range."""
    t, states = rollout(plant, road, duration_s, control_period_s=2e-3, physics_step_s=h)
    ref = plant.simulate(road, np.concatenate([[0.0], t]), rtol=1e-8, max_step_s=1e-3)
    for slot in (X.P_CYL, X.V_BODY, X.Z_WHEEL, VX.P3):
        r = ref.states[slot, 1:]
        err = np.max(np.abs(states[:, slot] - r)) / np.ptp(r)
        assert err < 0.01, (slot, err)


@pytest.mark.slow
def test_kernel_matches_the_reference_on_a_random_road(plant):
    assert_kernel_matches_reference(plant, RandomRoad("C", 20.0, 30.0, 0.05, 3), 0.5)


@pytest.mark.slow
def test_kernel_matches_the_reference_on_a_bump(plant):
    # a sharp 3 cm bump: the pilot poppet strikes its seat; error-controlled sub-steps
    assert_kernel_matches_reference(plant, Bump(0.03, 0.5, 10.0, 0.05), 0.4)


@pytest.mark.slow
def test_kernel_at_its_default_step_matches_the_reference(plant):
    # the accuracy bar of the default step, on a road faded in as in the benchmark
    road = FadeIn(RandomRoad("C", 20.0, 30.0, 0.05, 3), 0.3)
    assert_kernel_matches_reference(plant, road, 1.0, h=DEFAULT_PHYSICS_STEP_S)


def test_kernel_is_second_order(plant):
    """Halving the step divides the error by about four (ROS2 is of order 2)."""
    road = Sinusoid.at_frequency(0.5e-3, 3.0)
    final = {}
    for h in (4e-4, 2e-4, 1e-4, 1.25e-5):
        _, states = rollout(plant, road, 0.2, control_period_s=2e-3, physics_step_s=h)
        final[h] = states[-1]
    errs = [np.max(np.abs(final[h] - final[1.25e-5]) / plant.scale) for h in (4e-4, 2e-4, 1e-4)]
    orders = [math.log2(errs[k] / errs[k + 1]) for k in range(2)]
    assert all(1.8 < q < 2.6 for q in orders), orders


def test_batched_cars_equal_single_cars(plant):
    eq = plant.equilibrium()
    roads = [RandomRoad("C", 20.0, 30.0, 0.05, s) for s in range(3)]
    currents = np.array([eq.current_A, eq.current_A + 0.05, eq.current_A - 0.05])
    h, n = 1e-4, 50
    z = np.empty((3, n))
    dz = np.empty((3, n))
    for k, r in enumerate(roads):
        z[k], dz[k] = road_samples(r, 0.0, h, n)
    y_batch = np.repeat(eq.state[None, :], 3, axis=0)
    vp = np.repeat(plant.vp[None, :], 3, axis=0)
    pp = np.repeat(plant.pp[None, :], 3, axis=0)
    for _ in range(4):  # four control periods
        rollout_batch(y_batch, currents, z, dz, vp, pp, h, np.zeros(3), empty_status(3), PLAN)
    for k in range(3):
        y = eq.state.copy()[None, :]
        for _ in range(4):
            rollout_batch(
                y, currents[k : k + 1], z[k : k + 1], dz[k : k + 1], vp[:1], pp[:1], h,
                np.zeros(1), empty_status(1), PLAN,
            )  # fmt: skip
        np.testing.assert_array_equal(y[0], y_batch[k])
    assert not np.array_equal(y_batch[0], y_batch[1])


def test_a_diverging_car_is_reported_and_the_others_go_on(plant):
    eq = plant.equilibrium()
    y = np.repeat(eq.state[None, :], 3, axis=0)
    y[1, VX.P2] = np.nan
    y[2, X.P_CYL] = 80e6
    status = empty_status(3)
    n = 10
    zeros = np.zeros((3, n))
    vp = np.repeat(plant.vp[None, :], 3, axis=0)
    pp = np.repeat(plant.pp[None, :], 3, axis=0)
    cur = np.full(3, eq.current_A)
    rollout_batch(y, cur, zeros, zeros, vp, pp, 1e-4, np.array([0.5, 0.5, 0.5]), status, PLAN)
    assert status[0, 0] == STATUS_OK
    assert status[1, 0] == STATUS_NON_FINITE
    assert status[2, 0] == STATUS_PRESSURE_RANGE
    assert describe_status(status[1], state_names()) == "P2 is not finite at t = 0.5 s"
    assert "P_CYL left the physical pressure range" in describe_status(status[2], state_names())
    np.testing.assert_allclose(y[0], eq.state, rtol=0, atol=1e-6 * np.abs(eq.state).max())


def test_single_car_rollout_raises_a_clear_error(plant):
    y0 = plant.equilibrium().state.copy()
    y0[X.P_CYL] = np.inf
    with pytest.raises(ValueError, match=r"y0 must be finite; not finite: \['P_CYL'\]"):
        rollout(plant, None, 0.01, y0=y0)
    with pytest.raises(
        ValueError, match=rf"y0 must be {N_PLANT_STATES} values .* got shape \(5,\)"
    ):
        rollout(plant, None, 0.01, y0=np.zeros(5))  # it used to corrupt the heap
    y0 = plant.equilibrium().state.copy()
    y0[X.P_CYL] = 80e6  # finite, but outside physics: the kernel says which and when
    with pytest.raises(SimulationDivergedError, match="P_CYL left the physical pressure range"):
        rollout(plant, None, 0.01, y0=y0)


def test_control_period_must_be_a_multiple_of_the_physics_step():
    assert substeps(0.01, 1e-4) == 100
    with pytest.raises(ValueError, match="whole multiple of physics_step_s"):
        substeps(0.01, 3e-4)
    with pytest.raises(ValueError, match="physics_step_s must be > 0"):
        substeps(0.01, 0.0)


@pytest.mark.slow
def test_a_cavitated_strut_recovers_at_the_default_step(plant):
    """A 5 cm bump at 10 m/s throws the wheel: the strut cavitates, then refills.

    At the default step, a linearly implicit step over the closing cavity (the
    aerated oil's bulk modulus rising by decades) would leave the strut stuck
    at vacuum and the car falling onto its bump stop; the kernel resolves the
    recovery with shorter steps and follows the reference.
    """
    road = Bump(height_m=0.05, length_m=0.5, speed_m_s=10.0, start_s=1.0)
    t, states = rollout(plant, road, 1.3, control_period_s=0.01)
    ref = plant.simulate(road, np.concatenate([[0.0], t]), rtol=1e-8, max_step_s=1e-3)
    p_ref, p = ref.states[X.P_CYL, 1:], states[:, X.P_CYL]
    assert p_ref.min() < 0  # the reference cavitates too
    err = np.max(np.abs(p - p_ref)) / np.ptp(p_ref)
    assert err < 0.15, err
    assert p[-1] == pytest.approx(p_ref[-1], rel=0.05)
