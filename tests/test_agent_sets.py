"""Agent sets: one agent per training seed, run member by member and reported over the seeds.

A ``train --seeds`` run folder (``agent:DIR``) and a shipped set (``controllers/agents/SET``
with ``set.json``) expand to their members; the report's set row is the IQM and stratified
bootstrap interval of the members' runs (checked against :mod:`benchmarks.intervals` on the
runs that results.json holds), and the members' files are checked against the manifest as
a single agent's are."""

import json
import re
import shutil

import numpy as np
import pytest

import controllers.agents as agents_pkg
from benchmarks import ride_comfort
from benchmarks.intervals import stratified_interval
from benchmarks.set_report import scores
from controllers import registry
from controllers.rl import SB3Policy
from controllers.rl import agent_files as af

AGENTS = agents_pkg.AGENTS_DIR


def _seed_run(root, members: dict[int, str]):
    """A folder as ``controllers.rl.train --seeds`` writes it, its seeds copies of shipped
    agents (the members must differ for the interval to mean anything)."""
    root.mkdir()
    for seed, agent in members.items():
        shutil.copytree(AGENTS / agent, root / f"seed_{seed}")
    (root / "seeds.json").write_text(json.dumps(
        {"members": [{"seed": k, "folder": f"seed_{k}"} for k in members]}))  # fmt: skip
    return root


def test_a_seed_run_folder_is_a_set_of_its_members_and_no_one_controller(tmp_path):
    run = _seed_run(tmp_path / "run", {1: "ppo/seed_1", 2: "sac"})
    group, members = registry.expand(f"agent:{run}")
    assert group == f"agent:{run}"
    assert members == [f"agent:{run / 'seed_1'}", f"agent:{run / 'seed_2'}"]
    assert registry.expand(f"transfer:agent:{run}")[1][0] == f"transfer:agent:{run / 'seed_1'}"
    assert registry.expand("passive") == (None, ["passive"])
    with pytest.raises(ValueError, match=r"is a set of 2 agents .*name one member"):
        registry.resolve(f"agent:{run}")
    (run / "seeds.json").write_text('{"members": [{"seed": 1, "folder": "../evil"}]}')
    with pytest.raises(ValueError, match=r"seeds\.json: 'members' must list"):
        registry.expand(f"agent:{run}")


@pytest.mark.slow
def test_ride_comfort_reports_a_set_as_the_iqm_and_interval_of_its_members(tmp_path):
    run = _seed_run(tmp_path / "run", {1: "ppo/seed_4", 2: "ppo/seed_5"})
    args = ["--controllers", "passive", "--agent", str(run), "--scenarios", "iso_C_20",
            "--seeds", "1", "2", "--out", str(tmp_path / "r")]  # fmt: skip
    out = ride_comfort.main(args)
    res = json.loads((out / "results.json").read_text())
    members = [f"agent:{run / 'seed_1'}", f"agent:{run / 'seed_2'}"]
    assert res["config"]["agent_sets"] == {f"agent:{run}": members}
    runs = res["runs"]
    assert {r["controller"] for r in runs} == {"passive", *members}
    # independent of the report's code: each member's ride index over passive's, road by road
    ride = {(r["controller"], r["seed"]): r["metrics"]["ride_index"] for r in runs}
    s = np.array([[ride[m, k] / ride["passive", k] for k in (1, 2)] for m in members])
    assert np.allclose(scores(runs, members, "iso_C_20", "ride_index"), s)
    ci = stratified_interval(s)
    assert ci.iqm == pytest.approx(np.sort(s.ravel())[1:3].mean())  # 4 scores: middle two
    report = (out / "report.md").read_text()
    assert "agent sets over their training seeds" in report
    row = next(line for line in report.splitlines() if line.startswith(f"| agent:{run} |"))
    assert f"| {ci.cell()} |" in row
    assert re.search(rf"\| {s[0].mean():.3f}, {s[1].mean():.3f} \|", row)
    # the verdict weighs the set as one, by its IQM: its best seed is no candidate of its own
    verdict = next(line for line in report.splitlines() if line.startswith("Best under"))
    assert "seed_1" not in verdict and "seed_2" not in verdict
    passive_ride = np.mean([ride["passive", k] for k in (1, 2)])
    assert ci.iqm < 1.0  # two seeds that beat passive: the set is the verdict
    assert f"**agent:{run}** (ride index {ci.iqm * passive_ride:.3f}, the IQM" in verdict


