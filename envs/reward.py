"""The env's reward: named per-step cost terms, their caps and the ride filters.

Reward: ``-min(sum_k w_k c_k, STEP_COST_CAP)`` over the named terms
(``info["reward_terms"]``, each dimensionless, of order one for passive on every road class
and speed, and capped at :data:`TERM_CAP`); the step's cost is capped at
:data:`STEP_COST_CAP` (passive's is about 1.6 on classes B-C, above 13 on one step in 10^4),
so that no step's reward can blow up a return's normalisation:

- ``ride``: the per-step form of the benchmark's ``ride_index``
  (:mod:`suspension.score`): the body acceleration through an online 0-2 Hz low-pass and
  a 2-6 Hz band-pass (4th-order Butterworth each), each over its reference, squared and
  averaged, ``0.5 ((a_0-2 / r_0-2)^2 + (a_2-6 / r_2-6)^2) / severity``; its episode mean
  is close to ``ride_index^2 / severity``;
- ``handling``: ``((F_tyre - F_static) / F_static / h_ref)^2 / severity``, the per-step
  form of the ``handling_index`` over passive's on the reference road (:data:`HANDLING_REF`);
- ``travel``: ``((|travel| - comfort_band_m) / 1 cm)^2`` beyond the band (the stops'
  margin, weight 0.15 as before), nothing inside it. The benchmark limits the travel (at
  most 1.1 times passive's) and ends a run on a stop strike; it does not rank by travel.
  A term quadratic from zero (before) priced every millimetre, so that a policy which rode
  worse but travelled less out-earned passive: a 50 mA dither at 50 Hz (travel 0.88x, ride
  1.02x) did, on the env's default roads, and the return ranked the agents by their
  travel, not their ride;
- ``height``: ``((|h| - HEIGHT_BAND_M) / t_ref)^2 / max(severity, 1)`` beyond
  :data:`HEIGHT_BAND_M`, ``h`` the travel through a first-order low-pass of
  :data:`HEIGHT_TAU_S` (the ride height, not its oscillation), ``t_ref``
  :data:`TRAVEL_REF_M`: a car that sags eats its stops' margin, and with the env levelling
  no car (``EnvConfig.design_car``) holding the height is the policy's job; at the default
  weight a car 15 mm low pays 0.8 a step on classes B-C, half of passive's whole cost. The
  band and the division by a rough road's severity keep out the travel a comfort controller
  lets the road's slow undulation take (on the default roads' classes C-D LQR's 5 s
  low-passed travel reaches 18 mm, passive's 7 mm): priced from zero, or undivided, or at
  twice this weight (each measured on four blocks of 16 default roads), that travel cost
  more than the ride it buys and the return no longer ranked as the ride index. The 2 s
  is for learning: through a 5 s low-pass (at weight 4, 5 mm band) a PPO agent never
  related the cost to its command (gamma 0.99 sees about 1 s) and rode 15 mm low after
  10 M steps, paying more for the height than for the ride; at 2 s it held the height to
  2-8 mm low in 2 M steps. A band this wide leaves the agent free to ride that low: the
  gas spring is softer with less oil in the strut;
- ``travel_budget``: ``((rms / budget - 1) / 0.1)^2`` beyond the budget, ``rms`` the
  travel's running RMS (its square through a first-order low-pass of :data:`BUDGET_TAU_S`,
  the ride height included), ``budget`` :func:`travel_budget_m`: 1.2 times passive's RMS
  travel on a road of the car's severity (the benchmark's constraint,
  ``benchmarks.ride_report.CONSTRAINT_FACTOR``), with a floor of 7 mm under passive's
  (15.8 mm on the reference road, where passive travels 11.1 mm). The benchmark ranks by
  the ride within a travel limit; without this term the travel inside the stops' band was
  free, and a PPO agent on this reward spent it (0.957x passive's ride at 19.5 mm RMS
  travel, 1.8x passive's, on class C at 20 m/s). The floor, the factor and the weight 0.05
  leave LQR and LQG's travel (1.1-1.9x passive's on the default roads, the most on smooth
  ones) nearly free, so that the return still ranks them by their ride (measured offline on
  three blocks of 16 default roads: Spearman 0.979, 0.956, 0.918; on the first 0.931 since
  mpc rides better than lqg and earns less, ``tests/test_reward.py``); an agent at 1.8x pays
  0.29 a step on class C, four times what that travel bought it in ride;
- ``power``: the supply's pump shaft power over 1 kW (``Y.PUMP_POWER``, the run's supply:
  :mod:`suspension.valve.supply`): a compensated pump's or an accumulator circuit's follows
  what the valve draws, so a policy that throttles less oil through the lands pays less;
  a fixed pump's 2.1 kW is a constant no policy changes (it shifts the return, not the
  ranking). Its default weight (:data:`envs.config.DEFAULT_REWARD_WEIGHTS`) prices 100 W
  per corner at 5 % of passive's ride cost;
- ``chatter``: ``(i_hf / ref)^2``, the command through a 2nd-order Butterworth high-pass at
  :data:`COMMAND_HF_HZ` over :data:`CHATTER_REF_STEPS` times the actuator's
  :meth:`~suspension.actuators.base.Actuator.command_step_reference` (50 mA on a valve):
  the command above 6 Hz helps no ride band (the ride index ends at 6 Hz) and wears the
  valve. At the default weight 50 mA RMS of it costs 0.01 a step (passive pays about 1.4),
  134 mA (what the first shipped agent chattered) 0.07.

``severity`` is the random road's ``(Gd(n0) / Gd_C(n0)) (speed / 20 m/s)``: body
accelerations grow with the square root of both, so it keeps passive's cost near one from
class A to H (1 on fixed roads).

Termination never pays: the step on which an episode is terminated (a stop strike, the
tyre off the road, the car outside the model's range: :data:`STOP_PENETRATION_LIMIT_M`
past a stop, the body or wheel faster than :data:`BODY_SPEED_LIMIT_M_S`,
:data:`WHEEL_SPEED_LIMIT_M_S`; divergence; ``info["end_cause"]`` says which) costs its own
cost plus :data:`TERMINATION_STEP_COST` for every step the episode had left. That is the
cap of a step's cost, so ending an episode early costs at least as much as playing it out
in the worst way the reward can price; no state is so bad that ending the episode from it
pays. (Before, with terms capped at 100 each and termination at 10 per step, a car in a bad
state paid less by striking its bump stop than by driving on, and PPO learned to do it:
70 % of its training episodes ended early.)

The terms' slots (:class:`TERM`) are generated from :data:`REWARD_TERMS`; the compiled
:func:`reward_terms` fills one car's and :func:`step_reward` prices them.
"""

