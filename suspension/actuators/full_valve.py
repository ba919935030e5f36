"""``full_valve``: the seed paper's valve, every chamber and body, on the ROS2 kernel.

The plant of :mod:`suspension.vehicle.plant` (valve of :mod:`suspension.valve.model`,
strut, quarter car, the supply's unloading valve; 20 states,
:class:`~suspension.vehicle.plant.X`) integrated by the compiled ROS2 kernel with the
analytic Jacobian (:mod:`suspension.vehicle.integrator`).
Command: the solenoid current, 0 A to the rated current. The current driver may add a
dither (:mod:`suspension.valve.driver`; parameters ``dither_A`` and ``dither_Hz``, off by
default): ``full_valve:dither_A=0.2,dither_Hz=40``.
"""

from __future__ import annotations

import functools
from typing import ClassVar

import numpy as np
from numba import njit, prange

from suspension import _validate as v
from suspension.numerics.first_use import first_use
from suspension.numerics.kernel_status import empty_status
from suspension.valve.driver import MAX_DITHER_HZ, MIN_DITHER_HZ, Dither
from suspension.valve.model import VX
from suspension.vehicle.corner import PlantParams
from suspension.vehicle.fixed_step import DEFAULT_PHYSICS_STEP_S
from suspension.vehicle.integrator import NV, full_valve_kernels, pack_full_params
from suspension.vehicle.layout import PP, Y, pack_plant_params
from suspension.vehicle.plant import N_INPUTS, U, X, plant_outputs, state_names
from suspension.vehicle.plant_model import Plant

from .base import Command, Realiser
from .valve_force_map import PressureValve, ValveForceMap


@njit(cache=True)
def _full_outputs_one(y, current_A, road_m, road_rate_m_s, p, out):
    u = np.empty(N_INPUTS)
    u[U.CURRENT] = current_A
    u[U.ROAD] = road_m
    u[U.ROAD_RATE] = road_rate_m_s
    plant_outputs(y, u, p[:NV], p[NV:], out)


@njit(cache=True, parallel=True)
def full_outputs_batch(y, current_A, road_m, road_rate_m_s, p, out):
    """``out[b] = plant_outputs(y[b], ...)`` for every car (packed parameters), threaded."""
    for b in prange(y.shape[0]):
        _full_outputs_one(y[b], current_A[b], road_m[b], road_rate_m_s[b], p[b], out[b])


@njit(cache=True)
def full_outputs_serial(y, current_A, road_m, road_rate_m_s, p, out):
    """:func:`full_outputs_batch` on the calling thread."""
    for b in range(y.shape[0]):
        _full_outputs_one(y[b], current_A[b], road_m[b], road_rate_m_s[b], p[b], out[b])


@functools.lru_cache(maxsize=4096)
def full_valve_rest(params: PlantParams) -> tuple[np.ndarray, float]:
    """Rest state and current of the full plant (a Newton solve; cached per car).

    The first guess of a car's Newton solve is the rest of the *anchor* car of its valve
    and supply (:func:`_anchor_rest`: the default corner on them), a solve of about 1 ms;
    only the anchor itself, a car whose Newton solve fails from it, or a valve and supply
    that cannot carry the default corner start from the valve's steady state on the test
    rig (a stiff simulation of about 2.4 s). Either way the result is the equilibrium to
    the solver's tolerance (``tests/test_actuators.py`` compares them), so a randomised
    fleet's resets cost milliseconds, not seconds per car.
    """
    anchor = _anchor_rest(params.valve, params.supply)
    if anchor is not None and params != anchor[0]:
        try:
            eq = Plant(params).equilibrium(rig_state=anchor[1])
            return eq.state.copy(), eq.current_A
        except RuntimeError:  # too far from the anchor: the rig's guess below
            pass
    eq = Plant(params).equilibrium()
    return eq.state.copy(), eq.current_A


@functools.lru_cache(maxsize=16)
def _anchor_rest(valve, supply) -> tuple[PlantParams, np.ndarray] | None:
    """The default corner on ``valve`` and ``supply`` and its rest state, or None if they
    cannot carry it."""
    try:
        anchor = PlantParams(valve=valve, supply=supply)
    except ValueError:
        return None
    eq = Plant(anchor).equilibrium()
    return anchor, eq.state.copy()


def valve_command(params: PlantParams) -> Command:
    """The solenoid current, 0 A to the rated current."""
    return Command("current", "A", 0.0, params.valve.solenoid.rated_current_A)


