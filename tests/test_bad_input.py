"""The bad-input matrix: every public constructor, function and CLI flag, fed garbage.

Each case is ``(label, call, names)``: ``call()`` must raise ValueError or TypeError
(a CLI: exit with status 2) whose message names the parameter (one of ``names``,
case-insensitive). :func:`classify` sorts an outcome into ``clear`` (that),
``cryptic`` (another exception, or one that names nothing) or ``silent`` (no error);
``python tests/test_bad_input.py`` prints the counts, so that the matrix can be run
on another checkout.
"""

from __future__ import annotations

import dataclasses
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from _cli_call import CliError, cli
from _entry_point_cases import ENTRY_POINT_GROUPS

NAN, INF = math.nan, math.inf


def _param_cases() -> list:
    """Every float field of the parameter dataclasses: NaN, a string, a bool."""
    from suspension.valve.params import ValveParams
    from suspension.valve.supply import SupplyParams
    from suspension.vehicle.quarter_car import QuarterCarParams
    from suspension.vehicle.strut import StrutParams

    cases = []
    valve = ValveParams.seed_paper()
    groups = [(type(getattr(valve, f.name)), getattr(valve, f.name))
              for f in dataclasses.fields(valve)
              if dataclasses.is_dataclass(getattr(valve, f.name))]  # fmt: skip
    groups += [(StrutParams, StrutParams()), (QuarterCarParams, QuarterCarParams()),
               (SupplyParams, SupplyParams())]  # fmt: skip
    for cls, obj in groups:
        for f in dataclasses.fields(obj):
            if not isinstance(getattr(obj, f.name), float):
                continue
            bads = [NAN, "400"] + ([True] if cls in (StrutParams, QuarterCarParams) else [])
            for bad in bads:
                cases.append((f"{cls.__name__}.{f.name}={bad!r}",
                              lambda o=obj, n=f.name, b=bad: dataclasses.replace(o, **{n: b}),
                              [f.name]))  # fmt: skip
    return cases


