"""No cache can break a run: damaged artefacts are rebuilt, unwritable caches are run around.

Each cached artefact (numba's compiled kernels, the step matrix's sparsity plan, the
reduced valve's identification) is damaged in each way (garbage, empty, truncated, one
flipped byte, valid but altered content) and the work rerun: the result is the clean
cache's, and one line says what was rebuilt. A cache folder that cannot be made runs
(kernels kept for the run only), and nothing is written into the package's tree.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from suspension import _artefacts as art

ROOT = Path(__file__).resolve().parent.parent


def _garbage(p: Path) -> None:
    p.write_bytes(b"\x00\xffnot a cache file")


def _empty(p: Path) -> None:
    p.write_bytes(b"")


def _truncated(p: Path) -> None:
    p.write_bytes(p.read_bytes()[: len(p.read_bytes()) // 2])


def _flipped(p: Path) -> None:
    b = bytearray(p.read_bytes())
    b[len(b) // 2] ^= 0x40
    p.write_bytes(bytes(b))


def _altered(p: Path) -> None:
    """Valid content, edited without its digest: the issue's set pressures x1.1."""
    raw = p.read_bytes()
    head = len(art.MAGIC) + 32
    payload = raw[head:]
    try:
        d = json.loads(payload)
        for k, v in d.items():
            if isinstance(v, list) and v and isinstance(v[0], (int, float)):
                d[k] = [x * 1.1 if isinstance(x, float) else x + 1 for x in v]
                break
        payload = json.dumps(d).encode()
    except ValueError:  # a binary payload: another value of the same length
        payload = payload[::-1]
    p.write_bytes(raw[:head] + payload)


DAMAGE = {"garbage": _garbage, "empty": _empty, "truncated": _truncated,
          "flipped byte": _flipped, "altered": _altered}  # fmt: skip


@pytest.mark.parametrize("regulation", ["identified", "random"])
def test_another_cars_design_model_is_identified_once_and_rebuilt_when_damaged(
    tmp_path, monkeypatch, capsys, regulation
):
    """A car other than the default one: its design model's constants are identified on
    first use and kept on disk, so a second process (here: the same call, the fit's own
    in-process cache out of the way) reads them back without identifying again; a damaged
    file is identified again, to the same model, and said."""
    import dataclasses

    import controllers.design_choice as dc
    import suspension
    from controllers.design_model import IDENTIFIED_DEFAULT_CAR
    from suspension.actuators import make_actuator
    from suspension.vehicle.corner import PlantParams

    monkeypatch.setattr(suspension, "cache_dir", lambda kind, module=None: tmp_path / kind / "k")
    calls = []

    def fit(car):  # stands in for the 10-45 s identification
        calls.append(car)
        return {k: v * (1.0 + 0.01 * len(calls)) for k, v in IDENTIFIED_DEFAULT_CAR.items()}

    monkeypatch.setattr(
        dc, {"identified": "identify", "random": "identify_random"}[regulation], fit
    )
    nominal = PlantParams()
    car = dataclasses.replace(nominal, car=dataclasses.replace(
        nominal.car, sprung_mass_kg=1.1 * nominal.car.sprung_mass_kg))  # fmt: skip
    valve = make_actuator("full_valve")
    first = dc.design_model_for(valve, car, 0.01, regulation)
    again = dc.design_model_for(valve, car, 0.01, regulation)
    assert len(calls) == 1 and (again.A == first.A).all()
    (path,) = (tmp_path / "design_identification").glob("*/*.json")
    assert path.name.startswith(regulation)
    _flipped(path)
    capsys.readouterr()
    art._said.clear()
    rebuilt = dc.design_model_for(valve, car, 0.01, regulation)
    assert len(calls) == 2 and "unreadable" in capsys.readouterr().err
    assert not (rebuilt.A == first.A).all()  # identified again (the stand-in moves a little)
    assert dc.design_model_for(valve, car, 0.01, regulation).A.tolist() == rebuilt.A.tolist()
    assert len(calls) == 2


def test_a_sealed_file_refuses_every_damage(tmp_path):
    p = tmp_path / "a.json"
    assert art.write_sealed(p, json.dumps({"x": [1.0, 2.0]}).encode())
    assert json.loads(art.read_sealed(p)) == {"x": [1.0, 2.0]}
    good = p.read_bytes()
    for damage in DAMAGE.values():
        p.write_bytes(good)
        damage(p)
        with pytest.raises(art.DamagedArtefactError, match=r"a\.json"):
            art.read_sealed(p)
    (tmp_path / "blocker").write_text("a file where a folder would be")
    assert not art.write_sealed(tmp_path / "blocker" / "sub" / "b.json", b"{}")  # said, no raise