def valve_state_scale() -> np.ndarray:
    """Excursions of the 20 valve-plant states (:class:`~suspension.vehicle.plant.X`)."""
    s = np.empty(len(state_names()))
    s[VX.I_SOL] = 0.8
    s[[VX.X_P]] = 1e-4
    s[[VX.V_P, VX.V_S]] = 0.1
    s[[VX.Z_P, VX.Z_S]] = 1e-7
    s[VX.X_S] = 1e-3
    s[VX.P1 : VX.P6 + 1] = 5e6
    s[X.P_CYL] = 3e6
    s[X.V_GAS] = 1e-4
    s[[X.Z_BODY, X.Z_WHEEL]] = 0.1
    s[[X.V_BODY, X.V_WHEEL]] = 1.0
    s[X.SUPPLY_LOADED] = 1.0
    return s


class FullValve(PressureValve):
    """The full valve model (module docstring).

    Parameters
    ----------
    dither_A : float
        Amplitude of the current driver's dither, A (0: off), at most the coil's rated
        current (checked per car).
    dither_Hz : float
        Its frequency, Hz (:class:`~suspension.valve.driver.Dither`'s range).
    """

    name = "full_valve"
    state_names: ClassVar[tuple[str, ...]] = tuple(state_names())
    default_step_s = DEFAULT_PHYSICS_STEP_S
    road_sampling = "midpoint"

    def __init__(self, dither_A: float = 0.0, dither_Hz: float = 40.0) -> None:
        self.dither = Dither(
            amplitude_A=v.non_negative("full_valve: dither_A", dither_A),
            frequency_Hz=v.in_range(
                "full_valve: dither_Hz", dither_Hz, MIN_DITHER_HZ, MAX_DITHER_HZ
            ),
        )

    def command(self, params: PlantParams) -> Command:
        return valve_command(params)

    def pack(self, params: PlantParams) -> tuple[np.ndarray, ...]:
        vp, pp = pack_plant_params(params)
        if self.dither.on:
            rated = params.valve.solenoid.rated_current_A
            if self.dither.amplitude_A > rated:
                raise ValueError(f"full_valve: dither_A must lie in [0, {rated:g}] (the coil's "
                                 f"rated current), got {self.dither.amplitude_A!r}")  # fmt: skip
            pp[PP.DITHER_A] = self.dither.amplitude_A
            pp[PP.DITHER_HZ] = self.dither.frequency_Hz
        return (pack_full_params(vp, pp),)

    def rest(self, params: PlantParams) -> tuple[np.ndarray, float]:
        y, i = full_valve_rest(params)
        return y.copy(), i

    def prepare(self) -> None:
        first_use("compiling full_valve kernels", 27, _warm_up, __name__, compiled_only=True)

    def advance(self, y, command, road_m, road_rate_m_s, packed, h, t0, status, serial) -> None:
        batch, one_thread = full_valve_kernels()
        kernel = one_thread if serial else batch
        kernel(y, command, road_m, road_rate_m_s, packed[0], h, t0, status)

    def outputs(self, y, command, road_m, road_rate_m_s, packed, out, serial=True) -> None:
        kernel = full_outputs_serial if serial else full_outputs_batch
        kernel(y, command, road_m, road_rate_m_s, *packed, out)

    def state_scale(self) -> np.ndarray:
        return valve_state_scale()

    def realiser(self, params: PlantParams) -> Realiser:
        return ValveForceMap(params, self.command(params))

    def __repr__(self) -> str:
        if not self.dither.on:
            return "FullValve()"
        d = self.dither
        return f"FullValve(dither_A={d.amplitude_A!r}, dither_Hz={d.frequency_Hz!r})"


def _warm_up() -> None:
    """Compile (or load) both rollouts and the output map on one short step at rest."""
    params = PlantParams()
    model = FullValve()
    y, i = model.rest(params)
    p = model.pack(params)
    for serial in (True, False):
        model.advance(y[None, :].copy(), np.array([i]), np.zeros((1, 1)), np.zeros((1, 1)),
                      (p[0][None, :],), 1e-4, np.zeros(1), empty_status(1), serial)  # fmt: skip
    for outputs in (full_outputs_serial, full_outputs_batch):
        outputs(y[None, :], np.array([i]), np.zeros(1), np.zeros(1), p[0][None, :],
                np.empty((1, len(Y))))  # fmt: skip
