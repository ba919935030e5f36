"""Hydraulic building blocks: the orifice law and the oil's compressibility.

All functions here are compiled with numba and take plain floats, so the
valve's right-hand side can call them from the reference solver and from a
compiled integrator alike. Pressures are gauge pressures in Pa (tank = 0),
flows are volumetric in m^3/s.
"""

from __future__ import annotations

import math

from numba import njit

#: Standard atmospheric pressure, Pa. Gauge pressure + this = absolute pressure.
P_ATM_PA = 101_325.0


@njit(cache=True, inline="always")
def smooth_pos(x: float, eps: float) -> float:
    """Smooth ``max(x, 0)``: ``(x + sqrt(x^2 + eps^2)) / 2``.

    Differs from ``max(x, 0)`` by at most ``eps / 2`` (at ``x = 0``) and is
    infinitely differentiable, which keeps implicit solvers' Newton
    iterations from stalling on a kink.
    """
    return 0.5 * (x + math.sqrt(x * x + eps * eps))


@njit(cache=True, inline="always")
def smooth_abs(x: float, eps: float) -> float:
    """Smooth ``|x|``: ``sqrt(x^2 + eps^2)``."""
    return math.sqrt(x * x + eps * eps)


@njit(cache=True)
def orifice_flow(cd: float, area_m2: float, dp_Pa: float, rho: float, dp_cr_Pa: float) -> float:
    """Flow through a sharp-edged orifice, turbulent with a laminar core.

    Implements the orifice equations (1)-(9) of the seed paper, corrected as in
    departure 1 of docs/model.md: the sign of the pressure drop multiplies the root instead of
    standing inside it, so that reverse flow is reverse and never imaginary,

    ``Q = Cd A sqrt(2/rho) dp / (dp^2 + dp_cr^2)^(1/4)``.

    For ``|dp| >> dp_cr`` this is ``Cd A sign(dp) sqrt(2 |dp| / rho)``; below
    ``dp_cr`` it is linear in ``dp`` (laminar), so ``dQ/d(dp)`` stays finite at
    zero pressure drop (the form of Simscape Fluids' orifice blocks).

    Parameters
    ----------
    cd : float
        Discharge coefficient, dimensionless.
    area_m2 : float
        Flow area, m^2 (>= 0).
    dp_Pa : float
        Upstream minus downstream pressure, Pa; negative means reverse flow.
    rho : float
        Oil density, kg/m^3.
    dp_cr_Pa : float
        Laminar-turbulent transition pressure drop, Pa (> 0).

    Returns
    -------
    float
        Volumetric flow from upstream to downstream, m^3/s.
    """
    # (.)^(1/4) as two square roots: several times faster than pow in the hot loop
    s = dp_Pa * dp_Pa + dp_cr_Pa * dp_cr_Pa
    return cd * area_m2 * math.sqrt(2.0 / rho) * dp_Pa / math.sqrt(math.sqrt(s))


@njit(cache=True)
def effective_bulk_modulus(
    p_Pa: float, beta_oil_Pa: float, air_fraction: float, polytropic_index: float
) -> float:
    """Bulk modulus of oil with entrained air, Pa.

    This is the project's rule for pressures below tank (docs/model.md): free
    air entrained in the oil, a volume fraction ``air_fraction`` at atmospheric
    pressure, is compressed polytropically. With ``theta = a (p_atm / p_abs)^(1/n)`` the effective
    bulk modulus is

    ``beta_eff = beta_oil (1 + theta) / (1 + theta beta_oil / (n p_abs))``.

    At working pressures it is close to ``beta_oil``; towards zero absolute
    pressure it falls to zero, so a chamber that is emptied faster than it is
    fed stays at a small positive absolute pressure (the air expands) instead
    of going to minus hundreds of bar. The absolute pressure is floored
    smoothly at 1 kPa so the formula never divides by zero.

    Parameters
    ----------
    p_Pa : float
        Gauge pressure, Pa.
    beta_oil_Pa : float
        Bulk modulus of air-free oil, Pa (Table 1: 1.8e9 Pa).
    air_fraction : float
        Volume fraction of free air at atmospheric pressure, dimensionless.
    polytropic_index : float
        Polytropic exponent of the air, dimensionless (1 isothermal, 1.4 adiabatic).
    """
    p_abs = 1.0e3 + smooth_pos(p_Pa + P_ATM_PA - 1.0e3, 1.0e3)
    if air_fraction <= 0.0:
        return beta_oil_Pa
    theta = air_fraction * (P_ATM_PA / p_abs) ** (1.0 / polytropic_index)
    return beta_oil_Pa * (1.0 + theta) / (1.0 + theta * beta_oil_Pa / (polytropic_index * p_abs))


