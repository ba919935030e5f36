"""One metric table: a metric declared once reaches the run, the report and compare."""

from __future__ import annotations

import json

import numpy as np
import pytest

from benchmarks import compare, ride_comfort
from suspension import metric_table
from suspension.metric_table import Metric

ARGV = ["--controllers", "passive,skyhook", "--scenarios", "bump", "--actuator", "ideal_force"]


def _jerk(s):
    """Mean |d accel / dt| of the body, m/s^3."""
    return float(np.mean(np.abs(np.diff(s.body_accel_m_s2)))) / s.dt_s


@pytest.fixture
def jerk():
    """Mean absolute jerk, declared at run time as a user would: one Metric."""
    before = metric_table.schema_version()
    m = Metric("jerk_mean_abs_m_s3", "mean |jerk|", "m/s^3",
               "mean absolute rate of change of the body acceleration", _jerk, summary=True,
               since=before + 1, fmt=".2f")  # fmt: skip
    metric_table.register(m)
    yield m
    metric_table.METRICS.remove(m)


def test_every_key_of_a_run_is_declared_once_with_a_definition():
    keys = [m.key for m in metric_table.METRICS]
    assert len(keys) == len(set(keys))
    assert all(m.definition and m.label for m in metric_table.METRICS)
    with pytest.raises(ValueError, match="declared already"):
        metric_table.register(metric_table.metric("ride_index"))


def test_a_metric_declared_once_reaches_results_report_and_compare(tmp_path, jerk, capsys):
    old = tmp_path / "old"
    # a run from before the metric: written with the table as it was
    metric_table.METRICS.remove(jerk)
    ride_comfort.main([*ARGV, "--out", str(old)])
    metric_table.register(jerk)
    new = tmp_path / "new"
    ride_comfort.main([*ARGV, "--out", str(new)])
    data = json.loads((new / "results.json").read_text())
    assert data["schema"] == metric_table.schema() != json.loads(
        (old / "results.json").read_text())["schema"]  # fmt: skip
    jerks = [r["metrics"]["jerk_mean_abs_m_s3"] for r in data["runs"]]
    assert all(x > 0 for x in jerks)
    md = (new / "report.md").read_text()
    assert "mean |jerk| m/s^3" in md  # a summary column
    assert "**mean |jerk|** (m/s^3): mean absolute rate of change" in md  # its definition
    rows = compare.main([str(new / "results.json"), str(new / "results.json"), "--out",
                         str(tmp_path / "same")])  # fmt: skip
    assert any(r["metric"] == "jerk_mean_abs_m_s3" for r in rows)
    # the older file lacks the newer metric: accepted, and said
    rows = compare.main([str(old / "results.json"), str(new / "results.json"), "--out",
                         str(tmp_path / "cmp")])  # fmt: skip
    assert not any(r["metric"] == "jerk_mean_abs_m_s3" for r in rows)
    md = (tmp_path / "cmp" / "compare.md").read_text()
    assert "jerk_mean_abs_m_s3" in md and "written before them" in md
    assert any(r["metric"] == "ride_index" for r in rows)


def test_a_file_lacking_a_metric_of_its_own_schema_is_refused(tmp_path):
    out = tmp_path / "run"
    ride_comfort.main([*ARGV, "--out", str(out)])
    data = json.loads((out / "results.json").read_text())
    del data["runs"][0]["metrics"]["vdv_m_s1_75"]
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(data))
    with pytest.raises(compare.SchemaError, match="lacks metric"):
        compare.load_results(bad)


def test_energy_per_km_is_the_mean_power_over_the_speed_and_absent_without_one():
    """Each power's energy per distance is its mean over the road's speed (kJ/km = J/m), on
    the speed the env drew for the car; a road without a speed (a sine sweep) has none,
    and the flattened metrics leave it out rather than carry a NaN."""
    from controllers.classical import Passive
    from envs.config import EnvConfig
    from envs.evaluation import metrics, run

    kw = {"actuator": "reduced_valve", "road_classes": ("C",), "speed_range_m_s": (12.0, 18.0)}
    cfg = EnvConfig.from_kwargs(**kw, episode_s=4.0)
    tr = run([Passive(cfg)], kw, [1, 2], 4.0)
    assert 12.0 <= tr.speed_m_s.min() and tr.speed_m_s.max() <= 18.0
    assert tr.speed_m_s[0] != tr.speed_m_s[1]  # drawn per car
    for car in (0, 1):
        m = metrics(tr, car, cfg.car)
        for energy, power in (("pump_energy_kJ_km", "pump_power_W"),
                              ("valve_energy_kJ_km", "valve_power_W"),
                              ("strut_energy_kJ_km", "strut_power_W"),
                              ("coil_energy_kJ_km", "coil_power_W")):  # fmt: skip
            assert m[energy] == pytest.approx(m[power] / tr.speed_m_s[car], rel=1e-12)
        assert m["pump_energy_kJ_km"] > 0.0
    kw = {"actuator": "reduced_valve", "road": "sine_sweep"}
    cfg = EnvConfig.from_kwargs(**kw, episode_s=4.0)
    tr = run([Passive(cfg)], kw, [1], 4.0)
    m = metrics(tr, 0, cfg.car)
    assert m["pump_energy_kJ_km"] is None and m["pump_power_W"] > 0.0
    assert "pump_energy_kJ_km" not in metric_table.flat(m)
