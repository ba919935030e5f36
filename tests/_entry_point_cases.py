"""The bad-input matrix's cases at every entry point a user meets beyond the constructors.

Every controller's ``predict`` (built-in and shipped agents) fed observations of the
wrong shape or type; the scalar, vector and stable-baselines3 envs stepped wrongly; the
env's settings beyond physics (a 2 s control period, a day-long episode); every CLI
(ride_comfort, soak, compare, train, search, ship, curve, tuning, readme_figures, valve_design,
design_validation, throughput) with bad flags, bad files and outputs that cannot be
written; car files, agent folders and results files, damaged or foreign. Each case is
``(label, call, names)`` as in ``tests/test_bad_input.py``: the call must raise
ValueError or TypeError (a CLI: exit 2) naming one of ``names``.

Files the cases read are made once, lazily, in a temporary folder removed at exit.
"""

from __future__ import annotations

import atexit
import functools
import json
import math
import shutil
import tempfile
from pathlib import Path

import numpy as np
from _cli_call import cli

NAN = math.nan


@functools.cache
def _files() -> Path:
    """A temporary folder of the files the cases read (made on the first case run)."""
    root = Path(tempfile.mkdtemp(prefix="bad-input-"))
    atexit.register(shutil.rmtree, root, True)
    (root / "a_file").write_text("not a folder")
    cars = {
        "syntax.toml": "[car\nsprung_mass_kg = 400",
        "table.toml": "[wheel]\nmass_kg = 40.0\n",
        "field.toml": "[car]\nsprung_mass = 400.0\n",
        "string.toml": '[car]\nsprung_mass_kg = "400"\n',
        "tyre220.toml": "[car]\ntyre_stiffness_N_m = 220.0\n",
        "bore.toml": "[strut]\npiston_diameter_m = 32.0\n",
        "pump.toml": "[supply]\npump_flow_m3_s = 12.0\n",
        "precharge.toml": "[strut]\nprecharge_Pa = 9.0e6\n",
        "array.json": "[1, 2, 3]",
        "empty.json": "",
        "binary.json": "\x00\x01garbage",
        "stops.toml": "[strut]\nbump_travel_m = 0.5\n",
        "nan.json": '{"car": {"sprung_mass_kg": NaN}}',
    }
    for name, text in cars.items():
        (root / name).write_text(text)
    _results(root)
    _agents(root)
    return root


def _results(root: Path) -> None:
    """A good results.json (schema and one run) and damaged copies of it."""
    from suspension import metric_table
    from suspension.metrics import SEED_BANDS_HZ

    SCHEMA = metric_table.schema()
    dummy = {"bands": {b: 0.3 for b in SEED_BANDS_HZ}, "label": "not uncomfortable"}
    metrics = {m.key: dummy.get(m.kind, 0.01) for m in metric_table.METRICS}
    run = {"controller": "passive", "scenario": "iso_C_20", "seed": 1, "actuator": "full_valve",
           "failed": False, "metrics": metrics}  # fmt: skip
    good = {"schema": SCHEMA, "runs": [run], "versions": {},
            "config": {"suite": "quick", "actuators": ["full_valve"], "scenarios": []}}  # fmt: skip

    def variant(name: str, **change) -> None:
        data = json.loads(json.dumps(good))
        for path, value in change.items():
            *keys, last = path.split("__")
            obj = data
            for k in keys:
                obj = obj[int(k)] if isinstance(obj, list) else obj[k]
            obj[last] = value
        (root / f"{name}.json").write_text(json.dumps(data))

    variant("good")
    variant("band_number", runs__0__metrics__accel_band_rms_m_s2=0.5)
    variant("band_missing", runs__0__metrics__accel_band_rms_m_s2={"0-2Hz": 0.3})
    variant("metrics_list", runs__0__metrics=[1, 2])
    variant("controller_number", runs__0__controller=5)
    variant("seed_string", runs__0__seed="one")
    variant("config_list", config=[1])
    variant("runs_dict", runs={"a": 1})
    variant("actuator_number", runs__0__actuator=3)
    variant("metric_string", runs__0__metrics__travel_rms_m="0.01")
    variant("scenario_list", runs__0__scenario=["a"])
    (root / "garbage.json").write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00")
    (root / "script.json").write_text(json.dumps(good).replace('"passive"', '"<script>x|y"'))


