"""The ride-comfort benchmark: deterministic, its report looked at, bad input refused."""

import json
import shutil

import numpy as np
import pytest

from benchmarks import compare, ride_comfort
from benchmarks.ride_comfort import Scenario, run_suite
from suspension import metric_table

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
    assert all(r["metrics"] is not None and not r["failed"] for r in a)
    assert all(r["metrics"]["ride_index"] > 0 for r in a)
    # the command's RMS and its 6-20 Hz part: passive barely moves the current, skyhook does
    cmd = {r["controller"]: r["metrics"] for r in a if r["scenario"] == "bump"}
    assert cmd["skyhook"]["command_rms"] > 5 * cmd["passive"]["command_rms"]
    assert 0 <= cmd["skyhook"]["command_6_20Hz_rms"] <= cmd["skyhook"]["command_rms"]


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    ride_comfort.main(["--controllers", "passive,skyhook", "--scenarios", "iso_B_30", "bump",
                       "sine_sweep", "--actuator", "reduced_valve", "--out", str(out)])  # fmt: skip
    return out


@pytest.mark.slow
def test_report_is_written_with_its_schema_and_figures(report):
    data = json.loads((report / "results.json").read_text())
    assert data["schema"] == ride_comfort.SCHEMA
    run = data["runs"][0]
    assert {m.key for m in metric_table.METRICS} == set(run["metrics"])
    assert set(run["metrics"]["accel_band_rms_m_s2"]) == {"0-2Hz", "2-6Hz", "6-20Hz"}
    assert {"ride_index", "handling_index", "travel_use"} <= set(run["metrics"])
    html = (report / "report.html").read_text()
    assert html.count("data:image/png;base64,") >= 4  # self-contained: trade-off and the rest
    assert "**" not in html and "<b>passive</b> on a valve actuator" in html  # bold rendered
    md = (report / "report.md").read_text()
    assert md.index("## Summary") < md.index("## Definitions") < md.index("## Details")
    for words in ("Best under the constraint", "mean", "+-", "passive** on a valve actuator",
                  "positive in rebound", "three quarters of it comes from 6-20 Hz",
                  "ended early", "tradeoff.png", "invariant point"):  # fmt: skip
        assert words in md, words
    summary = md[md.index("### reduced_valve: iso_B_30") :].splitlines()
    row = next(line for line in summary if line.startswith("| skyhook |"))
    assert row.count("+-") == 6  # ride, handling, Wk, travel, travel use, pump power


@pytest.mark.skipif(shutil.which("chromium") is None, reason="Debian's chromium not installed")
@pytest.mark.slow
def test_report_renders_in_headless_chromium(report, tmp_path):
    from PIL import Image

    png = tmp_path / "shot.png"
    assert ride_comfort.screenshot(report / "report.html", png)
    img = Image.open(png).convert("RGB")
    colours = img.resize((100, 250)).getcolors(maxcolors=100000)
    assert img.size[0] >= 1000 and len(colours) > 50  # text, tables and plots, not a blank page
    # the whole page, to its last section: the screenshot is as tall as the page laid out
    height = ride_comfort.page_height(report / "report.html")
    assert height is not None and height > 3000
    assert img.size[1] == min(height, ride_comfort.SCREENSHOT_MAX_HEIGHT_PX)
    bottom = img.crop((0, img.size[1] - 400, img.size[0], img.size[1]))
    assert len(bottom.getcolors(maxcolors=100000)) > 5  # the page's end is drawn, not blank


def test_unknown_names_list_the_valid_ones(capsys):
    with pytest.raises(SystemExit):
        ride_comfort.main(["--controllers", "magic"])
    err = capsys.readouterr().err
    assert "magic" in err and "skyhook" in err
    with pytest.raises(SystemExit):
        ride_comfort.main(["--scenarios", "moon"])
    err = capsys.readouterr().err
    assert "moon" in err and "iso_C_20" in err


@pytest.mark.slow
def test_compare_flags_changes_and_refuses_other_schemas(report, tmp_path, capsys):
    data = json.loads((report / "results.json").read_text())
    a = tmp_path / "a.json"
    a.write_text(json.dumps(data))
    bump = next(r for r in data["runs"] if r["scenario"] == "bump")  # one seed: no spread
    bump["metrics"]["travel_rms_m"] *= 1.5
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


@pytest.mark.slow
def test_several_actuators_give_a_fidelity_table_and_a_car_file_is_taken(tmp_path):
    from suspension.vehicle.car_file import save_car
    from suspension.vehicle.corner import PlantParams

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


