"""Reduced-order valve: current to control flow, identified from the full model.

The full valve (:mod:`~suspension.valve_model`) has 13 states and modes of a
few microseconds. Seen from the strut it does three things, and this model
keeps exactly those:

1. **Lag.** The coil current follows the command with the coil's time
   constant ``L/R`` (:class:`~suspension.valve_params.SolenoidParams`):
   ``dI/dt = (i_cmd - I) / tau``. The pilot and spool add milliseconds to
   that; the coil's 78 ms is what sets the valve's 310 ms settling time.
2. **Dead zone and gain.** The pressure the valve holds on a blocked port,
   ``p_set(I)``, tabulated from the full model's steady states at 33 currents
   from 0 to the rated current (Newton's method on the full right-hand
   side, control port blocked). The table keeps the dead zone and the
   non-zero pressure at zero current; it has no hysteresis (the full model's
   2.3 % of friction hysteresis is dropped).
3. **Pressure regulation.** Off its set pressure the valve passes flow into
   or out of the strut, ``Q = Cd A_eff sign(e') sqrt(2 |e'| / rho)`` with the
   pressure error ``e = p_set - p_strut`` less a dead band (the spool's
   overlap): ``e' = e - d e / sqrt(e^2 + d^2)``. ``A_eff`` and ``d`` are fitted
   by least squares to the full model's steady flow against load pressure
   at the static current, 0.1-1.5 MPa either side of the set pressure
   (:func:`identify_reduced_valve`); the fit is dominated by the control
   orifice, which the spool keeps fed at nearly constant pressure. Inflow
   saturates at what the pump can give (its flow less the pilot's), through
   the smooth minimum ``Q / (1 + (Q / Q_max)^4)^(1/4)``.

4. **The spool's lag.** When the flow reverses the full valve's spool has to
   cross its overlap (0.4 mm) before the other land opens; meanwhile the
   strut is sealed and its pressure spikes. The reduced valve passes the
   static law's flow at the pressure error its spool senses, which lags the
   true error with a time constant ``tau_s`` (:mod:`~suspension.reduced_plant`).
   ``tau_s`` is fitted by least squares on the strut pressure to the full
   model driven by the compiled kernel over 2 s of an ISO C road at 20 m/s
   (seed 101: not a road any benchmark or test scores it on).
"""

from __future__ import annotations

import dataclasses
import functools
import os
from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import least_squares

from . import _validate as v

#: Currents of the set-pressure table (fraction of the rated current).
N_TABLE = 33


