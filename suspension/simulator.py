"""One interface to every actuator's kernel: ``B`` cars, a control period at a time.

:class:`BatchSimulator` owns the per-car state, parameters, time and status
arrays and hands them to the actuator model's kernel
(:meth:`~suspension.actuators.base.Actuator.advance`); it never asks which
model it has. The road under each car is given by the caller as samples over
the next control period at :meth:`BatchSimulator.road_sample_times`, so that
roads can be pre-tabulated and interpolated in bulk.
"""

from __future__ import annotations

import math
import time

import numpy as np
from numba import njit

from suspension.actuators import Actuator, make_actuator
from suspension.numerics.kernel_status import describe_status, empty_status
from suspension.numerics.thread_policy import AdaptiveThreads
from suspension.vehicle.corner import PlantParams
from suspension.vehicle.fixed_step import substeps
from suspension.vehicle.layout import N_OUTPUTS

#: Fewer cars than this run on the calling thread (the same per-car code, no thread start-up).
SERIAL_BELOW = 2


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


@njit(cache=True)
def _first_bad_input(cmd, z, dz, low, high) -> int:
    """0 if every input is fine; 1 a command out of [low, high] or NaN, 2 the road, 3 its rate."""
    tol = 1e-9 * (high - low)
    for b in range(cmd.size):
        if not (low - tol <= cmd[b] <= high + tol):
            return 1
    for b in range(z.shape[0]):
        for j in range(z.shape[1]):
            if not math.isfinite(z[b, j]):
                return 2
            if not math.isfinite(dz[b, j]):
                return 3
    return 0