def test_a_shipped_set_lists_its_members_checked_by_the_manifest(tmp_path, monkeypatch):
    home = tmp_path / "agents"
    home.mkdir()
    duo = _seed_run(home / "duo", {1: "ppo/seed_1", 3: "ppo/seed_2"})
    (duo / "set.json").write_text((duo / "seeds.json").read_text())
    (duo / "seeds.json").unlink()
    manifest = {"duo": af.manifest_entry(duo), "duo/seed_1": af.manifest_entry(duo / "seed_1"),
                "duo/seed_3": af.manifest_entry(duo / "seed_3")}  # fmt: skip
    (home / "manifest.json").write_text(json.dumps(manifest))
    monkeypatch.setattr(agents_pkg, "AGENTS_DIR", home)
    assert agents_pkg.shipped_sets() == {"duo": {"duo@1": duo / "seed_1", "duo@3": duo / "seed_3"}}
    assert registry.expand("duo") == ("duo", ["duo@1", "duo@3"])
    assert {"duo@1", "duo@3"} <= set(registry.controller_factories())
    assert "duo" in registry.every_named_controller()
    assert not {"duo@1", "duo@3"} & set(registry.every_named_controller())
    SB3Policy.load(duo / "seed_3")  # hashes hold
    shutil.copy(AGENTS / "sac" / "model.zip", duo / "seed_3" / "model.zip")
    with pytest.raises(af.AgentFileError, match=r"duo/seed_3/model\.zip: its SHA-256"):
        SB3Policy.load(duo / "seed_3")
    # a member the manifest does not list is no controller
    del manifest["duo/seed_1"]
    (home / "manifest.json").write_text(json.dumps(manifest))
    assert agents_pkg.shipped_sets() == {"duo": {"duo@3": duo / "seed_3"}}


def test_the_robust_table_gives_a_set_one_row_its_worst_condition_by_the_iqm():
    """Synthetic runs on two conditions: the set's ride on each is the IQM of its members'
    ratios to passive, its worst the larger; every member's early end is counted."""
    from types import SimpleNamespace

    from benchmarks.intervals import iqm
    from benchmarks.ride_report import robust_summary

    suite = [SimpleNamespace(name=n, condition=n, road_label="C at 20 m/s", seeds=(1, 2))
             for n in ("nominal", "laden")]  # fmt: skip
    ride = {("passive", "nominal"): (1.0, 1.0), ("passive", "laden"): (1.0, 2.0),
            ("a", "nominal"): (0.8, 0.9), ("a", "laden"): (1.2, 2.0),
            ("b", "nominal"): (0.7, 1.0), ("b", "laden"): (0.9, 3.0)}  # fmt: skip
    runs = [{"controller": c, "scenario": sc, "seed": k + 1, "failed": c == "b" and k == 1,
             "ended_early_at_s": 1.0, "end_reason": "bump stop",
             "metrics": {"ride_index": x[k], "travel_rms_m": 0.01, "handling_index": 0.2,
                         "ride_height_m": 0.0}}
            for (c, sc), x in ride.items() for k in range(2)]  # fmt: skip
    out = robust_summary(runs, ["passive", "a", "b"], suite, {"s": ["a", "b"]})
    assert set(out) == {"passive", "s"}  # the members are no rows of their own
    nominal, laden = iqm([0.8, 0.9, 0.7, 1.0]), iqm([1.2, 1.0, 0.9, 1.5])
    assert out["s"]["worst_ride"] == pytest.approx(max(nominal, laden))
    assert out["s"]["mean_ride"] == pytest.approx((nominal + laden) / 2)
    assert out["s"]["n_runs"] == 8 and len(out["s"]["ended"]) == 2 and not out["s"]["ok"]


