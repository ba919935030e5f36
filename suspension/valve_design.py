"""The seed's design study: how each valve parameter moves the valve's and the car's performance.

One parameter at a time is scaled by ``relative_value`` (:data:`PARAMETERS` says
which field, and how a value is formed), and for each value:

- on the paper's test rig (:mod:`suspension.rig`): the quasi-static
  characteristic (0 -> 0.7 A -> 0, 60 s ramps: dead zone, static gain, linearity,
  hysteresis, over the currents whose pressure stays below 9.9 MPa), the step to
  the current that gives 5 MPa (settling time to 2 %, overshoot), exactly as
  ``benchmarks.valve_validation`` measures the seed valve;
- the rig linearised at that 5 MPa equilibrium (a land open, throttle flow
  drawn): the small-signal response from commanded current to control pressure
  P7 (bandwidth at -3 dB of its gain at 0.1 Hz, above the friction's creep;
  phase at 2 Hz) and the output impedance, P7 per unit of flow drawn from the
  line, 0.5-20 Hz;
- in the car (:func:`car_measures`: the full valve at its static current,
  ISO 8608 class C at 20 m/s, one car per value in one batched kernel call):
  the 2-6 Hz band RMS of the strut pressure ("ripple") and of the body
  acceleration, against the sealed strut (ports blocked) on the same road.

A value whose valve does not settle, oscillates (a limit cycle) or whose
linearisation is unstable is reported with that status, not dropped.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from suspension import _validate as v
from suspension.metrics import band_rms
from suspension.numerics.reference_solver import fd_jacobian
from suspension.rig.experiments import static_characteristic, step_response
from suspension.rig.test_rig import (
    N_RIG_STATES,
    P7,
    RigParams,
    ValveTestRig,
    line_bulk_modulus,
    rig_state_scale,
    steady_state,
)
from suspension.vehicle.corner import PlantParams
from suspension.vehicle.layout import Y

#: The control pressure of the step, Pa (Figs. 5, 11).
STEP_PRESSURE_PA = 5e6
#: Frequencies of the small-signal response, Hz.
RESPONSE_FREQUENCIES_HZ = np.geomspace(0.1, 50.0, 300)
#: The response's reference frequency: above the friction bristles' creep mode, Hz.
REFERENCE_FREQUENCY_HZ = 0.1
#: Frequencies at which the output impedance is reported, Hz.
IMPEDANCE_FREQUENCIES_HZ = (0.5, 1.0, 2.0, 4.0, 6.0, 10.0, 20.0)
#: Peak-to-peak ripple of P7 over the step's last fifth, as a fraction of its final
#: value, above which the valve is said to be in a limit cycle.
LIMIT_CYCLE_FRACTION = 0.02


@dataclass(frozen=True)
class DesignParameter:
    """One swept parameter: how a relative value becomes rig parameters."""

    name: str
    field: str  # the dataclass path it sets, for the report
    unit: str
    description: str
    #: (RigParams, relative value) -> (RigParams, the parameter's value in ``unit``)
    apply: Callable[[RigParams, float], tuple[RigParams, float]]


def _valve_field(group: str, attr: str, *, scale: Callable[[float, float], float] | None = None,
                 also: tuple[str, ...] = ()):  # fmt: skip
    """An ``apply`` that scales ``valve.<group>.<attr>`` (and ``also`` with it)."""

    def apply(rig: RigParams, rel: float) -> tuple[RigParams, float]:
        sub = getattr(rig.valve, group)
        base = getattr(sub, attr)
        value = scale(base, rel) if scale else base * rel
        changes = {attr: value} | {a: getattr(sub, a) * value / base for a in also}
        valve = dataclasses.replace(rig.valve, **{group: dataclasses.replace(sub, **changes)})
        return dataclasses.replace(rig, valve=valve), value

    return apply


def _pilot_friction(rig: RigParams, rel: float) -> tuple[RigParams, float]:
    pop = rig.valve.poppet
    fr = dataclasses.replace(pop.friction, coulomb_force_N=pop.friction.coulomb_force_N * rel)
    valve = dataclasses.replace(rig.valve, poppet=dataclasses.replace(pop, friction=fr))
    return dataclasses.replace(rig, valve=valve), fr.coulomb_force_N


def _seat_diameter(rig: RigParams, rel: float) -> tuple[RigParams, float]:
    pop = rig.valve.poppet
    valve = dataclasses.replace(
        rig.valve, poppet=dataclasses.replace(pop, seat_area_m2=pop.seat_area_m2 * rel * rel)
    )
    return dataclasses.replace(rig, valve=valve), pop.seat_diameter_m * rel


def preload_reference_N(rig: RigParams) -> float:
    """The spring force at the end of the overlap, ``K_s x_n``: the preload sweep's unit, N."""
    return rig.valve.spool.spring_N_m * rig.valve.spool.overlap_m


