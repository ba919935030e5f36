"""Transmissibility of the plant: from its linearisation and from sine runs of the
nonlinear model, and the 2-6 Hz pressure-regulation measure of the seed's claim."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from suspension.metrics import band_rms
from suspension.road import RandomRoad, Sinusoid
from suspension.vehicle.layout import Y
from suspension.vehicle.linearize import LinearPlant
from suspension.vehicle.plant_model import Plant

#: Outputs whose road transmissibility is reported.
TRANSMISSIBILITY_OUTPUTS = (Y.BODY_ACCEL, Y.TRAVEL, Y.TYRE_LOAD)


def tone_amplitude(t: np.ndarray, x: np.ndarray, frequency_Hz: float) -> complex:
    """Complex amplitude of the ``frequency_Hz`` component of ``x`` over whole periods.

    ``(2/T) int x e^{-j w t} dt`` by the trapezoidal rule over the largest
    whole number of periods that fits in ``t``, mean removed.
    """
    period = 1.0 / frequency_Hz
    n_periods = math.floor((t[-1] - t[0]) / period + 1e-9)
    if n_periods < 1:
        raise ValueError("tone_amplitude: the record is shorter than one period")
    sel = t <= t[0] + n_periods * period + 1e-12
    tt, xx = t[sel], x[sel] - np.mean(x[sel])
    w = 2 * math.pi * frequency_Hz
    return complex(2.0 / (tt[-1] - tt[0]) * np.trapezoid(xx * np.exp(-1j * w * tt), tt))


@dataclass(frozen=True)
class SineRun:
    """Gains of one small-amplitude sine run of the nonlinear plant."""

    frequency_Hz: float
    gains: dict[str, complex]


def nonlinear_transmissibility(
    plant: Plant,
    frequency_Hz: float,
    amplitude_m: float = 0.2e-3,
    settle_periods: int = 4,
    measure_periods: int = 4,
    samples_per_period: int = 200,
) -> SineRun:
    """Road-to-output gains of the nonlinear plant from one sine run.

    The road is a sine of ``amplitude_m`` at ``frequency_Hz``; the first
    ``settle_periods`` (and at least 2.5 s, five body-mode time constants)
    are discarded, the gain is the output's tone amplitude over the road's.
    """
    period = 1.0 / frequency_Hz
    settle = max(settle_periods * period, 2.5)
    settle = math.ceil(settle / period) * period
    t_end = settle + measure_periods * period
    n = round(t_end / period * samples_per_period)
    t = np.linspace(0.0, t_end, n + 1)
    road = Sinusoid.at_frequency(amplitude_m, frequency_Hz)
    sol = plant.simulate(road, t, max_step_s=period / 20)
    keep = t >= settle - 1e-12
    z = tone_amplitude(t[keep], sol["road"][keep], frequency_Hz)
    gains = {}
    for out in TRANSMISSIBILITY_OUTPUTS:
        name = out.name.lower()
        gains[name] = tone_amplitude(t[keep], sol[name][keep], frequency_Hz) / z
    return SineRun(frequency_Hz, gains)


def linear_gains(lin: LinearPlant, frequency_Hz: np.ndarray) -> dict[str, np.ndarray]:
    """Road-to-output gains of the linearised plant."""
    return {
        out.name.lower(): lin.road_transmissibility(frequency_Hz, out)
        for out in TRANSMISSIBILITY_OUTPUTS
    }


def modal_frequencies(lin: LinearPlant) -> tuple[float, float]:
    """Undamped natural frequencies of the body mode and the wheel hop, Hz.

    The complex eigenvalue pairs of the linearised plant whose frequency lies
    in 0.5-3 Hz (body) and 5-25 Hz (wheel).
    """
    ev = np.linalg.eigvals(lin.A)
    pairs = ev[ev.imag > 0]
    f = np.abs(pairs) / (2 * math.pi)
    body = f[(f > 0.5) & (f < 3.0)]
    wheel = f[(f > 5.0) & (f < 25.0)]
    if body.size != 1 or wheel.size != 1:
        raise RuntimeError(f"expected one body and one wheel mode, found {body} and {wheel}")
    return float(body[0]), float(wheel[0])


@dataclass(frozen=True)
class RegulationResult:
    """Strut-pressure ripple in the 2-6 Hz band, valve regulating against ports blocked."""

    ripple_regulating_Pa: float
    ripple_blocked_Pa: float
    body_accel_2_6Hz_regulating_m_s2: float
    body_accel_2_6Hz_blocked_m_s2: float

    @property
    def ratio(self) -> float:
        """Regulating over blocked."""
        return self.ripple_regulating_Pa / self.ripple_blocked_Pa


def pressure_regulation(
    plant: Plant,
    road_class: str = "C",
    speed_m_s: float = 20.0,
    duration_s: float = 10.0,
    seed: int = 1,
    fs_Hz: float = 500.0,
) -> RegulationResult:
    """The seed's 2-6 Hz claim, measured on a random road.

    The same car on the same ISO 8608 road, the valve at its static current,
    once connected to the strut (the spool free to regulate) and once with
    its ports blocked (a sealed gas spring). Returns the 2-6 Hz band RMS of
    the strut pressure and of the body acceleration for both, skipping the
    first second.
    """
    length = speed_m_s * (duration_s + 1.0) + 1.0
    road = RandomRoad(road_class, speed_m_s, length, 0.05, seed)
    t = np.arange(0.0, duration_s, 1.0 / fs_Hz)
    out = {}
    for connected in (True, False):
        p = (
            plant
            if connected == plant.valve_connected
            else Plant(plant.params, valve_connected=connected)
        )
        sol = p.simulate(road, t, max_step_s=2e-3)
        keep = t >= 1.0
        out[connected] = (
            band_rms(sol["strut_pressure"][keep], fs_Hz, 2.0, 6.0),
            band_rms(sol["body_accel"][keep], fs_Hz, 2.0, 6.0),
        )
    return RegulationResult(out[True][0], out[False][0], out[True][1], out[False][1])
