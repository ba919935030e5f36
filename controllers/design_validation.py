"""The design model against the nonlinear plant, and identified from it: sines that open the lands.

A model-based controller is only as good as the plant it was designed on. Here
the full-valve car (:class:`~suspension.simulator.BatchSimulator`, one car per
frequency, all in one batch) is driven by sines of a stated amplitude, one input
at a time: the road elevation (the coil current held), or the command (the coil current) about
its static value (a level road). Each output's first harmonic over the input's
(:func:`~suspension.vehicle.frequency_response.tone_amplitude`, after a linear
detrend: a pressure valve holds no ride height, so the car creeps) is the
describing function of the plant at that amplitude; :func:`linear_gains` is the
same gain of a :class:`~controllers.design_model.DesignModel`.

:func:`identify` fits the regulating design model's six physical constants (valve
flow gain ``K_q``, regulation lag ``tau_s``, damper resistance ``R_d``, gas
stiffness ``K_g``, set-pressure slope ``G``, coil lag ``tau_c``) to the describing
functions at the stated amplitudes (:data:`IDENTIFICATION`: 5 mm road sines, and
current sines that give the coil 60 mA at every frequency, both large enough to
open the lands), by least squares on the log gain and half the phase (rad) of the
body acceleration and the strut pressure, 0.5-10 Hz.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from scipy.optimize import least_squares

from suspension.actuators import make_actuator
from suspension.numerics.first_use import say, ticking
from suspension.simulator import BatchSimulator
from suspension.vehicle.corner import PlantParams
from suspension.vehicle.frequency_response import tone_amplitude
from suspension.vehicle.layout import Y

from .design_model import DesignModel, design_model

#: The identification's sines: frequencies (Hz), road amplitude (m), coil-current amplitude
#: (A) from ``coil_corner_Hz`` up, less below it by ``(f / corner)^2.5`` but at least
#: ``coil_min_A`` (a current sine moves the car by its integral: 60 mA at 0.5 Hz would take
#: it 0.1 m, past its stops; below about 10 mA the pilot's dead zone passes nothing).
IDENTIFICATION = {"frequencies_Hz": (0.5, 0.7, 1.0, 1.4, 2.0, 2.8, 4.0, 5.6, 8.0, 10.0),
                  "road_m": 0.005, "coil_A": 0.06, "coil_corner_Hz": 1.4,
                  "coil_min_A": 0.02}  # fmt: skip
#: The constants identified, by design_model's keyword, with the derived value they start at.
IDENTIFIED = ("flow_gain_m3_s_Pa", "regulation_time_constant_s", "damper_resistance_Pa_s_m3",
              "gas_stiffness_Pa_m3", "set_pressure_slope_Pa_A", "coil_time_constant_s")  # fmt: skip

#: Outputs compared, by the design model's measured-output row and the plant's slot.
OUTPUTS = {"body_accel": (0, Y.BODY_ACCEL), "travel": (1, Y.TRAVEL),
           "pressure_dev": (3, Y.STRUT_PRESSURE)}  # fmt: skip


def sine_gains(
    frequency_Hz, input_name: str, amplitude: float, actuator: str = "full_valve",
    car: PlantParams | None = None, control_period_s: float = 0.002, settle_s: float = 3.0,
    measure_periods: int = 6, height_hold: bool = True,
) -> dict[str, np.ndarray]:  # fmt: skip
    """Describing-function gains of the nonlinear plant, per output, at each frequency.

    Parameters
    ----------
    frequency_Hz : array_like
        Frequencies, Hz, each > 0 and below a fifth of the control rate.
    input_name : {"road", "command"}
        The input driven: the road elevation (amplitude in m) or the command (the coil current)
        about its static value (amplitude in A).
    amplitude : float or array_like
        The sine's amplitude (> 0), in the input's unit: one for all frequencies or
        one per frequency (:func:`coil_amplitude` holds the coil current's).
    control_period_s : float
        How often the command and the outputs are sampled, s.
    height_hold : bool
        Close passive's slow ride-height hold around the car (:func:`height_hold_gains`),
        as every controller in the benchmark has it. Without it a pressure valve holds no
        height: under 5 mm road sines at 1.0-1.4 Hz the car ratchets onto its stops
        (+-80 mm, measured), and the gains are those of a car on its stops.

    Returns
    -------
    dict
        Complex gain per output name of :data:`OUTPUTS`, (n_frequencies,) each, in the
        output's SI unit per the input's (the command's: the sine added to the hold's).

    Raises
    ------
    RuntimeError
        If a run leaves the physical range or its travel comes within 10 mm of a stop.
    """
    from .base import HeightHold

    f = np.atleast_1d(np.asarray(frequency_Hz, dtype=float))
    if input_name not in ("road", "command"):
        raise ValueError(f"input_name must be 'road' or 'command', got {input_name!r}")
    if not (np.all(np.isfinite(f)) and np.all(f > 0) and np.all(f < 0.2 / control_period_s)):
        raise ValueError(f"frequency_Hz must lie in (0, {0.2 / control_period_s:g}) Hz, got {f}")
    amp = np.broadcast_to(np.asarray(amplitude, dtype=float), f.shape).copy()
    if not (np.all(np.isfinite(amp)) and np.all(amp > 0)):
        raise ValueError(f"amplitude must be finite and > 0, got {amplitude!r}")
    sim = BatchSimulator(actuator, f.size, car=car, control_period_s=control_period_s)
    prm = sim.car
    i0 = sim.rest_command
    lo, hi = sim.command.low, sim.command.high
    if input_name == "command" and not (lo <= i0 - amp.max() and i0 + amp.max() <= hi):
        raise ValueError(f"amplitude must keep the command within [{lo:g}, {hi:g}] "
                         f"{sim.command.unit} about its rest {i0:.3f}, got "
                         f"{amplitude}")  # fmt: skip
    fmap = make_actuator(actuator).realiser(prm)
    k_h, ki_h, _ = height_hold_gains(actuator, prm)
    hold = HeightHold(k_h, ki_h)
    t_end = settle_s + measure_periods / f.min()
    n = math.ceil(t_end / control_period_s)
    w = 2 * np.pi * f[:, None]
    a_col = amp[:, None]
    outs = np.empty((n, f.size, len(OUTPUTS)))
    slots = [slot for _, slot in OUTPUTS.values()]
    zero = np.zeros((f.size, sim.n_road_samples))
    u = np.empty((n, f.size))
    travel = np.zeros(f.size)
    starts = np.ones(f.size, dtype=bool)
    worst = 0.0
    for k in range(n):
        t0 = sim.t[0]
        extra = np.zeros(f.size)
        if height_hold:
            extra = fmap.realise(hold.force(travel, starts, control_period_s), 0.0)
            extra = extra - fmap.rest_command
            starts[:] = False
        if input_name == "road":
            ts = sim.road_sample_times()
            z, dz = a_col * np.sin(w * ts), a_col * w * np.cos(w * ts)
            u_ext = np.zeros(f.size)
        else:
            z, dz = zero, zero
            u_ext = amp * np.sin(w[:, 0] * (t0 + 0.5 * control_period_s))
        cmd = np.clip(i0 + u_ext + extra, lo, hi)
        sim.advance(cmd, z, dz)
        u[k] = amp * np.sin(w[:, 0] * sim.t) if input_name == "road" else u_ext
        zr = amp * np.sin(w[:, 0] * sim.t) if input_name == "road" else np.zeros(f.size)
        dzr = amp * w[:, 0] * np.cos(w[:, 0] * sim.t) if input_name == "road" else zr
        out = sim.outputs(cmd, zr, dzr)
        travel = out[:, Y.TRAVEL].copy()
        worst = max(worst, float(np.max(np.abs(travel))))
        outs[k] = out[:, slots]
    if np.any(sim.failed()):
        raise RuntimeError(f"a sine run left the physical range: {sim.failures()}")
    stroke = min(prm.strut.bump_travel_m, prm.strut.rebound_travel_m)
    if worst > stroke - 0.01:
        raise RuntimeError(f"a sine run's travel reached {1e3 * worst:.0f} mm, within 10 mm of "
                           "a stop: its gains would be the stop's")  # fmt: skip
    t = (np.arange(n) + 1) * control_period_s
    gains = {name: np.empty(f.size, dtype=complex) for name in OUTPUTS}
    for j, fj in enumerate(f):
        keep = t >= t_end - measure_periods / fj - 1e-12
        tt = t[keep]
        ref = tone_amplitude(tt, _detrend(tt, u[keep, j]), fj)
        for c, name in enumerate(OUTPUTS):
            gains[name][j] = tone_amplitude(tt, _detrend(tt, outs[keep, j, c]), fj) / ref
    return gains


def height_hold_gains(actuator: str = "full_valve", car: PlantParams | None = None):
    """``(k, k_i, dc/dF)``: passive's height hold (N/m, N/(m s)) and the slope of the
    actuator's realiser at rest (command per N), for closing it around a linear model."""
    from .classical import PASSIVE_HEIGHT_N_M

    prm = car if car is not None else PlantParams()
    fmap = make_actuator(actuator).realiser(prm)
    df = 1.0
    up, down = fmap.realise(np.array([df, -df]), 0.0)
    slope = float((up - down) / (2 * df))
    return PASSIVE_HEIGHT_N_M, 0.5 * PASSIVE_HEIGHT_N_M, slope


def coil_amplitude(frequency_Hz, coil_current_A: float, car: PlantParams | None = None):
    """Command amplitudes (A) that give the coil current the amplitude ``coil_current_A``
    at each frequency through the coil's first-order lag (the design model's)."""
    from suspension.reduced.valve import ReducedValveParams

    tau = ReducedValveParams.from_full(
        car if car is not None else PlantParams()
    ).coil_time_constant_s
    f = np.atleast_1d(np.asarray(frequency_Hz, dtype=float))
    return coil_current_A * np.abs(1.0 + 2j * np.pi * f * tau)


def _detrend(t: np.ndarray, x: np.ndarray) -> np.ndarray:
    return x - np.polyval(np.polyfit(t, x, 1), t)


def closed_loop(model: DesignModel, height_hold: tuple[float, float, float] | None = None):
    """``(A, b, g, C)``: the design model with passive's height hold closed around it
    (:func:`linear_gains`; one state more, the travel's integral), or as it is; ``b`` and
    ``g`` the command's and the road velocity's columns, (n,)."""
    a, b, g, c = model.A, model.B[:, 0], model.G[:, 0], model.C
    if height_hold is None:
        return a, b, g, c
    k, ki, slope = height_hold
    travel = model.C[1]
    a = np.block([[model.A - slope * k * np.outer(b, travel), -slope * ki * b[:, None]],
                  [travel[None, :], np.zeros((1, 1))]])  # fmt: skip
    c = np.hstack([model.C, np.zeros((model.C.shape[0], 1))])
    return a, np.append(b, 0.0), np.append(g, 0.0), c


def linear_gains(
    model: DesignModel, frequency_Hz, input_name: str,
    height_hold: tuple[float, float, float] | None = None,
) -> dict[str, np.ndarray]:  # fmt: skip
    """The design model's gains from the road elevation or the command to :data:`OUTPUTS`.

    The road enters the design model as its velocity (``G``), so its elevation's
    gain is ``j w`` times that. ``height_hold``: :func:`height_hold_gains`' ``(k, k_i,
    dc/dF)``, closed around the model as :func:`sine_gains` closes it around the car
    (``u = u_in + dc/dF (-k s - k_i q)``, ``q' = s``).
    """
    f = np.atleast_1d(np.asarray(frequency_Hz, dtype=float))
    a, b, g, c = closed_loop(model, height_hold)
    n = a.shape[0]
    gains = {name: np.empty(f.size, dtype=complex) for name in OUTPUTS}
    for j, fj in enumerate(f):
        jw = 2j * np.pi * fj
        x = np.linalg.solve(jw * np.eye(n) - a, g * jw if input_name == "road" else b)
        for name, (row, _) in OUTPUTS.items():
            gains[name][j] = c[row] @ x
    return gains


def identification_gains(car: PlantParams | None = None) -> dict[str, dict[str, np.ndarray]]:
    """The full-valve car's describing functions at :data:`IDENTIFICATION`'s sines."""
    f = np.array(IDENTIFICATION["frequencies_Hz"])
    return {"road": sine_gains(f, "road", IDENTIFICATION["road_m"], car=car),
            "command": sine_gains(f, "command", identification_command_amplitude(f, car),
                                  car=car)}  # fmt: skip


def identification_command_amplitude(frequency_Hz, car: PlantParams | None = None) -> np.ndarray:
    """The identification's command amplitudes, A (:data:`IDENTIFICATION`)."""
    f = np.atleast_1d(np.asarray(frequency_Hz, dtype=float))
    coil = np.maximum(IDENTIFICATION["coil_A"]
                      * np.minimum(1.0, f / IDENTIFICATION["coil_corner_Hz"]) ** 2.5,
                      IDENTIFICATION["coil_min_A"])  # fmt: skip
    return coil_amplitude(f, 1.0, car) * coil


def fit(gains: dict, car: PlantParams | None = None) -> dict[str, float]:
    """The :data:`IDENTIFIED` constants whose design model best matches ``gains`` (module doc)."""
    f = np.array(IDENTIFICATION["frequencies_Hz"])
    start = derived_constants(car)

    def model(x: np.ndarray) -> DesignModel:
        kw = {k: start[k] * math.exp(v) for k, v in zip(IDENTIFIED, x, strict=True)}
        return design_model(car, **kw)

    hold = height_hold_gains("full_valve", car)

    def residual(x: np.ndarray) -> np.ndarray:
        m, r = model(x), []
        for inp, g in gains.items():
            lin = linear_gains(m, f, inp, hold)
            for k in ("body_accel", "pressure_dev"):
                r += [np.log(np.abs(g[k]) / np.abs(lin[k])), 0.5 * np.angle(g[k] / lin[k])]
        return np.concatenate(r)

    sol = least_squares(residual, np.zeros(len(IDENTIFIED)))
    return {k: float(f"{start[k] * math.exp(v):.4g}")
            for k, v in zip(IDENTIFIED, sol.x, strict=True)}  # fmt: skip


def derived_constants(car: PlantParams | None = None) -> dict[str, float]:
    """The :data:`IDENTIFIED` constants as the derived design model has them."""
    from suspension.reduced.valve import ReducedValveParams
    from suspension.vehicle.layout import pack_plant_params

    from .design_model import E_TYP_PA, strut_small_signal

    prm = car if car is not None else PlantParams()
    rv = ReducedValveParams.from_full(prm)
    vp = pack_plant_params(prm)[0]
    i0 = float(rv.current_for_pressure_A(prm.static_pressure_Pa))
    k_g, r_d = strut_small_signal(prm)
    return {"flow_gain_m3_s_Pa": rv.flow_m3_s(E_TYP_PA, i0, vp) / E_TYP_PA,
            "regulation_time_constant_s": rv.regulation_time_constant_s(E_TYP_PA, i0, vp),
            "damper_resistance_Pa_s_m3": r_d, "gas_stiffness_Pa_m3": k_g,
            "set_pressure_slope_Pa_A": rv.set_pressure_slope_Pa_A(i0),
            "coil_time_constant_s": rv.coil_time_constant_s}  # fmt: skip


@functools.lru_cache(maxsize=8)
def identify(car: PlantParams | None = None) -> dict[str, float]:
    """:func:`fit` to :func:`identification_gains`: the identified constants of ``car``
    (about 10 s, said on stderr with a line every 10 s; cached per car)."""
    what = "identifying a design model from the full valve's describing functions"
    say(f"{what}, about 10 s")
    with ticking(what):
        return fit(identification_gains(car), car)