def _env_cases() -> list:
    from envs.config import EnvConfig

    def cfg(**kw):
        return lambda: EnvConfig.from_kwargs(**kw)

    return [
        ("actuator='magic'", cfg(actuator="magic"), ["actuator", "full_valve"]),
        ("car=5", cfg(car=5), ["car"]),
        ("car='missing.json'", cfg(car="missing.json"), ["missing.json", "car"]),
        ("road='moon'", cfg(road="moon"), ["road"]),
        ("road=3", cfg(road=3), ["road"]),
        ("road_classes=('Z',)", cfg(road_classes=("Z",)), ["road_classes"]),
        ("road_classes=()", cfg(road_classes=()), ["road_classes"]),
        ("speed_range_m_s=(5,)", cfg(speed_range_m_s=(5,)), ["speed_range_m_s"]),
        ("speed_range_m_s=(5,'a')", cfg(speed_range_m_s=(5, "a")), ["speed_range_m_s"]),
        ("speed_range_m_s=(-1,5)", cfg(speed_range_m_s=(-1, 5)), ["speed_range_m_s"]),
        ("speed_range_m_s=(30,10)", cfg(speed_range_m_s=(30, 10)), ["speed_range_m_s"]),
        ("speed_range_m_s=5", cfg(speed_range_m_s=5), ["speed_range_m_s"]),
        ("road_kwargs with random", cfg(road_kwargs={"height_m": 0.1}), ["road_kwargs"]),
        ("road_kwargs=3", cfg(road="bump", road_kwargs=3), ["road_kwargs"]),
        ("bump road_kwargs unknown", cfg(road="bump", road_kwargs={"magic": 1}), ["magic"]),
        ("control_period_s=0", cfg(control_period_s=0.0), ["control_period_s"]),
        ("control_period_s=nan", cfg(control_period_s=NAN), ["control_period_s"]),
        ("control_period_s='a'", cfg(control_period_s="a"), ["control_period_s"]),
        ("physics_step_s=-1", cfg(physics_step_s=-1.0), ["physics_step_s"]),
        ("physics_step_s > control", cfg(physics_step_s=0.02), ["physics_step", "control"]),
        ("episode_s=0", cfg(episode_s=0.0), ["episode_s"]),
        ("episode_s=inf", cfg(episode_s=INF), ["episode_s"]),
        ("episode_s=1.005", cfg(episode_s=1.005), ["episode_s"]),
        ("fade_in_s=-1", cfg(fade_in_s=-1.0), ["fade_in_s"]),
        ("fade_in_s > episode", cfg(fade_in_s=20.0), ["fade_in_s"]),
        ("vehicle_randomisation=0.5", cfg(vehicle_randomisation=0.5), ["vehicle_randomisation"]),
        ("vehicle_randomisation=True", cfg(vehicle_randomisation=True), ["vehicle_randomisation"]),
        ("sensor_noise=-0.1", cfg(sensor_noise=-0.1), ["sensor_noise"]),
        ("sensor_noise=nan", cfg(sensor_noise=NAN), ["sensor_noise"]),
        ("preview_s=3", cfg(preview_s=3.0), ["preview_s"]),
        ("preview_points=0", cfg(preview_points=0), ["preview_points"]),
        ("preview_points=2.5", cfg(preview_points=2.5), ["preview_points"]),
        ("preview_points=True", cfg(preview_points=True), ["preview_points"]),
        ("full_state='yes'", cfg(full_state="yes"), ["full_state"]),
        ("reward_weights={'ride': 'a'}", cfg(reward_weights={"ride": "a"}),
         ["reward_weights"]),
        ("reward_weights={'ride': -1}", cfg(reward_weights={"ride": -1}),
         ["reward_weights"]),
        ("reward_weights={'magic': 1}", cfg(reward_weights={"magic": 1}), ["magic"]),
        ("reward_weights='x'", cfg(reward_weights="x"), ["reward_weights"]),
        ("comfort_band_m=0", cfg(comfort_band_m=0.0), ["comfort_band_m"]),
        ("stop_impact_speed_m_s=nan", cfg(stop_impact_speed_m_s=NAN), ["stop_impact_speed_m_s"]),
        ("max_lift_off_s=-1", cfg(max_lift_off_s=-1.0), ["max_lift_off_s"]),
        ("unknown keyword", cfg(magic=1), ["magic"]),
        ("valve_model=", cfg(valve_model="full"), ["actuator"]),
    ]  # fmt: skip


def _vector_cases() -> list:
    from envs.vector import ActiveSuspensionVectorEnv

    def env():
        return ActiveSuspensionVectorEnv(2, actuator="ideal_force", episode_s=1.0)

    return [
        ("num_envs=0", lambda: ActiveSuspensionVectorEnv(0), ["num_envs"]),
        ("num_envs=2.5", lambda: ActiveSuspensionVectorEnv(2.5), ["num_envs"]),
        ("reset seed='a'", lambda: env().reset(seed="a"), ["seed"]),
        ("reset seed=-1", lambda: env().reset(seed=-1), ["seed"]),
        ("reset seed=[1]", lambda: env().reset(seed=[1]), ["seed"]),
        ("reset seed=True", lambda: env().reset(seed=True), ["seed"]),
        ("step action shape", lambda: _stepped(env(), np.zeros((2, 3))), ["actions"]),
        ("step action nan", lambda: _stepped(env(), np.full((2, 1), NAN)), ["action"]),
        ("render_mode='human'", lambda: ActiveSuspensionVectorEnv(2, render_mode="human"),
         ["render"]),
    ]  # fmt: skip


def _stepped(env, action):
    env.reset(seed=0)
    return env.step(action)


