"""The step matrix's sparse LU: its plan covers the Jacobian, and it solves like numpy."""

import numpy as np
import pytest

from suspension.numerics.sparse_lu import plan_elimination, sparse_lu_factor, sparse_lu_solve
from suspension.vehicle.integrator import GAMMA, step_matrix_plan
from suspension.vehicle.plant import N_PLANT_STATES
from suspension.vehicle.plant_jacobian import sample_plant_states
from suspension.vehicle.plant_model import Plant


@pytest.fixture(scope="module")
def plant():
    return Plant()


def test_plan_covers_the_jacobian_at_fresh_states(plant, rng):
    plan = step_matrix_plan()
    n = N_PLANT_STATES
    filled = np.zeros((n, n), dtype=bool)
    for k in range(n):
        filled[plan.lower_rows[plan.lower_ptr[k] : plan.lower_ptr[k + 1]], k] = True
        filled[k, plan.upper_cols[plan.upper_ptr[k] : plan.upper_ptr[k + 1]]] = True
    eq = plant.equilibrium()
    for _ in range(300):
        y, u = sample_plant_states(eq.state, eq.inputs, rng)
        nz = plant.jacobian(y, u) != 0
        np.fill_diagonal(nz, False)
        assert not np.any(nz & ~filled)


@pytest.mark.parametrize("h", [1e-5, 1e-4, 1e-3])
def test_sparse_lu_solves_like_numpy(plant, rng, h):
    plan = step_matrix_plan()
    eq = plant.equilibrium()
    for _ in range(100):
        y, u = sample_plant_states(eq.state, eq.inputs, rng)
        w = np.eye(N_PLANT_STATES) - GAMMA * h * plant.jacobian(y, u)
        lu = w.copy()
        assert sparse_lu_factor(lu, *plan)
        b = rng.normal(size=N_PLANT_STATES)
        x = b.copy()
        sparse_lu_solve(lu, *plan, x)
        # componentwise backward error (the rows' scales differ by 1e15)
        berr = np.abs(w @ x - b) / (np.abs(w) @ np.abs(x) + np.abs(b))
        assert berr.max() < 1e-12


def test_fill_in_is_planned():
    # An arrow matrix eliminated from its dense row fills everything.
    p = np.eye(4, dtype=bool)
    p[0, :] = p[:, 0] = True
    plan = plan_elimination(p)
    assert plan.n_multiply_adds == 9 + 4 + 1  # the first pivot fills the whole matrix
    assert plan_elimination(p[::-1, ::-1]).n_multiply_adds == 3  # dense last: no fill
    a = np.array([[4.0, 1, 1, 1], [1, 3, 0, 0], [1, 0, 2, 0], [1, 0, 0, 5]])
    lu = a.copy()
    assert sparse_lu_factor(lu, *plan)
    x = np.ones(4)
    sparse_lu_solve(lu, *plan, x)
    np.testing.assert_allclose(a @ x, np.ones(4), atol=1e-14)


def test_small_pivot_is_refused():
    plan = plan_elimination(np.ones((2, 2), dtype=bool))
    assert not sparse_lu_factor(np.array([[0.0, 1.0], [1.0, 0.0]]), *plan)
    with pytest.raises(ValueError, match="square"):
        plan_elimination(np.ones((2, 3), dtype=bool))