from __future__ import annotations

import math
from enum import IntEnum

import numpy as np
import scipy.signal as sps
from numba import njit

from suspension.metrics import WK_PARAMS, _wk_analog

REWARD_TERMS = ("ride", "handling", "travel", "height", "power", "chatter", "travel_budget")
#: Slot of each reward term in ``terms`` (``info["reward_terms"]``), from :data:`REWARD_TERMS`.
TERM = IntEnum("TERM", [(name.upper(), k) for k, name in enumerate(REWARD_TERMS)])
#: Every reward term is capped at this (``info["reward_terms"]``).
TERM_CAP = 100.0
#: A step's cost (the weighted sum of the terms) is capped at this; passive's is 1.6 on
#: average on classes B-C, 13 at its 99.99th percentile.
STEP_COST_CAP = 20.0
#: Cost per remaining step of an episode that is terminated: the cap of a step's cost, so
#: that no continuation can cost more than ending the episode.
TERMINATION_STEP_COST = STEP_COST_CAP
#: Passive's handling index and RMS travel (m) on the reference road (class C, 20 m/s, full
#: valve, seeds 1-8: ``tests/test_score.py`` measures the ride references the same way).
HANDLING_REF = 0.1966
TRAVEL_REF_M = 0.0111
#: The reference road's Gd(n0) (ISO 8608 class C), m^3, and speed, m/s.
SEVERITY_REF_GD0_M3 = 256e-6
SEVERITY_REF_SPEED_M_S = 20.0
#: Travel beyond the comfort band is priced per this much, m.
BAND_EXCESS_REF_M = 0.01
#: The pump's shaft power is priced per this much, W.
POWER_REF_W = 1000.0
#: Time constant of the low-pass that gives the ride height from the travel, s,
HEIGHT_TAU_S = 2.0
#: and the ride height within this of the design height is free, m.
HEIGHT_BAND_M = 0.008
#: The travel budget: the travel's running RMS (a first-order low-pass of its square over
#: this time constant, s) is free up to
BUDGET_TAU_S = 1.0
#: this factor times passive's RMS travel on a road of the car's severity, modelled as
#: ``sqrt(TRAVEL_REF_M^2 severity + BUDGET_FLOOR_M^2)``,
BUDGET_FACTOR = 1.2
#: the floor keeping a smooth road's budget clear of a comfort controller's slow travel, m,
BUDGET_FLOOR_M = 0.007
#: and priced per this fraction of the budget beyond it.
BUDGET_EXCESS_REF = 0.1
#: The chatter term prices the command above this frequency, Hz,
COMMAND_HF_HZ = 6.0
#: per this many of the actuator's command steps (``command_step_reference``).
CHATTER_REF_STEPS = 5.0


