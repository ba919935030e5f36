"""Outputs are checked before a run and written whole or not at all (suspension/outputs.py)."""

from __future__ import annotations

import json
import os

import pytest

from benchmarks import compare, ride_comfort
from suspension.outputs import prepare_output, write_text_atomic


def test_an_output_that_cannot_be_written_is_named_before_anything_is_made(tmp_path):
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    assert "is a file" in prepare_output(a_file / "out", "folder")
    assert "is a file, not a folder" in prepare_output(a_file, "folder")
    assert "is a folder, not a file" in prepare_output(tmp_path, "file")
    assert "cannot be written" in prepare_output("/proc/no/such/place", "folder")
    assert not (a_file / "out").exists()
    assert prepare_output(tmp_path / "new" / "deeper", "folder") is None
    assert (tmp_path / "new" / "deeper").is_dir()
    assert prepare_output(tmp_path / "f" / "x.json", "file") is None
    assert (tmp_path / "f").is_dir() and not (tmp_path / "f" / "x.json").exists()
    assert os.listdir(tmp_path / "f") == []  # the probe file is gone


def test_an_atomic_write_interrupted_leaves_the_old_file_and_no_stray(tmp_path, monkeypatch):
    path = tmp_path / "report.html"
    write_text_atomic(path, "old")

    def killed(*_args):
        raise KeyboardInterrupt

    monkeypatch.setattr(os, "replace", killed)
    with pytest.raises(KeyboardInterrupt):
        write_text_atomic(path, "new " * 1000)
    assert path.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["report.html"]


def test_a_run_killed_while_writing_its_reports_can_be_run_again(tmp_path, monkeypatch, capsys):
    """Before, a kill left a 0-byte report.html beside a valid results.json, and the folder
    then refused a rerun without --force. Now results.json is written last."""
    out = tmp_path / "run"
    argv = ["--controllers", "passive", "--scenarios", "bump", "--actuator", "ideal_force",
            "--out", str(out)]  # fmt: skip
    real = ride_comfort.write_reports

    def killed(out_dir, *args):
        (out_dir / "report.md").write_text("half")
        raise KeyboardInterrupt

    monkeypatch.setattr(ride_comfort, "write_reports", killed)
    with pytest.raises(KeyboardInterrupt):
        ride_comfort.main(argv)
    assert not (out / "results.json").exists()
    monkeypatch.setattr(ride_comfort, "write_reports", real)
    ride_comfort.main(argv)  # no --force needed
    data = json.loads((out / "results.json").read_text())
    assert {r["controller"] for r in data["runs"]} == {"passive"}
    assert (out / "report.html").stat().st_size > 1000
    with pytest.raises(SystemExit):  # now the folder is a finished run
        ride_comfort.main(argv)
    assert "--force" in capsys.readouterr().err


def test_compare_escapes_names_in_its_markdown(tmp_path):
    out = tmp_path / "run"
    ride_comfort.main(["--controllers", "passive", "--scenarios", "bump", "--actuator",
                       "ideal_force", "--out", str(out)])  # fmt: skip
    text = (out / "results.json").read_text().replace('"passive"', '"<script>x|y"')
    b = tmp_path / "b.json"
    b.write_text(text)
    compare.main([str(b), str(b), "--out", str(tmp_path / "cmp")])
    md = (tmp_path / "cmp" / "compare.md").read_text()
    assert "<script>" not in md and "&lt;script&gt;x\\|y" in md
