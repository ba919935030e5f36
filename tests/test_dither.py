"""The current driver's dither (suspension/valve/driver.py) in the full valve's kernel.

Checked against closed forms: the coil current holds the dither at its frequency with the
amplitude and phase of the coil's L/R lag; a dither clipped at 0 A (a unidirectional
driver) raises the coil's mean current by a half-wave rectified sine's mean, a / pi. And
against the valve's own physics: a dither of about the pilot's friction makes the strut
pressure follow a current signal too small to move the poppet without it.
"""

import math

import numpy as np
import pytest

from benchmarks.dither import pressure_response
from suspension.actuators import make_actuator
from suspension.simulator import BatchSimulator
from suspension.valve.driver import MAX_DITHER_HZ, Dither, driver_current
from suspension.vehicle.corner import PlantParams
from suspension.vehicle.layout import Y

TAU_S = PlantParams().valve.solenoid.time_constant_s


def _run(actuator, seconds, period_s, command=None):
    """Coil current and strut pressure of one car on a level road, sampled every period;
    ``command(k, rest)`` the current of period ``k`` (the rest current by default)."""
    sim = BatchSimulator(actuator, 1, control_period_s=period_s)
    n = round(seconds / period_s)
    road = np.zeros((1, sim.n_road_samples))
    coil, pressure = np.empty(n), np.empty(n)
    for k in range(n):
        i = sim.rest_command if command is None else command(k, sim.rest_command)
        cmd = np.array([i])
        sim.advance(cmd, road, road)
        out = sim.outputs(cmd, np.zeros(1), np.zeros(1))
        coil[k], pressure[k] = out[0, Y.ACTUATOR_STATE], out[0, Y.STRUT_PRESSURE]
    assert not sim.failures()
    return (np.arange(n) + 1) * period_s, coil, pressure


def _phasor(t, x, f_Hz):
    """Complex amplitude of ``x``'s component at ``f_Hz`` (whole cycles): ``A e^{j phi}`` for
    ``x = A sin(2 pi f t + phi)``."""
    return 2.0 * np.mean((x - x.mean()) * np.exp(-2j * np.pi * f_Hz * t)) * 1j


@pytest.mark.parametrize(("amplitude_A", "f_Hz"), [(0.2, 40.0), (0.3, 100.0)])
def test_coil_holds_the_dither_through_its_L_over_R(amplitude_A, f_Hz):
    t, coil, _ = _run(f"full_valve:dither_A={amplitude_A},dither_Hz={f_Hz}", 4.0, 0.002)
    late = t >= 2.0  # the coil's lag (78 ms) long settled; 2 s: whole cycles of both
    c = _phasor(t[late], coil[late], f_Hz)
    w_tau = 2 * math.pi * f_Hz * TAU_S
    assert abs(c) == pytest.approx(amplitude_A / math.sqrt(1 + w_tau**2), rel=0.01)
    assert math.degrees(np.angle(c)) == pytest.approx(-math.degrees(math.atan(w_tau)), abs=1.0)
    assert Dither(amplitude_A, f_Hz).at_coil_A(TAU_S) == pytest.approx(abs(c), rel=0.01)
    # nothing else in the coil: the rest current plus the dither, to 0.1 % of it
    assert coil[late].mean() == pytest.approx(_run("full_valve", 0.01, 0.01)[1][0], rel=1e-3)


def test_a_dither_clipped_at_zero_raises_the_mean_by_a_over_pi():
    a = 0.2
    t, coil, _ = _run(f"full_valve:dither_A={a},dither_Hz=50", 2.0, 0.002, lambda k, rest: 0.0)
    late = t >= 1.0
    assert coil[late].mean() == pytest.approx(a / math.pi, rel=0.01)  # half-wave rectified


def test_no_dither_is_the_plain_valve_bit_for_bit():
    _, coil0, p0 = _run("full_valve", 0.5, 0.01, lambda k, rest: rest + 0.02 * (k % 7 == 0))
    _, coil1, p1 = _run(make_actuator("full_valve", dither_A=0.0, dither_Hz=40.0), 0.5, 0.01,
                        lambda k, rest: rest + 0.02 * (k % 7 == 0))  # fmt: skip
    assert np.array_equal(coil0, coil1) and np.array_equal(p0, p1)
    assert driver_current(0.3, 1.234, 0.0, 40.0, 0.8) == 0.3


