"""Steady states of the full valve with a prescribed load pressure (Newton's method).

Used to identify the reduced valve (:mod:`~suspension.reduced.valve`): the
pressure the valve holds on a blocked port, the steady flow it passes into a
load held at a given pressure, and the pilot pressure's droop when the
moving spool draws from the pilot chamber.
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
    flows,
    valve_rhs,
    volumes,
)
from suspension.valve.supply import relief_flow
from suspension.vehicle.plant import PP

_FLOW_TOL_M3_S = 1e-12


def _weights(x: np.ndarray, vp: np.ndarray) -> np.ndarray:
    """Residual weights: 1 = 1e-12 m^3/s of imbalance, 1 uN of force, 1 nm/s of rate."""
    w = np.empty(N_VALVE_STATES)
    w[[VX.I_SOL, VX.X_P, VX.X_S, VX.Z_P, VX.Z_S]] = 1e9
    w[VX.V_P] = vp[VP.PO_MASS] / 1e-6
    w[VX.V_S] = vp[VP.SP_MASS] / 1e-6
    vol = np.empty(6)
    chamber_volumes(x, vp, vol)
    for k, slot in enumerate((VX.P1, VX.P2, VX.P3, VX.P4, VX.P5, VX.P6)):
        w[slot] = vol[k] / bulk_modulus(x[slot], vp) / _FLOW_TOL_M3_S
    return w


def _rates(x: np.ndarray, i_A: float, p_load: float | None, vp: np.ndarray, pp: np.ndarray):
    dx = np.empty(N_VALVE_STATES)
    q_supply = pp[PP.Q_PUMP] - relief_flow(x[VX.P1], pp[PP.P_CRACK], pp[PP.RELIEF_GAIN])
    q_c = valve_rhs(x, i_A, q_supply, x[VX.P3] if p_load is None else p_load, vp, dx)
    return dx, q_c


def valve_steady_state(
    vp: np.ndarray, pp: np.ndarray, current_A: float, p_load_Pa: float | None, x0: np.ndarray
) -> np.ndarray:
    """The valve's 13 states at rest at ``current_A`` with the load at ``p_load_Pa``.

    ``p_load_Pa=None`` blocks the control port (no flow).
    """
    scale = np.array([0.01, 1e-6, 1e-3, 1e-7, 1e-6, 1e-3, 1e-7] + [1e4] * 6)
    w = _weights(x0, vp)
    return newton_solve(
        lambda x: _rates(x, current_A, p_load_Pa, vp, pp)[0] * w,
        np.array(x0, dtype=float), scale, what="valve steady state",
    )  # fmt: skip


def valve_flow_curve(
    vp: np.ndarray, pp: np.ndarray, current_A: float, p_load_Pa: np.ndarray, x0: np.ndarray
) -> np.ndarray:
    """Steady flow into a load held at each of ``p_load_Pa``, m^3/s (positive into the load).

    The loads are solved in order of their distance from the blocked-port
    pressure, each from the nearest solved one.
    """
    p_load_Pa = np.asarray(p_load_Pa, dtype=float)
    x_blocked = valve_steady_state(vp, pp, current_A, None, x0)
    q = np.empty(p_load_Pa.size)
    for side in (p_load_Pa >= x_blocked[VX.P3], p_load_Pa < x_blocked[VX.P3]):
        idx = np.flatnonzero(side)
        idx = idx[np.argsort(np.abs(p_load_Pa[idx] - x_blocked[VX.P3]))]
        x = x_blocked
        for k in idx:
            x = valve_steady_state(vp, pp, current_A, p_load_Pa[k], x)
            q[k] = _rates(x, current_A, p_load_Pa[k], vp, pp)[1]
    return q


def pilot_pressure_with_draw(
    vp: np.ndarray,
    pp: np.ndarray,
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
    w = _weights(x_block, vp)[idx]

    def residual(u: np.ndarray) -> np.ndarray:
        x = x_block.copy()
        x[idx] = u
        if poppet == "presliding":
            x[VX.Z_P] = x_block[VX.Z_P] + (x[VX.X_P] - x_block[VX.X_P])
        dx, _ = _rates(x, current_A, None, vp, pp)
        q_p = flows(x, x[VX.P3], vp)[4]  # what the pilot orifice passed: replaced by the draw
        dx[VX.P2] += bulk_modulus(x[VX.P2], vp) / volumes(x, vp)[1] * (q_p - q_draw_m3_s)
        return dx[idx] * w

    scale = np.array([1e-6, 1e-3, 1e4, 1e4, 1e4])
    u = newton_solve(residual, x_block[idx].copy(), scale, what="pilot stage with a draw")
    return float(u[3])
