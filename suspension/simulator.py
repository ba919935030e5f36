"""One interface to the compiled kernels: ``B`` cars, either valve model, a control period.

:class:`BatchSimulator` owns the per-car state, parameters, time and status
arrays and calls :func:`~suspension.integrator.rollout_batch` (full valve,
ROS2) or :func:`~suspension.reduced_plant.reduced_rollout_batch` (reduced
valve, RK4). The road under each car is given by the caller as samples over
the next control period at :meth:`BatchSimulator.road_sample_times`, so
that roads can be pre-tabulated and interpolated in bulk.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numba import njit, prange

from .fixed_step import DEFAULT_PHYSICS_STEP_S, substeps
from .fluid import P_ATM_PA
from .integrator import describe_status, empty_status, rollout_batch, rollout_serial
from .plant import N_INPUTS, N_OUTPUTS, N_PLANT_STATES, PP, U, X, plant_outputs
from .plant_model import Plant
from .reduced_plant import (
    SPOOL,
    reduced_outputs,
    reduced_rollout_batch,
    reduced_rollout_serial,
)
from .reduced_valve import ReducedValveParams
from .valve_model import VX

ValveModel = Literal["full", "reduced"]
VALVE_MODELS: tuple[str, ...] = ("full", "reduced")

#: Fewer cars than this run on the calling thread (the same per-car code, no thread start-up).
SERIAL_BELOW = 2

#: Physics step of each valve model: the largest that meets its accuracy bar.
DEFAULT_STEPS_S: dict[str, float] = {"full": DEFAULT_PHYSICS_STEP_S, "reduced": 5e-3}


def check_valve_model(valve_model: str) -> str:
    """Return ``valve_model`` if known; ValueError naming the valid ones otherwise."""
    if valve_model not in VALVE_MODELS:
        raise ValueError(f"valve_model must be one of {VALVE_MODELS}, got {valve_model!r}")
    return valve_model


def reduced_equilibrium(plant: Plant, rv: ReducedValveParams) -> tuple[np.ndarray, float]:
    """Rest state and current of the reduced plant on a level road.

    The strut pressure carries the sprung weight, the gas is compressed to
    it, the set pressure equals it (the table inverted on its rising part),
    the car is at its static ride height and nothing moves. Closed form: no
    Newton solve of the full valve.
    """
    pp = plant.pp
    p_static = plant.params.static_pressure_Pa
    i_rest = float(rv.current_for_pressure_A(p_static))
    y = np.zeros(N_PLANT_STATES)
    y[VX.I_SOL] = i_rest
    y[SPOOL] = 0.0  # centred: both lands closed, the set pressure is the strut's
    y[X.P_CYL] = p_static
    y[X.V_GAS] = pp[PP.V_ACC] * (pp[PP.P_PRE_ABS] / (p_static + P_ATM_PA)) ** (1.0 / pp[PP.N_GAS])
    return y, i_rest


@njit(cache=True, parallel=True)
def full_outputs_batch(y, current_A, road_m, road_rate_m_s, vp, pp, out):
    """``out[b] = plant_outputs(y[b], ...)`` for every car, full valve."""
    for b in prange(y.shape[0]):
        u = np.empty(N_INPUTS)
        u[U.CURRENT] = current_A[b]
        u[U.ROAD] = road_m[b]
        u[U.ROAD_RATE] = road_rate_m_s[b]
        plant_outputs(y[b], u, vp[b], pp[b], out[b])


@njit(cache=True, parallel=True)
def reduced_outputs_batch(y, road_m, road_rate_m_s, rv, vp, pp, out):
    """``out[b] = reduced_outputs(y[b], ...)`` for every car."""
    for b in prange(y.shape[0]):
        reduced_outputs(y[b], road_m[b], road_rate_m_s[b], rv[b], vp[b], pp[b], out[b])


def _as_array(a, shape: tuple[int, ...]) -> np.ndarray:
    """``a`` as a C-contiguous float array of ``shape`` (no copy if it already is one)."""
    if not (isinstance(a, np.ndarray) and a.dtype == np.float64 and a.flags.c_contiguous):
        a = np.ascontiguousarray(a, dtype=float)
    if a.shape != shape:
        try:
            a = a.reshape(shape)
        except ValueError:
            raise ValueError(f"expected an array of shape {shape}, got {a.shape}") from None
    return a


class BatchSimulator:
    """``n_cars`` independent quarter cars advanced one control period at a time.

    Parameters
    ----------
    plant : Plant
        The plant whose parameters every car starts with.
    n_cars : int
        Number of cars, >= 1.
    valve_model : {"full", "reduced"}
        Which valve model the kernel integrates.
    control_period_s : float
        Time between calls of :meth:`advance`, s; a whole multiple of the physics step.
    physics_step_s : float, optional
        Kernel step, s; default :data:`DEFAULT_STEPS_S` of the valve model.
    reduced_valve : ReducedValveParams, optional
        The reduced valve; default identified from ``plant``'s full one.
    """

    def __init__(
        self,
        plant: Plant,
        n_cars: int,
        *,
        valve_model: ValveModel = "full",
        control_period_s: float = 0.01,
        physics_step_s: float | None = None,
        reduced_valve: ReducedValveParams | None = None,
    ) -> None:
        if not isinstance(n_cars, (int, np.integer)) or n_cars < 1:
            raise ValueError(f"n_cars must be an integer >= 1, got {n_cars!r}")
        self.valve_model = check_valve_model(valve_model)
        self.plant = plant
        self.n_cars = int(n_cars)
        h = DEFAULT_STEPS_S[valve_model] if physics_step_s is None else physics_step_s
        self.n_substeps = substeps(control_period_s, h)
        self.control_period_s = float(control_period_s)
        self.physics_step_s = self.control_period_s / self.n_substeps
        self.vp = np.tile(plant.vp, (n_cars, 1))
        self.pp = np.tile(plant.pp, (n_cars, 1))
        if valve_model == "reduced":
            self.reduced_valve = (
                reduced_valve
                if reduced_valve is not None
                else ReducedValveParams.from_full(plant.params)
            )
            self.rv = np.tile(self.reduced_valve.pack(), (n_cars, 1))
            rest, i_rest = reduced_equilibrium(plant, self.reduced_valve)
        else:
            self.reduced_valve = None
            self.rv = np.zeros((n_cars, 1))
            eq = plant.equilibrium()
            rest, i_rest = eq.state.copy(), eq.current_A
        self.rest_state = rest
        self.rest_current_A = i_rest
        self.y = np.tile(rest, (n_cars, 1))
        self.t = np.zeros(n_cars)
        self.status = empty_status(n_cars)
        self._out = np.empty((n_cars, N_OUTPUTS))

    # --- time and road -----------------------------------------------------------------

    @property
    def n_road_samples(self) -> int:
        """Road samples per car per control period."""
        return self.n_substeps if self.valve_model == "full" else 2 * self.n_substeps + 1

    def road_sample_times(self) -> np.ndarray:
        """Times (B, n_road_samples) at which :meth:`advance` wants each car's road, s.

        Full valve: the midpoints of the physics steps; reduced: every half
        step from the start to the end of the period.
        """
        h = self.physics_step_s
        if self.valve_model == "full":
            offs = (np.arange(self.n_substeps) + 0.5) * h
        else:
            offs = np.arange(2 * self.n_substeps + 1) * (0.5 * h)
        return self.t[:, None] + offs[None, :]

    # --- state -------------------------------------------------------------------------

    def reset(self, cars: np.ndarray | None = None, states: np.ndarray | None = None) -> None:
        """Put ``cars`` (a boolean mask or indices; all if None) at rest, t = 0, status OK."""
        idx = np.arange(self.n_cars) if cars is None else np.asarray(cars)
        self.y[idx] = self.rest_state if states is None else states
        self.t[idx] = 0.0
        self.status[idx] = empty_status(1)[0]

    def advance(self, current_A: np.ndarray, road_m: np.ndarray, road_rate_m_s: np.ndarray) -> None:
        """Advance every OK car one control period with its current held.

        ``road_m`` and ``road_rate_m_s`` are (B, :attr:`n_road_samples`) at
        :meth:`road_sample_times`. Cars that leave the physical range get a
        status row (:meth:`failures`) and are not advanced again until reset.
        """
        cur = _as_array(current_A, (self.n_cars,))
        z = _as_array(road_m, (self.n_cars, self.n_road_samples))
        dz = _as_array(road_rate_m_s, (self.n_cars, self.n_road_samples))
        serial = self.n_cars < SERIAL_BELOW
        if self.valve_model == "full":
            (rollout_serial if serial else rollout_batch)(
                self.y, cur, z, dz, self.vp, self.pp, self.physics_step_s, self.t, self.status
            )
        else:
            (reduced_rollout_serial if serial else reduced_rollout_batch)(
                self.y, cur, z, dz, self.rv, self.vp, self.pp, self.physics_step_s, self.t,
                self.status,
            )  # fmt: skip
        self.t += self.control_period_s

    def outputs(self, current_A: np.ndarray, road_m: np.ndarray, road_rate_m_s: np.ndarray):
        """Measured outputs (B, N_OUTPUTS), slots :class:`~suspension.plant.Y`, at the cars' now."""
        cur = np.ascontiguousarray(current_A, dtype=float).reshape(self.n_cars)
        z = np.ascontiguousarray(road_m, dtype=float).reshape(self.n_cars)
        dz = np.ascontiguousarray(road_rate_m_s, dtype=float).reshape(self.n_cars)
        if self.valve_model == "full":
            full_outputs_batch(self.y, cur, z, dz, self.vp, self.pp, self._out)
        else:
            reduced_outputs_batch(self.y, z, dz, self.rv, self.vp, self.pp, self._out)
        return self._out.copy()

    def failed(self) -> np.ndarray:
        """Boolean mask of cars that have left the physical range."""
        return self.status[:, 0] != 0

    def failures(self) -> list[tuple[int, str]]:
        """``(car, description)`` of every failed car."""
        return [(int(b), describe_status(self.status[b])) for b in np.flatnonzero(self.failed())]