def _agents(root: Path) -> None:
    """Copies of a member of the shipped ppo set, each damaged one way."""
    from controllers.agents import AGENTS_DIR

    def copy(name: str) -> Path:
        d = root / "agents" / name
        shutil.copytree(AGENTS_DIR / "ppo" / "seed_1", d)
        return d

    d = copy("truncated")
    (d / "model.zip").write_bytes((d / "model.zip").read_bytes()[:5000])
    copy("card_sac").joinpath("card.json").write_text('{"algo": "sac"}')
    copy("card_garbage").joinpath("card.json").write_text("{not json")
    d = copy("obs11")
    np.savez(d / "obs_normalisation.npz", mean=np.zeros(11), var=np.ones(11), clip_obs=10.0,
             epsilon=1e-8)  # fmt: skip
    d = copy("nan_var")
    np.savez(d / "obs_normalisation.npz", mean=np.zeros(9), var=np.full(9, NAN),
             clip_obs=10.0, epsilon=1e-8)  # fmt: skip
    d = copy("no_model")
    (d / "model.zip").unlink()
    (root / "agents" / "empty").mkdir()


# --- every controller's predict --------------------------------------------------------


@functools.cache
def _controller(name: str):
    """Controller ``name`` built as the benchmark builds it (its plant and preview)."""
    from controllers.registry import controller_factories
    from envs.config import EnvConfig

    f = controller_factories()[name]
    kw = {"actuator": getattr(f, "runs_on_actuator", "full_valve")}
    c = f(EnvConfig(**kw))
    preview = getattr(c, "preview", None)
    if preview is not None:
        c = f(EnvConfig(**kw, preview_s=float(preview[0]), preview_points=int(preview[1])))
    return c


def _predict(name: str, obs, episode_start=None):
    def call():
        c = _controller(name)
        n = getattr(c, "observation_slots", None) or getattr(c, "observation_size", 9)
        o = obs(n) if callable(obs) else obs
        return c.predict(o, episode_start=episode_start)

    return call


def predict_cases() -> list:
    from controllers.registry import controller_factories

    bad = [
        ("(5,)", np.zeros(5), ["observation", "shape"]),
        ("(9, 1) column", np.zeros((9, 1)), ["observation", "shape"]),
        ("(2, 5)", np.zeros((2, 5)), ["observation", "shape"]),
        ("(0, d) no cars", lambda n: np.zeros((0, n)), ["observation", "shape"]),
        ("scalar", np.float64(0.0), ["observation", "shape"]),
        ("(1, 2, d)", lambda n: np.zeros((1, 2, n)), ["observation", "shape"]),
        ("strings", lambda n: np.array(["0.1"] * n), ["observation", "dtype"]),
        ("nan", lambda n: np.full(n, NAN), ["observation", "finite"]),
    ]
    cases = []
    for name in controller_factories():
        for label, obs, names in bad:
            cases.append((f"{name}.predict {label}", _predict(name, obs), names))
        cases.append((f"{name}.predict episode_start of 3 for 2",
                      _predict(name, lambda n: np.zeros((2, n)), [True, False, True]),
                      ["episode_start"]))  # fmt: skip
    return cases


# --- the envs --------------------------------------------------------------------------


def _scalar_env(**kw):
    from envs.active_suspension import ActiveSuspensionEnv

    return ActiveSuspensionEnv(**({"actuator": "ideal_force", "episode_s": 0.05,
                                   "fade_in_s": 0.0} | kw))  # fmt: skip


def _step_scalar(action, reset: bool = True, steps: int = 1):
    def call():
        env = _scalar_env()
        if reset:
            env.reset(seed=0)
        for _ in range(steps):
            env.step(action)

    return call


def _vector(n: int = 2, **kw):
    from envs.vector import ActiveSuspensionVectorEnv

    return ActiveSuspensionVectorEnv(n, **({"actuator": "ideal_force", "episode_s": 0.05,
                                            "fade_in_s": 0.0} | kw))  # fmt: skip


def _step_vector(action, reset: bool = True):
    def call():
        env = _vector()
        if reset:
            env.reset(seed=0)
        env.step(action)

    return call


