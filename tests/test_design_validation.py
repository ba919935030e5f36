"""The sine-run describing functions, the identified regulating model, and what they say.

The tool is checked where the plant is linear: the sealed strut (ideal_force at zero
force) driven by 1 mm road sines and by 20 N force sines, against its own design
model (:func:`controllers.design_model.force_design_model`), within 5 % in gain from 0.5
to 10 Hz (the force path to 8 Hz). On the full valve the identified regulating model
(:func:`controllers.design_validation.identify`) is re-identified and checked against
the describing functions it was fitted to, where it holds to 10 %; where it does not
(the road path at the body mode, the current path at three frequencies) is in the README
(``python -m benchmarks.design_validation``).
"""

import numpy as np
import pytest

from controllers.design_model import IDENTIFIED_DEFAULT_CAR, design_model, force_design_model
from controllers.design_validation import (
    IDENTIFICATION,
    fit,
    height_hold_gains,
    identification_gains,
    linear_gains,
    sine_gains,
)

F_HZ = np.array([0.5, 1.0, 2.0, 4.0, 8.0, 10.0])


@pytest.mark.parametrize(("input_name", "amplitude"), [("road", 0.001), ("command", 20.0)])
def test_sine_gains_match_the_linear_sealed_strut(input_name, amplitude):
    g = sine_gains(F_HZ, input_name, amplitude, actuator="ideal_force")
    hold = height_hold_gains("ideal_force")  # closed around both (a force map of slope 1)
    assert hold[2] == pytest.approx(1.0)
    lin = linear_gains(force_design_model(None, 1e-4), F_HZ, input_name, hold)
    # the force path near the wheel hop (11 Hz) is 17 % above the design model at 10 Hz
    # (at 20 N and at 100 N alike: a linear difference of the models, not the amplitude)
    upto = F_HZ <= (10.0 if input_name == "road" else 8.0)
    for out in ("body_accel", "travel"):
        np.testing.assert_allclose(np.abs(g[out])[upto], np.abs(lin[out])[upto], rtol=0.05,
                                   err_msg=out)  # fmt: skip


@pytest.fixture(scope="module")
def valve_gains():
    return identification_gains()


@pytest.mark.slow
def test_the_identified_constants_are_reproduced(valve_gains):
    found = fit(valve_gains)
    for k, v in IDENTIFIED_DEFAULT_CAR.items():
        assert found[k] == pytest.approx(v, rel=0.02), k


def test_the_identified_model_holds_to_10_percent_where_the_readme_says(valve_gains):
    """Passive's height hold closed around car and model alike (without it the car ratchets
    onto its stops under 5 mm sines at 1.0-1.4 Hz, and the gains are the stops')."""
    f = np.array(IDENTIFICATION["frequencies_Hz"])
    hold = height_hold_gains()
    ident = design_model(**IDENTIFIED_DEFAULT_CAR)
    derived = design_model()
    err = {}
    for inp, g in valve_gains.items():
        for out in ("body_accel", "pressure_dev"):
            e = np.abs(np.abs(g[out]) / np.abs(linear_gains(ident, f, inp, hold)[out]) - 1.0)
            e_d = np.abs(np.abs(g[out]) / np.abs(linear_gains(derived, f, inp, hold)[out]) - 1.0)
            assert e.max() < e_d.max(), (inp, out)  # the identified model is the better one
            err[inp, out] = e
    for out in ("body_accel", "pressure_dev"):
        road, cur = err["road", out], err["command", out]
        # road: within 10 % at every frequency but 1.0 Hz, the body mode, where the car's
        # travel swings +-40 mm under a 5 mm sine (measured 32 % there)
        assert np.all(road[f != 1.0] <= 0.10), road
        assert road[f == 1.0][0] > 0.10
        # current: within 10 % but at 0.7, 1.4 and 10 Hz (17 %, 12 %, 12 %)
        assert np.all(cur <= 0.18), cur
        assert np.all(cur[~np.isin(f, (0.7, 1.4, 10.0))] <= 0.10), cur
    with pytest.raises(ValueError, match="input_name"):
        sine_gains(F_HZ, "current", 0.1)


def test_a_sine_that_drives_the_car_onto_its_stops_is_refused():
    # 60 mA at 0.5 Hz: the valve's flow moves the car by its integral, 0.1 m
    with pytest.raises(RuntimeError, match="stop"):
        sine_gains(np.array([0.5]), "command", 0.064)
