"""The design model against the full-valve car under the benchmark's own excitation: a random
road and a random current together, two-input H1.

The sine identification (:mod:`.design_validation`) drives one input at a time with one
amplitude; on a road both inputs act at once, at every frequency, with the amplitudes a
road class and a speed give. Here the full-valve car (one car per road seed, one batch)
drives an ISO 8608 road at a constant speed while an independent random current is added
to passive's command (band-limited Gaussian, :data:`RANDOM_EXCITATION`: 25 mA RMS at the
coil, its spectrum there flat over 0.3-12 Hz: the command pre-emphasised by the inverse
of the coil's L/R lag, so that the current's share of the response at 8-10 Hz, where the
lag would take it down five-fold, is not lost in the road's), passive's height hold
closed around the car as around the model
(:func:`~.design_validation.linear_gains`). The two-input H1 estimate
(:func:`suspension.spectral.h1_two_input`, the seeds' spectra pooled) from the road
elevation and the added current to the body acceleration and the travel, with its
multiple coherence, is the car's linear response at that excitation; :func:`model_errors`
sets a design model beside it, and :func:`fit_random` fits the six constants of
:data:`~.design_validation.IDENTIFIED` to it (log gain and half the phase, body
acceleration and travel, every frequency of 0.5-10 Hz whose coherence is at least 0.8).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares
from scipy.signal import butter, sosfiltfilt

from suspension import _validate as v
from suspension.actuators import make_actuator
from suspension.numerics.first_use import say, ticking
from suspension.road import RandomRoad
from suspension.simulator import BatchSimulator
from suspension.spectral import h1_two_input
from suspension.vehicle.corner import PlantParams
from suspension.vehicle.layout import Y

from .design_model import DesignModel, design_model
from .design_validation import (
    IDENTIFIED,
    closed_loop,
    derived_constants,
    height_hold_gains,
    linear_gains,
)

#: The added current: its RMS at the coil (A), band (Hz); the records: seeds (one car
#: each), length (s) after a settling lead-in (s); the control period (s); the estimate's
#: taper half-bandwidth (Hz). 16 records of 300 s: with 4 of 100 s (and a current flat at
#: the command, not at the coil) the current path's estimate scattered by 10-30 % at
#: 8-10 Hz from one point to the next, noise that a fit cannot follow (docs/measured.md)
RANDOM_EXCITATION = {"coil_rms_A": 0.025, "band_Hz": (0.3, 12.0), "seeds": tuple(range(1, 17)),
                     "duration_s": 300.0, "lead_in_s": 5.0, "control_period_s": 0.01,
                     "half_bandwidth_Hz": 0.05}  # fmt: skip
#: The frequencies compared and fitted, Hz (the sine identification's, 0.5-10 Hz).
FREQUENCIES_HZ = (0.5, 0.7, 1.0, 1.4, 2.0, 2.8, 4.0, 5.6, 8.0, 10.0)
#: The outputs: the plant's slot and the design model's measured-output row.
OUTPUTS = {"body_accel": (Y.BODY_ACCEL, 0), "travel": (Y.TRAVEL, 1)}
INPUTS = ("road", "command")
MIN_COHERENCE = 0.8
#: The design point of ``regulation="random"`` (:func:`identify_random`): the benchmark's
#: headline road, ISO class and speed m/s (the Kalman filter's ``design_road`` too).
DESIGN_POINT = ("C", 20.0)


@dataclass(frozen=True)
class RandomGains:
    """The car's two-input H1 gains at :data:`FREQUENCIES_HZ`: ``gains[input][output]``
    (complex, output unit per input unit: per m of road, per A of command) and the multiple
    coherence per output; the excitation's road RMS (m) and coil RMS (A)."""

    frequency_Hz: np.ndarray
    gains: dict[str, dict[str, np.ndarray]]
    coherence: dict[str, np.ndarray]
    road_rms_m: float
    coil_rms_A: float
    cars: int