def test_the_tradeoff_figure_draws_a_set_as_one_point_at_its_iqm_with_its_interval():
    """Synthetic runs of passive and a three-member set on one road: the set is one point,
    at the IQM over seeds and roads of its members' travel and ride (the members are not
    drawn), its bars the 95 % interval; passive keeps its own point."""
    from types import SimpleNamespace

    from benchmarks.intervals import iqm
    from benchmarks.ride_report import tradeoff_axes

    rng = np.random.default_rng(5)
    suite = [SimpleNamespace(name="iso_C_20", description="C at 20 m/s", figures=("tradeoff",))]
    runs, travel, ride = [], {}, {}
    for c in ("passive", "s@1", "s@2", "s@3"):
        for seed in range(1, 5):
            t, r = rng.uniform(10e-3, 14e-3), rng.uniform(0.8, 1.0)
            travel[c, seed], ride[c, seed] = t, r
            runs.append({"controller": c, "scenario": "iso_C_20", "seed": seed,
                         "failed": False, "metrics": {"ride_index": r, "travel_rms_m": t,
                                                      "pump_power_W": 300.0}})  # fmt: skip
    members = ["s@1", "s@2", "s@3"]
    fig, _ = tradeoff_axes(suite, ["passive", *members], runs, sets={"s": members})
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert legend == ["passive", "s (IQM of 3 seeds, 95 % interval)"]
    ax = fig.axes[0]
    points = {c.get_label(): c for c in ax.containers}  # each errorbar, by its label
    x, y = points[legend[1]].lines[0].get_data()
    assert x[0] == pytest.approx(1e3 * iqm([travel[m, k] for m in members for k in range(1, 5)]))
    assert y[0] == pytest.approx(iqm([ride[m, k] for m in members for k in range(1, 5)]))
    px, _ = points["passive"].lines[0].get_data()
    assert px[0] == pytest.approx(1e3 * np.mean([travel["passive", k] for k in range(1, 5)]))


def test_a_sets_trace_is_shown_by_its_member_nearest_its_iqm():
    """``representative``: of members riding 0.80, 0.90 and 1.30 (IQM over their roads
    0.90), the one at 0.90; not the best seed."""
    from benchmarks.set_report import representative

    runs = [{"controller": c, "scenario": "sc", "seed": k, "failed": False,
             "metrics": {"ride_index": x}}
            for c, x in (("s@1", 0.8), ("s@2", 0.9), ("s@3", 1.3)) for k in (1, 2)]  # fmt: skip
    assert representative(runs, ["s@1", "s@2", "s@3"], "sc") == "s@2"
    assert representative(runs, ["s@1", "s@2", "s@3"], "other") is None


def test_the_supply_table_gives_a_set_one_row_of_iqms():
    """``benchmarks.supply_power.table`` on synthetic runs: a set's row holds the IQM of its
    members' figures (not one member's), with its members' early ends counted."""
    from benchmarks.intervals import iqm
    from benchmarks.supply_power import KEYS, table
    from suspension.valve.supply import SUPPLY_KINDS

    rng = np.random.default_rng(2)
    runs = [{"controller": c, "scenario": "iso_C_20", "seed": k, "failed": c == "s@2" and k == 1,
             "metrics": {key: float(rng.uniform(1, 2)) for key in KEYS}}
            for c in ("passive", "s@1", "s@2", "s@3") for k in (1, 2)]  # fmt: skip
    results = {kind: {"runs": runs, "config": {"agent_sets": {"s": ["s@1", "s@2", "s@3"]}}}
               for kind in SUPPLY_KINDS}  # fmt: skip
    rows = [line.split(" | ") for line in table(results, "iso_C_20").splitlines()[2:]]
    assert [r[0].strip("| ") for r in rows] == ["passive", "s (IQM of 3 seeds)"]
    pump = iqm([r["metrics"]["pump_power_W"] for r in runs if r["controller"] != "passive"])
    ride = iqm([r["metrics"]["ride_index"] for r in runs if r["controller"] != "passive"])
    assert rows[1][1] == f"{ride:.3f} (1/6 ended early)" and rows[1][2] == f"{pump:.0f}"