def _simulator_cases() -> list:
    from suspension.simulator import BatchSimulator

    def advance(command, road=0.0):
        sim = BatchSimulator("reduced_valve", 2)
        tt = sim.road_sample_times()
        return sim.advance(np.asarray(command, float), np.full_like(tt, road),
                           np.zeros_like(tt))  # fmt: skip

    def bad_shape():
        sim = BatchSimulator("reduced_valve", 2)
        return sim.advance(np.zeros(2), np.zeros((2, 1)), np.zeros((2, 1)))

    return [
        ("n_cars=0", lambda: BatchSimulator("reduced_valve", 0), ["n_cars"]),
        ("n_cars='2'", lambda: BatchSimulator("reduced_valve", "2"), ["n_cars"]),
        ("car='x'", lambda: BatchSimulator("reduced_valve", 1, car="x"), ["car"]),
        ("model='magic'", lambda: BatchSimulator("magic", 1), ["actuator", "magic"]),
        ("control_period_s=-1", lambda: BatchSimulator("reduced_valve", 1, control_period_s=-1),
         ["control_period_s"]),
        ("advance -5 A", lambda: advance([-5.0, 0.3]), ["command"]),
        ("advance 50 A", lambda: advance([50.0, 0.3]), ["command"]),
        ("advance nan A", lambda: advance([NAN, 0.3]), ["command"]),
        ("advance nan road", lambda: advance([0.3, 0.3], NAN), ["road_m"]),
        ("advance road shape", bad_shape, ["shape"]),
        ("advance command shape", lambda: advance([0.3, 0.3, 0.3]), ["shape"]),
    ]  # fmt: skip


def _measure_cases() -> list:
    from suspension import metrics as m
    from suspension.score import handling_index, ride_index, travel_use
    from suspension.spectral import h1_estimate

    x = np.sin(np.arange(1000) * 0.1)
    return [
        ("band_rms above Nyquist", lambda: m.band_rms(x, 100.0, 40.0, 60.0), ["f_hi_Hz"]),
        ("band_rms hi < lo", lambda: m.band_rms(x, 100.0, 6.0, 2.0), ["f_hi_Hz"]),
        ("band_rms fs=0", lambda: m.band_rms(x, 0.0, 0.0, 2.0), ["fs_Hz"]),
        ("band_rms lo=-1", lambda: m.band_rms(x, 100.0, -1.0, 2.0), ["f_lo_Hz"]),
        ("band_rms nan signal", lambda: m.band_rms([1.0, NAN, 2.0], 100.0, 0.0, 2.0), ["signal"]),
        ("band_rms one sample", lambda: m.band_rms([1.0], 100.0, 0.0, 2.0), ["signal"]),
        ("wk_filter fs=100", lambda: m.wk_filter(x, 100.0), ["fs_Hz"]),
        ("iso2631_wk_rms 2-D", lambda: m.iso2631_wk_rms(np.ones((3, 3)), 1000.0), ["accel_m_s2"]),
        ("vdv inf", lambda: m.vdv([1.0, INF, 0.0], 1000.0), ["accel_m_s2"]),
        ("crest_factor zeros", lambda: m.crest_factor(np.zeros(10), 1000.0), ["crest_factor"]),
        ("comfort_label -1", lambda: m.comfort_label(-1.0), ["aw_rms_m_s2"]),
        ("comfort_label 'a'", lambda: m.comfort_label("a"), ["aw_rms_m_s2"]),
        ("rms empty", lambda: m.rms([]), ["x"]),
        ("travel_rms nan", lambda: m.travel_rms([0.0, NAN]), ["travel_m"]),
        ("dynamic_tyre_load_ratio static 0",
         lambda: m.dynamic_tyre_load_ratio([1.0, 2.0], 0.0), ["static_load_N"]),
        ("lift_off_fraction nan", lambda: m.lift_off_fraction([NAN, 1.0]), ["tyre_load_N"]),
        ("energy fs=-1", lambda: m.energy([1.0, 2.0], -1.0), ["fs_Hz"]),
        ("ride_index missing band", lambda: ride_index({"0-2Hz": 0.3}), ["band_rms_m_s2"]),
        ("ride_index nan", lambda: ride_index({"0-2Hz": NAN, "2-6Hz": 0.5}), ["band_rms_m_s2"]),
        ("handling_index static 0", lambda: handling_index(1.0, 0.0), ["static_load_N"]),
        ("travel_use bump 0", lambda: travel_use(0.01, 0.0, 0.08), ["bump_travel_m"]),
        ("h1_estimate lengths", lambda: h1_estimate(x, x[:-1], 100.0), ["same length"]),
        ("h1_estimate bandwidth", lambda: h1_estimate(x, x, 100.0, 1e3), ["half_bandwidth_Hz"]),
    ]  # fmt: skip


