"""``reduced_valve``: the valve's main stage with everything faster taken as instantaneous.

The reduced valve of :mod:`suspension.reduced.valve` (identified from the
full valve's own equations and steady states, cached on disk) in the plant
of :mod:`suspension.reduced.plant`, on its own compiled RK4
(:func:`~suspension.reduced.plant.reduced_rollout_one`) with the spool's
regulating mode stabilised. It
keeps the full plant's 19-slot layout (:class:`~suspension.vehicle.plant.X`),
advancing only the coil current, the spool, the gas volume and the car; the
pilot's stiction state lives in the poppet's friction slot. Command: the
solenoid current.

A car of the randomised fleet shares the reduced valve identified for the
nominal car it was drawn around (its valve and supply do not change).
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from numba import njit, prange

from suspension.numerics.first_use import first_use
from suspension.numerics.kernel_status import empty_status
from suspension.reduced.plant import (
    NP,
    NV,
    PILOT_PLAY,
    SPOOL,
    pack_reduced_params,
    reduced_kernels,
    reduced_outputs,
)
from suspension.reduced.valve import ReducedValveParams
from suspension.valve.model import VX
from suspension.vehicle.corner import PlantParams
from suspension.vehicle.layout import Y, pack_plant_params
from suspension.vehicle.plant import N_PLANT_STATES, X, state_names

from .base import Command, Realiser
from .full_valve import valve_command, valve_state_scale
from .valve_force_map import PressureValve, ValveForceMap


@njit(cache=True)
def _outputs_one(y, road_m, road_rate_m_s, p, out):
    reduced_outputs(y, road_m, road_rate_m_s, p[NV + NP :], p[:NV], p[NV : NV + NP], out)


@njit(cache=True, parallel=True)
def reduced_outputs_batch(y, road_m, road_rate_m_s, p, out):
    """``out[b] = reduced_outputs(y[b], ...)`` for every car (packed parameters), threaded."""
    for b in prange(y.shape[0]):
        _outputs_one(y[b], road_m[b], road_rate_m_s[b], p[b], out[b])


@njit(cache=True)
def reduced_outputs_serial(y, road_m, road_rate_m_s, p, out):
    """:func:`reduced_outputs_batch` on the calling thread."""
    for b in range(y.shape[0]):
        _outputs_one(y[b], road_m[b], road_rate_m_s[b], p[b], out[b])


def reduced_equilibrium(params: PlantParams, rv: ReducedValveParams) -> tuple[np.ndarray, float]:
    """Rest state and current of the reduced plant on a level road.

    The strut pressure carries the sprung weight, the gas is compressed to
    it, the set pressure equals it (the table inverted on its rising part),
    the car is at its static ride height and nothing moves. Closed form: no
    Newton solve of the full valve.
    """
    p_static = params.static_pressure_Pa
    i_rest = float(rv.current_for_pressure_A(p_static))
    y = np.zeros(N_PLANT_STATES)
    y[VX.I_SOL] = i_rest
    y[SPOOL] = 0.0  # centred: both lands closed, the set pressure is the strut's
    y[X.P_CYL] = p_static
    y[X.V_GAS] = params.strut.gas_volume_at(p_static)
    if params.supply.kind == "accumulator":  # charged to its cut-out, the pump unloaded
        y[VX.P1] = rv.supply_pressure_Pa
        y[X.SUPPLY_LOADED] = 0.0
    return y, i_rest


class ReducedValve(PressureValve):
    """The reduced valve (module docstring).

    Parameters
    ----------
    reduced_valve : ReducedValveParams, optional
        The reduced valve itself; by default identified from the car's full
        valve on first use (a few seconds, then cached on disk).
    """

    name = "reduced_valve"
    state_names: ClassVar[tuple[str, ...]] = tuple(state_names())
    default_step_s = 5e-3
    road_sampling = "half_step"

    def __init__(self, reduced_valve: ReducedValveParams | None = None) -> None:
        if reduced_valve is not None and not isinstance(reduced_valve, ReducedValveParams):
            raise ValueError(
                f"reduced_valve must be a ReducedValveParams, got {type(reduced_valve).__name__}"
            )
        self._given = reduced_valve
        self._identified: dict[tuple, ReducedValveParams] = {}

    def reduced_valve(self, params: PlantParams) -> ReducedValveParams:
        """The reduced valve of the car ``params`` (given, or identified from its valve)."""
        if self._given is not None:
            return self._given
        key = (params.valve, params.supply)
        if key not in self._identified:
            self._identified[key] = first_use(
                "identifying the reduced valve from the full one",
                5,
                lambda: ReducedValveParams.from_full(params),
                "suspension.reduced.valve",
            )
        return self._identified[key]

    def command(self, params: PlantParams) -> Command:
        return valve_command(params)

    def pack(self, params: PlantParams) -> tuple[np.ndarray, ...]:
        vp, pp = pack_plant_params(params)
        return (pack_reduced_params(vp, pp, self.reduced_valve(params).pack()),)

    def rest(self, params: PlantParams) -> tuple[np.ndarray, float]:
        return reduced_equilibrium(params, self.reduced_valve(params))

    def prepare(self) -> None:
        first_use("compiling reduced_valve kernels", 4, _warm_up, __name__, compiled_only=True)

    def advance(self, y, command, road_m, road_rate_m_s, packed, h, t0, status, serial) -> None:
        batch, one_thread = reduced_kernels()
        (one_thread if serial else batch)(y, command, road_m, road_rate_m_s, packed[0], h, t0,
                                          status)  # fmt: skip

    def outputs(self, y, command, road_m, road_rate_m_s, packed, out, serial=True) -> None:
        kernel = reduced_outputs_serial if serial else reduced_outputs_batch
        kernel(y, road_m, road_rate_m_s, *packed, out)

    def state_scale(self) -> np.ndarray:
        s = valve_state_scale()
        s[PILOT_PLAY] = 1e-5  # the pilot's play: a spool displacement flow (0.13 m/s), m^3/s
        return s

    def realiser(self, params: PlantParams) -> Realiser:
        return ValveForceMap(params, self.command(params), self.reduced_valve(params))

    def __repr__(self) -> str:
        return "ReducedValve()" if self._given is None else f"ReducedValve({self._given!r})"


def _warm_up() -> None:
    """Compile (or load) both rollouts and the output map on one step at rest."""
    params = PlantParams()
    model = ReducedValve()
    y, i = model.rest(params)
    p = (model.pack(params)[0][None, :],)
    for serial in (True, False):
        model.advance(y[None, :].copy(), np.array([i]), np.zeros((1, 3)), np.zeros((1, 3)), p,
                      1e-3, np.zeros(1), empty_status(1), serial)  # fmt: skip
        model.outputs(y[None, :], np.array([i]), np.zeros(1), np.zeros(1), p,
                      np.empty((1, len(Y))), serial)  # fmt: skip
