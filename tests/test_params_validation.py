"""Bad input is refused where it enters, with the parameter's name in the message."""

import dataclasses
import math

import numpy as np
import pytest

from suspension.rig.experiments import step_response
from suspension.rig.test_rig import RigParams, ValveTestRig
from suspension.valve.current_profile import CurrentProfile
from suspension.valve.params import (
    ChamberParams,
    FrictionParams,
    OilParams,
    OrificeParams,
    PoppetParams,
    SolenoidParams,
    SpoolParams,
    ValveParams,
)
from suspension.valve.supply import SupplyParams


@pytest.mark.parametrize(
    ("cls", "field", "bad"),
    [
        (PoppetParams, "seat_area_m2", -4.91e-6),
        (PoppetParams, "seat_area_m2", 0.0),
        (PoppetParams, "mass_kg", 0.0),
        (SpoolParams, "mass_kg", -1.2e-3),
        (SpoolParams, "diameter_m", 0.0),
        (OrificeParams, "supply_diameter_m", -0.3e-3),
        (ChamberParams, "pilot_m3", 0.0),
        (ChamberParams, "supply_m3", -1e-6),
        (OilParams, "bulk_modulus_Pa", 0.0),
        (OilParams, "density_kg_m3", math.nan),
        (SolenoidParams, "time_constant_s", math.inf),
        (RigParams, "line_volume_m3", -0.3e-3),
        (SupplyParams, "pump_flow_m3_s", 0.0),
    ],
)
def test_non_positive_or_non_finite_parameters_are_refused_by_name(cls, field, bad):
    with pytest.raises(ValueError, match=rf"{cls.__name__}\.{field}"):
        cls(**{field: bad})


def test_coefficients_outside_their_range_are_refused():
    with pytest.raises(ValueError, match=r"discharge_coefficient must lie in \(0, 1\]"):
        SpoolParams(discharge_coefficient=1.2)
    with pytest.raises(ValueError, match="entrained_air_fraction"):
        OilParams(entrained_air_fraction=-0.01)


def test_inconsistent_geometry_is_refused():
    with pytest.raises(ValueError, match="stroke_m must exceed the larger overlap"):
        SpoolParams(stroke_m=0.25e-3)
    with pytest.raises(ValueError, match="stroke_m must exceed the larger overlap"):
        SpoolParams(land2_overlap_m=0.95e-3)
    with pytest.raises(ValueError, match="feedback_end_m3 must exceed"):
        ValveParams(chambers=ChamberParams(feedback_end_m3=1e-8))
    with pytest.raises(ValueError, match="friction must be a FrictionParams"):
        PoppetParams(friction=0.45)
    with pytest.raises(ValueError, match=r"FrictionParams\.coulomb_force_N"):
        FrictionParams(-1.0)


def test_params_are_frozen():
    p = ValveParams.seed_paper()
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.oil = OilParams()  # type: ignore[misc]


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_current_is_refused(bad):
    with pytest.raises(ValueError, match=r"currents_A\[1\] must be finite"):
        CurrentProfile.step(0.1, 0.0, bad)
    with pytest.raises(ValueError, match="current_A must be finite"):
        step_response(ValveTestRig(), bad)


@pytest.mark.parametrize("bad", [-0.1, 0.81, 2.0])
def test_current_outside_the_rated_range_is_refused(bad):
    rig = ValveTestRig()
    with pytest.raises(ValueError, match=r"current_A must lie in \[0, 0.8\]"):
        step_response(rig, bad)
    with pytest.raises(ValueError, match=r"CurrentProfile.currents_A\[1\] must lie in"):
        rig.simulate(CurrentProfile.step(0.1, 0.0, bad), np.array([0.0, 0.2]))


def test_current_profile_interpolates_and_steps():
    prof = CurrentProfile((0.0, 1.0, 1.0, 2.0), (0.0, 0.5, 0.2, 0.4))
    assert prof(-1.0) == 0.0
    assert prof(0.5) == pytest.approx(0.25)
    assert prof(1.0) == 0.2  # right-continuous at the step
    assert prof(1.5) == pytest.approx(0.3)
    assert prof(3.0) == 0.4
    assert prof.breakpoints_s == (0.0, 1.0, 2.0)
    with pytest.raises(ValueError, match="non-decreasing"):
        CurrentProfile((1.0, 0.0), (0.0, 0.0))