def _road_cases() -> list:
    from suspension import road as r

    rr = r.RandomRoad("C", 20.0, 100.0)
    return [
        ("RandomRoad.elevation(nan)", lambda: rr.elevation(NAN), ["t_s"]),
        ("RandomRoad.rate(inf)", lambda: rr.rate(np.array([0.0, INF])), ["t_s"]),
        ("Bump.elevation(nan)", lambda: r.Bump().elevation(NAN), ["t_s"]),
        ("RandomRoad class Z", lambda: r.RandomRoad("Z", 20.0, 100.0), ["road_class"]),
        ("RandomRoad speed 0", lambda: r.RandomRoad("C", 0.0, 100.0), ["speed"]),
        ("RandomRoad interpolation", lambda: r.RandomRoad("C", 20.0, 100.0, interpolation="x"),
         ["interpolation"]),
        ("iso8608 length < 1.5 dx", lambda: r.iso8608("C", 0.07, 0.05, 0), ["dx_m"]),
        ("iso8608 seed -1", lambda: r.iso8608("C", 10.0, 0.05, -1), ["seed"]),
        ("iso8608 seed 'a'", lambda: r.iso8608("C", 10.0, 0.05, "a"), ["seed"]),
        ("iso8608 n_range decreasing", lambda: r.iso8608("C", 10.0, 0.05, 0, (2.0, 1.0)),
         ["n_range"]),
        ("make_road unknown", lambda: r.make_road("moon"), ["moon"]),
        ("make_road bad keyword", lambda: r.make_road("bump", magic=1), ["magic"]),
        ("Bump height nan", lambda: r.Bump(height_m=NAN), ["height_m"]),
        ("Bump length 0", lambda: r.Bump(length_m=0.0), ["length_m"]),
        ("Sinusoid frequency -1", lambda: r.Sinusoid.at_frequency(0.01, -1.0, 10.0),
         ["frequency", "wavelength"]),
        ("SineSweep decreasing", lambda: r.SineSweep(f_start_Hz=5.0, f_end_Hz=1.0), ["f_end_Hz"]),
        ("SineSweep amplitude 'a'", lambda: r.SineSweep(amplitude_m="a"), ["amplitude_m"]),
        ("FadeIn duration -1", lambda: r.FadeIn(r.Flat(), -1.0), ["fade_s"]),
        ("FadeIn of a non-road", lambda: r.FadeIn(3, 1.0), ["road"]),
    ]  # fmt: skip