def transition_pressure(
    cd: float, hydraulic_diameter_m: float, rho: float, nu_m2_s: float, re_cr: float
) -> float:
    """Laminar-turbulent transition pressure drop of an orifice, Pa.

    ``dp_cr = rho/2 (Re_cr nu / (Cd D_h))^2``: the pressure drop at which the
    turbulent orifice law gives the critical Reynolds number in a bore of
    hydraulic diameter ``D_h`` (the Simscape convention).
    """
    return 0.5 * rho * (re_cr * nu_m2_s / (cd * hydraulic_diameter_m)) ** 2


@njit(cache=True, inline="always")
def smooth_pos_slope(x: float, eps: float) -> float:
    """``d smooth_pos(x, eps) / dx``."""
    return 0.5 * (1.0 + x / math.sqrt(x * x + eps * eps))


@njit(cache=True)
def orifice_flow_partials(
    cd: float, area_m2: float, dp_Pa: float, rho: float, dp_cr_Pa: float
) -> tuple[float, float]:
    """Partial derivatives of :func:`orifice_flow`: ``(dQ/d(dp), dQ/dA)``.

    ``dQ/d(dp) = Cd A sqrt(2/rho) (dp^2/2 + dp_cr^2) / (dp^2 + dp_cr^2)^(5/4)``,
    ``dQ/dA = Cd sqrt(2/rho) dp / (dp^2 + dp_cr^2)^(1/4)``.
    """
    k = cd * math.sqrt(2.0 / rho)
    s = dp_Pa * dp_Pa + dp_cr_Pa * dp_cr_Pa
    s_quarter = math.sqrt(math.sqrt(s))
    return (
        k * area_m2 * (0.5 * dp_Pa * dp_Pa + dp_cr_Pa * dp_cr_Pa) / (s * s_quarter),
        k * dp_Pa / s_quarter,
    )


@njit(cache=True)
def effective_bulk_modulus_and_slope(
    p_Pa: float, beta_oil_Pa: float, air_fraction: float, polytropic_index: float
) -> tuple[float, float]:
    """:func:`effective_bulk_modulus` and :func:`effective_bulk_modulus_slope` at once.

    One power instead of two, for the Jacobian (Pa, dimensionless).
    """
    x = p_Pa + P_ATM_PA - 1.0e3
    p_abs = 1.0e3 + smooth_pos(x, 1.0e3)
    if air_fraction <= 0.0:
        return beta_oil_Pa, 0.0
    n = polytropic_index
    theta = air_fraction * (P_ATM_PA / p_abs) ** (1.0 / n)
    num = 1.0 + theta
    den = 1.0 + theta * beta_oil_Pa / (n * p_abs)
    dtheta = -theta / (n * p_abs)
    dden = beta_oil_Pa / n * (dtheta / p_abs - theta / (p_abs * p_abs))
    slope = beta_oil_Pa * (dtheta * den - num * dden) / (den * den) * smooth_pos_slope(x, 1.0e3)
    return beta_oil_Pa * num / den, slope


@njit(cache=True)
def effective_bulk_modulus_slope(
    p_Pa: float, beta_oil_Pa: float, air_fraction: float, polytropic_index: float
) -> float:
    """``d beta_eff / d p`` of :func:`effective_bulk_modulus`, dimensionless."""
    if air_fraction <= 0.0:
        return 0.0
    x = p_Pa + P_ATM_PA - 1.0e3
    p_abs = 1.0e3 + smooth_pos(x, 1.0e3)
    dpabs = smooth_pos_slope(x, 1.0e3)
    n = polytropic_index
    theta = air_fraction * (P_ATM_PA / p_abs) ** (1.0 / n)
    dtheta = -theta / (n * p_abs)
    num = 1.0 + theta
    den = 1.0 + theta * beta_oil_Pa / (n * p_abs)
    dden = beta_oil_Pa / n * (dtheta / p_abs - theta / (p_abs * p_abs))
    return beta_oil_Pa * (dtheta * den - num * dden) / (den * den) * dpabs


@njit(cache=True)
def orifice_pressure_drop(q_m3_s: float, k: float, dp_cr_Pa: float) -> tuple[float, float]:
    """Pressure drop that drives ``q_m3_s`` through an orifice, and its slope ``d dp / dQ``.

    The exact inverse of :func:`~suspension.fluid.orifice_flow` with
    ``k = Cd A sqrt(2 / rho)``: with ``D = dp^2``,
    ``Q = k dp / (D + c^2)^(1/4)`` gives ``k^4 D^2 - Q^4 D - Q^4 c^2 = 0``,
    whose positive root is taken. Returns ``(dp_Pa, ddp_dQ_Pa_s_m3)``.
    """
    c = dp_cr_Pa
    q2 = (q_m3_s / k) ** 2
    q4 = q2 * q2
    d = 0.5 * (q4 + math.sqrt(q4 * q4 + 4.0 * q4 * c * c))
    dp = math.copysign(math.sqrt(d), q_m3_s)
    s = d + c * c
    sq = math.sqrt(math.sqrt(s))
    return dp, (s * sq) / (k * (0.5 * d + c * c))