@dataclass(frozen=True)
class ReducedValveParams:
    """Parameters of the reduced valve; :meth:`from_full` identifies them.

    Attributes
    ----------
    coil_time_constant_s : float
        Coil ``L/R``, s.
    table_currents_A, table_set_pressures_Pa : tuple of float
        Set pressure on a blocked port against coil current (increasing).
    flow_area_m2 : float
        Effective flow area of the regulation law, m^2.
    dead_band_Pa : float
        Pressure error taken up by the spool's overlap, Pa.
    discharge_coefficient : float
        Discharge coefficient of the regulation law, dimensionless.
    transition_pressure_Pa : float
        Laminar-turbulent transition of the regulation law, Pa.
    max_inflow_m3_s : float
        Largest flow the valve can pass into the strut, m^3/s.
    density_kg_m3 : float
        Oil density, kg/m^3.
    flow_time_constant_s : float
        Lag ``tau_s`` of the pressure error the spool senses, s.
    """

    coil_time_constant_s: float
    table_currents_A: tuple[float, ...]
    table_set_pressures_Pa: tuple[float, ...]
    flow_area_m2: float
    dead_band_Pa: float
    discharge_coefficient: float
    transition_pressure_Pa: float
    max_inflow_m3_s: float
    density_kg_m3: float
    flow_time_constant_s: float = 3e-3

    def __post_init__(self) -> None:
        for name in (
            "coil_time_constant_s",
            "flow_area_m2",
            "discharge_coefficient",
            "transition_pressure_Pa",
            "max_inflow_m3_s",
            "density_kg_m3",
            "flow_time_constant_s",
        ):
            v.positive(name, getattr(self, name))
        v.non_negative("dead_band_Pa", self.dead_band_Pa)
        i = np.asarray(self.table_currents_A, dtype=float)
        p = np.asarray(self.table_set_pressures_Pa, dtype=float)
        if i.ndim != 1 or i.size < 2 or i.shape != p.shape:
            raise ValueError(
                "table_currents_A and table_set_pressures_Pa must be 1-D of one length >= 2, "
                f"got {i.shape} and {p.shape}"
            )
        if not (np.all(np.isfinite(i)) and np.all(np.isfinite(p))):
            raise ValueError("table_currents_A and table_set_pressures_Pa must be finite")
        if not np.all(np.diff(i) > 0):
            raise ValueError("table_currents_A must be strictly increasing")

    def set_pressure_Pa(self, current_A: float | np.ndarray) -> float | np.ndarray:
        """Blocked-port pressure at a coil current, Pa (linear in the table)."""
        return np.interp(current_A, self.table_currents_A, self.table_set_pressures_Pa)

    def rising_table(self) -> tuple[np.ndarray, np.ndarray]:
        """``(currents_A, set_pressures_Pa)`` on the table's rising part (past the dead zone)."""
        i = np.asarray(self.table_currents_A)
        p = np.asarray(self.table_set_pressures_Pa)
        rising = np.flatnonzero(np.diff(p) > 0)
        span = slice(rising[0], rising[-1] + 2)
        return i[span], p[span]

    def current_for_pressure_A(self, pressure_Pa: float | np.ndarray) -> float | np.ndarray:
        """The current whose set pressure is ``pressure_Pa`` (A; clamped to the rising part)."""
        i, p = self.rising_table()
        return np.interp(pressure_Pa, p, i)

    def set_pressure_slope_Pa_A(self, current_A: float) -> float:
        """``d p_set / d I`` of the table at ``current_A``, Pa/A."""
        i = np.asarray(self.table_currents_A)
        p = np.asarray(self.table_set_pressures_Pa)
        return float(np.interp(current_A, i[1:], np.diff(p) / np.diff(i)))

    def flow_m3_s(self, error_Pa: float) -> float:
        """Flow into the strut at a pressure error ``p_set - p_strut``, m^3/s."""
        return float(regulation_flow(error_Pa, self.pack()))

    def pack(self) -> np.ndarray:
        """The packed array of :mod:`~suspension.reduced_plant` (slots :class:`RV`)."""
        from .reduced_plant import pack_reduced_valve

        return pack_reduced_valve(self)

    @classmethod
    def from_full(cls, params=None) -> ReducedValveParams:
        """Identify the reduced valve from the full model of ``params`` (a PlantParams)."""
        from .plant import PlantParams

        return identify_reduced_valve(params if params is not None else PlantParams.default())


def regulation_flow(error_Pa: float, rv: np.ndarray) -> float:
    """Python view of :func:`~suspension.reduced_plant.valve_flow` (for fitting and tests)."""
    from .reduced_plant import valve_flow

    return valve_flow(error_Pa, rv)


@functools.lru_cache(maxsize=8)
def identify_reduced_valve(params) -> ReducedValveParams:
    """Identify :class:`ReducedValveParams` from the full valve of ``params``.

    Steady states of the full valve by Newton's method (about 50 of them):
    the set-pressure table on a blocked port, and the flow against load
    pressure at the static current, to which the regulation law is fitted by
    least squares in the relative flow error; then the spool's lag against
    the full model on a road. About 10 s, so the result is kept on disk
    (:func:`suspension.cache_dir`, keyed by the sources and ``params``).
    """
    import hashlib
    import json

    from . import cache_dir

    key = hashlib.sha1(repr(params).encode()).hexdigest()[:16]
    path = cache_dir("reduced_valve") / f"{key}.json"
    if path.exists():
        d = json.loads(path.read_text())
        for k in ("table_currents_A", "table_set_pressures_Pa"):
            d[k] = tuple(d[k])
        return ReducedValveParams(**d)
    rv = _identify(params)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(f".{os.getpid()}.tmp")
    tmp.write_text(json.dumps(dataclasses.asdict(rv)))
    tmp.replace(path)  # atomic: parallel processes never read half a file
    return rv