def _preload(rig: RigParams, rel: float) -> tuple[RigParams, float]:
    sp = rig.valve.spool
    value = (rel - 1.0) * preload_reference_N(rig)
    valve = dataclasses.replace(rig.valve, spool=dataclasses.replace(sp, spring_preload_N=value))
    return dataclasses.replace(rig, valve=valve), value


def _hose_volume(rig: RigParams, rel: float) -> tuple[RigParams, float]:
    value = rig.line_volume_m3 * rel
    return dataclasses.replace(rig, line_volume_m3=value), value


_P = DesignParameter
#: The swept parameters, by name (Table 1's and the values the paper leaves open).
PARAMETERS: dict[str, DesignParameter] = {p.name: p for p in (
    _P("solenoid_gain", "valve.solenoid.force_gain_N_A", "N/A",
       "force per ampere of the proportional solenoid", _valve_field("solenoid", "force_gain_N_A")),
    _P("coil_time_constant", "valve.solenoid.time_constant_s", "s",
       "coil L/R", _valve_field("solenoid", "time_constant_s")),
    _P("pilot_orifice_diameter", "valve.orifices.pilot_diameter_m", "m",
       "pilot orifice, P2 -> P5 (Table 1: 0.3 mm)",
       _valve_field("orifices", "pilot_diameter_m")),
    _P("feedback_orifice_diameter", "valve.orifices.feedback_diameter_m", "m",
       "feedback orifice, P3 -> P4 (Table 1: 0.3 mm)",
       _valve_field("orifices", "feedback_diameter_m")),
    _P("supply_orifice_diameter", "valve.orifices.supply_diameter_m", "m",
       "supply orifice, P1 -> P2 (Table 1: 0.3 mm)",
       _valve_field("orifices", "supply_diameter_m")),
    _P("return_orifice_diameter", "valve.orifices.return_diameter_m", "m",
       "return orifice, P6 -> tank (Table 1: 0.7 mm)",
       _valve_field("orifices", "return_diameter_m")),
    _P("spool_diameter", "valve.spool.diameter_m", "m", "spool diameter (Table 1: 10 mm)",
       _valve_field("spool", "diameter_m")),
    _P("spool_spring_stiffness", "valve.spool.spring_N_m", "N/m",
       "feedback spring (Table 1: 6.47 kN/m)", _valve_field("spool", "spring_N_m")),
    _P("spool_spring_preload", "valve.spool.spring_preload_N", "N",
       "spring preload, (relative_value - 1) x K_s x_n (the spring force at the overlap's "
       "end, 1.29 N): 0 at the nominal point", _preload),
    _P("spool_mass", "valve.spool.mass_kg", "kg", "spool mass (Table 1: 1.2 g)",
       _valve_field("spool", "mass_kg")),
    _P("land1_overlap", "valve.spool.overlap_m", "m", "overlap of land 1, supply to control "
       "(Table 1: 0.2 mm)", _valve_field("spool", "overlap_m")),
    _P("land2_overlap", "valve.spool.land2_overlap_m", "m", "overlap of land 2, control to tank "
       "(Table 1: 0.2 mm)", _valve_field("spool", "land2_overlap_m")),
    _P("poppet_seat_diameter", "valve.poppet.seat_area_m2", "m",
       "seat diameter (Table 1: port area 4.91e-6 m^2, 2.5 mm); the area scales with its square",
       _seat_diameter),
    _P("poppet_seat_angle", "valve.poppet.half_angle_deg", "deg",
       "seat half-angle (Table 1: 20 deg), the jet angle of eq. (26) with it",
       _valve_field("poppet", "half_angle_deg", also=("jet_angle_deg",))),
    _P("pilot_friction", "valve.poppet.friction.coulomb_force_N", "N",
       "Coulomb friction of poppet and armature (calibrated: 0.45 N)", _pilot_friction),
    _P("oil_bulk_modulus", "valve.oil.bulk_modulus_Pa", "Pa",
       "bulk modulus of the oil (Table 1: 1.8 GPa)", _valve_field("oil", "bulk_modulus_Pa")),
    _P("entrained_air", "valve.oil.entrained_air_fraction", "-",
       "free air entrained in the oil (0.2 %)", _valve_field("oil", "entrained_air_fraction")),
    _P("load_hose_volume", "rig.line_volume_m3", "m^3",
       "the rig's load hose (0.3 L); not in the car", _hose_volume),
)}  # fmt: skip


