"""The choice between threaded and one-thread kernels, and that nothing heavy runs at import."""

import subprocess
import sys

import pytest

from suspension.numerics.thread_policy import MAX_PROBE_INTERVAL, AdaptiveThreads


def drive(policy: AdaptiveThreads, cost: dict, n: int) -> list[bool]:
    """Run ``n`` calls whose duration is ``cost[serial]``; return the modes used."""
    used = []
    for _ in range(n):
        serial = policy.choose()
        policy.record(serial, cost[serial])
        used.append(serial)
    return used


def test_it_moves_to_the_faster_mode_and_back_when_the_machine_changes():
    p = AdaptiveThreads("auto")
    idle = {False: 1e-4, True: 3e-4}  # threads three times faster
    used = drive(p, idle, 2000)
    assert not p.serial and sum(used) < 0.02 * len(used)  # probes cost under 2 % of calls
    busy = {False: 5e-3, True: 6e-4}  # another process holds a core: threads 8x slower
    used = drive(p, busy, 2 * MAX_PROBE_INTERVAL + 200)
    assert p.serial
    used = drive(p, idle, 3 * MAX_PROBE_INTERVAL)
    assert not p.serial


def test_a_forced_mode_never_probes():
    for mode, want in (("serial", True), ("threads", False)):
        p = AdaptiveThreads(mode)
        assert set(drive(p, {False: 1.0, True: 1e-6}, 100)) == {want}


def test_the_environment_variable_is_validated(monkeypatch):
    monkeypatch.setenv("SUSPENSION_THREADING", "sometimes")
    with pytest.raises(ValueError, match="SUSPENSION_THREADING"):
        AdaptiveThreads()
    monkeypatch.setenv("SUSPENSION_THREADING", "serial")
    assert AdaptiveThreads().serial


def test_importing_the_envs_builds_no_plan_solves_nothing_and_compiles_nothing():
    code = (
        "import envs, benchmarks.ride_comfort\n"
        "from suspension.numerics import rk4, ros2\n"
        "from suspension.vehicle import integrator, plant\n"
        "from suspension.actuators import full_valve\n"
        "print(integrator.step_matrix_plan.cache_info().currsize,"
        " full_valve.full_valve_rest.cache_info().currsize,"
        " rk4.rk4_kernels.cache_info().currsize, ros2.ros2_kernels.cache_info().currsize,"
        " len(plant.plant_rhs.overloads))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["0"] * 5
