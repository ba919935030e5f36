"""The execution seam (suspension/execution.py): the same results wherever the tasks run, a
task whose worker dies retried, a task that fails twice reported, never dropped."""

from __future__ import annotations

import builtins
import json
import os

import pytest

from benchmarks import ride_comfort
from suspension.execution import Outcome, Task, run_tasks

# the full valve too: its rest states are Newton solves through LAPACK, whose last bits
# depend on the BLAS thread count, which every run holds at one (suspension/numerics/blas.py)
TINY = ["--scenarios", "iso_C_20", "bump", "--seeds", "1", "--controllers", "passive",
        "skyhook", "lqg", "--actuator", "full_valve"]  # fmt: skip


def fails_once(marker: str, value: int) -> int:
    """Raises the first time (no file at ``marker``), returns ``value`` after."""
    if not os.path.exists(marker):
        open(marker, "w").close()
        raise RuntimeError("the first attempt fails")
    return value


def always_fails() -> None:
    raise ValueError("this task never works")


def test_local_tasks_keep_their_order_and_a_failure_is_retried_then_reported(tmp_path):
    done = []
    tasks = [Task("test_execution:fails_once", {"marker": str(tmp_path / "m"), "value": 7}),
             Task("test_execution:always_fails"),
             Task("math:hypot", {})]  # fmt: skip
    out = run_tasks(tasks, on_done=lambda i, o: done.append(i))
    assert [o.task for o in out] == tasks and done == [0, 1, 2]
    assert out[0].ok and out[0].value == 7 and out[0].attempts == 2
    assert not out[1].ok and "never works" in out[1].error and out[1].attempts == 2
    assert out[2].ok and out[2].value == 0.0  # hypot() of nothing
    with pytest.raises(ValueError, match="backend"):
        run_tasks(tasks, backend="spark")
    with pytest.raises(ValueError, match="workers"):
        run_tasks(tasks, workers=0)
    with pytest.raises(ValueError, match="module:function"):
        Task("no_colon")


@pytest.mark.slow
def test_a_pool_worker_that_dies_is_replaced_and_its_task_retried(tmp_path):
    (tmp_path / "kept").touch()  # a task that returns at once
    tasks = [Task("suspension.execution:die_once", {"marker": str(tmp_path / "a"), "value": 1}),
             Task("suspension.execution:die_once", {"marker": str(tmp_path / "kept"),
                                                    "value": 4})]  # fmt: skip
    out = run_tasks(tasks, workers=2)
    assert (tmp_path / "a").exists()  # the first attempt ran, and killed its worker
    assert [o.value for o in out] == [1, 4] and all(isinstance(o, Outcome) for o in out)
    assert all(o.ok for o in out)


def _metrics(folder) -> list:
    data = json.loads((folder / "results.json").read_text())
    return [((r["controller"], r["scenario"], r["seed"]), r["metrics"]) for r in data["runs"]]


@pytest.mark.slow
def test_a_pool_of_workers_gives_the_local_runs_bit_for_bit(tmp_path):
    ride_comfort.main([*TINY, "--out", str(tmp_path / "local")])
    ride_comfort.main([*TINY, "--workers", "2", "--out", str(tmp_path / "pool")])
    assert _metrics(tmp_path / "local") == _metrics(tmp_path / "pool")


@pytest.mark.slow
def test_a_local_ray_cluster_gives_the_local_runs_bit_for_bit_and_retries_a_dead_worker(
    tmp_path, ray_cluster
):
    ride_comfort.main([*TINY, "--out", str(tmp_path / "local")])
    ride_comfort.main([*TINY, "--backend", "ray", "--out", str(tmp_path / "ray")])
    assert _metrics(tmp_path / "local") == _metrics(tmp_path / "ray")
    # a worker killed in the middle of a run: its task is retried, the results complete
    marker, kept = tmp_path / "killed", tmp_path / "kept"
    kept.touch()
    tasks = [Task("suspension.execution:die_once", {"marker": str(kept), "value": k})
             for k in range(4)]  # fmt: skip
    tasks.insert(2, Task("suspension.execution:die_once", {"marker": str(marker),
                                                            "value": "survived"}))  # fmt: skip
    out = run_tasks(tasks, backend="ray")
    assert marker.exists()  # it did die once
    assert [o.value for o in out] == [0, 1, "survived", 2, 3]
    assert all(o.ok for o in out)
    assert ray_cluster.is_initialized()  # a cluster the caller started is left running


def test_without_ray_the_ray_backend_says_how_to_install_it(monkeypatch, capsys):
    real_import = builtins.__import__

    def no_ray(name, *args, **kwargs):
        if name == "ray" or name.startswith("ray."):
            raise ImportError("No module named 'ray'")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_ray)
    with pytest.raises(SystemExit):
        ride_comfort.main([*TINY, "--backend", "ray"])
    assert 'pip install -e ".[ray]"' in capsys.readouterr().err
    with pytest.raises(RuntimeError, match=r"\.\[ray\]"):
        run_tasks([Task("math:hypot")], backend="ray")


def test_no_module_imports_ray_when_loaded():
    """Ray is imported only inside the functions that run on it (the seam's Ray backend,
    the Tune search): importing any module of the project never needs it."""
    import ast
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    top_level = []
    for pkg in ("suspension", "envs", "controllers", "benchmarks"):
        for p in (root / pkg).rglob("*.py"):
            tree = ast.parse(p.read_text())
            imp = ast.Import | ast.ImportFrom
            nodes = [n for n in tree.body if isinstance(n, imp)]
            nodes += [n for t in tree.body if isinstance(t, ast.Try | ast.If)
                      for n in ast.walk(t) if isinstance(n, imp)]  # fmt: skip
            for n in nodes:
                names = [a.name for a in n.names] if isinstance(n, ast.Import) else [n.module]
                if any(m and (m == "ray" or m.startswith("ray.")) for m in names):
                    top_level.append(f"{p.relative_to(root)}:{n.lineno}")
    assert not top_level, top_level


def test_without_ray_tune_the_search_says_how_to_install_it(monkeypatch, capsys, tmp_path):
    from controllers.rl import search

    real_import = builtins.__import__

    def no_ray(name, *args, **kwargs):
        if name == "ray" or name.startswith("ray."):
            raise ImportError("No module named 'ray'")
        return real_import(name, *args, **kwargs)

    space = tmp_path / "space.toml"
    space.write_text("[space]\nlearning_rate = { loguniform = [1e-4, 1e-3] }\n")
    monkeypatch.setattr(builtins, "__import__", no_ray)
    with pytest.raises(SystemExit):
        search.main(["--algo", "ppo", "--space", str(space), "--timesteps", "10", "--out",
                     str(tmp_path / "out")])  # fmt: skip
    assert 'pip install -e ".[ray]"' in capsys.readouterr().err
