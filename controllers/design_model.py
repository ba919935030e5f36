"""The linear design model of LQR and H-infinity: the plant with the valve regulating.

Linearising the full plant at rest puts the spool in its overlap: the lands
are closed and the current has no small-signal path to the strut (README).
The design model is therefore the reduced valve (:mod:`~suspension.reduced_valve`,
derived from the full model) linearised in its *regulating* regime, with the
spool at rest where it holds a typical pressure error ``e_typ`` (a land open,
past the overlap): its static pressure-flow law by the secant through
``e_typ`` instead of its slope at zero, and the spool's regulation as a
first-order lag ``tau_s`` of the error its position stands for (the
reduced spool linearised at that position:
:meth:`~suspension.reduced_valve.ReducedValveParams.regulation_time_constant_s`,
about 1 ms).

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
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from suspension.fluid import P_ATM_PA
from suspension.plant_model import Plant
from suspension.reduced_valve import ReducedValveParams

STATES = ("dI", "e", "dV_gas", "travel", "v_body", "tyre_defl", "v_wheel")
#: Measured outputs, in the order of :attr:`DesignModel.C`.
MEASURED = ("body_accel", "travel", "travel_rate", "pressure_dev", "coil_current_dev")


@dataclass(frozen=True)
class DesignModel:
    """``dx/dt = A x + B dI_cmd + G w``, ``y = C x`` (:data:`MEASURED`)."""

    A: np.ndarray
    B: np.ndarray
    G: np.ndarray
    C: np.ndarray
    #: row of ``dP`` (strut pressure less static) as a function of the state
    dp_row: np.ndarray
    static_current_A: float
    area_m2: float
    sprung_mass_kg: float
    tyre_stiffness_N_m: float

    def state_space(self) -> control.StateSpace:
        """The model as a named ``control.StateSpace`` (inputs: current, road velocity)."""
        return control.ss(
            self.A, np.hstack([self.B, self.G]), self.C, np.zeros((len(MEASURED), 2)),
            states=list(STATES), inputs=["current", "road_velocity"], outputs=list(MEASURED),
        )  # fmt: skip


def design_model(plant: Plant | None = None, e_typ_Pa: float = 0.3e6) -> DesignModel:
    """Linearise the reduced plant in the valve's regulating regime (module docstring)."""
    plant = plant if plant is not None else Plant()
    prm = plant.params
    rv = ReducedValveParams.from_full(prm)
    a = prm.strut.piston_area_m2
    m_s, m_u = prm.car.sprung_mass_kg, prm.car.unsprung_mass_kg
    k_t, c_t = prm.car.tyre_stiffness_N_m, prm.car.tyre_damping_N_s_m
    p0 = prm.static_pressure_Pa
    v_g0 = prm.strut.gas_volume_at(p0)
    k_g = prm.strut.gas_polytropic_index * (p0 + P_ATM_PA) / v_g0  # -dp/dV
    # damper: laminar slope of the orifice law at zero flow, dQ/d(dp) = k / sqrt(dp_cr)
    k_d = (
        prm.strut.damper_discharge_coefficient
        * prm.strut.damper_area_m2
        * np.sqrt(2.0 / prm.valve.oil.density_kg_m3)
    )
    r_d = np.sqrt(prm.strut.damper_transition_pressure_Pa) / k_d
    i0 = float(rv.current_for_pressure_A(p0))
    k_q = rv.flow_m3_s(e_typ_Pa, i0, plant.vp) / e_typ_Pa
    g = rv.set_pressure_slope_Pa_A(i0)
    tau_c = rv.coil_time_constant_s
    tau_s = rv.regulation_time_constant_s(e_typ_Pa, i0, plant.vp)
    # dP as a row over the states [dI, e, dVg, s, vb, d, vw]; v_rel = vb - vw
    dp = np.array([0.0, r_d * k_q, -k_g, 0.0, -r_d * a, 0.0, r_d * a])
    A = np.zeros((7, 7))
    A[0, 0] = -1.0 / tau_c
    A[1] = -dp / tau_s
    A[1, 0] += g / tau_s
    A[1, 1] -= 1.0 / tau_s
    A[2] = [0.0, -k_q, 0.0, 0.0, a, 0.0, -a]
    A[3, 4], A[3, 6] = 1.0, -1.0
    A[4] = a * dp / m_s
    A[5, 6] = 1.0
    A[6] = -a * dp / m_u
    A[6, 5] -= k_t / m_u
    A[6, 6] -= c_t / m_u
    B = np.zeros((7, 1))
    B[0, 0] = 1.0 / tau_c
    G = np.zeros((7, 1))
    G[5, 0] = -1.0
    G[6, 0] = c_t / m_u
    C = np.vstack([
        a * dp / m_s,  # body acceleration
        [0, 0, 0, 1, 0, 0, 0],  # travel
        [0, 0, 0, 0, 1, 0, -1],  # travel rate
        dp,  # pressure deviation
        [1, 0, 0, 0, 0, 0, 0],  # coil current deviation
    ])  # fmt: skip
    return DesignModel(A, B, G, C, dp, i0, a, m_s, k_t)