def random_current(n: int, period_s: float, coil_rms_A: float, seed: int,
                   car: PlantParams | None = None) -> np.ndarray:  # fmt: skip
    """A current command of ``n`` control periods whose part at the coil (behind its L/R
    lag) is band-limited Gaussian, flat over :data:`RANDOM_EXCITATION`'s band, with
    ``coil_rms_A`` RMS, A: band-limited white noise through the lag's inverse
    ``1 + j w tau`` (periodic, an FFT filter; :func:`_at_coil` undoes it exactly)."""
    prm = car if car is not None else PlantParams()
    lo, hi = RANDOM_EXCITATION["band_Hz"]
    rng = np.random.default_rng([seed, 27])
    x = sosfiltfilt(butter(4, (lo, hi), "bandpass", fs=1.0 / period_s, output="sos"),
                    rng.normal(size=n))  # fmt: skip
    tau = prm.valve.solenoid.time_constant_s
    f = np.fft.rfftfreq(n, period_s)
    u = np.fft.irfft(np.fft.rfft(x) * (1.0 + 2j * np.pi * f * tau), n)
    return u * (v.positive("coil_rms_A", coil_rms_A) / np.std(_at_coil(u, period_s, prm)))


def _at_coil(command_A: np.ndarray, period_s: float, car: PlantParams) -> np.ndarray:
    """A command record behind the coil's L/R lag (periodic: an FFT filter), A."""
    tau = car.valve.solenoid.time_constant_s
    f = np.fft.rfftfreq(command_A.size, period_s)
    return np.fft.irfft(np.fft.rfft(command_A) / (1.0 + 2j * np.pi * f * tau), command_A.size)


def random_gains(
    road_class: str, speed_m_s: float, coil_rms_A: float | None = None,
    actuator: str = "full_valve", car: PlantParams | None = None,
) -> RandomGains:  # fmt: skip
    """The car's two-input H1 gains on ``road_class`` at ``speed_m_s`` with the added current
    (module docstring); cars that leave the physical range are left out (an error if all do)."""
    ex = RANDOM_EXCITATION
    coil_rms = ex["coil_rms_A"] if coil_rms_A is None else coil_rms_A
    seeds = ex["seeds"]
    period = ex["control_period_s"]
    lead = round(ex["lead_in_s"] / period)
    n = lead + round(ex["duration_s"] / period)
    sim = BatchSimulator(actuator, len(seeds), car=car, control_period_s=period)
    prm = sim.car
    length = speed_m_s * (n + 2) * period + 10.0
    roads = [RandomRoad(road_class, speed_m_s, length_m=length, seed=s, interpolation="linear")
             for s in seeds]  # fmt: skip
    added = np.stack([random_current(n, period, coil_rms, s, prm) for s in seeds])
    fmap = make_actuator(actuator).realiser(prm)
    k_h, ki_h, _ = height_hold_gains(actuator, prm)
    from .base import HeightHold

    hold = HeightHold(k_h, ki_h)
    lo, hi = sim.command.low, sim.command.high
    travel = np.zeros(len(seeds))
    starts = np.ones(len(seeds), dtype=bool)
    z_out = np.empty((n, len(seeds)))
    outs = np.empty((n, len(seeds), len(OUTPUTS)))
    slots = [slot for slot, _ in OUTPUTS.values()]
    for k in range(n):
        ts = sim.road_sample_times()
        z = np.stack([r.elevation(t) for r, t in zip(roads, ts, strict=True)])
        dz = np.stack([r.rate(t) for r, t in zip(roads, ts, strict=True)])
        extra = fmap.realise(hold.force(travel, starts, period), 0.0) - fmap.rest_command
        starts[:] = False
        cmd = np.clip(sim.rest_command + added[:, k] + extra, lo, hi)
        sim.advance(cmd, z, dz)
        zr = np.array([r.elevation(t) for r, t in zip(roads, sim.t, strict=True)])
        dzr = np.array([r.rate(t) for r, t in zip(roads, sim.t, strict=True)])
        out = sim.outputs(cmd, zr, dzr)
        travel = out[:, Y.TRAVEL].copy()
        z_out[k] = zr
        outs[k] = out[:, slots]
    ok = ~sim.failed()
    if not np.any(ok):
        raise RuntimeError(f"every car left the physical range: {sim.failures()}")
    keep = slice(lead, n)
    u = added[ok, lead:n]
    zr = z_out[keep][:, ok].T
    ys = {name: outs[keep][:, ok, c].T for c, name in enumerate(OUTPUTS)}
    f, gains, coherence = gains_from_records(zr, u, ys, period)
    coil_rms = float(np.mean([np.std(_at_coil(a, period, prm)) for a in u]))
    return RandomGains(f, gains, coherence, float(np.std(zr)), coil_rms, int(ok.sum()))


