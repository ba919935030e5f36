"""The design model against the nonlinear plant: sine runs large enough to open the valve's lands.

A model-based controller is only as good as the plant it was designed on. Here
the full-valve car (:class:`~suspension.simulator.BatchSimulator`, one car per
frequency, all in one batch) is driven by sines of a stated amplitude, one input
at a time: the road elevation (the coil current held), or the command (the coil current) about
its static value (a level road). Each output's first harmonic over the input's
(:func:`~suspension.vehicle.frequency_response.tone_amplitude`, after a linear
detrend: a pressure valve holds no ride height, so the car creeps) is the
describing function of the plant at that amplitude; :func:`linear_gains` is the
same gain of a :class:`~controllers.design_model.DesignModel`.
"""

from __future__ import annotations

import math

import numpy as np

from suspension.simulator import BatchSimulator
from suspension.vehicle.frequency_response import tone_amplitude
from suspension.vehicle.plant import PlantParams, Y

from .design_model import DesignModel

#: Outputs compared, by the design model's measured-output row and the plant's slot.
OUTPUTS = {"body_accel": (0, Y.BODY_ACCEL), "travel": (1, Y.TRAVEL),
           "pressure_dev": (3, Y.STRUT_PRESSURE)}  # fmt: skip


def sine_gains(
    frequency_Hz, input_name: str, amplitude: float, actuator: str = "full_valve",
    car: PlantParams | None = None, control_period_s: float = 0.002, settle_s: float = 3.0,
    measure_periods: int = 6,
) -> dict[str, np.ndarray]:  # fmt: skip
    """Describing-function gains of the nonlinear plant, per output, at each frequency.

    Parameters
    ----------
    frequency_Hz : array_like
        Frequencies, Hz, each > 0 and below a fifth of the control rate.
    input_name : {"road", "command"}
        The input driven: the road elevation (amplitude in m) or the command (the coil current)
        about its static value (amplitude in A).
    amplitude : float
        The sine's amplitude (> 0), in the input's unit.
    control_period_s : float
        How often the command and the outputs are sampled, s.

    Returns
    -------
    dict
        Complex gain per output name of :data:`OUTPUTS`, (n_frequencies,) each, in the
        output's SI unit per the input's.
    """
    f = np.atleast_1d(np.asarray(frequency_Hz, dtype=float))
    if input_name not in ("road", "command"):
        raise ValueError(f"input_name must be 'road' or 'command', got {input_name!r}")
    if not (np.all(np.isfinite(f)) and np.all(f > 0) and np.all(f < 0.2 / control_period_s)):
        raise ValueError(f"frequency_Hz must lie in (0, {0.2 / control_period_s:g}) Hz, got {f}")
    if not (math.isfinite(amplitude) and amplitude > 0):
        raise ValueError(f"amplitude must be finite and > 0, got {amplitude!r}")
    sim = BatchSimulator(actuator, f.size, car=car, control_period_s=control_period_s)
    i0 = sim.rest_command
    lo, hi = sim.command.low, sim.command.high
    if input_name == "command" and not lo <= i0 - amplitude < i0 + amplitude <= hi:
        raise ValueError(f"amplitude must keep the command within [{lo:g}, {hi:g}] "
                         f"{sim.command.unit} about its rest {i0:.3f}, got "
                         f"{amplitude}")  # fmt: skip
    t_end = settle_s + measure_periods / f.min()
    n = math.ceil(t_end / control_period_s)
    w = 2 * np.pi * f[:, None]
    outs = np.empty((n, f.size, len(OUTPUTS)))
    slots = [slot for _, slot in OUTPUTS.values()]
    zero = np.zeros((f.size, sim.n_road_samples))
    u = np.empty((n, f.size))
    for k in range(n):
        t0 = sim.t[0]
        if input_name == "road":
            ts = sim.road_sample_times()
            z, dz = amplitude * np.sin(w * ts), amplitude * w * np.cos(w * ts)
            cmd = np.full(f.size, i0)
        else:
            z, dz = zero, zero
            cmd = i0 + amplitude * np.sin(w[:, 0] * (t0 + 0.5 * control_period_s))
        sim.advance(cmd, z, dz)
        u[k] = amplitude * np.sin(w[:, 0] * sim.t) if input_name == "road" else cmd - i0
        zr = amplitude * np.sin(w[:, 0] * sim.t) if input_name == "road" else np.zeros(f.size)
        dzr = amplitude * w[:, 0] * np.cos(w[:, 0] * sim.t) if input_name == "road" else zr
        outs[k] = sim.outputs(cmd, zr, dzr)[:, slots]
    if np.any(sim.failed()):
        raise RuntimeError(f"a sine run left the physical range: {sim.failures()}")
    t = (np.arange(n) + 1) * control_period_s
    gains = {name: np.empty(f.size, dtype=complex) for name in OUTPUTS}
    for j, fj in enumerate(f):
        keep = t >= t_end - measure_periods / fj - 1e-12
        tt = t[keep]
        ref = tone_amplitude(tt, _detrend(tt, u[keep, j]), fj)
        for c, name in enumerate(OUTPUTS):
            gains[name][j] = tone_amplitude(tt, _detrend(tt, outs[keep, j, c]), fj) / ref
    return gains


def _detrend(t: np.ndarray, x: np.ndarray) -> np.ndarray:
    return x - np.polyval(np.polyfit(t, x, 1), t)


def linear_gains(model: DesignModel, frequency_Hz, input_name: str) -> dict[str, np.ndarray]:
    """The design model's gains from the road elevation or the command to :data:`OUTPUTS`.

    The road enters the design model as its velocity (``G``), so its elevation's
    gain is ``j w`` times that.
    """
    f = np.atleast_1d(np.asarray(frequency_Hz, dtype=float))
    n = model.A.shape[0]
    gains = {name: np.empty(f.size, dtype=complex) for name in OUTPUTS}
    for j, fj in enumerate(f):
        jw = 2j * np.pi * fj
        b = model.G[:, 0] * jw if input_name == "road" else model.B[:, 0]
        x = np.linalg.solve(jw * np.eye(n) - model.A, b)
        for name, (row, _) in OUTPUTS.items():
            gains[name][j] = model.C[row] @ x
    return gains
