"""Measures of a valve's response: settling, overshoot, dead zone, linearity, hysteresis.

Pure functions of sampled signals, so that they can be checked on signals
whose answer is known in closed form.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from suspension import _validate as v


class NotSettledError(ValueError):
    """The signal was still leaving its settling band near the end of the record."""


def settling_time(
    time_s: np.ndarray,
    signal: np.ndarray,
    t_step_s: float,
    band: float = 0.02,
    settled_fraction: float = 0.2,
) -> float:
    """Time from ``t_step_s`` until ``signal`` stays within ``band`` of its final value, s.

    The final value is the last sample; the band is ``band * |final|``
    (the paper's 2 % criterion). Returns 0 if the signal never leaves it
    after the step.

    Raises
    ------
    NotSettledError
        If the signal leaves the band within the last ``settled_fraction``
        of the record after the step: it has not been seen to settle (a
        limit cycle, or a record too short), and no number would be honest.
    """
    t = v.signal("time_s", time_s)
    y = v.signal("signal", signal)
    v.in_range("band", band, 0.0, 1.0, True, True)
    final = y[-1]
    outside = np.abs(y - final) > band * abs(final)
    after = t >= t_step_s
    idx = np.nonzero(outside & after)[0]
    if idx.size == 0:
        return 0.0
    k = idx[-1]
    if t[k] > t[-1] - settled_fraction * (t[-1] - t_step_s):
        raise NotSettledError(
            f"signal leaves its {band:.0%} band at t = {t[k]:.4g} s, within the last "
            f"{settled_fraction:.0%} of the record: not settled"
        )
    # Interpolate the crossing between the last sample outside and the next one inside.
    lim = final + np.sign(y[k] - final) * band * abs(final)
    frac = (y[k] - lim) / (y[k] - y[k + 1]) if y[k] != y[k + 1] else 1.0
    return float(t[k] + frac * (t[k + 1] - t[k]) - t_step_s)


def overshoot_pct(signal: np.ndarray, initial: float) -> float:
    """Overshoot past the final value, as a percentage of the step ``final - initial``."""
    y = v.signal("signal", signal)
    step = y[-1] - initial
    if step == 0.0:
        raise ValueError("overshoot_pct: the signal did not step (final == initial)")
    peak = y.max() if step > 0 else y.min()
    return float(max(0.0, (peak - y[-1]) / step * 100.0))


@dataclass(frozen=True)
class LineFit:
    """Least-squares line ``y = slope x + intercept`` and its R^2."""

    slope: float
    intercept: float
    r2: float


def fit_line(x: np.ndarray, y: np.ndarray) -> LineFit:
    """Straight-line least-squares fit with its coefficient of determination."""
    x = v.signal("x", x)
    y = v.signal("y", y)
    slope, intercept = np.polyfit(x, y, 1)
    resid = y - (slope * x + intercept)
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    r2 = 1.0 - float(np.sum(resid**2)) / ss_tot if ss_tot > 0 else 0.0
    return LineFit(float(slope), float(intercept), r2)


@dataclass(frozen=True)
class StaticMeasures:
    """Figures of a static characteristic (Fig. 10)."""

    dead_zone_A: float
    max_current_A: float
    pressure_at_max_current_Pa: float
    linearity_r2: float
    linearity_r2_up: float
    linearity_r2_down: float
    hysteresis_pct: float
    zero_current_pressure_Pa: float
    gain_Pa_per_A: float


def static_measures(
    current_up_A: np.ndarray,
    pressure_up_Pa: np.ndarray,
    current_down_A: np.ndarray,
    pressure_down_Pa: np.ndarray,
    *,
    full_scale_Pa: float | None = None,
    fit_margin_A: float = 0.05,
) -> StaticMeasures:
    """Dead zone, linearity and hysteresis of a pressure-current characteristic.

    Parameters
    ----------
    current_up_A, pressure_up_Pa : ndarray
        The rising branch, current increasing.
    current_down_A, pressure_down_Pa : ndarray
        The falling branch (any order).
    full_scale_Pa : float, optional
        Full scale for the hysteresis percentage; the pressure at the largest
        current by default.
    fit_margin_A : float
        The controlled range starts this far above the first estimate of the
        dead zone, so that the rounded corner does not enter the fit.

    Notes
    -----
    *Dead zone*: the current at which the straight line fitted to the
    controlled range of the rising branch reaches the zero-current pressure,
    i.e. where the linear characteristic begins (read off Fig. 10 the same way).
    *Linearity*: R^2 of a straight-line fit over the controlled range,
    from the dead zone plus ``fit_margin_A`` to the largest current, for each
    branch; ``linearity_r2`` is the worse of the two.
    *Hysteresis*: the largest gap between the branches at equal current
    over the controlled range, in percent of full scale.
    """
    iu = v.signal("current_up_A", current_up_A)
    pu = v.signal("pressure_up_Pa", pressure_up_Pa)
    idn = v.signal("current_down_A", current_down_A)
    pdn = v.signal("pressure_down_Pa", pressure_down_Pa)
    order = np.argsort(idn)
    idn, pdn = idn[order], pdn[order]
    i_max = float(iu.max())
    p0 = float(pu[np.argmin(iu)])
    # Two passes: a first line over the upper half, then over the whole controlled range.
    dead = 0.0
    for lo in (0.5 * i_max, None):
        start = lo if lo is not None else dead + fit_margin_A
        sel = iu >= start
        fit_up = fit_line(iu[sel], pu[sel])
        dead = (p0 - fit_up.intercept) / fit_up.slope
    sel_dn = idn >= dead + fit_margin_A
    fit_dn = fit_line(idn[sel_dn], pdn[sel_dn])
    grid = np.linspace(dead + fit_margin_A, min(i_max, idn.max()), 200)
    gap = np.interp(grid, idn, pdn) - np.interp(grid, iu, pu)
    p_max = float(pu[np.argmax(iu)])
    fs = p_max if full_scale_Pa is None else v.positive("full_scale_Pa", full_scale_Pa)
    return StaticMeasures(
        dead_zone_A=float(dead),
        max_current_A=i_max,
        pressure_at_max_current_Pa=p_max,
        linearity_r2=min(fit_up.r2, fit_dn.r2),
        linearity_r2_up=fit_up.r2,
        linearity_r2_down=fit_dn.r2,
        hysteresis_pct=float(np.max(np.abs(gap)) / fs * 100.0),
        zero_current_pressure_Pa=p0,
        gain_Pa_per_A=fit_up.slope,
    )
