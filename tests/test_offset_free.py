"""Offset-free control (controllers/offset_free.py): the target against the force balance, the
estimate against a simulated load, and a loaded car levelled by the design of a nominal one."""

import numpy as np
import pytest

from controllers.conditioning import state_scales, zoh
from controllers.design_choice import design_model_for
from controllers.estimation import KalmanEstimator
from controllers.offset_free import LowpassedDisturbance, SteadyTarget, augmented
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


def test_the_targets_low_pass_is_a_first_order_filter_restarted_per_episode():
    """Against scipy's lfilter of the backward-Euler first-order low-pass, per car and per
    disturbance; where an episode starts it restarts from the estimate itself."""
    import scipy.signal as sps

    tau, dt = 3.0, 0.01
    lp = LowpassedDisturbance(tau, dt, warm_s=0.0)
    rng = np.random.default_rng(5)
    d = rng.normal(size=(300, 3, 2))
    starts = np.zeros((300, 3), dtype=bool)
    starts[0] = True
    starts[150, 1] = True  # car 1's next episode
    got = np.array([lp(d[k], starts[k]) for k in range(300)])
    g = dt / (tau + dt)
    for car, first in ((0, 0), (2, 0), (1, 150)):
        x = d[first:, car]
        zi = (1 - g) * x[0][None, :]  # the state that starts the filter at x[0]
        want = sps.lfilter([g], [1.0, g - 1.0], x, axis=0, zi=zi)[0]
        np.testing.assert_allclose(got[first:, car], want, rtol=1e-12, atol=1e-14)
    assert got[150, 1] == pytest.approx(d[150, 1])  # restarted from the estimate
    lp.reset()
    assert np.array_equal(lp(d[0], np.zeros(3, dtype=bool)), d[0])  # a fresh start


def test_the_targets_low_pass_follows_the_estimate_while_it_warms_up():
    """For the first warm_s of an episode the output is the estimate itself, then the
    low-pass starts from there (its first step's gain dt / (tau + dt))."""
    lp = LowpassedDisturbance(3.0, 0.01, warm_s=0.5)
    rng = np.random.default_rng(6)
    d = rng.normal(size=(80, 2, 2))
    starts = np.zeros((80, 2), dtype=bool)
    starts[0] = True
    starts[30, 1] = True
    got = np.array([lp(d[k], starts[k]) for k in range(80)])
    np.testing.assert_array_equal(got[:50, 0], d[:50, 0])  # 0.5 s of car 0's episode
    np.testing.assert_array_equal(got[30:80, 1], d[30:80, 1])  # car 1's next episode
    g = 0.01 / 3.01
    np.testing.assert_allclose(got[50, 0], got[49, 0] + g * (d[50, 0] - got[49, 0]), rtol=1e-12)


@pytest.mark.parametrize("tau", [0.0, -1.0, float("inf"), True])
def test_a_bad_target_low_pass_is_refused(tau):
    with pytest.raises(ValueError, match="target_lowpass_s"):
        LowpassedDisturbance(tau, 0.01)
    with pytest.raises(ValueError, match="warm_s"):
        LowpassedDisturbance(3.0, 0.01, warm_s=-abs(float(tau)) - 1.0)