def _identify(params) -> ReducedValveParams:
    from .plant_model import Plant
    from .valve_steady_state import valve_flow_curve, valve_steady_state

    plant = Plant(params)
    eq = plant.equilibrium()
    vp, pp = plant.vp, plant.pp
    rated = params.valve.solenoid.rated_current_A
    currents = np.linspace(0.0, rated, N_TABLE)
    x = eq.state[:13].copy()
    set_p = np.empty(N_TABLE)
    # From the static current outwards, each solve starting from its neighbour.
    order = np.argsort(np.abs(currents - eq.current_A))
    done: dict[int, np.ndarray] = {}
    for k in order:
        nearest = min(done, key=lambda j: abs(j - k)) if done else None
        x0 = done[nearest] if nearest is not None else x
        xs = valve_steady_state(vp, pp, currents[k], None, x0)
        done[k] = xs
        set_p[k] = xs[9]  # P3: the control chamber
    p_static = eq.strut_pressure_Pa
    offsets = np.concatenate([-np.geomspace(1.5e6, 1e5, 8), np.geomspace(1e5, 1.5e6, 8)])
    p_load = p_static + offsets
    q = valve_flow_curve(vp, pp, eq.current_A, p_load, eq.state[:13])
    pump = params.supply.pump_flow_m3_s
    q_max = pump - _pilot_flow(vp, pp, eq)
    rho = params.valve.oil.density_kg_m3
    cd = params.valve.orifices.discharge_coefficient
    dp_cr = 1e3
    set_at_static = float(np.interp(eq.current_A, currents, set_p))

    def residual(theta: np.ndarray) -> np.ndarray:
        area, db = np.exp(theta)
        trial = ReducedValveParams(
            params.valve.solenoid.time_constant_s, tuple(currents), tuple(set_p), area, db, cd,
            dp_cr, q_max, rho,
        )  # fmt: skip
        rv = trial.pack()
        model = np.array([regulation_flow(set_at_static - p, rv) for p in p_load])
        return (model - q) / (np.abs(q) + 0.05 * pump)

    a0 = np.pi / 4 * params.valve.orifices.control_diameter_m**2
    fit = least_squares(residual, np.log([a0, 3e4]), method="lm")
    area, db = np.exp(fit.x)
    static = ReducedValveParams(
        params.valve.solenoid.time_constant_s, tuple(currents), tuple(set_p), float(area),
        float(db), cd, dp_cr, float(q_max), rho,
    )  # fmt: skip
    return _fit_dynamics(plant, static)


