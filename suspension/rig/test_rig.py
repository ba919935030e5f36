"""The paper's test rig (Fig. 9): pump, relief valve, load line and throttle.

A fixed-displacement pump delivers 12 L/min into the valve's supply chamber,
a relief valve set to 10.5 MPa limits the supply pressure, and the control
port feeds a hose to a variable throttle to tank (the paper's P7 node with
eqs. (9) and (20)). The rig state is the valve state followed by P7.

What makes the rig slow. A rigid, oil-filled load of a few hundred cm^3 would
let the valve settle in milliseconds (docs/model.md, "what the paper does not
give"). Here the load line is a flexible hose whose effective bulk modulus
(wall expansion in series with oil and entrained air) is far below the oil's,
charged by a pump limited to 12 L/min: that alone takes about 35 ms to charge
and then rings with the spool for about 190 ms. The coil's L/R
(``SolenoidParams.time_constant_s``) is what sets the paper's 310 ms; the
benchmark ``benchmarks/valve_validation.py`` measures each share by
switching the lags off one at a time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import auto

import numpy as np
from numba import njit

from suspension import _validate as v
from suspension._layout import ZeroBasedEnum
from suspension.fluid import effective_bulk_modulus, orifice_flow
from suspension.numerics.newton import newton_solve
from suspension.numerics.reference_solver import solve_stiff
from suspension.numerics.trajectory import Trajectory
from suspension.valve.current_profile import CurrentProfile
from suspension.valve.model import (
    N_VALVE_STATES,
    VP,
    VX,
    pack_valve_params,
    valve_rhs,
)
from suspension.valve.params import ValveParams, _is
from suspension.valve.steady_state import residual_weights, valve_state_scale
from suspension.valve.supply import SupplyParams, pump_delivery, relief_flow


@dataclass(frozen=True)
class RigParams:
    """Supply and load of the valve test rig (Fig. 9)."""

    supply: SupplyParams = field(default_factory=SupplyParams)
    # The throttle that loads the control port, not given: a 0.5 mm needle
    # opening takes about 0.9 L/min at 5 MPa, a levelling flow of a strut.
    throttle_diameter_m: float = 0.5e-3
    throttle_discharge_coefficient: float = 0.7
    # Load line: 2 m of 1/2" (12.7 mm bore) hose from valve block to throttle,
    # with fittings and the pressure transducer, about 0.3 L.
    line_volume_m3: float = 0.3e-3
    # Effective bulk modulus of the hose wall alone, not given: SAE 100R2 hoses
    # measure 0.2-0.7 GPa at working pressure; 0.3 GPa.
    hose_bulk_modulus_Pa: float = 0.3e9
    valve: ValveParams = field(default_factory=ValveParams.seed_paper)

    def __post_init__(self) -> None:
        v.check_dataclass(
            self,
            {
                "supply": (_is(SupplyParams),),
                "throttle_diameter_m": (v.non_negative,),
                "throttle_discharge_coefficient": (v.in_range, 0.0, 1.0, True),
                "line_volume_m3": (v.positive,),
                "hose_bulk_modulus_Pa": (v.positive,),
                "valve": (_is(ValveParams),),
            },
        )
        if self.supply.kind == "accumulator":
            raise ValueError(
                "RigParams.supply: the test rig is fed by a pump (fixed_pump or "
                "pressure_compensated); the accumulator circuit is modelled in the car only"
            )

    @classmethod
    def seed_paper(cls) -> RigParams:
        """The rig of the seed paper, Fig. 9, with the seed valve."""
        return cls()

    @property
    def throttle_area_m2(self) -> float:
        """Flow area of the throttle load, m^2."""
        return 0.25 * math.pi * self.throttle_diameter_m**2


class RX(ZeroBasedEnum):
    """Slots of the rig's parameter array (appended after the valve's)."""

    Q_PUMP = auto()
    P_CRACK = auto()
    RELIEF_GAIN = auto()
    A_THROTTLE = auto()
    CD_THROTTLE = auto()
    DPCR_THROTTLE = auto()
    V_LINE = auto()
    BETA_HOSE = auto()
    SUPPLY_KIND = auto()
    P_COMP = auto()
    COMP_BAND = auto()


#: Index of the load pressure P7 in the rig state.
P7 = N_VALVE_STATES
N_RIG_STATES = N_VALVE_STATES + 1


def pack_rig_params(rig: RigParams) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(valve_array, rig_array)`` for :func:`rig_rhs`."""
    r = np.empty(len(RX))
    r[RX.Q_PUMP] = rig.supply.pump_flow_m3_s
    r[RX.P_CRACK] = rig.supply.relief_cracking_pressure_Pa
    r[RX.RELIEF_GAIN] = rig.supply.relief_gain_m3_s_Pa
    r[RX.A_THROTTLE] = rig.throttle_area_m2
    r[RX.CD_THROTTLE] = rig.throttle_discharge_coefficient
    r[RX.DPCR_THROTTLE] = rig.valve.oil.dp_cr(
        rig.throttle_discharge_coefficient, max(rig.throttle_diameter_m, 1e-6)
    )
    r[RX.V_LINE] = rig.line_volume_m3
    r[RX.BETA_HOSE] = rig.hose_bulk_modulus_Pa
    r[RX.SUPPLY_KIND] = rig.supply.kind_code
    r[RX.P_COMP] = rig.supply.compensator_pressure_Pa
    r[RX.COMP_BAND] = rig.supply.compensator_band_Pa
    return pack_valve_params(rig.valve), r