def relative_values(span: float, n: int = 5) -> np.ndarray:
    """``n`` relative values from ``1 - span`` to ``1 + span`` (odd ``n``: 1 among them)."""
    s = v.in_range("span", span, 0.0, 0.9, lo_open=True)
    if not isinstance(n, (int, np.integer)) or n < 3 or n % 2 == 0:
        raise ValueError(f"n must be an odd integer >= 3, got {n!r}")
    return np.round(np.linspace(1.0 - s, 1.0 + s, n), 12)


def vary(name: str, rel: float, base: RigParams | None = None) -> tuple[RigParams, float]:
    """The rig with parameter ``name`` at ``rel`` times nominal; and the parameter's value."""
    if name not in PARAMETERS:
        raise ValueError(f"unknown design parameter {name!r}; parameters are {sorted(PARAMETERS)}")
    r = v.positive("relative_value", rel)
    rig = base if base is not None else RigParams.seed_paper()
    return PARAMETERS[name].apply(rig, r) if r != 1.0 else (rig, _nominal_value(name, rig))


def _nominal_value(name: str, rig: RigParams) -> float:
    return PARAMETERS[name].apply(rig, 1.0)[1]


# --- the linearised rig ------------------------------------------------------------


@dataclass(frozen=True)
class LinearRig:
    """The rig linearised at an equilibrium: ``dy/dt = A y + b_i i + b_q q_drawn``."""

    A: np.ndarray
    b_current: np.ndarray
    b_draw: np.ndarray
    state: np.ndarray
    current_A: float

    def response(self, frequency_Hz: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Complex gain to P7 of the input whose column is ``b``."""
        eye = np.eye(self.A.shape[0])
        return np.array([np.linalg.solve(2j * math.pi * f * eye - self.A, b)[P7]
                         for f in np.atleast_1d(frequency_Hz)])  # fmt: skip

    def current_response(self, frequency_Hz: np.ndarray) -> np.ndarray:
        """P7 per commanded current, Pa/A."""
        return self.response(frequency_Hz, self.b_current)

    def output_impedance(self, frequency_Hz: np.ndarray) -> np.ndarray:
        """P7 per flow drawn from the load line, Pa/(m^3/s)."""
        return self.response(frequency_Hz, self.b_draw)

    @property
    def max_real_eigenvalue(self) -> float:
        return float(np.max(np.linalg.eigvals(self.A).real))


def linearize_rig(rig: ValveTestRig, state: np.ndarray, current_A: float) -> LinearRig:
    """Central differences of the rig's compiled right-hand side at ``state`` (1e-4 of each
    state's typical size, :func:`~suspension.rig.test_rig.rig_state_scale`)."""
    a = fd_jacobian(lambda _t, y: rig.rhs(y, current_A), 0.0, state, rig_state_scale(),
                    step=1e-4, relative=False)  # fmt: skip
    di = 1e-5
    b_i = (rig.rhs(state, current_A + di) - rig.rhs(state, current_A - di)) / (2.0 * di)
    b_q = np.zeros(N_RIG_STATES)
    b_q[P7] = -line_bulk_modulus(state[P7], rig._vp, rig._rp) / rig.params.line_volume_m3
    return LinearRig(a, b_i, b_q, state.copy(), current_A)


def bandwidth_Hz(f_Hz: np.ndarray, gain: np.ndarray, reference: float) -> float:
    """First frequency where ``|gain|`` falls below ``reference / sqrt(2)`` (log-interpolated)."""
    m = np.abs(gain) / reference
    below = np.flatnonzero(m < 1.0 / math.sqrt(2.0))
    if below.size == 0:
        return math.inf
    k = int(below[0])
    if k == 0:
        return float(f_Hz[0])
    x0, x1 = math.log(f_Hz[k - 1]), math.log(f_Hz[k])
    y0, y1 = math.log(m[k - 1]), math.log(m[k])
    target = math.log(1.0 / math.sqrt(2.0))
    return float(math.exp(x0 + (target - y0) * (x1 - x0) / (y1 - y0)))


# --- one value on the rig ----------------------------------------------------------

#: The static characteristic is measured up to this pressure (the paper's 9.8 MPa at
#: 0.7 A, and a margin below the relief's cracking pressure), Pa.
STATIC_FULL_SCALE_PA = 9.9e6


def _static_measures_below_full_scale(static) -> tuple:
    """The characteristic's measures over the currents whose pressure stays below full scale.

    A valve with a higher gain than the seed's reaches the supply's relief before
    0.7 A; the saturated top would enter the straight-line fit. The seed valve
    (9.80 MPa at 0.7 A) keeps the whole ramp, so its figures are the validated ones.
    """
    from suspension.rig.response_measures import static_measures

    i_up, p_up = static.current_up_A, static.pressure_up_Pa
    over = np.flatnonzero(p_up > STATIC_FULL_SCALE_PA)
    if over.size == 0:
        return static.measures, float(i_up[-1])
    i_top = float(i_up[over[0] - 1])
    keep_up = i_up <= i_top
    keep_dn = static.current_down_A <= i_top
    m = static_measures(i_up[keep_up], p_up[keep_up], static.current_down_A[keep_dn],
                        static.pressure_down_Pa[keep_dn])  # fmt: skip
    return m, i_top


def rig_measures(params: RigParams) -> dict:
    """Every rig measure of one parameter set (module docstring), with a ``status``.

    ``status`` is ``"ok"``, ``"not settled"``, ``"limit cycle"``, ``"unstable"``
    (an eigenvalue of the linearisation with a positive real part) or
    ``"failed: <why>"``; the measures that could be taken are kept beside it.
    """
    out: dict = {"status": "ok"}
    try:
        rig = ValveTestRig(params)
        static = static_characteristic(rig, peak_current_A=0.7, ramp_time_s=60.0)
        m, i_top = _static_measures_below_full_scale(static)
        out |= {"dead_zone_A": m.dead_zone_A, "static_gain_Pa_per_A": m.gain_Pa_per_A,
                "linearity_r2": m.linearity_r2, "hysteresis_pct": m.hysteresis_pct,
                "pressure_at_0_7A_Pa": float(static.pressure_up_Pa[-1]),
                "static_range_top_A": i_top}  # fmt: skip
        i_step = static.current_for_pressure(STEP_PRESSURE_PA)
        step = step_response(rig, i_step, require_settled=False)
        p7 = step.solution["P7_Pa"]
        tail = p7[-len(p7) // 5 :]
        ripple = float(tail.max() - tail.min())
        out |= {"step_current_A": i_step, "settling_time_s": step.settling_time_s,
                "overshoot_pct": step.overshoot_pct, "final_pressure_Pa": step.final_pressure_Pa,
                "step_tail_ripple_Pa": ripple}  # fmt: skip
        if ripple > LIMIT_CYCLE_FRACTION * abs(step.final_pressure_Pa):
            out["status"] = "limit cycle"
        elif not math.isfinite(step.settling_time_s):
            out["status"] = "not settled"
        eq = steady_state(rig, i_step, step.solution.final_state)
        out["rig_state_5MPa"] = eq
        lin = linearize_rig(rig, eq, i_step)
        f = RESPONSE_FREQUENCIES_HZ
        h = lin.current_response(f)
        ref = abs(lin.current_response(np.array([REFERENCE_FREQUENCY_HZ]))[0])
        h2 = lin.current_response(np.array([2.0]))[0]
        z = lin.output_impedance(np.array(IMPEDANCE_FREQUENCIES_HZ))
        out |= {"bandwidth_Hz": bandwidth_Hz(f, h, ref),
                "phase_at_2Hz_deg": math.degrees(math.atan2(h2.imag, h2.real)),
                "small_signal_gain_Pa_per_A": ref,
                "max_real_eigenvalue_1_s": lin.max_real_eigenvalue,
                "output_impedance_Pa_s_per_m3": {f"{fk:g}": float(abs(zk)) for fk, zk in
                                                 zip(IMPEDANCE_FREQUENCIES_HZ, z, strict=True)},
                "bode": {"frequency_Hz": f.tolist(), "magnitude_Pa_per_A": np.abs(h).tolist(),
                         "phase_deg": np.degrees(np.unwrap(np.angle(h))).tolist()}}  # fmt: skip
        if lin.max_real_eigenvalue > 0 and out["status"] == "ok":
            out["status"] = "unstable"
    except (RuntimeError, ValueError, np.linalg.LinAlgError) as e:
        out["status"] = f"failed: {e}"
    return out


# --- the car -----------------------------------------------------------------------


def car_rest(valve, rig_state: np.ndarray | None = None) -> tuple[np.ndarray, float]:
    """Rest state and static current of the full-valve car with ``valve`` (a Newton solve).

    ``rig_state``: the valve's steady state on the rig near the static pressure,
    as a first guess (:meth:`~suspension.vehicle.plant_model.Plant.equilibrium`).
    """
    from suspension.vehicle.plant_model import Plant

    eq = Plant(PlantParams(valve=valve)).equilibrium(rig_state)
    return eq.state.copy(), eq.current_A


def car_measures(
    valves: list, rests: list | None = None, road_seed: int = 1, duration_s: float = 10.0,
    skip_s: float = 1.0,
) -> tuple[list[dict], dict]:  # fmt: skip
    """2-6 Hz strut-pressure ripple and body acceleration of each valve in the car.

    One car per valve (:class:`~suspension.valve.params.ValveParams`) in one
    batched call of the full valve's kernel, each at its own static current, on
    ISO 8608 class C at 20 m/s (seed ``road_seed``, faded in over 0.5 s); and the
    sealed strut (ports blocked: :mod:`~suspension.actuators.force_lag` at zero
    force) on the same road. ``rests``: each car's :func:`car_rest`, if already
    solved (the benchmark solves them in its worker processes). Returns the
    per-valve measures and the sealed strut's.
    """
    from suspension.road import FadeIn, RandomRoad
    from suspension.simulator import BatchSimulator

    dt = 0.01
    n = round(duration_s / dt)
    road = FadeIn(RandomRoad("C", 20.0, 20.0 * (duration_s + 1.0), 0.05, road_seed, "linear"),
                  0.5)  # fmt: skip
    cars = [PlantParams(valve=vp) for vp in valves]
    sim = BatchSimulator("full_valve", len(cars), car=cars[0], control_period_s=dt)
    sealed = BatchSimulator("ideal_force", 1, car=PlantParams(), control_period_s=dt)
    rest = list(rests) if rests is not None else [car_rest(vp) for vp in valves]
    if len(rest) != len(cars):
        raise ValueError(f"rests must hold one (state, current) per valve ({len(cars)}), "
                         f"got {len(rest)}")  # fmt: skip
    for b, car in enumerate(cars):
        for arr, a in zip(sim.packed, sim.model.pack(car), strict=True):
            arr[b] = a
    sim.reset(None, np.array([y for y, _ in rest]))
    cmd = np.array([i for _, i in rest])
    zero = np.zeros(1)
    p = np.empty((n, len(cars)))
    a = np.empty((n, len(cars)))
    ps, as_ = np.empty(n), np.empty(n)
    for k in range(n):
        for s, c in ((sim, cmd), (sealed, zero)):
            tt = s.road_sample_times()
            s.advance(c, road.elevation(tt), road.rate(tt))
        t = np.full(len(cars), (k + 1) * dt)
        out = sim.outputs(cmd, road.elevation(t), road.rate(t))
        p[k], a[k] = out[:, Y.STRUT_PRESSURE], out[:, Y.BODY_ACCEL]
        o = sealed.outputs(zero, road.elevation(t[:1]), road.rate(t[:1]))[0]
        ps[k], as_[k] = o[Y.STRUT_PRESSURE], o[Y.BODY_ACCEL]
    k0 = round(skip_s / dt)
    fs = 1.0 / dt
    sealed_m = {"ripple_2_6Hz_Pa": band_rms(ps[k0:], fs, 2.0, 6.0),
                "body_accel_2_6Hz_m_s2": band_rms(as_[k0:], fs, 2.0, 6.0)}  # fmt: skip
    failures = dict(sim.failures())
    out = []
    for b in range(len(cars)):
        if b in failures:
            out.append({"car_status": f"diverged: {failures[b]}"})
            continue
        rip = band_rms(p[k0:, b], fs, 2.0, 6.0)
        acc = band_rms(a[k0:, b], fs, 2.0, 6.0)
        out.append(
            {
                "car_status": "ok",
                "static_current_A": float(cmd[b]),
                "ripple_2_6Hz_Pa": rip,
                "body_accel_2_6Hz_m_s2": acc,
                "ripple_vs_sealed": rip / sealed_m["ripple_2_6Hz_Pa"],
                "body_accel_2_6Hz_vs_sealed": acc / sealed_m["body_accel_2_6Hz_m_s2"],
            }
        )
    return out, sealed_m