class BatchSimulator:
    """``n_cars`` independent quarter cars advanced one control period at a time.

    Parameters
    ----------
    model : Actuator or str
        The plant variant (:mod:`suspension.actuators`), or its registry name.
    n_cars : int
        Number of cars, >= 1.
    car : PlantParams, optional
        The car every one of them starts as (:meth:`set_car` changes one);
        the default corner by default.
    control_period_s : float
        Time between calls of :meth:`advance`, s; a whole multiple of the physics step.
    physics_step_s : float, optional
        Kernel step, s; default the model's own.

    Notes
    -----
    A batch of cars runs on numba's threads or on the calling thread,
    whichever measures faster on this machine now (:mod:`~suspension.numerics.thread_policy`;
    ``SUSPENSION_THREADING`` overrides it); one car always on the calling thread.
    """

    def __init__(
        self,
        model: Actuator | str,
        n_cars: int,
        *,
        car: PlantParams | None = None,
        control_period_s: float = 0.01,
        physics_step_s: float | None = None,
    ) -> None:
        if not isinstance(n_cars, (int, np.integer)) or n_cars < 1:
            raise ValueError(f"n_cars must be an integer >= 1, got {n_cars!r}")
        if car is not None and not isinstance(car, PlantParams):
            raise ValueError(f"car must be a PlantParams, got {type(car).__name__}")
        self.model = make_actuator(model)
        self.car = car if car is not None else PlantParams()
        self.n_cars = int(n_cars)
        h = self.model.default_step_s if physics_step_s is None else physics_step_s
        self.n_substeps = substeps(control_period_s, h)
        self.control_period_s = float(control_period_s)
        self.physics_step_s = self.control_period_s / self.n_substeps
        self.command = self.model.command(self.car)
        self.model.prepare()
        packed = self.model.pack(self.car)
        self.packed = tuple(np.tile(a, (self.n_cars, 1)) for a in packed)
        rest, c_rest = self.model.rest(self.car)
        self.rest_state = rest
        self.rest_command = float(c_rest)
        self.y = np.tile(rest, (self.n_cars, 1))
        self.t = np.zeros(self.n_cars)
        self.status = empty_status(self.n_cars)
        self._out = np.empty((self.n_cars, N_OUTPUTS))
        self.threads = AdaptiveThreads()
        self._serial = self.n_cars < SERIAL_BELOW

    def set_car(self, b: int, car: PlantParams,
                filled_for: PlantParams | None = None) -> tuple[np.ndarray, float]:  # fmt: skip
        """Make car ``b`` the car ``car``; return its rest ``(state, command)``, or where it is
        parked with its strut filled for ``filled_for`` (:meth:`Actuator.parked`)."""
        for arr, a in zip(self.packed, self.model.pack(car), strict=True):
            arr[b] = a
        if filled_for is None or filled_for == car:
            return self.model.rest(car)
        return self.model.parked(car, filled_for)

    # --- time and road -----------------------------------------------------------------

    @property
    def road_stride(self) -> int:
        """Road samples by which one control period moves the window on."""
        return self.n_substeps if self.model.road_sampling == "midpoint" else 2 * self.n_substeps

    @property
    def n_road_samples(self) -> int:
        """Road samples per car per control period."""
        return self.road_stride + (0 if self.model.road_sampling == "midpoint" else 1)

    def road_sample_offsets(self) -> np.ndarray:
        """Times within a control period at which :meth:`advance` wants the road, s.

        ``midpoint``: the midpoints of the physics steps; ``half_step``: every
        half step from the start to the end of the period.
        """
        h = self.physics_step_s
        if self.model.road_sampling == "midpoint":
            return (np.arange(self.n_substeps) + 0.5) * h
        return np.arange(2 * self.n_substeps + 1) * (0.5 * h)

    def road_sample_times(self) -> np.ndarray:
        """Times (B, n_road_samples) at which :meth:`advance` wants each car's road, s."""
        return self.t[:, None] + self.road_sample_offsets()[None, :]

    # --- state -------------------------------------------------------------------------

    def reset(self, cars: np.ndarray | None = None, states: np.ndarray | None = None) -> None:
        """Put ``cars`` (a boolean mask or indices; all if None) at rest, t = 0, status OK."""
        idx = np.arange(self.n_cars) if cars is None else np.asarray(cars)
        self.y[idx] = self.rest_state if states is None else states
        self.t[idx] = 0.0
        self.status[idx] = empty_status(1)[0]

    def advance(self, command: np.ndarray, road_m: np.ndarray, road_rate_m_s: np.ndarray) -> None:
        """Advance every OK car one control period with its command held.

        ``command`` (B,) is in the model's command unit (:attr:`command`);
        ``road_m`` and ``road_rate_m_s`` are (B, :attr:`n_road_samples`) at
        :meth:`road_sample_times`. Cars that leave the physical range get a
        status row (:meth:`failures`) and are not advanced again until reset.
        """
        cmd = _as_array(command, (self.n_cars,))
        z = _as_array(road_m, (self.n_cars, self.n_road_samples))
        dz = _as_array(road_rate_m_s, (self.n_cars, self.n_road_samples))
        bad = _first_bad_input(cmd, z, dz, self.command.low, self.command.high)
        if bad:
            self._raise_bad_input(bad, cmd)
        serial = self.n_cars < SERIAL_BELOW or self.threads.choose()
        t0 = time.perf_counter()
        self.model.advance(self.y, cmd, z, dz, self.packed, self.physics_step_s, self.t,
                           self.status, serial)  # fmt: skip
        if self.n_cars >= SERIAL_BELOW:
            self.threads.record(serial, time.perf_counter() - t0)
        self._serial = self.threads.serial or self.n_cars < SERIAL_BELOW
        self.t += self.control_period_s

    def _raise_bad_input(self, bad: int, cmd: np.ndarray) -> None:
        c = self.command
        if bad == 1:
            raise ValueError(
                f"command must be finite and within [{c.low:g}, {c.high:g}] {c.unit} "
                f"({c.name}), got {cmd}"
            )
        raise ValueError(f"{'road_m' if bad == 2 else 'road_rate_m_s'} must be finite")

    def outputs(self, command: np.ndarray, road_m: np.ndarray, road_rate_m_s: np.ndarray):
        """Outputs (B, N_OUTPUTS) now, slots :class:`~suspension.vehicle.layout.Y`."""
        cmd = _as_array(command, (self.n_cars,))
        z = _as_array(road_m, (self.n_cars,))
        dz = _as_array(road_rate_m_s, (self.n_cars,))
        self.model.outputs(self.y, cmd, z, dz, self.packed, self._out, self._serial)
        return self._out.copy()

    def failed(self) -> np.ndarray:
        """Boolean mask of cars that have left the physical range."""
        return self.status[:, 0] != 0

    def failures(self) -> list[tuple[int, str]]:
        """``(car, description)`` of every failed car."""
        names = list(self.model.state_names)
        return [(int(b), describe_status(self.status[b], names))
                for b in np.flatnonzero(self.failed())]  # fmt: skip