def test_the_band_bars_draw_a_set_as_one_bar_per_band_at_its_iqm():
    """Synthetic runs of passive and a three-member set: one bar per band for the set, at the
    IQM over seeds and roads of its members' band RMS, its error bar the 95 % interval; the
    members get no bars of their own."""
    from types import SimpleNamespace

    from benchmarks.intervals import iqm
    from benchmarks.ride_report import BANDS, bands_axes

    rng = np.random.default_rng(8)
    sc = SimpleNamespace(name="iso_C_20", description="C at 20 m/s")
    band = {(c, k, b): rng.uniform(0.2, 0.6) for c in ("passive", "s@1", "s@2", "s@3")
            for k in range(1, 5) for b in BANDS}  # fmt: skip
    runs = [{"controller": c, "scenario": "iso_C_20", "seed": k, "failed": False,
             "metrics": {"accel_band_rms_m_s2": {b: band[c, k, b] for b in BANDS}}}
            for c in ("passive", "s@1", "s@2", "s@3") for k in range(1, 5)]  # fmt: skip
    members = ["s@1", "s@2", "s@3"]
    fig = bands_axes([sc], ["passive", *members], runs, {"s": members})
    ax = fig.axes[0]
    bars = {c.get_label(): c for c in ax.containers if hasattr(c, "patches")}
    assert sorted(bars) == ["passive", "s (IQM of 3 seeds, 95 % interval)"]
    heights = [p.get_height() for p in bars["s (IQM of 3 seeds, 95 % interval)"].patches]
    assert heights == pytest.approx(
        [iqm([band[m, k, b] for m in members for k in range(1, 5)]) for b in BANDS]
    )
    passive = [p.get_height() for p in bars["passive"].patches]
    assert passive == pytest.approx([np.mean([band["passive", k, b] for k in range(1, 5)])
                                     for b in BANDS])  # fmt: skip


def test_the_psd_draws_a_set_as_the_mean_over_every_members_roads():
    """A trace of passive and a two-member set on two roads each (random accelerations): the
    set's line is Welch's PSD averaged over the four member runs; no member has a line."""
    from types import SimpleNamespace

    from scipy.signal import welch

    from benchmarks.ride_report import psd_axes

    rng = np.random.default_rng(1)
    n, cars = 1500, 6  # passive, s@1, s@2 in blocks of two roads
    tr = SimpleNamespace(time_s=np.arange(n) * 0.01, body_accel_m_s2=rng.normal(size=(n, cars)),
                         ended_at=np.full(cars, n))  # fmt: skip
    sc = SimpleNamespace(name="iso_C_20", description="C at 20 m/s", seeds=(1, 2))
    fig = psd_axes(sc, tr, ["passive", "s@1", "s@2"], {"s": ["s@1", "s@2"]})
    lines = {ln.get_label(): ln for ln in fig.axes[0].get_lines()}
    assert sorted(lines) == ["passive", "s (mean of 2 seeds)"]
    _, p = welch(tr.body_accel_m_s2[100:, 2:], 100.0, nperseg=256, axis=0)
    assert lines["s (mean of 2 seeds)"].get_ydata() == pytest.approx(p.mean(axis=1)[1:])