def _readme_controller() -> str:
    """The Python block of docs/architecture.md's "Add your controller" section."""
    from pathlib import Path

    text = (Path(__file__).parent.parent / "docs" / "architecture.md").read_text()
    section = text.split("## Add your controller", 1)[1]
    return section.split("```python\n", 1)[1].split("```", 1)[0]


def test_the_documented_controller_runs_through_the_benchmark_by_module_and_class(
    tmp_path, monkeypatch
):
    (tmp_path / "my_controller.py").write_text(_readme_controller())
    monkeypatch.syspath_prepend(str(tmp_path))
    out = tmp_path / "mine"
    ride_comfort.main(["--controllers", "passive", "my_controller:MySkyhook", "--scenarios",
                       "bump", "--actuator", "reduced_valve", "--out", str(out)])  # fmt: skip
    data = json.loads((out / "results.json").read_text())
    mine = [r for r in data["runs"] if r["controller"] == "my_controller:MySkyhook"]
    passive = [r for r in data["runs"] if r["controller"] == "passive"]
    assert len(mine) == 1 and not mine[0]["failed"]
    # it acted: its travel differs from passive's on the same bump
    assert mine[0]["metrics"]["travel_rms_m"] != passive[0]["metrics"]["travel_rms_m"]
    assert "my_controller:MySkyhook" in (out / "report.md").read_text()


class DropToZero:
    """Duck-typed controller (predict only): the lowest command, so the car sinks onto its stop."""

    def __init__(self, config) -> None:
        pass

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        import numpy as np

        return -np.ones((np.atleast_2d(obs).shape[0], 1), dtype=np.float32), state


def test_a_run_that_ends_early_fails_and_borrows_no_samples(tmp_path):
    from benchmarks import ride_report
    from controllers.registry import build
    from envs.config import EnvConfig
    from envs.evaluation import MIN_SCORED_S, metrics, run
    from suspension.vehicle.corner import PlantParams

    sc = Scenario("iso_D_15", {"road_classes": ("D",), "speed_range_m_s": (15.0, 15.0)}, (1, 2),
                  6.0)  # fmt: skip
    names = ["passive", "test_ride_comfort:DropToZero"]
    runs, traces = run_suite([sc], names, "reduced_valve")
    drop = [r for r in runs if r["controller"] == names[1]]
    assert all(r["failed"] and "bump-stop strike" in r["end_reason"] for r in drop)
    assert not any(r["failed"] for r in runs if r["controller"] == "passive")
    t_end = drop[0]["ended_early_at_s"]
    assert 0 < t_end < 6.0
    # scored on its own samples only: equal to the metrics of the record cut at its end
    tr = traces["iso_D_15"]
    k_end = int(tr.ended_at[2])
    assert k_end < tr.time_s.size
    m = metrics(tr, 2, PlantParams())
    if (k_end - 100) * 0.01 < MIN_SCORED_S:
        assert m is None and drop[0]["metrics"] is None
    else:
        cfg = EnvConfig.from_kwargs(actuator="reduced_valve", episode_s=6.0, **sc.env)
        ctrls = [build(n, cfg)[1] for n in names]
        again = run(ctrls, sc.env | {"actuator": "reduced_valve"}, [1, 2], 6.0)
        again.body_accel_m_s2[k_end:, 2] = 1e6  # what followed the end must not matter
        assert metrics(again, 2, PlantParams()) == m
    # the report flags it and never names it best
    assert ride_report.best_controller(runs, names, "iso_D_15")[0] != names[1]
    row = ride_report.summary_rows(runs, names, "iso_D_15")[1]
    assert "2/2 FAILED" in row[-1] and "bump-stop strike" in row[-1]


def test_the_output_folder_is_made_after_the_checks_and_never_overwritten(tmp_path, capsys):
    out = tmp_path / "never"
    with pytest.raises(SystemExit):
        ride_comfort.main(["--controllers", "magic", "--out", str(out)])
    assert not out.exists()
    out.mkdir()
    (out / "results.json").write_text("{}")
    with pytest.raises(SystemExit):
        ride_comfort.main(["--scenarios", "bump", "--out", str(out)])
    assert "--force" in capsys.readouterr().err
    assert (out / "results.json").read_text() == "{}"


