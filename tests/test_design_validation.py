"""The sine-run describing functions, and what they say of the valve's design model.

The tool is checked where the plant is linear: the sealed strut (ideal_force at zero
force) driven by 1 mm road sines and by 20 N force sines, against its own design
model (:func:`controllers.design_model.force_design_model`), within 5 % in gain from 0.5
to 10 Hz (the force path to 8 Hz). On the full valve the regulating design model is not within 10 %
(``python -m benchmarks.design_validation``; README): the test pins the direction
of the largest miss so that a better model shows up as a failure to update.
"""

import numpy as np
import pytest

from controllers.design_model import design_model, force_design_model
from controllers.design_validation import linear_gains, sine_gains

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


def test_the_valve_design_model_misses_the_large_road_sines_in_2_6_Hz():
    g = sine_gains(np.array([3.0, 6.0]), "road", 0.02)
    lin = linear_gains(design_model(), np.array([3.0, 6.0]), "road")
    # measured 1.45x and 2.7x: the overlap keeps the lands shut for part of each cycle,
    # so the real strut is stiffer than the regulating model
    assert np.all(np.abs(g["body_accel"]) > 1.2 * np.abs(lin["body_accel"]))
    with pytest.raises(ValueError, match="input_name"):
        sine_gains(F_HZ, "current", 0.1)