def _controller_cases() -> list:
    from controllers import LQG, LQR, HInfinity, Hybrid, Passive, Preview, Sealed, Skyhook
    from controllers.design_choice import design_model_for
    from controllers.design_model import design_model
    from controllers.design_validation import sine_gains
    from controllers.h2 import ScoreWeights, ShapedDesign
    from controllers.registry import resolve
    from suspension.actuators import make_actuator
    from suspension.vehicle.corner import PlantParams

    return [
        ("Skyhook c_sky -1", lambda: Skyhook(c_sky_N_s_m=-1.0), ["c_sky_N_s_m"]),
        ("Skyhook c_sky nan", lambda: Skyhook(c_sky_N_s_m=NAN), ["c_sky_N_s_m"]),
        ("Hybrid alpha 2", lambda: Hybrid(alpha=2.0), ["alpha"]),
        ("Passive height -1", lambda: Passive(height_stiffness_N_m=-1.0),
         ["height_stiffness_N_m"]),
        ("LQR sensor_sigma negative", lambda: LQR(sensor_sigma=(-1, 1, 1, 1, 1)),
         ["sensor_sigma"]),
        ("LQR sensor_sigma short", lambda: LQR(sensor_sigma=(1, 1)), ["sensor_sigma"]),
        ("LQR cutoff above Nyquist", lambda: LQR(comfort_cutoff_Hz=80.0), ["comfort_cutoff_Hz"]),
        ("LQR travel_ref 0", lambda: LQR(travel_ref_m=0.0), ["travel_ref_m"]),
        ("LQR current_ref 'a'", lambda: LQR(current_ref_A="a"), ["current_ref_A"]),
        ("predict nan obs", lambda: Passive().predict(np.full(7, NAN)), ["observation"]),
        ("predict 3-D obs", lambda: Passive().predict(np.zeros((2, 2, 7))), ["observation"]),
        ("LQG current_ref 0", lambda: LQG(current_ref_A=0.0), ["current_ref_A"]),
        ("LQG travel_ref nan", lambda: LQG(travel_ref_m=NAN), ["travel_ref_m"]),
        ("LQG height hold -1", lambda: LQG(height_hold_N_m=-1.0), ["height_hold_N_m"]),
        ("LQG band weight 0", lambda: LQG(band_2_6_weight=0.0), ["band_2_6_weight"]),
        ("Preview horizon 0", lambda: Preview(horizon_s=0.0), ["horizon_s"]),
        ("Preview horizon off the period", lambda: Preview(horizon_s=0.505), ["horizon_s"]),
        ("Preview points 0", lambda: Preview(points=0), ["points"]),
        ("Preview without preview obs", lambda: Preview().predict(np.zeros(9)), ["preview_s"]),
        ("HInfinity current_ref -1", lambda: HInfinity(current_ref_A=-1.0), ["current_ref_A"]),
        ("HInfinity sensor_sigma short", lambda: HInfinity(sensor_sigma=(1, 1)),
         ["sensor_sigma"]),
        ("Sealed on a valve", lambda: Sealed(), ["ideal_force"]),
        ("design_model flow gain -1", lambda: design_model(flow_gain_m3_s_Pa=-1.0),
         ["flow_gain_m3_s_Pa"]),
        ("design_model_for regulation 'x'",
         lambda: design_model_for(make_actuator("full_valve"), PlantParams(), 0.01, "x"),
         ["regulation"]),
        ("LQG design_regulation 'x'", lambda: LQG(design_regulation="x"), ["regulation"]),
        ("ShapedDesign preview_steps -1",
         lambda: ShapedDesign(design_model(), ScoreWeights(), 0.01, -1), ["preview_steps"]),
        ("sine_gains frequency nan", lambda: sine_gains([NAN], "road", 0.005), ["frequency_Hz"]),
        ("sine_gains amplitude 0", lambda: sine_gains([1.0], "road", 0.0), ["amplitude"]),
        ("sine_gains current past its range", lambda: sine_gains([1.0], "command", 0.5),
         ["amplitude"]),
        ("registry unknown", lambda: resolve("magic"), ["magic"]),
        ("registry no module", lambda: resolve("no_such_module_xyz:X"), ["no_such_module_xyz"]),
        ("registry no attribute", lambda: resolve("os:no_such_thing"), ["no_such_thing"]),
        ("registry not callable", lambda: resolve("math:pi"), ["math:pi"]),
    ]  # fmt: skip


def _rollout_cases() -> list:
    from suspension.vehicle.fixed_step import rollout
    from suspension.vehicle.plant_model import Plant

    return [
        ("rollout y0 shape", lambda: rollout(Plant(), None, 0.01, y0=np.zeros(5)), ["y0"]),
        ("rollout y0 nan", lambda: rollout(Plant(), None, 0.01, y0=np.full(19, NAN)), ["y0"]),
        ("rollout duration -1", lambda: rollout(Plant(), None, -1.0), ["duration_s"]),
        ("rollout current 5 A", lambda: rollout(Plant(), None, 0.01, current_A=5.0),
         ["current_A"]),
    ]  # fmt: skip


