"""Flow areas of the spool's metering lands and of the poppet seat.

Eqs. (10)-(13) of the seed paper, with the correction of departure 7 of docs/model.md.
"""

from __future__ import annotations

import math

from numba import njit

#: Width over which an opening's flow area is rounded in, m: below a micrometre
#: the real edge radius and surface finish decide anyway, and a slope that
#: jumps at zero opening makes a linearly implicit integrator overshoot.
EDGE_ROUNDING_M = 1e-6


@njit(cache=True, inline="always")
def rounded_opening(s: float, eps: float) -> float:
    """``max(s, 0)`` with its corner rounded over ``[0, eps]``: C1, exactly 0 for s <= 0.

    ``s^2 / (2 eps)`` on ``[0, eps]``, ``s - eps/2`` above.
    """
    if s <= 0.0:
        return 0.0
    if s < eps:
        return 0.5 * s * s / eps
    return s - 0.5 * eps


@njit(cache=True, inline="always")
def rounded_opening_slope(s: float, eps: float) -> float:
    """``d rounded_opening / ds``."""
    if s <= 0.0:
        return 0.0
    if s < eps:
        return s / eps
    return 1.0


@njit(cache=True)
def land_area(opening_m: float, diameter_m: float, angle_rad: float, chamfer_m: float) -> float:
    """Flow area of a chamfered spool metering land, m^2.

    Eqs. (10)-(12) corrected (departure 7 of docs/model.md). The opening ``s`` is measured
    from the end of the overlap (``s = x_s - x_n`` for land 1). Closed for
    ``s <= 0`` (eq. 10). Across the chamfer, ``0 < s <= x``, the gap is the
    conical surface of eq. (11) written in ``s`` rather than in the negative
    ``s - x`` of the print,

    ``A = pi sin(theta) s (D_s - s sin(2 theta) / 2)``.

    Past the chamfer the land edge has cleared the bore and the area grows
    with the full circumference, ``dA/ds = pi D_s`` (eq. 12), continuing
    from the value the chamfer reached so that the area is continuous at both
    zone edges.

    Parameters
    ----------
    opening_m : float
        Opening past the overlap, m (negative: overlapped, closed).
    diameter_m : float
        Spool diameter D_s, m.
    angle_rad : float
        Chamfer angle (theta for land 1, gamma for land 2), rad.
    chamfer_m : float
        Chamfer length x, m.
    """
    return chamfered_land_area(
        opening_m, diameter_m, math.sin(angle_rad), math.sin(2.0 * angle_rad), chamfer_m
    )


@njit(cache=True)
def chamfered_land_area(
    opening_m: float, diameter_m: float, sin_t: float, sin_2t: float, chamfer_m: float
) -> float:
    """:func:`land_area` with the chamfer angle given by ``sin(theta)`` and ``sin(2 theta)``.

    The valve's hot loop packs the two sines once
    (:func:`~suspension.valve.model.pack_valve_params`).
    """
    if opening_m <= 0.0:
        return 0.0
    if opening_m <= chamfer_m:
        return math.pi * sin_t * opening_m * (diameter_m - 0.5 * opening_m * sin_2t)
    a_chamfer = math.pi * sin_t * chamfer_m * (diameter_m - 0.5 * chamfer_m * sin_2t)
    return a_chamfer + math.pi * diameter_m * (opening_m - chamfer_m)


@njit(cache=True)
def poppet_area(lift_m: float, seat_diameter_m: float, half_angle_rad: float) -> float:
    """Flow area between a conical poppet and its seat, m^2 (eq. 13).

    ``A_po = pi x_p sin(alpha) (D_p - x_p sin(2 alpha) / 2)``; zero for a
    closed poppet (``x_p <= 0``).
    """
    if lift_m <= 0.0:
        return 0.0
    return (
        math.pi
        * lift_m
        * math.sin(half_angle_rad)
        * (seat_diameter_m - 0.5 * lift_m * math.sin(2.0 * half_angle_rad))
    )


@njit(cache=True)
def chamfered_land_area_slope(
    opening_m: float, diameter_m: float, sin_t: float, sin_2t: float, chamfer_m: float
) -> float:
    """``dA/ds`` of :func:`chamfered_land_area`, m (one-sided at the zone edges: the upper side)."""
    if opening_m <= 0.0:
        return 0.0
    if opening_m <= chamfer_m:
        return math.pi * sin_t * (diameter_m - opening_m * sin_2t)
    return math.pi * diameter_m


@njit(cache=True)
def poppet_area_slope(lift_m: float, seat_diameter_m: float, half_angle_rad: float) -> float:
    """``dA_po/dx_p`` of :func:`poppet_area`, m."""
    if lift_m <= 0.0:
        return 0.0
    return (
        math.pi
        * math.sin(half_angle_rad)
        * (seat_diameter_m - lift_m * math.sin(2.0 * half_angle_rad))
    )