def wk_sos(fs_Hz: float) -> np.ndarray:
    """Second-order sections of the Wk weighting at sample rate ``fs_Hz`` (bilinear).

    The bilinear transform without prewarping, as :func:`suspension.metrics.wk_filter`.
    Below 250 Hz the 100 Hz band-limiting low-pass, above the Nyquist frequency, is
    left out. At the 100 Hz control rate the gain is within 1.1 % of the standard's up
    to 10 Hz, -2.9 % at 12.5 Hz, -6.9 % at 16 Hz and -12.8 % at 20 Hz (the transform's
    frequency warping; prewarping at any one frequency moves the error, it does not
    remove it: ``tests/test_metrics.py``).
    """
    num, den = _wk_analog()
    if fs_Hz < 250.0:
        w2 = 2 * math.pi * WK_PARAMS["f2"]
        num = np.polydiv(num, [w2**2])[0]
        den = np.polydiv(den, [1, w2 * math.sqrt(2.0), w2**2])[0]
    z, p, k = sps.tf2zpk(num, den)
    return sps.zpk2sos(*sps.bilinear_zpk(z, p, k, fs_Hz))


def ride_band_sos(fs_Hz: float) -> tuple[np.ndarray, np.ndarray]:
    """The ride term's online filters at ``fs_Hz``: a 0-2 Hz low-pass and a 2-6 Hz
    band-pass, 4th-order Butterworth each (bilinear, prewarped at their corners)."""
    lo = sps.butter(4, 2.0, btype="lowpass", output="sos", fs=fs_Hz)
    band = sps.butter(2, (2.0, 6.0), btype="bandpass", output="sos", fs=fs_Hz)
    return lo, band


def command_hf_sos(fs_Hz: float) -> np.ndarray:
    """The chatter term's high-pass at ``fs_Hz``: 2nd-order Butterworth at
    :data:`COMMAND_HF_HZ` (bilinear, prewarped)."""
    if not fs_Hz > 2.0 * COMMAND_HF_HZ:
        raise ValueError(f"the control rate must exceed {2 * COMMAND_HF_HZ:g} Hz "
                         f"(the chatter term's high-pass), got {fs_Hz:g} Hz")  # fmt: skip
    return sps.butter(2, COMMAND_HF_HZ, btype="highpass", output="sos", fs=fs_Hz)


@njit(cache=True)
def height_step(height_m: float, travel_m: float, dt_s: float) -> float:
    """One step of the ride height's low-pass (backward Euler, :data:`HEIGHT_TAU_S`), m."""
    return height_m + dt_s / (HEIGHT_TAU_S + dt_s) * (travel_m - height_m)


