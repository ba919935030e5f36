"""No controller moves the body-acceleration invariant point of the quarter car.

At the tyre's own frequency ``w_t = sqrt(k_t / m_u)`` the wheel's inertia cancels
the tyre spring, so the strut force is ``k_t z_r`` whatever the suspension does and
the body acceleration is ``k_t z_r / m_s`` (Hedrick and Butsuen 1990): no controller
acting through the strut can change it. Checked with a 5 mm road sine at that
frequency, sampled every 2 ms (11 Hz is well below its 250 Hz Nyquist frequency, so
the valve's harmonics do not alias onto it), against passive and the linearised plant.
"""

import math

import numpy as np
import pytest

from envs.evaluation import run
from suspension.vehicle.corner import PlantParams
from suspension.vehicle.frequency_response import tone_amplitude

CAR = PlantParams().car
F_T_HZ = math.sqrt(CAR.tyre_stiffness_N_m / CAR.unsprung_mass_kg) / (2 * math.pi)
AMPLITUDE_M = 0.005
SPEED_M_S = 10.0
ENV = {"actuator": "full_valve", "road": "sinusoid", "control_period_s": 0.002,
       "road_kwargs": {"amplitude_m": AMPLITUDE_M, "wavelength_m": SPEED_M_S / F_T_HZ,
                       "speed_m_s": SPEED_M_S}}  # fmt: skip
NAMES = ["passive", "skyhook", "groundhook", "hybrid", "lqr", "lqg", "hinf", "preview"]


@pytest.fixture(scope="module")
def gains():
    from benchmarks.ride_comfort import Scenario, controllers_for
    from controllers.registry import resolve
    from envs.evaluation import merge

    sc = Scenario("invariant", {k: v for k, v in ENV.items() if k != "actuator"}, (0,), 4.0)
    ctrls, groups = controllers_for(sc, [resolve(n)[1] for n in NAMES], NAMES,
                                    ["full_valve"] * len(NAMES), PlantParams())  # fmt: skip
    tr = merge([(ix, run([ctrls[i] for i in ix], kw, [0], 4.0)) for kw, ix in groups], 1)
    keep = tr.time_s >= 2.0
    out = {}
    for c, name in enumerate(NAMES):
        assert tr.ended_at[c] == tr.time_s.size, name
        a = tone_amplitude(tr.time_s[keep], tr.body_accel_m_s2[keep, c], F_T_HZ)
        z = tone_amplitude(tr.time_s[keep], tr.road_m[keep, c], F_T_HZ)
        out[name] = abs(a / z)
    return out


@pytest.mark.slow
def test_the_invariant_point_is_the_closed_form(gains):
    """The full plant linearised at rest (finite differences) against the sine run.

    Both sit below the ideal ``k_t / m_s`` (550 s^-2: 512 and 521), by what the
    tyre's damper carries at w_t (``j w c_t (z_r - z_w)``), which the ideal omits."""
    from suspension.vehicle.layout import Y
    from suspension.vehicle.linearize import linearize
    from suspension.vehicle.plant_model import Plant

    lin = linearize(Plant(PlantParams()))
    linear = abs(lin.road_transmissibility(np.array([F_T_HZ]), Y.BODY_ACCEL)[0])
    assert 0.85 < linear / (CAR.tyre_stiffness_N_m / CAR.sprung_mass_kg) < 1.0
    assert gains["passive"] == pytest.approx(linear, rel=0.03)


@pytest.mark.parametrize("name", NAMES[1:])
def test_no_controller_moves_the_invariant_point(gains, name):
    assert gains[name] == pytest.approx(gains["passive"], rel=0.01)
