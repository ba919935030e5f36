"""The analytic Jacobian of the coupled plant against finite differences."""

import numpy as np
import pytest

from suspension.valve.model import VX
from suspension.valve.supply import SupplyParams
from suspension.vehicle.corner import PlantParams
from suspension.vehicle.plant import N_PLANT_STATES, X, state_names
from suspension.vehicle.plant_model import Plant


@pytest.fixture(scope="module")
def plant():
    return Plant()


def fd_jacobian(plant, y, u, rel):
    J = np.zeros((N_PLANT_STATES, N_PLANT_STATES))
    # the unloading valve's state is discrete (0 or 1, switched after a step, its rate 0):
    # its column is zero by definition, and the step never moves it
    for j in range(N_PLANT_STATES):
        if j == X.SUPPLY_LOADED:
            continue
        h = rel * plant.scale[j]
        a, b = y.copy(), y.copy()
        a[j] += h
        b[j] -= h
        J[:, j] = (plant.rhs(a, u) - plant.rhs(b, u)) / (2 * h)
    return J


def assert_jacobians_match(plant, y, u, rel, tol):
    J = plant.jacobian(y, u)
    Jfd = fd_jacobian(plant, y, u, rel)
    row_scale = np.abs(Jfd).max(axis=1, keepdims=True) + 1e-300
    bad = np.argwhere(np.abs(J - Jfd) > tol * (np.abs(Jfd) + 1e-7 * row_scale))
    names = state_names()
    assert bad.size == 0, [(names[i], names[j], J[i, j], Jfd[i, j]) for i, j in bad[:5]]


def test_jacobian_at_the_equilibrium(plant):
    eq = plant.equilibrium()
    # the control orifice is laminar only within ~20 Pa: tiny pressure steps here
    assert_jacobians_match(plant, eq.state, eq.inputs, rel=1e-6, tol=1e-4)


def test_jacobian_at_random_states(plant, rng):
    eq = plant.equilibrium()
    for _ in range(25):
        y = eq.state.copy()
        y[4] = rng.uniform(-0.5e-3, 0.5e-3)  # spool: lands open either way
        y[5] = rng.normal(0, 0.01)
        y[1] = rng.uniform(5e-6, 2e-4)
        y[2] = rng.normal(0, 0.01)
        y[7:13] += rng.uniform(-1e6, 1e6, 6)
        y[13] += rng.uniform(-1e6, 1e6)
        y[15] = rng.uniform(-0.05, 0.05)
        y[16] = rng.normal(0, 0.3)
        u = eq.inputs + np.array([rng.uniform(0, 0.3), rng.uniform(-0.01, 0.01), 0.2])
        assert_jacobians_match(plant, y, u, rel=1e-3, tol=1e-4)


def test_jacobian_with_the_valve_blocked(plant, rng):
    blocked = Plant(plant.params, valve_connected=False)
    eq = plant.equilibrium()
    y = eq.state.copy()
    y[13] += 2e5
    y[4] = 0.35e-3  # land 1 open past its chamfer (0.3 mm is the chamfer edge: a kink)
    assert_jacobians_match(blocked, y, eq.inputs, rel=1e-3, tol=1e-4)


def test_jacobian_on_the_accumulator_circuit(rng):
    """The supply chamber's row scaled by the accumulator's compliance, and its slope."""
    acc = Plant(PlantParams(supply=SupplyParams.accumulator()))
    eq = acc.equilibrium()
    assert eq.state[X.SUPPLY_LOADED] == 0.0  # charged, the pump unloaded
    for loaded in (0.0, 1.0):
        for _ in range(6):
            y = eq.state.copy()
            y[X.SUPPLY_LOADED] = loaded
            y[VX.P1] = rng.uniform(8.3e6, 10.1e6)
            y[4] = rng.uniform(-0.5e-3, 0.5e-3)
            y[13] += rng.uniform(-1e6, 1e6)
            u = eq.inputs + np.array([rng.uniform(0, 0.3), 0.0, 0.1])
            assert_jacobians_match(acc, y, u, rel=1e-3, tol=1e-4)
