"""The valve's own steady state: at rest at a constant current, its load held or blocked.

The valve alone, between its supply (pump and relief, eq. 14) and a load whose
pressure is prescribed (or a blocked control port): what the test rig, the car's
equilibrium and the reduced valve's identification all start from. Also the
valve states' typical sizes, the scale of every Newton solve and difference step
over them.
"""

from __future__ import annotations

import numpy as np

from suspension.numerics.newton import newton_solve
from suspension.valve.model import (
    N_VALVE_STATES,
    VP,
    VX,
    bulk_modulus,
    chamber_volumes,
    valve_rhs,
)
from suspension.valve.supply import SupplyParams

#: Flow imbalance that counts as zero in a valve steady state, m^3/s.
FLOW_TOL_M3_S = 1e-12


def valve_state_scale() -> np.ndarray:
    """Typical magnitude of each valve state (:class:`~suspension.valve.model.VX`): A, m, m/s, Pa.

    The scale of Newton steps and finite differences over the valve's states,
    not their ranges: 10 mA, 1 um, 0.1 mm/s, a nanometre of friction bristle, 10 kPa.
    """
    s = np.empty(N_VALVE_STATES)
    s[VX.I_SOL] = 1e-2
    s[VX.X_P] = 1e-6
    s[VX.X_S] = 1e-6
    s[VX.V_P] = 1e-4
    s[VX.V_S] = 1e-4
    s[VX.Z_P] = 1e-9
    s[VX.Z_S] = 1e-9
    s[VX.P1 : VX.P6 + 1] = 1e4
    return s


def residual_weights(x: np.ndarray, vp: np.ndarray, flow_tol_m3_s: float) -> np.ndarray:
    """Weights that turn the valve's ``dx/dt`` into convergence units (1 = converged).

    1 nm/s of displacement rate and 1 nA/s of current, 1 uN of net force on the
    poppet and the spool, ``flow_tol_m3_s`` of flow imbalance in each chamber
    (eq. 20's ``V / beta dP/dt``).
    """
    w = np.empty(N_VALVE_STATES)
    w[[VX.I_SOL, VX.X_P, VX.X_S, VX.Z_P, VX.Z_S]] = 1e9
    w[VX.V_P] = vp[VP.PO_MASS] / 1e-6
    w[VX.V_S] = vp[VP.SP_MASS] / 1e-6
    vol = np.empty(6)
    chamber_volumes(x, vp, vol)
    for k, slot in enumerate((VX.P1, VX.P2, VX.P3, VX.P4, VX.P5, VX.P6)):
        w[slot] = vol[k] / bulk_modulus(x[slot], vp) / flow_tol_m3_s
    return w


def valve_rates(
    x: np.ndarray, current_A: float, p_load_Pa: float | None, vp: np.ndarray, supply: SupplyParams
) -> tuple[np.ndarray, float]:
    """``(dx/dt, Q_c)`` of the valve fed by ``supply`` with its load at ``p_load_Pa``.

    ``p_load_Pa=None`` blocks the control port (the load is the control chamber
    itself: no flow through the control orifice).
    """
    dx = np.empty(N_VALVE_STATES)
    q_supply = supply.net_flow_m3_s(x[VX.P1])
    q_c = valve_rhs(x, current_A, q_supply, x[VX.P3] if p_load_Pa is None else p_load_Pa, vp, dx)
    return dx, q_c


def valve_steady_state(
    vp: np.ndarray,
    supply: SupplyParams,
    current_A: float,
    p_load_Pa: float | None,
    x0: np.ndarray,
) -> np.ndarray:
    """The valve's 13 states at rest at ``current_A`` with the load at ``p_load_Pa``.

    Newton's method from ``x0`` (a nearby rest state). At rest every velocity is
    zero, so the friction bristles have relaxed and every chamber's net flow is
    zero (eqs. 16-25 with ``d/dt = 0``). ``p_load_Pa=None`` blocks the control
    port: the pressure the valve holds with no flow. An accumulator circuit, which has no
    steady state of its own, is solved at its rest (:meth:`SupplyParams.at_rest`).

    Raises
    ------
    RuntimeError
        If Newton's method does not converge from ``x0``.
    """
    w = residual_weights(x0, vp, FLOW_TOL_M3_S)
    scale = np.array([0.01, 1e-6, 1e-3, 1e-7, 1e-6, 1e-3, 1e-7] + [1e4] * 6)
    return newton_solve(
        lambda x: valve_rates(x, current_A, p_load_Pa, vp, supply.at_rest())[0] * w,
        np.array(x0, dtype=float), scale, what="valve steady state",
    )  # fmt: skip