@njit(cache=True)
def rig_relief_flow(p1_Pa: float, rp: np.ndarray) -> float:
    """Flow through the rig's relief valve, m^3/s."""
    return relief_flow(p1_Pa, rp[RX.P_CRACK], rp[RX.RELIEF_GAIN])


@njit(cache=True)
def throttle_flow(p7_Pa: float, vp: np.ndarray, rp: np.ndarray) -> float:
    """Flow through the throttle load to tank, m^3/s (eq. 9)."""
    return orifice_flow(
        rp[RX.CD_THROTTLE], rp[RX.A_THROTTLE], p7_Pa, vp[VP.RHO], rp[RX.DPCR_THROTTLE]
    )


@njit(cache=True)
def line_bulk_modulus(p7_Pa: float, vp: np.ndarray, rp: np.ndarray) -> float:
    """Effective bulk modulus of the load line: oil with air, in series with the hose wall, Pa."""
    b_oil = effective_bulk_modulus(p7_Pa, vp[VP.BETA], vp[VP.AIR], vp[VP.N_AIR])
    return 1.0 / (1.0 / b_oil + 1.0 / rp[RX.BETA_HOSE])


@njit(cache=True)
def rig_rhs(y: np.ndarray, i_cmd_A: float, vp: np.ndarray, rp: np.ndarray, dy: np.ndarray) -> None:
    """Time derivative of the rig state ``[valve state, P7]``.

    Eq. (14) closed with the pump and relief flows (departure 9 of docs/model.md), eq. (20)
    with the throttle of eq. (9):
    ``dP7/dt = beta_line(P7) / V_line (Q_c - Q_th)``.
    """
    q_supply = pump_delivery(y[VX.P1], rp[RX.Q_PUMP], int(rp[RX.SUPPLY_KIND]), rp[RX.P_COMP],
                             rp[RX.COMP_BAND], 1.0) - rig_relief_flow(y[VX.P1], rp)  # fmt: skip
    p7 = y[P7]
    q_c = valve_rhs(y[:N_VALVE_STATES], i_cmd_A, q_supply, p7, vp, dy[:N_VALVE_STATES])
    dy[P7] = line_bulk_modulus(p7, vp, rp) / rp[RX.V_LINE] * (q_c - throttle_flow(p7, vp, rp))


def rig_state_scale() -> np.ndarray:
    """Typical magnitude of each rig state (A, m, m/s, Pa): the valve's, then P7's."""
    return np.append(valve_state_scale(), 1e4)


RIG_SIGNAL_UNITS = {
    "current_cmd_A": "A",
    "current_A": "A",
    "poppet_lift_m": "m",
    "spool_displacement_m": "m",
    **{f"P{k}_Pa": "Pa" for k in range(1, 8)},
    "relief_flow_m3_s": "m^3/s",
    "throttle_flow_m3_s": "m^3/s",
}


