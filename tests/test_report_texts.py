"""Report texts that quote a figure compute it from the run they describe."""

import pytest

from benchmarks import ride_report
from benchmarks.suite_files import Scenario

SC = Scenario("iso_C_20", {"road_classes": ("C",), "speed_range_m_s": (20.0, 20.0)}, (1,), 10.0)


def _run(name, travel, ride, preview=0.0):
    metrics = {"travel_rms_m": travel, "ride_index": ride}
    return {"controller": name, "scenario": "iso_C_20", "seed": 1, "failed": False,
            "preview_s": preview, "metrics": metrics}  # fmt: skip


def test_the_front_note_quotes_how_far_this_runs_points_lie_above_its_front():
    fronts = {"iso_C_20": {"no preview": [(0.005, 0.5), (0.015, 0.7)],
                           "with preview": [(0.005, 0.25), (0.015, 0.35)]}}  # fmt: skip
    runs = [_run("a", 0.010, 1.2), _run("b", 0.010, 0.9), _run("c", 0.030, 1.0),
            _run("d", 0.010, 0.6, preview=0.5)]  # fmt: skip
    note = ride_report.front_note([SC], ["a", "b", "c", "d"], runs, fronts)
    # a: 1.2 / 0.6 = 2.0; b: 0.9 / 0.6 = 1.5; c beyond the front's travel; d: 0.6 / 0.3
    assert "3 measured points" in note and "1.50-2.00x" in note and "none below it" in note
    below = ride_report.front_note([SC], ["b"], [_run("b", 0.010, 0.3)], fronts)
    assert "0.50-0.50x" in below and "1 of them below it" in below
    assert "No measured point" in ride_report.front_note([SC], ["c"], runs, fronts)


@pytest.mark.parametrize("text", [ride_report.FRONT_NOTE, ride_report.BASELINES])
def test_fixed_report_texts_quote_no_measured_ratio(text):
    assert "x)" not in text and "1.09" not in text