def gains_from_records(road_m: np.ndarray, command: np.ndarray, outputs: dict[str, np.ndarray],
                       period_s: float) -> tuple:  # fmt: skip
    """``(f, gains, coherence)`` of :class:`RandomGains` from records (R, n) sampled at the
    end of each control period: the road elevation there, the command held over the period
    just ended, each output (:data:`OUTPUTS`) there."""
    f = np.array(FREQUENCIES_HZ)
    gains: dict[str, dict[str, np.ndarray]] = {i: {} for i in INPUTS}
    coherence = {}
    # The outputs are sampled at the end of each period; the command of period k is held
    # over it: its gain is the sampled-data one (:func:`model_gains` compares it with the
    # model's, discretised with the same hold, aliasing and all). The road enters as its mean
    # velocity over each period (its elevation's spectrum falls as f^-2: leakage would bias
    # the estimate low); that difference of the end samples is z (1 - e^{-j w T}) / T =
    # z j w sinc(f T) e^{-j w T/2}: back to the elevation, the continuous gain.
    road_factor = 2j * np.pi * f * np.sinc(f * period_s) * np.exp(-1j * np.pi * f * period_s)
    road_rate = np.diff(road_m, axis=-1) / period_s
    for name, y in outputs.items():
        est = h1_two_input(road_rate, command[..., 1:], y[..., 1:], 1.0 / period_s,
                           RANDOM_EXCITATION["half_bandwidth_Hz"])  # fmt: skip
        idx = np.array([int(np.argmin(np.abs(est.frequency_Hz - fj))) for fj in f])
        gains["road"][name] = est.response[idx, 0] * road_factor
        gains["command"][name] = est.response[idx, 1]
        coherence[name] = np.where(est.resolved[idx], est.coherence[idx], 0.0)
    return f, gains, coherence


def model_gains(model: DesignModel, frequency_Hz, height_hold, period_s: float) -> dict:
    """A design model's gains as :func:`gains_from_records` measures the car's, per input and
    output: from the road elevation, continuous (:func:`~.design_validation.linear_gains`);
    from the command, sampled: the model (height hold closed) discretised with the command
    held over each period, its outputs at the period's end, ``z C (z I - A_d)^-1 B_d``."""
    from .conditioning import STATE_MAGNITUDE, state_scales, zoh

    f = np.atleast_1d(np.asarray(frequency_Hz, dtype=float))
    road = linear_gains(model, f, "road", height_hold)
    a, b, _, c = closed_loop(model, height_hold)
    t = state_scales(model.states)
    if a.shape[0] > t.size:  # the height hold's travel integral
        t = np.append(t, STATE_MAGNITUDE["travel"])
    ad, bd = zoh(a, b[:, None], period_s, t)
    command = {name: np.empty(f.size, dtype=complex) for name in OUTPUTS}
    for j, fj in enumerate(f):
        z = np.exp(2j * np.pi * fj * period_s)
        x = np.linalg.solve(z * np.eye(a.shape[0]) - ad, bd[:, 0]) * z
        for name, (_, row) in OUTPUTS.items():
            command[name][j] = c[row] @ x
    return {"road": {name: road[name] for name in OUTPUTS}, "command": command}


