"""The valve design study against independent expectations, and its output's layout."""

import dataclasses
import itertools
import json
import math

import numpy as np
import pytest

from benchmarks import valve_design as bench
from suspension.rig.test_rig import RigParams, ValveTestRig, steady_state
from suspension.valve.model import VX
from suspension.valve_design import (
    PARAMETERS,
    RESPONSE_FREQUENCIES_HZ,
    bandwidth_Hz,
    linearize_rig,
    rig_measures,
    vary,
)

SWEPT = ["solenoid_gain", "poppet_seat_diameter", "coil_time_constant"]


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("valve_design")
    bench.main(["--params", *SWEPT, "--json", str(out / "vd.json"), "--plots", str(out)])
    return json.loads((out / "vd.json").read_text()), out


def _values(study, name):
    return study[0]["sweeps"][name]["values"]


@pytest.mark.slow
def test_the_output_has_the_issues_layout_and_its_charts(study):
    _, out = study
    keys = {"relative_value", "value", "settling_time_s", "overshoot_pct", "dead_zone_A",
            "static_gain_Pa_per_A", "linearity_r2", "hysteresis_pct", "bandwidth_Hz",
            "phase_at_2Hz_deg", "ripple_2_6Hz_Pa", "status"}  # fmt: skip
    for name in SWEPT:
        rows = _values(study, name)
        assert [r["relative_value"] for r in rows] == [0.8, 0.9, 1.0, 1.1, 1.2]
        for r in rows:
            assert keys <= set(r) and r["status"] == "ok"
            assert all(isinstance(r[k], float) and math.isfinite(r[k])
                       for k in keys - {"status"})  # fmt: skip
    for key, _, _ in bench.MEASURES:
        assert (out / f"tornado_{key}.png").stat().st_size > 10_000
    assert (out / "bode.png").exists() and "| solenoid_gain |" in (
        out / "elasticities.md"
    ).read_text()


def test_at_least_fourteen_parameters_and_each_nominal_is_the_seed_rig():
    assert len(PARAMETERS) >= 14
    seed = RigParams.seed_paper()
    for name in PARAMETERS:
        assert vary(name, 1.0)[0] == seed
        assert vary(name, 1.1)[0] != seed, name  # and a value away from 1 changes the rig


@pytest.mark.slow
def test_the_nominal_point_equals_the_validated_valve_exactly(study):
    """The figures of benchmarks.valve_validation (its experiments, its paper bands)."""
    from benchmarks.valve_validation import PAPER
    from suspension.rig.experiments import static_characteristic, step_response

    rig = ValveTestRig(RigParams.seed_paper())
    static = static_characteristic(rig, peak_current_A=0.7, ramp_time_s=60.0)
    step = step_response(rig, static.current_for_pressure(5e6))
    sm = static.measures
    validated = {"settling_time_s": step.settling_time_s, "dead_zone_A": sm.dead_zone_A,
                 "linearity_r2": sm.linearity_r2, "hysteresis_pct": sm.hysteresis_pct}  # fmt: skip
    for k, x in validated.items():
        assert PAPER[k][1] <= x <= PAPER[k][2], k  # the validated valve is the paper's
    for name in SWEPT:
        nom = next(r for r in _values(study, name) if r["relative_value"] == 1.0)
        for k, x in validated.items():
            assert nom[k] == x, (name, k)
        assert nom["static_gain_Pa_per_A"] == sm.gain_Pa_per_A


@pytest.mark.slow
def test_static_gain_scales_with_the_solenoid_gain_over_the_seat_area(study):
    """Pilot force balance: P A_seat = k_sol (i - i_dead), so dP/di = k_sol / A_seat."""
    seed = RigParams.seed_paper().valve
    for name in ("solenoid_gain", "poppet_seat_diameter"):
        for r in _values(study, name):
            k = r["value"] if name == "solenoid_gain" else seed.solenoid.force_gain_N_A
            area = (math.pi / 4 * r["value"] ** 2 if name == "poppet_seat_diameter"
                    else seed.poppet.seat_area_m2)  # fmt: skip
            assert r["static_gain_Pa_per_A"] == pytest.approx(k / area, rel=0.05), (name, r)


@pytest.mark.slow
def test_settling_time_grows_with_the_coil_time_constant(study):
    ts = [r["settling_time_s"] for r in _values(study, "coil_time_constant")]
    assert all(b > a for a, b in itertools.pairwise(ts))


@pytest.mark.slow
def test_the_bandwidth_is_the_coil_corner_combined_with_the_rigs_hydraulic_lag():
    """The coil's L/R lag in series with the rest of the linearised rig (its own -3 dB
    corner, from the coil current to P7), as two first-order lags: within 10 %."""
    rig = ValveTestRig()
    m = rig_measures(RigParams.seed_paper())
    y = steady_state(rig, m["step_current_A"])
    lin = linearize_rig(rig, y, m["step_current_A"])
    keep = [k for k in range(lin.A.shape[0]) if k != VX.I_SOL]
    a_h, b_h = lin.A[np.ix_(keep, keep)], lin.A[keep, VX.I_SOL]
    out = keep.index(len(keep))  # P7, the last state

    def gain(f):
        return np.linalg.solve(2j * np.pi * f * np.eye(len(keep)) - a_h, b_h)[out]

    f = RESPONSE_FREQUENCIES_HZ
    f_h = bandwidth_Hz(f, np.array([gain(fk) for fk in f]), abs(gain(0.1)))
    f_c = 1.0 / (2 * math.pi * RigParams.seed_paper().valve.solenoid.time_constant_s)
    a, b = 1.0 / (f_c * f_h) ** 2, 1.0 / f_c**2 + 1.0 / f_h**2
    combined = math.sqrt((-b + math.sqrt(b * b + 4 * a)) / (2 * a))
    assert m["bandwidth_Hz"] == pytest.approx(combined, rel=0.10)
    assert 1.0 < f_h / f_c  # the hydraulics are the faster of the two


@pytest.mark.slow
def test_a_valve_in_a_limit_cycle_is_reported_as_such():
    """A rigid steel line and no coil lag: the pilot's friction makes the loop hunt."""
    rig = RigParams.seed_paper()
    valve = dataclasses.replace(
        rig.valve, solenoid=dataclasses.replace(rig.valve.solenoid, time_constant_s=1e-3)
    )
    m = rig_measures(dataclasses.replace(rig, valve=valve, hose_bulk_modulus_Pa=1e15))
    assert m["status"] == "limit cycle"
    assert m["step_tail_ripple_Pa"] > 0.02 * m["final_pressure_Pa"]


def test_bad_arguments_are_refused(capsys):
    cases = (
        (["--params", "magic"], "magic"),
        (["--span", "0"], "span"),
        (["--values", "4"], "n must be an odd"),
        (["--workers", "0"], "workers"),
    )
    for argv, word in cases:
        with pytest.raises(SystemExit):
            bench.main(argv)
        assert word in capsys.readouterr().err
    with pytest.raises(ValueError, match="unknown design parameter"):
        vary("magic", 1.0)
