"""What the reduced valve is identified from: the full valve's steady flow and pilot droop.

Used to identify the reduced valve (:mod:`~suspension.reduced.valve`), over the
valve's own steady state (:mod:`suspension.valve.steady_state`): the steady flow
it passes into a load held at a given pressure, and the pilot pressure's droop
when the moving spool draws from the pilot chamber.
"""

from __future__ import annotations

import numpy as np

from suspension.numerics.newton import newton_solve
from suspension.valve.model import VX, bulk_modulus, flows, volumes
from suspension.valve.steady_state import (
    FLOW_TOL_M3_S,
    residual_weights,
    valve_rates,
    valve_steady_state,
)
from suspension.valve.supply import SupplyParams


def valve_flow_curve(
    vp: np.ndarray, supply: SupplyParams, current_A: float, p_load_Pa: np.ndarray, x0: np.ndarray
) -> np.ndarray:
    """Steady flow into a load held at each of ``p_load_Pa``, m^3/s (positive into the load).

    The loads are solved in order of their distance from the blocked-port
    pressure, each from the nearest solved one.
    """
    p_load_Pa = np.asarray(p_load_Pa, dtype=float)
    x_blocked = valve_steady_state(vp, supply, current_A, None, x0)
    q = np.empty(p_load_Pa.size)
    for side in (p_load_Pa >= x_blocked[VX.P3], p_load_Pa < x_blocked[VX.P3]):
        idx = np.flatnonzero(side)
        idx = idx[np.argsort(np.abs(p_load_Pa[idx] - x_blocked[VX.P3]))]
        x = x_blocked
        for k in idx:
            x = valve_steady_state(vp, supply, current_A, p_load_Pa[k], x)
            q[k] = valve_rates(x, current_A, p_load_Pa[k], vp, supply)[1]
    return q


def pilot_pressure_with_draw(
    vp: np.ndarray,
    supply: SupplyParams,
    current_A: float,
    q_draw_m3_s: float,
    x_block: np.ndarray,
    *,
    poppet: str = "sliding",
) -> float:
    """Pilot pressure P2, Pa, with ``q_draw_m3_s`` drawn from the pilot chamber instead of Q_p.

    The pilot stage (poppet, supply, pilot and downstream chambers) at rest
    about the blocked-port steady state ``x_block`` while something (the
    moving spool, through the pilot orifice) takes ``q_draw_m3_s`` from P2;
    the spool and its chambers are held. ``poppet="sliding"``: the poppet
    finds its new lift with its friction unchanged (the slope of P2 against
    the draw is the pilot's droop while the poppet slides);
    ``"presliding"``: the poppet is stuck, its friction bristle deflecting
    with it (eq. 25's LuGre friction in its elastic range).
    """
    if poppet not in ("sliding", "presliding"):
        raise ValueError(f"poppet must be 'sliding' or 'presliding', got {poppet!r}")
    idx = [VX.X_P, VX.V_P, VX.P1, VX.P2, VX.P6]
    w = residual_weights(x_block, vp, FLOW_TOL_M3_S)[idx]

    def residual(u: np.ndarray) -> np.ndarray:
        x = x_block.copy()
        x[idx] = u
        if poppet == "presliding":
            x[VX.Z_P] = x_block[VX.Z_P] + (x[VX.X_P] - x_block[VX.X_P])
        dx, _ = valve_rates(x, current_A, None, vp, supply)
        q_p = flows(x, x[VX.P3], vp)[4]  # what the pilot orifice passed: replaced by the draw
        dx[VX.P2] += bulk_modulus(x[VX.P2], vp) / volumes(x, vp)[1] * (q_p - q_draw_m3_s)
        return dx[idx] * w

    scale = np.array([1e-6, 1e-3, 1e4, 1e4, 1e4])
    u = newton_solve(residual, x_block[idx].copy(), scale, what="pilot stage with a draw")
    return float(u[3])