def _sb3(n: int = 2, **kw):
    from envs.sb3 import SB3VecEnv

    return SB3VecEnv(n, **({"actuator": "ideal_force", "episode_s": 0.05, "fade_in_s": 0.0}
                           | kw))  # fmt: skip


def _step_sb3(action, reset: bool = True):
    def call():
        env = _sb3()
        if reset:
            env.reset()
        env.step(action)

    return call


def env_cases() -> list:
    from envs.config import EnvConfig

    def cfg(**kw):
        return lambda: EnvConfig.from_kwargs(**kw)

    reset_needed = ["reset"]
    return [
        ("control_period_s=2.0", cfg(control_period_s=2.0), ["control_period_s"]),
        ("control_period_s=0.2", cfg(control_period_s=0.2, episode_s=10.0),
         ["control_period_s"]),
        ("control_period_s=1e-6", cfg(control_period_s=1e-6, episode_s=0.001),
         ["control_period_s"]),
        ("physics_step_s=1e-9", cfg(physics_step_s=1e-9), ["physics_step_s"]),
        ("episode_s=1e5", cfg(episode_s=1e5), ["episode_s"]),
        ("episode_s='10'", cfg(episode_s="10"), ["episode_s"]),
        ("fade_in_s=nan", cfg(fade_in_s=NAN), ["fade_in_s"]),
        ("comfort_band_m=1.0 (beyond the stops)", cfg(comfort_band_m=1.0), ["comfort_band_m"]),
        ("stop_impact_speed_m_s=inf", cfg(stop_impact_speed_m_s=math.inf),
         ["stop_impact_speed_m_s"]),
        ("max_lift_off_s=1e9", cfg(max_lift_off_s=1e9), ["max_lift_off_s"]),
        ("delta_range=5", cfg(delta_range=5.0), ["delta_range"]),
        ("delta_range=nan", cfg(delta_range=NAN), ["delta_range"]),
        ("action_mode='abs'", cfg(action_mode="abs"), ["action_mode"]),
        ("reward_weights ride inf", cfg(reward_weights={"ride": math.inf}), ["reward_weights"]),
        ("reward_weights ride True", cfg(reward_weights={"ride": True}), ["reward_weights"]),
        ("sensor_noise=True", cfg(sensor_noise=True), ["sensor_noise"]),
        ("vehicle_randomisation='0.1'", cfg(vehicle_randomisation="0.1"),
         ["vehicle_randomisation"]),
        ("speed_range_m_s=(nan, 5)", cfg(speed_range_m_s=(NAN, 5.0)), ["speed_range_m_s"]),
        ("speed_range_m_s=(10, 100)", cfg(speed_range_m_s=(10.0, 100.0)), ["speed_range_m_s"]),
        ("preview_s=nan", cfg(preview_s=NAN), ["preview_s"]),
        ("preview_points=51", cfg(preview_points=51), ["preview_points"]),
        ("road=a Road class", cfg(road=type("R", (), {})), ["road"]),
        ("car=a dict", cfg(car={"car": {}}), ["car"]),
        ("road_classes='Z'", cfg(road_classes="Z"), ["road_classes"]),
        ("scalar step before reset", _step_scalar(0.0, reset=False), reset_needed),
        ("scalar step after the end", _step_scalar(0.0, steps=7), reset_needed),
        ("scalar action string", _step_scalar("0.5"), ["action"]),
        ("scalar action (2,)", _step_scalar(np.zeros(2)), ["action"]),
        ("scalar action complex", _step_scalar(0.5j), ["action"]),
        ("scalar action nan", _step_scalar(NAN), ["action"]),
        ("scalar reset seed -1", lambda: _scalar_env().reset(seed=-1), ["seed"]),
        ("scalar reset seed 'a'", lambda: _scalar_env().reset(seed="a"), ["seed"]),
        ("scalar render_mode 'x'", lambda: _scalar_env(render_mode="x"), ["render_mode"]),
        ("vector num_envs=True", lambda: _vector(True), ["num_envs"]),
        ("vector num_envs=10**7", lambda: _vector(10**7), ["num_envs"]),
        ("vector step before reset", _step_vector(np.zeros(2), reset=False), reset_needed),
        ("vector action (1, 2)", _step_vector(np.zeros((1, 2))), ["actions"]),
        ("vector action strings", _step_vector(np.array(["0", "0"])), ["actions"]),
        ("vector action bool", _step_vector(np.array([True, False])), ["actions"]),
        ("vector reset seed of 3 for 2", lambda: _vector().reset(seed=[1, 2, 3]), ["seed"]),
        ("sb3 num_envs=True", lambda: _sb3(True), ["num_envs"]),
        ("sb3 num_envs=0", lambda: _sb3(0), ["num_envs"]),
        ("sb3 step before reset", _step_sb3(np.zeros(2), reset=False), reset_needed),
        ("sb3 action (1, 2)", _step_sb3(np.zeros((1, 2))), ["actions"]),
        ("sb3 action strings", _step_sb3(np.array(["0", "0"])), ["actions"]),
        ("sb3 action nan", _step_sb3(np.full(2, NAN)), ["action"]),
        ("sb3 unknown keyword", lambda: _sb3(magic=1), ["magic"]),
    ]  # fmt: skip


