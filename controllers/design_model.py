"""The linear design models of LQR: the plant with the valve regulating, or with a force actuator.

**Valve actuators** (commanded in current).

Linearising the full plant at rest puts the spool in its overlap: the lands
are closed and the current has no small-signal path to the strut (README).
The design model is therefore the reduced valve (:mod:`~suspension.reduced.valve`,
derived from the full model) linearised in its *regulating* regime, with the
spool at rest where it holds a typical pressure error ``e_typ`` (a land open,
past the overlap): its static pressure-flow law by the secant through
``e_typ`` instead of its slope at zero, and the spool's regulation as a
first-order lag ``tau_s`` of the error its position stands for (the
reduced spool linearised at that position:
:meth:`~suspension.reduced.valve.ReducedValveParams.regulation_time_constant_s`,
about 1 ms).

That *derived* model misses the full-valve car's describing functions by up to 81 %
(``python -m benchmarks.design_validation``): the overlap keeps the lands shut for part
of every cycle, so the real strut is stiffer and its regulation slower. The
*identified* model (:data:`IDENTIFIED_DEFAULT_CAR`, ``regulation="identified"`` in
:func:`design_model_for`) has the same structure with its six constants fitted to
those describing functions (:func:`controllers.design_validation.identify`); LQG and
preview design on it, LQR and H-infinity on the derived one (README, "Classical
control at its best").

States, in the road's frame so that the road velocity ``w`` is the only
disturbance (for ISO 8608 roads it is white, ``Gd(n) ~ n^-2``):

``[dI, e, dV_gas, s, v_b, d, v_w]`` = coil current less its static value (A),
the pressure error the spool's position balances (Pa), gas volume less static (m^3), travel
``z_b - z_w`` (m), body velocity (m/s), tyre deflection ``z_w - z_r``
(m, + extended), wheel velocity (m/s).

``dP = -K_g dV_gas + R_d (K_q e - A v_rel)`` (gas stiffness, laminar damper
resistance, valve flow), ``de/dt = (G dI - dP - e) / tau_s``,
``dV_gas/dt = -(K_q e - A v_rel)``, ``m_s dv_b/dt = A dP``,
``m_u dv_w/dt = -k_t d - c_t (v_w - w) - A dP``, ``dd/dt = v_w - w``.

**Force actuators** (commanded in force, :func:`force_design_model`): the
sealed strut (gas spring, laminar damper) with the actuator force ``F`` in
parallel, a first-order lag of the command; states ``[dF, s, v_b, d, v_w]``
(sealed, the gas volume follows the travel: ``dV_gas = A s``). An actuator
without a lag is designed for as a lag of half the control period (the
zero-order hold's delay), so that the measured actuator force stays a state.
:func:`design_model_for` picks the model by the actuator's command.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from suspension.reduced.valve import ReducedValveParams
from suspension.vehicle.corner import PlantParams
from suspension.vehicle.layout import pack_plant_params

STATES = ("dI", "e", "dV_gas", "travel", "v_body", "tyre_defl", "v_wheel")
FORCE_STATES = ("dF", "travel", "v_body", "tyre_defl", "v_wheel")
#: Measured outputs, in the order of :attr:`DesignModel.C`.
MEASURED = ("body_accel", "travel", "travel_rate", "pressure_dev", "actuator_dev")


@dataclass(frozen=True)
class DesignModel:
    """``dx/dt = A x + B du_cmd + G w``, ``y = C x`` (:data:`MEASURED`).

    ``du_cmd`` is the actuator's command less its rest value (A or N).
    """

    A: np.ndarray
    B: np.ndarray
    G: np.ndarray
    C: np.ndarray
    #: row of ``dP`` (strut pressure less static) as a function of the state
    dp_row: np.ndarray
    rest_command: float
    area_m2: float
    sprung_mass_kg: float
    tyre_stiffness_N_m: float
    states: tuple[str, ...] = STATES

    def index(self, state: str) -> int:
        """Index of a named state."""
        return self.states.index(state)

    def state_space(self) -> control.StateSpace:
        """The model as a named ``control.StateSpace`` (inputs: command, road velocity)."""
        return control.ss(
            self.A, np.hstack([self.B, self.G]), self.C, np.zeros((len(MEASURED), 2)),
            states=list(self.states), inputs=["command", "road_velocity"],
            outputs=list(MEASURED),
        )  # fmt: skip


def strut_small_signal(prm: PlantParams) -> tuple[float, float]:
    """``(K_g, R_d)``: the gas's ``-dp/dV`` (Pa/m^3) and the damper's laminar resistance (Pa s/m^3).

    The gas law linearised at the static pressure (the strut's own
    :meth:`~suspension.vehicle.strut.StrutParams.gas_stiffness_N_m`, over ``A^2``),
    and the orifice law's slope at zero flow, ``dQ/d(dp) = k / sqrt(dp_cr)``.
    """
    k_g = prm.strut.gas_stiffness_N_m(prm.static_pressure_Pa) / prm.strut.piston_area_m2**2
    k_d = (
        prm.strut.damper_discharge_coefficient
        * prm.strut.damper_area_m2
        * np.sqrt(2.0 / prm.valve.oil.density_kg_m3)
    )
    return k_g, np.sqrt(prm.strut.damper_transition_pressure_Pa) / k_d


def _with_quarter_car(
    prm: PlantParams, A: np.ndarray, B: np.ndarray, f_up: np.ndarray, dp: np.ndarray,
    rest_command: float, states: tuple[str, ...],
) -> DesignModel:  # fmt: skip
    """Complete a design model with the quarter car's rows and the measured outputs.

    ``A`` holds the actuator's and the strut's rows already; ``f_up`` is the
    force of strut and actuator on the body as a row over the states, ``dp``
    the strut pressure's. Fills the rows of travel ``s``, body velocity,
    tyre deflection ``d`` and wheel velocity (found by name in ``states``):
    ``m_s dv_b/dt = f_up``, ``m_u dv_w/dt = -k_t d - c_t (v_w - w) - f_up``.
    """
    m_s, m_u = prm.car.sprung_mass_kg, prm.car.unsprung_mass_kg
    k_t, c_t = prm.car.tyre_stiffness_N_m, prm.car.tyre_damping_N_s_m
    n = len(states)
    s, vb, d, vw = (states.index(k) for k in ("travel", "v_body", "tyre_defl", "v_wheel"))
    A[s, vb], A[s, vw] = 1.0, -1.0
    A[vb] = f_up / m_s
    A[d, vw] = 1.0
    A[vw] = -f_up / m_u
    A[vw, d] -= k_t / m_u
    A[vw, vw] -= c_t / m_u
    G = np.zeros((n, 1))
    G[d, 0] = -1.0
    G[vw, 0] = c_t / m_u
    eye = np.eye(n)
    C = np.vstack([f_up / m_s, eye[s], eye[vb] - eye[vw], dp, eye[0]])  # MEASURED, in order
    return DesignModel(A, B, G, C, dp, rest_command, prm.strut.piston_area_m2, m_s, k_t, states)


#: The pressure error at which the derived model takes the valve's secant flow gain, Pa.
E_TYP_PA = 0.3e6


def design_model(car: PlantParams | None = None, e_typ_Pa: float = E_TYP_PA, *,
                 flow_gain_m3_s_Pa: float | None = None,
                 regulation_time_constant_s: float | None = None,
                 damper_resistance_Pa_s_m3: float | None = None,
                 set_pressure_slope_Pa_A: float | None = None,
                 gas_stiffness_Pa_m3: float | None = None,
                 coil_time_constant_s: float | None = None) -> DesignModel:  # fmt: skip
    """Linearise the reduced plant in the valve's regulating regime (module docstring).

    The keyword-only parameters replace the derived ``K_q``, ``tau_s``, ``R_d``, ``G``,
    ``K_g`` and ``tau_c`` (each > 0 if given): a model identified from the nonlinear
    plant's describing functions (:mod:`controllers.design_validation`).
    """
    prm = car if car is not None else PlantParams()
    vp = pack_plant_params(prm)[0]
    rv = ReducedValveParams.from_full(prm)
    a = prm.strut.piston_area_m2
    p0 = prm.static_pressure_Pa
    k_g, r_d = strut_small_signal(prm)
    i0 = float(rv.current_for_pressure_A(p0))
    k_q = rv.flow_m3_s(e_typ_Pa, i0, vp) / e_typ_Pa
    g = rv.set_pressure_slope_Pa_A(i0)
    tau_c = rv.coil_time_constant_s
    tau_s = rv.regulation_time_constant_s(e_typ_Pa, i0, vp)
    given = {"flow_gain_m3_s_Pa": flow_gain_m3_s_Pa,
             "regulation_time_constant_s": regulation_time_constant_s,
             "damper_resistance_Pa_s_m3": damper_resistance_Pa_s_m3,
             "set_pressure_slope_Pa_A": set_pressure_slope_Pa_A,
             "gas_stiffness_Pa_m3": gas_stiffness_Pa_m3,
             "coil_time_constant_s": coil_time_constant_s}  # fmt: skip
    for name, val in given.items():
        if val is not None and not (np.isfinite(val) and val > 0):
            raise ValueError(f"{name} must be finite and > 0, got {val!r}")
    k_q = k_q if flow_gain_m3_s_Pa is None else float(flow_gain_m3_s_Pa)
    tau_s = tau_s if regulation_time_constant_s is None else float(regulation_time_constant_s)
    r_d = r_d if damper_resistance_Pa_s_m3 is None else float(damper_resistance_Pa_s_m3)
    g = g if set_pressure_slope_Pa_A is None else float(set_pressure_slope_Pa_A)
    k_g = k_g if gas_stiffness_Pa_m3 is None else float(gas_stiffness_Pa_m3)
    tau_c = tau_c if coil_time_constant_s is None else float(coil_time_constant_s)
    # dP as a row over the states [dI, e, dVg, s, vb, d, vw]; v_rel = vb - vw
    dp = np.array([0.0, r_d * k_q, -k_g, 0.0, -r_d * a, 0.0, r_d * a])
    A = np.zeros((7, 7))
    A[0, 0] = -1.0 / tau_c
    A[1] = -dp / tau_s
    A[1, 0] += g / tau_s
    A[1, 1] -= 1.0 / tau_s
    A[2] = [0.0, -k_q, 0.0, 0.0, a, 0.0, -a]
    B = np.zeros((7, 1))
    B[0, 0] = 1.0 / tau_c
    return _with_quarter_car(prm, A, B, a * dp, dp, i0, STATES)


def force_design_model(car: PlantParams | None, lag_s: float) -> DesignModel:
    """The sealed strut with a force actuator lagging its command by ``lag_s``, s (module doc)."""
    prm = car if car is not None else PlantParams()
    if not lag_s > 0:
        raise ValueError(f"lag_s must be > 0, got {lag_s}")
    a = prm.strut.piston_area_m2
    k_g, r_d = strut_small_signal(prm)
    # sealed: the gas volume follows the travel, dV_gas = A s. dP over [dF, s, vb, d, vw]:
    dp = np.array([0.0, -k_g * a, -r_d * a, 0.0, r_d * a])
    A = np.zeros((5, 5))
    A[0, 0] = -1.0 / lag_s
    B = np.zeros((5, 1))
    B[0, 0] = 1.0 / lag_s
    f_up = a * dp + np.eye(5)[0]  # strut plus actuator, on the body
    return _with_quarter_car(prm, A, B, f_up, dp, 0.0, FORCE_STATES)


#: The regulating model's constants identified on the default car
#: (``controllers.design_validation.identify()``; ``tests/test_design_validation.py``
#: re-identifies them).
IDENTIFIED_DEFAULT_CAR = {
    "flow_gain_m3_s_Pa": 3.177e-10, "regulation_time_constant_s": 0.03691,
    "damper_resistance_Pa_s_m3": 3.72e9, "gas_stiffness_Pa_m3": 7.031e10,
    "set_pressure_slope_Pa_A": 1.499e7, "coil_time_constant_s": 0.131,
}  # fmt: skip

#: The same constants fitted to the full-valve car's two-input H1 gains on the benchmark's
#: own excitation, ISO C at 20 m/s with 25 mA RMS of random current at the coil
#: (``controllers.random_identification.identify_random()``; ``regulation="random"`` in
#: :func:`controllers.design_choice.design_model_for`; ``tests/test_random_identification.py``
#: re-identifies them): within 4 % of the car's gains on all four paths at 0.5-10 Hz there.
RANDOM_IDENTIFIED_DEFAULT_CAR = {
    "flow_gain_m3_s_Pa": 1.718e-10, "regulation_time_constant_s": 0.02751,
    "damper_resistance_Pa_s_m3": 4.095e9, "gas_stiffness_Pa_m3": 3.831e10,
    "set_pressure_slope_Pa_A": 1.443e7, "coil_time_constant_s": 0.07775,
}  # fmt: skip
