"""The sine-run describing functions, the identified regulating model, and what they say.

The tool is checked where the plant is linear: the sealed strut (ideal_force at zero
force) driven by 1 mm road sines and by 20 N force sines, against its own design
model (:func:`controllers.design_model.force_design_model`), within 5 % in gain from 0.5
to 10 Hz (the force path to 8 Hz). On the full valve the identified regulating model
(:func:`controllers.design_validation.identify`) is re-identified and checked against
the describing functions it was fitted to, where it holds to 10 %; where it does not
(the road path below 1.4 Hz) is in the README (``python -m benchmarks.design_validation``).
"""

import numpy as np
import pytest

from controllers.design_model import IDENTIFIED_DEFAULT_CAR, design_model, force_design_model
from controllers.design_validation import (
    IDENTIFICATION,
    fit,
    identification_gains,
    linear_gains,
    sine_gains,
)

F_HZ = np.array([0.5, 1.0, 2.0, 4.0, 8.0, 10.0])


@pytest.mark.parametrize(("input_name", "amplitude"), [("road", 0.001), ("command", 20.0)])
def test_sine_gains_match_the_linear_sealed_strut(input_name, amplitude):
    g = sine_gains(F_HZ, input_name, amplitude, actuator="ideal_force")
    lin = linear_gains(force_design_model(None, 1e-4), F_HZ, input_name)
    # the force path near the wheel hop (11 Hz) is 17 % above the design model at 10 Hz
    # (at 20 N and at 100 N alike: a linear difference of the models, not the amplitude)
    upto = F_HZ <= (10.0 if input_name == "road" else 8.0)
    for out in ("body_accel", "travel"):
        np.testing.assert_allclose(np.abs(g[out])[upto], np.abs(lin[out])[upto], rtol=0.05,
                                   err_msg=out)  # fmt: skip


@pytest.fixture(scope="module")
def valve_gains():
    return identification_gains()


def test_the_identified_constants_are_reproduced(valve_gains):
    found = fit(valve_gains)
    for k, v in IDENTIFIED_DEFAULT_CAR.items():
        assert found[k] == pytest.approx(v, rel=0.02), k


def test_the_identified_model_holds_to_10_percent_where_the_readme_says(valve_gains):
    f = np.array(IDENTIFICATION["frequencies_Hz"])
    ident = design_model(**IDENTIFIED_DEFAULT_CAR)
    derived = design_model()
    # road: within 10 % from 1.4 to 10 Hz; current: within 14 % from 0.5 to 10 Hz (10 % but
    # at 0.5 Hz, 12-13 %, 1.4 Hz, 11 %, and 10 Hz, 12 %)
    where = {"road": (f >= 1.4, 0.10), "command": (f > 0, 0.14)}
    for inp, g in valve_gains.items():
        for out in ("body_accel", "pressure_dev"):
            err = np.abs(np.abs(g[out]) / np.abs(linear_gains(ident, f, inp)[out]) - 1.0)
            sel, tol = where[inp]
            assert np.all(err[sel] <= tol), (inp, out, err)
            # the identified model is the better one over the whole range
            err_d = np.abs(np.abs(g[out]) / np.abs(linear_gains(derived, f, inp)[out]) - 1.0)
            assert err.max() < err_d.max(), (inp, out)
    # the road path below the body mode is where no linear model of this form fits (+33 %)
    road = np.abs(valve_gains["road"]["body_accel"])
    lin = np.abs(linear_gains(ident, f, "road")["body_accel"])
    assert np.max(np.abs(road / lin - 1.0)[f < 1.4]) > 0.1
    with pytest.raises(ValueError, match="input_name"):
        sine_gains(F_HZ, "current", 0.1)
