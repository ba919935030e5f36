"""Offset-free control (controllers/offset_free.py): the target against the force balance, the
estimate against a simulated load, and a loaded car levelled by the design of a nominal one."""

import numpy as np
import pytest

from controllers.conditioning import state_scales, zoh
from controllers.design_choice import design_model_for
from controllers.estimation import KalmanEstimator
from controllers.offset_free import SteadyTarget, augmented
from suspension.actuators import make_actuator
from suspension.vehicle.corner import PlantParams

DT = 0.01


@pytest.fixture(scope="module")
def model():
    return design_model_for(make_actuator("full_valve"), PlantParams(), DT, "identified")


def test_the_target_carries_a_load_at_zero_travel_and_undoes_an_offset(model):
    """Under a load of 1 kN the steady state's strut pressure carries it (A dP = load: the
    body's force balance), the travel is zero and nothing moves; an actuator offset of
    +20 mA is undone by 20 mA less command and leaves the rest of the state at rest."""
    tgt = SteadyTarget.of(model, state_scales(model.states), 0.1)
    a, b, _, _, _, _ = augmented(model)
    n = model.A.shape[0]
    x, u = tgt.target(np.array([[1000.0, 0.0], [0.0, 0.02]]))
    for k, d in enumerate(([1000.0, 0.0], [0.0, 0.02])):
        z = np.concatenate([x[k], d])
        size = np.abs(a[:n]) @ np.abs(z) + np.abs(b[:n, 0] * u[k])  # each derivative's terms
        assert np.all(np.abs(a[:n] @ z + b[:n, 0] * u[k]) <= 1e-12 * size.max())
        assert x[k, model.index("travel")] == pytest.approx(0.0, abs=1e-12)
    assert model.area_m2 * (model.dp_row @ x[0]) == pytest.approx(1000.0, rel=1e-9)
    assert u[0] > 0.0  # more current for more pressure
    assert u[1] == pytest.approx(-0.02, rel=1e-9)
    assert x[1, 0] == pytest.approx(-0.02, rel=1e-9)  # the coil carries the command
    np.testing.assert_allclose(x[1, 1:], 0.0, atol=1e-12)  # the rest at the nominal rest


def test_the_filter_finds_a_load_and_an_offset_from_the_sensors(model):
    """The design model driven by a constant 800 N load and a -15 mA offset at a held command
    (no road, no noise), observed through its own sensors: the filter's last two states
    converge to them."""
    a, b, _, c, _, t_d = augmented(model, 2.0)
    t = np.concatenate([state_scales(model.states), t_d])
    ad, bd = zoh(a, b, DT, t)
    est = KalmanEstimator(model, DT, disturbance_drift_s=2.0)
    truth = np.zeros(a.shape[0])
    truth[-2:] = (800.0, -0.015)
    u = np.array([0.01])
    x_est = None
    for k in range(3000):  # 30 s
        truth = ad @ truth + bd[:, 0] * u[0]
        x_est = est.step(u, (c @ truth)[None, :], np.array([k == 0]))
    assert x_est[0, -2] == pytest.approx(800.0, rel=0.01)
    assert x_est[0, -1] == pytest.approx(-0.015, rel=0.01)


def test_bad_drift_is_refused(model):
    with pytest.raises(ValueError, match="drift_s"):
        augmented(model, 0.0)


def test_a_force_actuator_carries_the_load_itself():
    """A force actuator's design has the load only (its offset would load the car as a load
    does): the steady command under a load is that load, N, at zero travel."""
    m = design_model_for(make_actuator("force_lag"), PlantParams(), DT)
    tgt = SteadyTarget.of(m, state_scales(m.states), 100.0)
    x, u = tgt.target(np.array([[750.0]]))
    assert u[0] == pytest.approx(750.0, rel=1e-9)
    assert x[0, m.index("travel")] == pytest.approx(0.0, abs=1e-12)
