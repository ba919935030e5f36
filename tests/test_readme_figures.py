"""``benchmarks.readme_figures``: the README's tables are what a results file says.

On a small synthetic quick-suite results file: ``--write`` fills the blocks, ``--check``
then passes; a figure moved beyond its seed-to-seed spread is named and fails the check,
one moved within it does not; a README without the blocks fails, naming them.
"""

import json

from benchmarks import readme_figures as rf


def _results(rng) -> dict:
    runs = []
    for c, scale in (("passive", 1.0), ("lqg", 0.85)):
        for sc in rf.SCENARIOS:
            for seed in (1, 2, 3):
                m = {
                    "ride_index": scale * (1 + 0.02 * rng.standard_normal()),
                    "handling_index": 0.2 + 0.004 * rng.standard_normal(),
                    "accel_wk_rms_m_s2": 1.1 + 0.02 * rng.standard_normal(),
                    "travel_rms_m": 0.011 + 0.0005 * rng.standard_normal(),
                    "tyre_load_rms_ratio": 0.2,
                    "command_rms": 0.05,
                    "command_6_20Hz_rms": 0.02,
                    "comfort_label": "fairly comfortable",
                    "accel_band_rms_m_s2": {"0-2Hz": 0.3 * scale, "2-6Hz": 0.5, "6-20Hz": 1.0},
                }
                runs.append(
                    {
                        "controller": c,
                        "scenario": sc,
                        "seed": seed,
                        "actuator": "full_valve",
                        "failed": False,
                        "metrics": m,
                    }
                )
    return {"runs": runs, "config": {"suite": "quick"}}  # fmt: skip


def test_write_then_check_and_a_moved_figure_is_named(tmp_path, rng, capsys):
    res, readme = tmp_path / "results.json", tmp_path / "README.md"
    res.write_text(json.dumps(_results(rng)))
    blocks = "".join(f"<!-- readme_figures:{n} -->\n<!-- /readme_figures:{n} -->\ntext\n"
                     for n in ("summary", "bands", "hinf"))  # fmt: skip
    readme.write_text("# title\n" + blocks)
    args = ["--results", str(res), "--readme", str(readme)]
    assert rf.main(["--write", *args]) == 0
    assert rf.main(["--check", *args]) == 0
    text = readme.read_text()
    row = next(ln for ln in text.splitlines() if ln.startswith("| lqg (H2 on the score) |"))
    ride = row.split("|")[2].split("+-")
    mean, sd = float(ride[0]), float(ride[1])
    for shift, fails in ((0.5 * sd, False), (3 * sd + 0.01, True)):
        moved = row.replace(f"{mean:.3f} +-", f"{mean + shift:.3f} +-", 1)
        readme.write_text(text.replace(row, moved))
        capsys.readouterr()
        assert rf.main(["--check", *args]) == int(fails), (shift, sd)
        out = capsys.readouterr().out
        assert ("summary: lqg (H2 on the score) / ISO C, 20 m/s: ride index" in out) == fails, out
    readme.write_text("# no blocks\n")
    assert rf.main(["--check", *args]) == 1
    assert "no block <!-- readme_figures:summary -->" in capsys.readouterr().out