@njit(cache=True)
def mean_square_step(ms_m2: float, travel_m: float, dt_s: float) -> float:
    """One step of the travel budget's running mean square (backward Euler,
    :data:`BUDGET_TAU_S`), m^2."""
    return ms_m2 + dt_s / (BUDGET_TAU_S + dt_s) * (travel_m * travel_m - ms_m2)


@njit(cache=True)
def travel_budget_m(severity: float) -> float:
    """The travel budget on a road of ``severity``, m: :data:`BUDGET_FACTOR` times
    passive's RMS travel there, ``sqrt(TRAVEL_REF_M^2 severity + BUDGET_FLOOR_M^2)``
    (15.8 mm on the reference road, where passive travels 11.1 mm)."""
    return BUDGET_FACTOR * math.sqrt(TRAVEL_REF_M * TRAVEL_REF_M * severity
                                     + BUDGET_FLOOR_M * BUDGET_FLOOR_M)  # fmt: skip


@njit(cache=True)
def _sos_step(sos: np.ndarray, zi: np.ndarray, x: float) -> float:
    """One sample through second-order sections (transposed direct form II), state in ``zi``."""
    for s in range(sos.shape[0]):
        b0, b1, b2, a0, a1, a2 = sos[s]
        y = (b0 * x + zi[s, 0]) / a0
        zi[s, 0] = (b1 * x - a1 * y) / a0 + zi[s, 1]
        zi[s, 1] = (b2 * x - a2 * y) / a0
        x = y
    return x


@njit(cache=True)
def reward_terms(
    a_lo: float, a_band: float, severity: float, travel_m: float, band_m: float,
    height_m: float, tyre_load_N: float, static_tyre_load_N: float, power_W: float,
    cmd_hf: float, travel_ms_m2: float, terms: np.ndarray,
) -> None:  # fmt: skip
    """Fill one car's ``terms`` (slots :class:`TERM`), each capped at :data:`TERM_CAP`.

    ``a_lo`` and ``a_band`` are the body acceleration's 0-2 Hz and 2-6 Hz parts over
    their references, ``height_m`` the low-passed travel (:func:`height_step`), ``cmd_hf``
    the command above :data:`COMMAND_HF_HZ` over its chatter reference, ``travel_ms_m2``
    the travel's running mean square (:func:`mean_square_step`).
    """
    over = max(abs(travel_m) - band_m, 0.0) / BAND_EXCESS_REF_M
    dtyre = (tyre_load_N - static_tyre_load_N) / static_tyre_load_N / HANDLING_REF
    h_rel = max(abs(height_m) - HEIGHT_BAND_M, 0.0) / TRAVEL_REF_M
    rough = max(severity, 1.0)
    budget_over = max(math.sqrt(travel_ms_m2) / travel_budget_m(severity) - 1.0, 0.0)
    budget_over /= BUDGET_EXCESS_REF
    terms[TERM.RIDE] = min(0.5 * (a_lo * a_lo + a_band * a_band) / severity, TERM_CAP)
    terms[TERM.HANDLING] = min(dtyre * dtyre / severity, TERM_CAP)
    terms[TERM.TRAVEL] = min(over * over, TERM_CAP)
    terms[TERM.HEIGHT] = min(h_rel * h_rel / rough, TERM_CAP)
    terms[TERM.POWER] = min(max(power_W, 0.0) / POWER_REF_W, TERM_CAP)
    terms[TERM.CHATTER] = min(cmd_hf * cmd_hf, TERM_CAP)
    terms[TERM.TRAVEL_BUDGET] = min(budget_over * budget_over, TERM_CAP)


@njit(cache=True)
def step_reward(terms: np.ndarray, weights: np.ndarray) -> float:
    """``-min(sum_k w_k c_k, STEP_COST_CAP)`` of one car's terms."""
    cost = 0.0
    for j in range(terms.shape[0]):
        cost += weights[j] * terms[j]
    return -min(cost, STEP_COST_CAP)
