"""Reduced-order valve: the full valve's main stage with its fast parts taken as instantaneous.

The full valve (:mod:`~suspension.valve.model`) has 13 states and modes of a
few microseconds. Seen from the strut it does four things, and this model
keeps exactly those (the equations are in :mod:`~suspension.reduced.plant`):

1. **Lag.** The coil current follows the command with the coil's time
   constant ``L/R`` (:class:`~suspension.valve.params.SolenoidParams`):
   ``dI/dt = (i_cmd - I) / tau``. The coil's 78 ms is what sets the valve's
   310 ms settling time.
2. **Dead zone and gain.** The pilot stage holds the pressure the valve
   keeps on a blocked port, ``p_set(I)``, tabulated from the full model's
   steady states at 33 currents from 0 to the rated current (Newton's
   method on the full right-hand side, control port blocked). The table
   keeps the dead zone and the non-zero pressure at zero current; it has no
   hysteresis in the current (the full model's 2.3 % in a slow current
   sweep, from the poppet's friction, is dropped: that friction enters only
   against the spool's draw, item 4).
3. **Pressure regulation.** The spool, massless, with incompressible end
   chambers, moves as fast as its end orifices pass oil under the pressure
   its spring, flow force and the control orifice leave unbalanced; its
   lands meter the flow (the full model's geometry, eqs. 10-12, and orifice
   laws, eqs. 1-9, called, not copied). Its 0.4 mm of overlap is what the
   flow has to wait for when it reverses: 10-50 ms on a road.
4. **The pilot's droop and stiction.** The oil the moving spool draws from,
   or pushes back into, the pilot chamber makes the poppet pass less or
   more, and the pilot pressure sags or rises against the spool. While the
   poppet slides, ``P2 = p_set - R Q_sp -+ f``: the droop ``R`` of the
   pilot's steady states with a flow drawn from P2, and the poppet's
   Coulomb friction over its seat area, ``f = F_c / A_seat`` (92 kPa). When
   the draw reverses the poppet sticks, its friction bristle deflecting
   (eq. 25's LuGre friction in its elastic range), and P2 follows the draw
   with the stiffer droop ``R_stuck`` of that presliding steady state until
   the friction is overcome on the other side: an elasto-plastic (play)
   hysteresis of width ``2 f / (R_stuck - R)`` in the draw, whose state is
   kept in the poppet's friction slot. This is what lets the full valve sit
   off its set pressure after a single event, the spool a little open.
   Both droops come from Newton solves of the full valve's pilot stage
   (:func:`~suspension.reduced.steady_state.pilot_pressure_with_draw`).

The supply is at its relief pressure (its sag when the pump saturates is
not followed) and the inflow is capped by what the pump gives less the
pilot's flow.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from suspension import _validate as v
from suspension import cache_dir
from suspension._artefacts import DamagedArtefactError, discard, read_sealed, write_sealed
from suspension.fluid import orifice_flow
from suspension.reduced.plant import pack_reduced_valve, set_pressure, spool_speed, spool_stage
from suspension.reduced.steady_state import pilot_pressure_with_draw
from suspension.rig.test_rig import line_bulk_modulus
from suspension.valve.model import VP, VX, flows
from suspension.valve.steady_state import valve_steady_state
from suspension.vehicle.corner import PlantParams
from suspension.vehicle.plant_model import Plant

#: Currents of the set-pressure table (fraction of the rated current).
N_TABLE = 33


@dataclass(frozen=True)
class ReducedValveParams:
    """Parameters of the reduced valve; :meth:`from_full` identifies them.

    The spool stage's geometry (lands, spring, end orifices, control
    orifice) is the full valve's: the kernel reads it from the same packed
    valve parameters as the full model.

    Attributes
    ----------
    coil_time_constant_s : float
        Coil ``L/R``, s.
    table_currents_A, table_set_pressures_Pa : tuple of float
        Set pressure on a blocked port against coil current (increasing).
    supply_pressure_Pa : float
        Supply pressure at rest (the relief valve's), Pa.
    max_inflow_m3_s : float
        Largest flow the valve can pass into the strut (pump less pilot), m^3/s.
    pilot_flow_m3_s : float
        Flow the pilot stage takes from the supply, m^3/s.
    pilot_droop_Pa_s_m3 : float
        Pilot pressure drop per unit of the spool's displacement flow while
        the poppet slides, Pa s/m^3.
    pilot_stuck_droop_Pa_s_m3 : float
        The same while the poppet is stuck (presliding), Pa s/m^3; larger.
    pilot_friction_Pa : float
        The poppet's Coulomb friction over its seat area, Pa.
    """

    coil_time_constant_s: float
    table_currents_A: tuple[float, ...]
    table_set_pressures_Pa: tuple[float, ...]
    supply_pressure_Pa: float
    max_inflow_m3_s: float
    pilot_flow_m3_s: float
    pilot_droop_Pa_s_m3: float
    pilot_stuck_droop_Pa_s_m3: float
    pilot_friction_Pa: float

    def __post_init__(self) -> None:
        for name in (
            "coil_time_constant_s",
            "supply_pressure_Pa",
            "max_inflow_m3_s",
            "pilot_droop_Pa_s_m3",
        ):
            v.positive(name, getattr(self, name))
        v.non_negative("pilot_flow_m3_s", self.pilot_flow_m3_s)
        v.non_negative("pilot_friction_Pa", self.pilot_friction_Pa)
        if not self.pilot_stuck_droop_Pa_s_m3 > self.pilot_droop_Pa_s_m3:
            raise ValueError(
                "pilot_stuck_droop_Pa_s_m3 must exceed pilot_droop_Pa_s_m3 "
                f"({self.pilot_droop_Pa_s_m3}), got {self.pilot_stuck_droop_Pa_s_m3}"
            )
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

    def static_spool_position_m(self, error_Pa: float, current_A: float, vp: np.ndarray) -> float:
        """Spool position at rest under a pressure error ``p_set - p_strut``, m.

        The root of ``s(x) = error`` (:func:`~suspension.reduced.plant.spool_stage`),
        ``s`` rising in ``x`` across the stroke. ``vp``: the full valve's
        packed parameters.
        """

        rv = self.pack()
        p_set = float(self.set_pressure_Pa(current_A))
        stroke = float(vp[VP.SP_STROKE])

        def f(x: float) -> float:
            return spool_stage(x, p_set, rv, vp)[1] - error_Pa

        if f(stroke) <= 0.0:
            return stroke
        if f(-stroke) >= 0.0:
            return -stroke
        return brentq(f, -stroke, stroke, xtol=1e-12)

    def flow_m3_s(self, error_Pa: float, current_A: float, vp: np.ndarray) -> float:
        """Steady flow into the strut at a pressure error ``p_set - p_strut``, m^3/s."""

        x = self.static_spool_position_m(error_Pa, current_A, vp)
        return float(spool_stage(x, float(self.set_pressure_Pa(current_A)), self.pack(), vp)[0])

    def regulation_time_constant_s(
        self, error_Pa: float, current_A: float, vp: np.ndarray
    ) -> float:
        """Time constant of the spool's regulation at rest under ``error_Pa``, s.

        Linearised at its static position ``x*`` with the poppet sliding:
        ``tau = A_s (R + r_l) / s'(x*)``, the spool's speed per unbalanced
        pascal at zero speed being ``1 / (A_s (R + r_l))``
        (:func:`~suspension.reduced.plant.spool_speed`; the spool's own
        friction aside). Used by the linear design model of LQR.
        """

        x = self.static_spool_position_m(error_Pa, current_A, vp)
        ds_dx = spool_stage(x, float(self.set_pressure_Pa(current_A)), self.pack(), vp)[3]
        r_l = vp[VP.SP_END_RL]
        return float(vp[VP.SP_AREA] * (self.pilot_droop_Pa_s_m3 + r_l) / ds_dx)

    def pack(self) -> np.ndarray:
        """The packed array of :mod:`~suspension.reduced.plant` (slots :class:`RV`)."""

        return pack_reduced_valve(self)

    @classmethod
    def from_full(cls, params=None) -> ReducedValveParams:
        """Identify the reduced valve from the full model of ``params`` (a PlantParams)."""

        return identify_reduced_valve(params if params is not None else PlantParams.default())


@functools.lru_cache(maxsize=8)
def identify_reduced_valve(params) -> ReducedValveParams:
    """Identify :class:`ReducedValveParams` from the full valve of ``params``.

    The set-pressure table from 33 steady states of the full valve on a
    blocked port (Newton's method), the supply and pilot flows at rest, and
    the pilot's droops from steady states of its pilot stage with a flow
    drawn (module docstring). A few seconds, so the result is kept on disk
    (:func:`suspension.cache_dir`, keyed by the sources and ``params``).
    """
    import hashlib
    import json

    key = hashlib.sha1(repr(params).encode()).hexdigest()[:16]
    path = cache_dir("reduced_valve", __name__) / f"{key}.json"
    try:  # sealed with a digest (suspension._artefacts): a damaged or edited file is rebuilt
        d = json.loads(read_sealed(path))
        for k in ("table_currents_A", "table_set_pressures_Pa"):
            d[k] = tuple(d[k])
        return ReducedValveParams(**d)
    except FileNotFoundError:
        pass
    except (DamagedArtefactError, ValueError, TypeError, KeyError, OSError) as e:
        discard(path, f"the reduced valve's identification {path} is unreadable ({e})")
    rv = _identify(params)
    write_sealed(path, json.dumps(dataclasses.asdict(rv)).encode())
    return rv


def _identify(params) -> ReducedValveParams:

    plant = Plant(params)
    eq = plant.equilibrium()
    vp = plant.vp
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
        xs = valve_steady_state(vp, params.supply, currents[k], None, x0)
        done[k] = xs
        set_p[k] = xs[VX.P3]
    q_pilot = _pilot_flow(vp, eq)
    nearest_static = int(np.argmin(np.abs(currents - eq.current_A)))
    r_slide, r_stuck = _pilot_droops(vp, params.supply, eq.current_A, done[nearest_static])
    return ReducedValveParams(
        coil_time_constant_s=params.valve.solenoid.time_constant_s,
        table_currents_A=tuple(currents),
        table_set_pressures_Pa=tuple(set_p),
        supply_pressure_Pa=float(eq.state[VX.P1]),
        max_inflow_m3_s=float(params.supply.pump_flow_m3_s - q_pilot),
        pilot_flow_m3_s=float(q_pilot),
        pilot_droop_Pa_s_m3=r_slide,
        pilot_stuck_droop_Pa_s_m3=r_stuck,
        pilot_friction_Pa=float(vp[VP.PO_FR_FC] / vp[VP.PO_SEAT_AREA]),
    )


def _pilot_droops(vp: np.ndarray, supply, current_A: float, x_near: np.ndarray):
    """``(R, R_stuck)``: ``-dP2/dQ_draw`` of the pilot stage, poppet sliding and stuck, Pa s/m^3.

    Central differences of :func:`~suspension.reduced.steady_state.pilot_pressure_with_draw`
    about the blocked-port steady state at ``current_A`` (the static current).
    """

    x_block = valve_steady_state(vp, supply, current_A, None, x_near)
    dq = 2e-8  # m^3/s: a spool speed of 0.25 mm/s, inside the presliding range
    out = []
    for poppet in ("sliding", "presliding"):
        p_minus = pilot_pressure_with_draw(vp, supply, current_A, -dq, x_block, poppet=poppet)
        p_plus = pilot_pressure_with_draw(vp, supply, current_A, dq, x_block, poppet=poppet)
        out.append(float((p_minus - p_plus) / (2 * dq)))
    return out[0], out[1]


def _pilot_flow(vp: np.ndarray, eq) -> float:
    """Flow the pilot stage takes from the pump at rest (through the return orifice), m^3/s."""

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

    The same experiment as :func:`~suspension.rig.experiments.step_response`
    (0 -> ``current_A`` at ``t_step_s``), with the line and throttle of the
    rig (eq. 20 with the throttle of eq. 9) fed by the reduced valve:
    ``dP7/dt = beta_line / V_line (Q(x) - Q_th(P7))``, the spool moving as in
    :func:`~suspension.reduced.plant.spool_speed` under
    ``p_set(I) - P7 - s(x)``.
    """
    from scipy.integrate import solve_ivp

    rp, vp = rig._rp, rig._vp
    pr = rig.params
    packed = rv.pack()
    a_th = pr.throttle_area_m2
    cd_th = pr.throttle_discharge_coefficient
    rho = float(vp[VP.RHO])

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        i_cmd = current_A if t >= t_step_s else 0.0
        i_sol, x, p7 = y
        p_set = set_pressure(i_sol, packed)
        q, s, _, _, _ = spool_stage(x, p_set, packed, vp)
        q_th = orifice_flow(cd_th, a_th, p7, rho, 1e3)
        dp7 = line_bulk_modulus(p7, vp, rp) / pr.line_volume_m3 * (q - q_th)
        vx = spool_speed(p_set - p7 - s, 0.0, packed, vp)[0]  # the play centred: a monotone step
        return np.array([(i_cmd - i_sol) / rv.coil_time_constant_s, vx, dp7])

    t = np.arange(0.0, duration_s + 0.5 * sample_step_s, sample_step_s)
    x0, p0 = _rest_on_the_rig(rv, packed, vp, cd_th, a_th, rho)
    sol = solve_ivp(rhs, (0.0, duration_s), [0.0, x0, p0], method="Radau", t_eval=t, rtol=1e-8,
                    atol=[1e-9, 1e-10, 1.0], max_step=1e-3)  # fmt: skip
    return sol.t, sol.y[2]


def _rest_on_the_rig(rv, packed, vp, cd_th, a_th, rho) -> tuple[float, float]:
    """Spool position and line pressure at rest at zero current: the lands feed the throttle."""

    p_set0 = rv.table_set_pressures_Pa[0]

    def flow_gap(p: float) -> float:
        x = rv.static_spool_position_m(p_set0 - p, 0.0, vp)
        q = spool_stage(x, p_set0, packed, vp)[0]
        return q - orifice_flow(cd_th, a_th, p, rho, 1e3)

    p0 = brentq(flow_gap, 0.0, p_set0 + 1.0)
    return rv.static_spool_position_m(p_set0 - p0, 0.0, vp), p0