def model_errors(model: DesignModel, measured: RandomGains, car: PlantParams | None = None,
                 actuator: str = "full_valve") -> dict[str, dict[str, np.ndarray]]:  # fmt: skip
    """``|H_car / H_model| - 1`` per input and output at the measured frequencies (NaN-free:
    frequencies whose coherence is under :data:`MIN_COHERENCE` are given as 0 with the mask
    in ``trusted``)."""
    hold = height_hold_gains(actuator, car)
    gm = model_gains(model, measured.frequency_Hz, hold, RANDOM_EXCITATION["control_period_s"])
    out: dict[str, dict[str, np.ndarray]] = {}
    for inp in INPUTS:
        lin = gm[inp]
        out[inp] = {name: np.abs(measured.gains[inp][name]) / np.abs(lin[name]) - 1.0
                    for name in OUTPUTS}  # fmt: skip
    out["trusted"] = {name: measured.coherence[name] >= MIN_COHERENCE for name in OUTPUTS}
    return out


def fit_random(measured: list[RandomGains], car: PlantParams | None = None,
               actuator: str = "full_valve") -> dict[str, float]:  # fmt: skip
    """The :data:`IDENTIFIED` constants whose design model best matches ``measured``'s
    trusted gains (module docstring), from the derived constants."""
    start = derived_constants(car)
    hold = height_hold_gains(actuator, car)

    def model(x: np.ndarray) -> DesignModel:
        kw = {k: start[k] * math.exp(xv) for k, xv in zip(IDENTIFIED, x, strict=True)}
        return design_model(car, **kw)

    def residual(x: np.ndarray) -> np.ndarray:
        m, r = model(x), []
        for g in measured:
            gm = model_gains(m, g.frequency_Hz, hold, RANDOM_EXCITATION["control_period_s"])
            for inp in INPUTS:
                lin = gm[inp]
                for name in OUTPUTS:
                    w = (g.coherence[name] >= MIN_COHERENCE).astype(float)
                    ratio = g.gains[inp][name] / lin[name]
                    r += [w * np.log(np.abs(ratio)), w * 0.5 * np.angle(ratio)]
        return np.concatenate(r)

    sol = least_squares(residual, np.zeros(len(IDENTIFIED)))
    return {k: float(f"{start[k] * math.exp(xv):.4g}")
            for k, xv in zip(IDENTIFIED, sol.x, strict=True)}  # fmt: skip


def scheduled_constants(schedule: list[tuple[float, dict[str, float]]],
                        road_rms_m: float) -> dict[str, float]:  # fmt: skip
    """The six constants at a road of ``road_rms_m`` RMS elevation, m, from a schedule of
    ``(road RMS m, constants)`` points (each fitted at its own point, :func:`fit_random`):
    every constant's logarithm interpolated linearly in the logarithm of the road's RMS,
    held at the nearest end outside the schedule's range."""
    if not schedule:
        raise ValueError("schedule must hold at least one (road RMS, constants) point")
    pts = sorted(schedule, key=lambda p: p[0])
    x = np.log([v.positive("schedule road RMS", r) for r, _ in pts])
    at = math.log(v.positive("road_rms_m", road_rms_m))
    return {k: float(math.exp(np.interp(at, x, [math.log(c[k]) for _, c in pts])))
            for k in IDENTIFIED}  # fmt: skip


@functools.lru_cache(maxsize=8)
def identify_random(car: PlantParams | None = None,
                    point: tuple[str, float] = DESIGN_POINT) -> dict[str, float]:  # fmt: skip
    """The six constants of ``car`` fitted at ``point`` (:func:`random_gains` on the full
    valve, then :func:`fit_random`; about 45 s, cached per car and point)."""
    cls, speed = point
    what = f"identifying a design model on ISO {cls} at {speed:g} m/s with a random current"
    say(f"{what}, about 45 s")
    with ticking(what):
        return fit_random([random_gains(cls, speed, car=car)], car)