def test_dither_makes_a_small_current_signal_move_the_pressure():
    """A 5 mA, 1 Hz current signal about rest: without a dither the pilot's friction (0.45 N,
    6 mA of solenoid force) holds the poppet and the pressure barely answers; with 0.1 A at
    40 Hz (5 mA at the coil) it answers with most of the large-signal gain."""
    large = pressure_response("full_valve", 0.05)["gain_MPa_A"]  # moves the poppet either way
    assert pressure_response("full_valve", 0.005)["gain_MPa_A"] < 0.05 * large
    dithered = pressure_response("full_valve:dither_A=0.1,dither_Hz=40", 0.005)
    assert dithered["gain_MPa_A"] > 0.6 * large
    assert abs(dithered["mean_shift_kPa"]) < 5.0  # the dither does not move the set point


def test_bad_dither_is_refused_naming_the_parameter():
    with pytest.raises(ValueError, match=rf"dither_Hz must lie in \[1, {MAX_DITHER_HZ:g}\]"):
        make_actuator("full_valve:dither_A=0.1,dither_Hz=900")
    with pytest.raises(ValueError, match="dither_A must be >= 0"):
        make_actuator("full_valve", dither_A=-0.1)
    with pytest.raises(ValueError, match="frequency_Hz must lie in"):
        Dither(0.1, 0.5)
    with pytest.raises(ValueError, match=r"dither_A must lie in \[0, 0.8\]"):
        make_actuator("full_valve:dither_A=1.5").pack(PlantParams())
    # the reduced valve's 5 ms step cannot hold a dither: it takes none
    with pytest.raises(ValueError, match="unknown parameter"):
        make_actuator("reduced_valve:dither_A=0.1")


def test_the_ride_table_needs_a_run_without_and_with_a_dither():
    from benchmarks.dither import ride_table

    def run(actuator, controller, ride):
        metrics = {"ride_index": ride, "command_6_20Hz_rms": 0.01, "valve_power_W": 300.0}
        return {"actuator": actuator, "controller": controller, "scenario": "iso_C_20", "seed": 1,
                "failed": False, "metrics": metrics, "ended_early_at_s": None}  # fmt: skip

    dithered = "full_valve:dither_A=0.1"
    results = {"config": {"actuators": ["full_valve", dithered]},
               "runs": [run("full_valve", "lqr", 0.9), run(dithered, "lqr", 0.81)]}  # fmt: skip
    row = ride_table(results).splitlines()[2]
    assert row.startswith("| lqr | 0.900 | 0.810 | -10.0 % |")
    # a set of agents is one row, at the IQM of its members' figures (three members, four
    # roads each), its members' early ends counted
    from benchmarks.intervals import iqm

    rng = np.random.default_rng(4)
    ride = {(a, m, k): rng.uniform(0.8, 1.0) for a in ("full_valve", dithered)
            for m in ("s@1", "s@2", "s@3") for k in range(1, 5)}  # fmt: skip
    results["config"]["agent_sets"] = {"s": ["s@1", "s@2", "s@3"]}
    results["runs"] += [run(a, m, x) | {"seed": k} for (a, m, k), x in ride.items()]
    results["runs"][-1]["ended_early_at_s"] = 2.0
    rows = ride_table(results).splitlines()[2:]
    assert [r.split(" | ")[0] for r in rows] == ["| lqr", "| s (IQM of 3 seeds)"]
    off, on = (iqm([x for (a, _, _), x in ride.items() if a == want])
               for want in ("full_valve", dithered))  # fmt: skip
    assert rows[1].startswith(f"| s (IQM of 3 seeds) | {off:.3f} | {on:.3f} |")
    assert rows[1].endswith("| 0 / 1 (of 12) |")
    with pytest.raises(ValueError, match="two full valves"):
        ride_table({"config": {"actuators": ["full_valve", "ideal_force"]}, "runs": []})