@pytest.mark.slow
def test_the_plan_and_the_identification_are_rebuilt_the_same(tmp_path, monkeypatch, capsys):
    import suspension.reduced.valve as rvm
    import suspension.vehicle.integrator as integ
    from suspension.vehicle.corner import PlantParams

    monkeypatch.setattr(integ, "cache_dir", lambda kind, module=None: tmp_path / kind)
    monkeypatch.setattr(rvm, "cache_dir", lambda kind, module=None: tmp_path / kind)
    integ.step_matrix_plan.cache_clear()
    plan = integ.step_matrix_plan()
    rvm.identify_reduced_valve.cache_clear()
    good_rv = rvm.identify_reduced_valve(PlantParams())
    files = {"plan": next((tmp_path / "plans").iterdir()),
             "identification": next((tmp_path / "reduced_valve").iterdir())}  # fmt: skip
    clean = {k: p.read_bytes() for k, p in files.items()}
    for kind, path in files.items():
        for name, damage in DAMAGE.items():
            path.write_bytes(clean[kind])
            damage(path)
            capsys.readouterr()
            art._said.clear()  # each damage says its line
            if kind == "plan":
                integ.step_matrix_plan.cache_clear()
                again = integ.step_matrix_plan()
                assert all((a == b).all() for a, b in zip(again, plan, strict=True)), name
            else:
                rvm.identify_reduced_valve.cache_clear()
                assert rvm.identify_reduced_valve(PlantParams()) == good_rv, name
            assert "rebuilding it" in capsys.readouterr().err, (kind, name)
            assert path.read_bytes() == clean[kind], (kind, name)  # resealed, the same


SCRIPT = """
import numpy as np, envs, gymnasium as gym
e = gym.make("ActiveSuspension-v0", actuator="force_lag")
o, _ = e.reset(seed=3)
for _ in range(40):
    o, *_ = e.step(np.array([0.3], dtype=np.float32))
print(repr(o.tolist()))
"""


def _run(cache: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, XDG_CACHE_HOME=str(cache))
    env.pop("NUMBA_CACHE_DIR", None)
    return subprocess.run([sys.executable, "-c", SCRIPT], cwd=ROOT, env=env, text=True,
                          capture_output=True, timeout=600, check=True)  # fmt: skip


def _kernel_files(cache: Path, suffix: str) -> list[Path]:
    return [p for p in (cache / "suspension-testbed" / "numba").rglob(f"*rollout_serial*{suffix}")
            if "rk4_force_lag" in p.name]  # fmt: skip


@pytest.fixture(scope="module")
def compiled(tmp_path_factory) -> tuple[Path, str]:
    """A cache the script compiled its kernels into, from nothing, and what it printed."""
    cache = tmp_path_factory.mktemp("compiled") / "cache"
    return cache, _run(cache).stdout


@pytest.mark.slow
def test_a_damaged_compiled_kernel_is_recompiled_with_the_same_results(compiled):
    cache, clean = compiled
    # each damage once, on the kernel's data files or on its index (which, damaged, hides them)
    plan = [(".nbc", "garbage"), (".nbc", "truncated"), (".nbc", "flipped byte"),
            (".nbi", "empty"), (".nbi", "altered")]  # fmt: skip
    for suffix, name in plan:
        files = _kernel_files(cache, suffix)
        assert files, suffix
        for f in files:
            DAMAGE[name](f)
        r = _run(cache)
        assert r.stdout == clean, (suffix, name)
        assert "was damaged" in r.stderr and "recompiling" in r.stderr, (suffix, name, r.stderr)
    assert "was damaged" not in _run(cache).stderr  # healed: silent again


@pytest.mark.slow
def test_a_cache_that_cannot_be_made_runs_and_writes_nothing_into_the_package(tmp_path, compiled):
    before = set(ROOT.rglob("*.nbi"))
    blocker = tmp_path / "a_file"
    blocker.write_text("a file where the cache folder would be")
    r = _run(blocker / "cache")
    assert r.stdout == compiled[1]  # what a run with a cache printed
    assert "cannot be written" in r.stderr
    assert set(ROOT.rglob("*.nbi")) == before