def _fit_dynamics(plant, static: ReducedValveParams, duration_s: float = 2.0) -> ReducedValveParams:
    """Fit the spool's lag to the full model on a road; the static law stays as fitted.

    Least squares on the strut pressure every 10 ms against the full model
    driven by the compiled kernel. (Refitting the flow area and dead band
    here as well lowers the RMS error only from 2.5 % to 2.2 % of the
    pressure range and costs the static law 15-25 % of its flow: not kept.)
    """
    from .plant import Y
    from .road import FadeIn, RandomRoad
    from .simulator import BatchSimulator

    road = FadeIn(RandomRoad("C", 20.0, 20.0 * duration_s + 2.0, 0.05, 101), 0.5)

    def pressures(valve_model: str, rv: ReducedValveParams | None) -> np.ndarray:
        sim = BatchSimulator(plant, 1, valve_model=valve_model, control_period_s=1e-2,
                             reduced_valve=rv)  # fmt: skip
        cur = np.array([sim.rest_current_A])
        out = []
        for _ in range(round(duration_s / sim.control_period_s)):
            tt = sim.road_sample_times()
            sim.advance(cur, road.elevation(tt), road.rate(tt))
            te = sim.t
            out.append(sim.outputs(cur, road.elevation(te), road.rate(te))[0, Y.STRUT_PRESSURE])
        if sim.failed().any():
            raise RuntimeError(f"identifying the reduced valve's dynamics: {sim.failures()}")
        return np.array(out)

    full = pressures("full", None)
    scale = np.ptp(full)

    def trial(theta: np.ndarray) -> ReducedValveParams:
        return replace(static, flow_time_constant_s=float(np.exp(theta[0])))

    def residual(theta: np.ndarray) -> np.ndarray:
        return (pressures("reduced", trial(theta)) - full) / scale

    fit = least_squares(residual, [np.log(5e-3)], bounds=([np.log(2e-4)], [np.log(0.1)]),
                        diff_step=0.02, xtol=1e-3)  # fmt: skip
    return trial(fit.x)


def _pilot_flow(vp: np.ndarray, pp: np.ndarray, eq) -> float:
    """Flow the pilot stage takes from the pump at rest (through the return orifice), m^3/s."""
    from .valve_model import flows

    q = flows(eq.state[:13], eq.state[13], vp)
    return float(q[6])  # q_r


def rig_step_response(
    rv: ReducedValveParams,
    rig,
    current_A: float,
    *,
    t_step_s: float = 0.05,
    duration_s: float = 1.5,
    sample_step_s: float = 5e-4,
) -> tuple[np.ndarray, np.ndarray]:
    """The reduced valve on the test rig's load line: ``(t, P7)`` for a current step.

    The same experiment as :func:`~suspension.valve_experiments.step_response`
    (0 -> ``current_A`` at ``t_step_s``), with the line and throttle of the
    rig (eq. 20 with the throttle of eq. 9) fed by the reduced valve:
    ``dP7/dt = beta_line / V_line (Q(e) - Q_th(P7))``, ``e`` the sensed error.
    """
    from scipy.integrate import solve_ivp

    from .fluid import orifice_flow
    from .test_rig import line_bulk_modulus

    rp, vp = rig._rp, rig._vp
    pr = rig.params
    packed = rv.pack()
    a_th = pr.throttle_area_m2
    cd_th = pr.throttle_discharge_coefficient
    rho = rv.density_kg_m3

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        i_cmd = current_A if t >= t_step_s else 0.0
        i_sol, e, p7 = y
        q = regulation_flow(e, packed)
        q_th = orifice_flow(cd_th, a_th, p7, rho, 1e3)
        dp7 = line_bulk_modulus(p7, vp, rp) / pr.line_volume_m3 * (q - q_th)
        de = (float(rv.set_pressure_Pa(i_sol)) - p7 - e) / rv.flow_time_constant_s
        return np.array([(i_cmd - i_sol) / rv.coil_time_constant_s, de, dp7])

    t = np.arange(0.0, duration_s + 0.5 * sample_step_s, sample_step_s)
    p0 = _rest_line_pressure(rv, packed, cd_th, a_th, rho)
    e0 = rv.table_set_pressures_Pa[0] - p0
    sol = solve_ivp(rhs, (0.0, duration_s), [0.0, e0, p0], method="Radau", t_eval=t, rtol=1e-8,
                    atol=[1e-9, 1.0, 1.0], max_step=1e-3)  # fmt: skip
    return sol.t, sol.y[2]


def _rest_line_pressure(rv, packed, cd_th, a_th, rho) -> float:
    from scipy.optimize import brentq

    from .fluid import orifice_flow

    p_set0 = rv.table_set_pressures_Pa[0]
    return brentq(
        lambda p: regulation_flow(p_set0 - p, packed) - orifice_flow(cd_th, a_th, p, rho, 1e3),
        0.0, p_set0 + 1.0,
    )  # fmt: skip
