"""Suites as data: a user's suite file runs with no code, and bad ones are refused."""

from __future__ import annotations

import json

import pytest

from benchmarks import ride_comfort
from benchmarks.suite_files import SuiteError, builtin_suites, load_suite, with_overrides

MY_SUITE = """
description = "my two roads"

[[scenario]]
name = "my_rough"
description = "class D at 12 m/s"
seeds = [5, 6]
duration_s = 3.0
lead_in_s = 0.8
figures = ["tradeoff"]
env = { road_classes = ["D"], speed_range_m_s = [12.0, 12.0] }

[[scenario]]
name = "my_bump"
seeds = [0]
duration_s = 2.0
[scenario.env]
road = "bump"
road_kwargs = { height_m = 0.03, length_m = 0.4, speed_m_s = 8.0, start_s = 0.5 }
"""


def test_the_built_in_suites_are_files_with_the_benchmarks_scenarios():
    assert set(builtin_suites()) == {"quick", "standard", "robust", "held_out"}
    held = {
        s.name: s.env["road_classes"] + s.env["speed_range_m_s"][:1] for s in load_suite("held_out")
    }
    assert held == {"iso_C_25": ("C", 25.0), "iso_D_20": ("D", 20.0), "iso_A_35": ("A", 35.0)}
    quick = load_suite("quick")
    assert [(s.name, s.seeds) for s in quick] == [
        ("iso_C_20", (1, 2, 3)), ("iso_B_30", (1, 2)), ("bump", (0,)), ("pothole", (0,)),
        ("sine_sweep", (0,))]  # fmt: skip
    assert [s.lead_in_s for s in quick] == [1.0, 1.0, 0.5, 0.5, 0.5]
    standard = {s.name: s for s in load_suite("standard")}
    assert standard["iso_D_15"].env["speed_range_m_s"] == (15.0, 15.0)
    robust = load_suite("robust")  # ten conditions on two roads, each car file found
    assert len({s.condition for s in robust}) == 10 and len({s.road_label for s in robust}) == 2
    laden = {s.name: s for s in robust}["payload_p25_C20"]
    assert laden.car.car.sprung_mass_kg == 500.0
    coil = {s.name: s for s in robust}["coil_tau_p30_D15"].car.valve.solenoid
    assert coil.time_constant_s == 0.1014
    assert {s.name: s for s in robust}["delay_10ms_C20"].env["sensor_delay_s"] == 0.01


def test_a_users_suite_file_runs_through_ride_comfort(tmp_path):
    path = tmp_path / "my.toml"
    path.write_text(MY_SUITE)
    out = tmp_path / "run"
    ride_comfort.main(["--suite", str(path), "--controllers", "passive", "--actuator",
                       "ideal_force", "--out", str(out)])  # fmt: skip
    data = json.loads((out / "results.json").read_text())
    assert {(r["scenario"], r["seed"]) for r in data["runs"]} == {
        ("my_rough", 5), ("my_rough", 6), ("my_bump", 0)}  # fmt: skip
    sc = {s["name"]: s for s in data["config"]["scenarios"]}
    assert sc["my_rough"]["lead_in_s"] == 0.8 and sc["my_bump"]["lead_in_s"] == 0.5
    assert sc["my_bump"]["figures"] == ["trace"]  # the default of a fixed road
    md = (out / "report.md").read_text()
    assert "class D at 12 m/s" in md and "trace_my_bump.png" in md


def test_seeds_speeds_and_classes_from_the_command_line():
    suite = with_overrides(load_suite("quick"), seeds=[7, 8], speeds=[10.0, 25.0],
                           road_classes=["A", "E"])  # fmt: skip
    rand = [s for s in suite if s.kind == "random"]
    assert [s.name for s in rand] == ["iso_A_10", "iso_A_25", "iso_E_10", "iso_E_25"]
    assert all(s.seeds == (7, 8) for s in rand)
    assert [s.name for s in suite if s.kind != "random"] == ["bump", "pothole", "sine_sweep"]


@pytest.mark.parametrize(
    "edit, words",
    [
        (lambda t: t.replace('lead_in_s = 0.8', 'lead_in_s = 3.0'), "lead_in_s"),
        (lambda t: t.replace("seeds = [5, 6]", "seeds = [5, -1]"), "seeds"),
        (lambda t: t.replace('figures = ["tradeoff"]', 'figures = ["magic"]'), "figures"),
        (lambda t: t.replace('name = "my_bump"', 'name = "my_rough"'), "used twice"),
        (lambda t: t.replace('road_classes = ["D"]', 'road_classes = ["Z"]'), "road_classes"),
        (lambda t: t.replace("duration_s = 3.0", "duration_s = 3.0\nspeed = 4"), "speed"),
        (lambda t: t.replace("[[scenario]]", "[[scenario", 1), "TOML"),
        (lambda t: t.replace("height_m = 0.03", "height = 0.03"), "height"),
    ],
    ids=["lead-in past the end", "negative seed", "unknown figure", "duplicate name",
         "class Z", "unknown field", "not TOML", "bad road keyword"],
)  # fmt: skip
def test_a_bad_suite_file_is_refused_naming_the_file_and_field(tmp_path, edit, words):
    path = tmp_path / "bad.toml"
    path.write_text(edit(MY_SUITE))
    with pytest.raises(SuiteError, match=words) as e:
        load_suite(path)
    assert "bad.toml" in str(e.value)


def test_a_scenario_drives_its_own_car_from_the_suite_file(tmp_path):
    (tmp_path / "laden.toml").write_text("[car]\nsprung_mass_kg = 480.0\n")
    (tmp_path / "s.toml").write_text("""
[[scenario]]
name = "empty"
seeds = [3]
duration_s = 3.0
env = { road_classes = ["C"], speed_range_m_s = [20.0, 20.0] }

[[scenario]]
name = "laden"
seeds = [3]
duration_s = 3.0
car = "laden.toml"
env = { road_classes = ["C"], speed_range_m_s = [20.0, 20.0] }
""")
    suite = load_suite(tmp_path / "s.toml")
    assert suite[1].car.car.sprung_mass_kg == 480.0 and suite[0].car is None
    out = tmp_path / "run"
    ride_comfort.main(["--suite", str(tmp_path / "s.toml"), "--controllers", "passive",
                       "--actuator", "ideal_force", "--out", str(out)])  # fmt: skip
    data = json.loads((out / "results.json").read_text())
    sc = {s["name"]: s for s in data["config"]["scenarios"]}
    assert sc["laden"]["car_params"]["car"]["sprung_mass_kg"] == 480.0
    assert sc["empty"]["car_params"] is None
    m = {r["scenario"]: r["metrics"] for r in data["runs"]}
    assert m["laden"]["accel_rms_m_s2"] != m["empty"]["accel_rms_m_s2"]  # the same road
    (tmp_path / "bad.toml").write_text((tmp_path / "s.toml").read_text().replace(
        "laden.toml", "missing.toml"))  # fmt: skip
    with pytest.raises(SuiteError, match=r"missing\.toml"):
        load_suite(tmp_path / "bad.toml")