def _cli_cases(tmp: Path) -> list:
    rc, soak, cmp = "benchmarks.ride_comfort", "benchmarks.soak", "benchmarks.compare"
    out = str(tmp / "never")
    return [
        ("ride_comfort --suite moon", cli(rc, "--suite", "moon", "--out", out), ["suite"]),
        ("ride_comfort --controllers magic", cli(rc, "--controllers", "magic", "--out", out),
         ["magic"]),
        ("ride_comfort --controllers x:Y", cli(rc, "--controllers", "no_mod_xyz:Y", "--out",
                                                out), ["no_mod_xyz"]),
        ("ride_comfort --scenarios moon", cli(rc, "--scenarios", "moon", "--out", out),
         ["moon"]),
        ("ride_comfort --actuator magic", cli(rc, "--actuator", "magic", "--out", out),
         ["actuator"]),
        ("ride_comfort --car missing", cli(rc, "--car", str(tmp / "missing.json"), "--out",
                                            out), ["car"]),
        ("ride_comfort --valve-model", cli(rc, "--valve-model", "full"), ["--actuator"]),
        ("soak --steps 0", cli(soak, "--steps", "0"), ["--steps"]),
        ("soak --steps nan", cli(soak, "--steps", "nan"), ["--steps"]),
        ("soak --cars 0", cli(soak, "--cars", "0"), ["--cars"]),
        ("soak --actuator magic", cli(soak, "--actuator", "magic"), ["--actuator"]),
        ("compare missing files", cli(cmp, str(tmp / "a.json"), str(tmp / "b.json")),
         ["a.json"]),
    ]  # fmt: skip


def all_cases(tmp: Path) -> list:
    groups = (_param_cases, _env_cases, _vector_cases, _simulator_cases, _measure_cases,
              _road_cases, _controller_cases, _rollout_cases, *ENTRY_POINT_GROUPS)  # fmt: skip
    cases = []
    for g in groups:
        try:
            cases += g()
        except ImportError as e:  # an older checkout without this API
            cases.append((f"{g.__name__}: {e}", None, []))
    return cases + _cli_cases(tmp)


def classify(call, names: list[str]) -> tuple[str, str]:
    """``("clear" | "cryptic" | "silent", message)`` of one case.

    Clear errors are ValueError and TypeError, and gymnasium's ResetNeeded (its own error
    for a step before ``reset()`` or after the end)."""
    from gymnasium.error import ResetNeeded

    if call is None:
        return "cryptic", "API missing"
    try:
        call()
    except CliError as e:
        msg = str(e)
        named = any(n.lower() in msg.lower() for n in names)
        return ("clear" if e.code == 2 and named else "cryptic"), msg.strip()[-300:]
    except (ValueError, TypeError, ResetNeeded) as e:
        msg = str(e)
        return ("clear" if any(n.lower() in msg.lower() for n in names) else "cryptic"), msg
    except Exception as e:
        return "cryptic", f"{type(e).__name__}: {e}"
    return "silent", ""


CASES = all_cases(Path("/nonexistent-bad-input"))


def test_the_matrix_is_large_enough():
    assert len(CASES) >= 150


@pytest.mark.parametrize(("label", "call", "names"), CASES, ids=[c[0] for c in CASES])
def test_bad_input_gives_a_clear_error_naming_the_parameter(label, call, names):
    outcome, msg = classify(call, names)
    assert outcome == "clear", f"{label}: {outcome} ({msg})"


if __name__ == "__main__":
    counts: dict[str, list[str]] = {"clear": [], "cryptic": [], "silent": []}
    for label, call, names in CASES:
        outcome, msg = classify(call, names)
        counts[outcome].append(f"{label}: {msg[:120]}")
    for k, v in counts.items():
        print(f"{k}: {len(v)}")
    if "-v" in sys.argv:
        for k in ("cryptic", "silent"):
            for line in counts[k]:
                print(f"  {k}: {line}")
