"""The ride-comfort benchmark: deterministic, its report looked at, bad input refused."""

import json
import shutil

import pytest

from benchmarks import compare, ride_comfort
from benchmarks.ride_comfort import Scenario, run_suite

MINI = [
    Scenario("iso_C_20", {"road_classes": ("C",), "speed_range_m_s": (20.0, 20.0)}, (1, 2), 2.0),
    Scenario(
        "bump",
        {
            "road": "bump",
            "road_kwargs": {"height_m": 0.05, "length_m": 0.5, "speed_m_s": 10.0, "start_s": 0.5},
        },
        (0,),
        1.5,
        "bump",
    ),
]


def test_the_suite_is_deterministic():
    names = ["passive", "skyhook", "lqr"]
    a, _ = run_suite(MINI, names, "full_valve")
    b, _ = run_suite(MINI, names, "full_valve")
    assert [r["metrics"] for r in a] == [r["metrics"] for r in b]
    assert not any(r["diverged"] for r in a)


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    ride_comfort.main(["--controllers", "passive,skyhook", "--scenarios", "bump", "sine_sweep",
                       "--actuator", "reduced_valve", "--out", str(out)])  # fmt: skip
    return out


def test_report_is_written_with_its_schema_and_figures(report):
    data = json.loads((report / "results.json").read_text())
    assert data["schema"] == ride_comfort.SCHEMA
    run = data["runs"][0]
    assert set(ride_comfort.METRIC_KEYS) <= set(run["metrics"])
    assert set(run["metrics"]["accel_band_rms_m_s2"]) == {"0-2Hz", "2-6Hz", "6-20Hz"}
    html = (report / "report.html").read_text()
    assert html.count("data:image/png;base64,") >= 2  # self-contained
    assert "2-6 Hz" in (report / "report.md").read_text()


@pytest.mark.skipif(shutil.which("chromium") is None, reason="Debian's chromium not installed")
def test_report_renders_in_headless_chromium(report, tmp_path):
    from PIL import Image

    png = tmp_path / "shot.png"
    assert ride_comfort.screenshot(report / "report.html", png)
    img = Image.open(png).convert("RGB")
    colours = img.resize((100, 250)).getcolors(maxcolors=100000)
    assert img.size[0] >= 1000 and len(colours) > 50  # text, tables and plots, not a blank page


def test_unknown_names_list_the_valid_ones(capsys):
    with pytest.raises(SystemExit):
        ride_comfort.main(["--controllers", "magic"])
    err = capsys.readouterr().err
    assert "magic" in err and "skyhook" in err
    with pytest.raises(SystemExit):
        ride_comfort.main(["--scenarios", "moon"])
    err = capsys.readouterr().err
    assert "moon" in err and "iso_C_20" in err


def test_compare_flags_changes_and_refuses_other_schemas(report, tmp_path, capsys):
    data = json.loads((report / "results.json").read_text())
    a = tmp_path / "a.json"
    a.write_text(json.dumps(data))
    data["runs"][0]["metrics"]["travel_rms_m"] *= 1.5
    b = tmp_path / "b.json"
    b.write_text(json.dumps(data))
    rows = compare.main([str(a), str(b), "--out", str(tmp_path)])
    flagged = [r for r in rows if r["flagged"]]
    assert len(flagged) == 1 and flagged[0]["metric"] == "travel_rms_m"
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"full": {"realtime_factor": 1}}))
    with pytest.raises(SystemExit):
        compare.main([str(a), str(bad)])
    assert "schema" in capsys.readouterr().err


def test_several_actuators_give_a_fidelity_table_and_a_car_file_is_taken(tmp_path):
    from suspension.vehicle.car_file import save_car
    from suspension.vehicle.plant import PlantParams

    car = tmp_path / "car.json"
    save_car(PlantParams(), car)
    out = tmp_path / "fid"
    args = ["--controllers", "passive,skyhook", "--scenarios", "bump", "--actuator",
            "ideal_force", "reduced_valve", "--car", str(car), "--out", str(out)]  # fmt: skip
    ride_comfort.main(args)
    data = json.loads((out / "results.json").read_text())
    assert {r["actuator"] for r in data["runs"]} == {"ideal_force", "reduced_valve"}
    assert data["config"]["car_params"]["car"]["sprung_mass_kg"] == 400.0
    md = (out / "report.md").read_text()
    assert (
        "## Fidelity" in md
        and "| scenario | controller | metric | ideal_force | reduced_valve |" in md
    )
    html = (out / "report.html").read_text()
    assert "Fidelity" in html and html.count("<table>") >= 3
    # the skyhook rows carry a change on each actuator, and they differ
    row = next(line for line in md.splitlines() if line.startswith("| bump | skyhook | 0-2 Hz"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[3].endswith("%") and cells[4].endswith("%") and cells[3] != cells[4]


def test_the_old_valve_model_option_names_its_replacement(capsys):
    with pytest.raises(SystemExit):
        ride_comfort.main(["--valve-model", "full"])
    assert "--actuator full_valve" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        ride_comfort.main(["--actuator", "magic"])
    assert "ideal_force" in capsys.readouterr().err