# --- the CLIs, car files, agent folders, results files ---------------------------------


def _f(name: str) -> str:
    return str(_files() / name)


def _lazy_cli(module: str, *argv):
    """:func:`cli` with arguments that may be callables (files made on first use)."""

    def call():
        return cli(module, *[str(a()) if callable(a) else a for a in argv])()

    return call


def cli_cases() -> list:
    rc, cmp, soak = "benchmarks.ride_comfort", "benchmarks.compare", "benchmarks.soak"
    train, ship, curve = "controllers.rl.train", "benchmarks.ship_agent", "controllers.rl.curve"
    out = lambda: _f("never")  # noqa: E731 (a path made lazily)
    under_file = lambda: _f("a_file/out")  # noqa: E731
    good = lambda: _f("good.json")  # noqa: E731

    def ride(*argv):
        return _lazy_cli(rc, *argv, "--controllers", "passive", "--scenarios", "bump")

    def car(name):
        return _lazy_cli(rc, "--car", lambda: _f(name), "--out", out)

    def agent(name):
        return _lazy_cli(rc, "--controllers", "passive", "--agent", lambda: _f(f"agents/{name}"),
                         "--out", out)  # fmt: skip

    def compare_b(name):
        return _lazy_cli(cmp, good, lambda: _f(f"{name}.json"), "--out", out)

    return [
        ("ride_comfort --controllers ''", _lazy_cli(rc, "--controllers", "", "--out", out),
         ["--controllers"]),
        ("ride_comfort --controllers ' , '", _lazy_cli(rc, "--controllers", ",", "--out", out),
         ["--controllers"]),
        ("ride_comfort --scenarios ''", _lazy_cli(rc, "--scenarios", "", "--out", out),
         ["scenario"]),
        ("ride_comfort --actuator ''", _lazy_cli(rc, "--actuator", "", "--out", out),
         ["actuator"]),
        ("ride_comfort --out under a file", ride("--out", under_file), ["--out", "a_file"]),
        ("ride_comfort --out a file", ride("--out", lambda: _f("a_file")), ["--out"]),
        ("ride_comfort --out in a read-only place", ride("--out", "/proc/never"), ["--out"]),
        ("ride_comfort --suite ''", _lazy_cli(rc, "--suite", "", "--out", out), ["suite"]),
        ("ride_comfort --suite not a suite", _lazy_cli(rc, "--suite", lambda: _f("field.toml"),
                                                       "--out", out), ["field.toml"]),
        ("ride_comfort --suite missing file", _lazy_cli(rc, "--suite", lambda: _f("no.toml"),
                                                        "--out", out), ["no.toml"]),
        ("ride_comfort --seeds -1", _lazy_cli(rc, "--seeds", "-1", "--out", out), ["--seeds"]),
        ("ride_comfort --seeds x", _lazy_cli(rc, "--seeds", "x", "--out", out), ["--seeds"]),
        ("ride_comfort --speeds fast", _lazy_cli(rc, "--speeds", "fast", "--out", out),
         ["--speeds"]),
        ("ride_comfort --speeds 100", _lazy_cli(rc, "--speeds", "100", "--out", out),
         ["speed_range_m_s"]),
        ("ride_comfort --road-classes Z", _lazy_cli(rc, "--road-classes", "Z", "--out", out),
         ["road_classes"]),
        ("ride_comfort --car syntax", car("syntax.toml"), ["syntax.toml"]),
        ("ride_comfort --car unknown table", car("table.toml"), ["wheel"]),
        ("ride_comfort --car unknown field", car("field.toml"), ["sprung_mass"]),
        ("ride_comfort --car string", car("string.toml"), ["sprung_mass_kg"]),
        ("ride_comfort --car 220 N/m tyre", car("tyre220.toml"), ["tyre_stiffness_N_m"]),
        ("ride_comfort --car 32 m bore", car("bore.toml"), ["piston_diameter_m"]),
        ("ride_comfort --car 12 m3/s pump", car("pump.toml"), ["pump_flow_m3_s"]),
        ("ride_comfort --car precharge above static", car("precharge.toml"), ["precharge"]),
        ("ride_comfort --car 0.5 m stops", car("stops.toml"), ["bump_travel_m"]),
        ("ride_comfort --car json array", car("array.json"), ["array.json", "table"]),
        ("ride_comfort --car empty", car("empty.json"), ["empty.json"]),
        ("ride_comfort --car binary", car("binary.json"), ["binary.json"]),
        ("ride_comfort --car NaN", car("nan.json"), ["nan.json", "NaN"]),
        ("ride_comfort --car a folder", _lazy_cli(rc, "--car", _files, "--out", out),
         ["--car"]),
        ("ride_comfort --agent missing", agent("missing"), ["missing"]),
        ("ride_comfort --agent empty folder", agent("empty"), ["empty"]),
        ("ride_comfort --agent truncated zip", agent("truncated"), ["model.zip"]),
        ("ride_comfort --agent card says sac", agent("card_sac"), ["model.zip", "card"]),
        ("ride_comfort --agent card garbage", agent("card_garbage"), ["card.json"]),
        ("ride_comfort --agent 11 observations", agent("obs11"), ["model.zip", "obs"]),
        ("ride_comfort --agent NaN variance", agent("nan_var"), ["obs_normalisation.npz"]),
        ("ride_comfort --agent no model", agent("no_model"), ["model.zip"]),
        ("ride_comfort --agent a file", _lazy_cli(rc, "--controllers", "passive", "--agent",
                                                  lambda: _f("a_file"), "--out", out),
         ["a_file"]),
        ("compare garbage", compare_b("garbage"), ["garbage.json"]),
        ("compare band a number", compare_b("band_number"), ["accel_band_rms_m_s2"]),
        ("compare band missing", compare_b("band_missing"), ["accel_band_rms_m_s2", "2-6Hz"]),
        ("compare metrics a list", compare_b("metrics_list"), ["metrics"]),
        ("compare controller a number", compare_b("controller_number"), ["controller"]),
        ("compare seed a string", compare_b("seed_string"), ["seed"]),
        ("compare config a list", compare_b("config_list"), ["config"]),
        ("compare runs a dict", compare_b("runs_dict"), ["runs"]),
        ("compare actuator a number", compare_b("actuator_number"), ["actuator"]),
        ("compare metric a string", compare_b("metric_string"), ["travel_rms_m"]),
        ("compare scenario a list", compare_b("scenario_list"), ["scenario"]),
        ("compare --out under a file", _lazy_cli(cmp, good, good, "--out", under_file),
         ["--out"]),
        ("soak --cars 1.5", cli(soak, "--cars", "1.5"), ["--cars"]),
        ("soak --seed -1", cli(soak, "--seed", "-1"), ["--seed"]),
        ("soak --json under a file", _lazy_cli(soak, "--steps", "10", "--json",
                                               lambda: _f("a_file/x.json")), ["--json"]),
        ("soak --steps 1e13", cli(soak, "--steps", "1e13"), ["--steps"]),
        ("train --timesteps 0", _lazy_cli(train, "--algo", "ppo", "--timesteps", "0", "--out",
                                          out), ["--timesteps"]),
        ("train --seed -1", _lazy_cli(train, "--algo", "ppo", "--seed", "-1", "--out", out),
         ["--seed"]),
        ("train --config missing", _lazy_cli(train, "--algo", "ppo", "--config",
                                             lambda: _f("missing.toml"), "--out", out),
         ["missing.toml"]),
        ("train --config not toml", _lazy_cli(train, "--algo", "ppo", "--config",
                                              lambda: _f("syntax.toml"), "--out", out),
         ["syntax.toml"]),
        ("train --algo magic", cli(train, "--algo", "magic", "--out", "/x"), ["--algo"]),
        ("train --out under a file", _lazy_cli(train, "--algo", "ppo", "--timesteps", "10",
                                               "--out", under_file), ["--out"]),
        ("train --torch-threads 0", _lazy_cli(train, "--algo", "ppo", "--torch-threads", "0",
                                              "--out", out), ["--torch-threads"]),
        ("train --resume with nothing", _lazy_cli(train, "--algo", "ppo", "--resume",
                                                  "--out", out), ["--resume"]),
        ("ship missing run", _lazy_cli(ship, lambda: _f("no_run"), "--name", "x"), ["no_run"]),
        ("ship --name '../x'", _lazy_cli(ship, lambda: _f("agents/no_model"), "--name", "../x"),
         ["--name"]),
        ("curve missing run", _lazy_cli(curve, lambda: _f("no_run")), ["no_run"]),
        ("tuning unknown name", cli("controllers.tuning", "magic"), ["magic"]),
        ("tuning --workers 0", cli("controllers.tuning", "skyhook", "--workers", "0"),
         ["--workers"]),
        ("tuning --ray-address without ray", cli("controllers.tuning", "skyhook",
                                                 "--ray-address", "h:1"), ["--ray-address"]),
        ("train --seeds 5-1", _lazy_cli(train, "--algo", "ppo", "--seeds", "5-1", "--out", out),
         ["--seeds"]),
        ("train --seeds x", _lazy_cli(train, "--algo", "ppo", "--seeds", "x", "--out", out),
         ["--seeds"]),
        ("train --workers without --seeds", _lazy_cli(train, "--algo", "ppo", "--workers", "2",
                                                      "--out", out), ["--seeds"]),
        ("search --trials 0", _lazy_cli("controllers.rl.search", "--algo", "ppo", "--space",
                                        lambda: _f("space.toml"), "--trials", "0",
                                        "--timesteps", "10", "--out", out), ["--trials"]),
        ("search --space garbage", _lazy_cli("controllers.rl.search", "--algo", "ppo",
                                             "--space", lambda: _f("garbage.json"),
                                             "--timesteps", "10", "--out", out), ["--space"]),
        ("valve_design --workers 0", cli("benchmarks.valve_design", "--workers", "0"),
         ["--workers"]),
        ("readme_figures --results garbage", _lazy_cli("benchmarks.readme_figures", "--check",
                                                       "--results", lambda: _f("garbage.json")),
         ["garbage.json"]),
        ("valve_design --span 2", cli("benchmarks.valve_design", "--span", "2"), ["--span"]),
        ("valve_design --values 4", cli("benchmarks.valve_design", "--values", "4"),
         ["--values"]),
        ("valve_design --params magic", cli("benchmarks.valve_design", "--params", "magic"),
         ["magic"]),
        ("design_validation --out under a file", _lazy_cli("benchmarks.design_validation",
                                                           "--out", under_file), ["--out"]),
        ("valve_validation --json under a file", _lazy_cli("benchmarks.valve_validation",
                                                           "--json", lambda: _f("a_file/v.json")),
         ["--json"]),
        ("frequency_response --plots a file", _lazy_cli("benchmarks.frequency_response",
                                                        "--plots", lambda: _f("a_file")),
         ["--plots"]),
        ("throughput --json under a file", _lazy_cli("benchmarks.throughput", "--json",
                                                     lambda: _f("a_file/t.json")), ["--json"]),
        ("env_ids --json under a file", _lazy_cli("benchmarks.env_ids", "--json",
                                                  lambda: _f("a_file/t.json")), ["--json"]),
    ]  # fmt: skip


ENTRY_POINT_GROUPS = (predict_cases, env_cases, cli_cases)