@pytest.mark.slow
def test_compare_refuses_what_it_cannot_compare(report, tmp_path, capsys):
    data = json.loads((report / "results.json").read_text())

    def refused(b: dict, *extra: str) -> str:
        pa, pb = tmp_path / "a.json", tmp_path / "b.json"
        pa.write_text(json.dumps(data))
        pb.write_text(json.dumps(b))
        with pytest.raises(SystemExit) as e:
            compare.main([str(pa), str(pb), "--out", str(tmp_path / "c"), *extra])
        assert e.value.code == 2
        return capsys.readouterr().err

    other = json.loads(json.dumps(data))
    for r in other["runs"]:
        r["scenario"] = "elsewhere"
    assert "no scenario in common" in refused(other)
    other = json.loads(json.dumps(data))
    other["config"]["actuators"] = ["full_valve"]
    assert "--allow-different-settings" in refused(other)
    other = json.loads(json.dumps(data))
    other["runs"][0]["metrics"]["travel_rms_m"] = float("nan")
    assert "travel_rms_m is nan, not a finite number" in refused(other)
    other["runs"][0]["metrics"]["travel_rms_m"] = "0.01"
    assert "not a finite number" in refused(other)
    # compare.md is not overwritten silently
    (tmp_path / "c").mkdir()
    (tmp_path / "c" / "compare.md").write_text("mine")
    assert "--force" in refused(data)
    assert (tmp_path / "c" / "compare.md").read_text() == "mine"


def test_the_designs_own_prediction_is_kept_beside_the_measured_point():
    """lqg runs its design's gain, so each of its random-road runs keeps that design's
    full-state prediction; passive and hinf (whose design is a weighting, not its law) keep
    none, nor does a bump. The report pairs the prediction with the measured mean and its
    note gives the gap."""
    from benchmarks import ride_report as rr

    runs, _ = run_suite(MINI, ["passive", "lqg", "hinf"], "full_valve")
    by = {(r["controller"], r["scenario"]): r["design_prediction"] for r in runs}
    pred = by[("lqg", "iso_C_20")]
    assert 0.1 < pred["ride_index"] < 2.0 and 1e-3 < pred["travel_rms_m"] < 0.05
    assert by[("passive", "iso_C_20")] is None and by[("hinf", "iso_C_20")] is None
    assert by[("lqg", "bump")] is None
    pairs = rr.design_predictions(runs, ["passive", "lqg", "hinf"], "iso_C_20")
    assert list(pairs) == ["lqg"]
    measured = rr.stats(runs, "lqg", "iso_C_20")["mean"]
    assert pairs["lqg"] == (pred, measured)
    fronts = {"iso_C_20": {"H2": [(0.005, 1.5), (0.02, 0.5)]}}
    note = rr.front_note(MINI, ["passive", "lqg", "hinf"], runs, fronts)
    gap = measured["ride_index"] / pred["ride_index"] - 1
    assert f"lqg {gap:+.0%} in ride index" in note


def test_twenty_controllers_each_have_their_own_look_and_no_labels_overlap():
    """A trade-off plot of 20 controllers (the named ones and a user's up to 20, clustered as
    the quick suite's are between ride index 0.8 and 1.1): no two share a look, every look is
    the same whatever else is in the run, and no two point labels overlap."""
    from benchmarks import ride_report as rr
    from benchmarks.labels import overlaps
    from benchmarks.styles import NAMED, style_of, styles_for

    names = [*NAMED, *(f"my_controllers:Variant{k}" for k in range(20 - len(NAMED)))]
    assert len(NAMED) <= 16 and len(names) == 20
    look = styles_for(names)
    assert len(set(look.values())) == len(names)
    assert look == styles_for(list(reversed(names))) | {}  # order does not matter
    assert all(look[n] == style_of(n) for n in NAMED)
    rng = np.random.default_rng(3)
    runs = []
    for j, n in enumerate(names):
        ride = 1.8 if n == "sealed" else (0.42 if "preview" in n else rng.uniform(0.8, 1.1))
        for seed in (1, 2, 3):
            runs.append({"controller": n, "scenario": "iso_C_20", "seed": seed, "failed": False,
                         "metrics": {"ride_index": ride + rng.normal(0, 0.005),
                                     "travel_rms_m": (35e-3 if j == 19 else
                                                      rng.uniform(10.5e-3, 12.5e-3)),
                                     "pump_power_W": 0.0 if n == "sealed" else
                                     rng.uniform(300, 420)}})  # fmt: skip
    fig, labels = rr.tradeoff_axes(MINI[:1], names, runs)
    assert overlaps(labels) == []
    assert len(labels) >= 30  # of 40 points in the two panels, most labelled where they sit
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert all(any(x.startswith(n) for x in legend) for n in names)  # every one is named
    # the outliers sit on the axes' edges, their values in the legend: the rest not squeezed
    assert f"{names[19]} (35 mm, off the axis)" in legend
    assert fig.axes[0].get_xlim()[1] < 20
    assert any(t.get_text() == "sealed: 0" for t in labels)  # 0 W, on the power axis's edge
    assert fig.axes[1].get_xlim()[0] > 100