class ValveTestRig:
    """The seed valve on the paper's test rig, solved with the reference solver.

    Parameters
    ----------
    params : RigParams, optional
        Rig and valve parameters; the seed paper's by default.
    """

    def __init__(self, params: RigParams | None = None) -> None:
        self.params = params if params is not None else RigParams.seed_paper()
        self._vp, self._rp = pack_rig_params(self.params)
        self.scale = rig_state_scale()

    def rhs(self, y: np.ndarray, current_A: float) -> np.ndarray:
        """``dy/dt`` of the rig at state ``y`` and coil command ``current_A``."""
        dy = np.empty(N_RIG_STATES)
        rig_rhs(y, current_A, self._vp, self._rp, dy)
        return dy

    def initial_guess(self) -> np.ndarray:
        """A state to start from: all at rest, tank pressure, poppet at its back stop."""
        y = np.zeros(N_RIG_STATES)
        y[VX.X_P] = self.params.valve.poppet.max_lift_m
        return y

    def rest_state(self, current_A: float = 0.0, settle_time_s: float = 1.0) -> np.ndarray:
        """State after holding ``current_A`` for ``settle_time_s`` from :meth:`initial_guess`."""
        self.params.valve.solenoid.check_current("current_A", current_A)
        y0 = self.initial_guess()
        y0[VX.I_SOL] = current_A
        traj = self.simulate(
            CurrentProfile((0.0,), (current_A,)), np.array([0.0, settle_time_s]), y0
        )
        return traj.final_state

    def simulate(
        self,
        profile: CurrentProfile,
        t_eval_s: np.ndarray,
        y0: np.ndarray | None = None,
        *,
        rtol: float = 1e-6,
    ) -> RigTrajectory:
        """Reference solve of the rig under a current profile.

        Parameters
        ----------
        profile : CurrentProfile
            Commanded coil current, within the solenoid's rated range.
        t_eval_s : ndarray
            Output times, s.
        y0 : ndarray, optional
            Initial state; :meth:`rest_state` at the profile's first current by default.
        rtol : float
            Relative tolerance of the stiff solver.
        """
        profile.check_rated(self.params.valve.solenoid)
        t_eval_s = np.asarray(t_eval_s, dtype=float)
        if y0 is None:
            y0 = self.rest_state(profile(t_eval_s[0]))

        def fun(t: float, y: np.ndarray) -> np.ndarray:
            return self.rhs(y, profile(t))

        states = solve_stiff(
            fun, y0, t_eval_s, self.scale, breakpoints=profile.breakpoints_s, rtol=rtol
        )
        return RigTrajectory.from_states(t_eval_s, states, profile, self._vp, self._rp)


@dataclass(frozen=True)
class RigTrajectory:
    """A rig solution: the raw states and the labelled signals derived from them."""

    states: np.ndarray
    trajectory: Trajectory

    @classmethod
    def from_states(
        cls,
        t: np.ndarray,
        states: np.ndarray,
        profile: CurrentProfile,
        vp: np.ndarray,
        rp: np.ndarray,
    ) -> RigTrajectory:
        sig = {
            "current_cmd_A": np.array([profile(tk) for tk in t]),
            "current_A": states[VX.I_SOL],
            "poppet_lift_m": states[VX.X_P],
            "spool_displacement_m": states[VX.X_S],
        }
        for k, slot in enumerate((VX.P1, VX.P2, VX.P3, VX.P4, VX.P5, VX.P6, P7), start=1):
            sig[f"P{k}_Pa"] = states[slot]
        sig["relief_flow_m3_s"] = np.array([rig_relief_flow(p, rp) for p in states[VX.P1]])
        sig["throttle_flow_m3_s"] = np.array([throttle_flow(p, vp, rp) for p in states[P7]])
        return cls(states, Trajectory(t, sig, dict(RIG_SIGNAL_UNITS)))

    @property
    def final_state(self) -> np.ndarray:
        """The state at the last output time."""
        return self.states[:, -1].copy()

    def __getitem__(self, name: str) -> np.ndarray:
        return self.trajectory[name]

    @property
    def time_s(self) -> np.ndarray:
        return self.trajectory.time_s


def steady_state(
    rig: ValveTestRig,
    current_A: float,
    y_guess: np.ndarray | None = None,
) -> np.ndarray:
    """The rig's equilibrium at a constant current, solved by Newton's method.

    Starts from :meth:`ValveTestRig.rest_state` (or ``y_guess``). At
    equilibrium every velocity is zero, so the friction bristles have relaxed
    (z = 0) and every chamber's net flow is zero. Converged means: every
    chamber's flow imbalance below 1e-10 of the pump flow, every net force
    below 1 uN, every rate of displacement below 1 nm/s.

    Raises
    ------
    RuntimeError
        If Newton's method does not converge.
    """
    y = rig.rest_state(current_A) if y_guess is None else np.asarray(y_guess, dtype=float).copy()
    w = _residual_weights(rig, y)
    return newton_solve(lambda u: rig.rhs(u, current_A) * w, y, rig.scale, what="rig steady_state")


def _residual_weights(rig: ValveTestRig, y: np.ndarray) -> np.ndarray:
    """Weights that turn the rig's dy/dt into the convergence units of :func:`steady_state`."""

    q_tol = 1e-10 * rig.params.supply.pump_flow_m3_s
    w = np.empty(N_RIG_STATES)
    w[:N_VALVE_STATES] = residual_weights(y[:N_VALVE_STATES], rig._vp, q_tol)
    w[P7] = rig.params.line_volume_m3 / line_bulk_modulus(y[P7], rig._vp, rig._rp) / q_tol
    return w
