"""``force_lag``: the sealed hydro-pneumatic strut with a bounded, lagged force actuator beside it.

The valve's ports are blocked: the strut is the conventional hydro-pneumatic
corner, a gas spring behind a damping orifice (cylinder pressure from its
flow balance, :func:`~suspension.vehicle.corner_physics.strut_pressure_from_flow`), with its
bump and rebound stops, on the same quarter car and tyre. In parallel with it
a force actuator pushes the body up and the wheel down by ``F``, which
follows the commanded force through a first-order lag,

``dF/dt = (clamp(F_cmd, -F_max, F_max) - F) / tau``, ``tau = 1 / (2 pi f_b)``,

with the bandwidth ``f_b`` (default 10 Hz) and the force limit ``F_max``
(default: what the valve can deliver at this strut, the smaller of
``A_p (p_relief - p_static)`` upwards and ``A_p p_static`` downwards, since
the valve can neither exceed its relief pressure nor pull a vacuum).
With ``bandwidth_Hz=None`` the lag vanishes (:mod:`~suspension.actuators.ideal_force`).

States (:data:`FORCE_STATES`): the actuator force (N), the gas volume (m^3),
the body's and the wheel's position and velocity (m, m/s) from the static
equilibrium. Integrated by the generic RK4 stepper
(:mod:`suspension.numerics.rk4`), compiled for these functions.
Command: the force, N, in ``[-F_max, F_max]``.
"""

from __future__ import annotations

import math
from enum import IntEnum
from typing import ClassVar

import numpy as np
from numba import njit
from scipy.optimize import brentq

from suspension import _validate as v
from suspension.numerics.first_use import first_use
from suspension.numerics.kernel_status import empty_status
from suspension.numerics.rk4 import outputs_kernel, rk4_kernels
from suspension.vehicle.corner import PlantParams
from suspension.vehicle.corner_physics import (
    car_accelerations,
    car_range_status,
    car_rates,
    gas_pressure,
    strut_force,
    strut_pressure_from_flow,
    travel_stop_force,
    tyre_contact_force,
)
from suspension.vehicle.layout import PP, Y, pack_plant_params

from .base import Actuator, Capabilities, Command, Realiser


class FX(IntEnum):
    """Slots of the force-actuator plant's state."""

    F_ACT = 0  #: actuator force on the body (up +), N
    V_GAS = 1  #: gas volume in the sphere, m^3
    Z_BODY = 2  #: body position, m
    V_BODY = 3  #: body velocity, m/s
    Z_WHEEL = 4  #: wheel position, m
    V_WHEEL = 5  #: wheel velocity, m/s


FORCE_STATES = tuple(m.name for m in FX)


class FP(IntEnum):
    """Slots appended to the packed plant array (:class:`~suspension.vehicle.layout.PP`)."""

    RHO = len(PP)  #: oil density, kg/m^3
    TAU = len(PP) + 1  #: actuator time constant, s (0: no lag)
    F_MAX = len(PP) + 2  #: force limit, N


@njit(cache=True)
def sealed_strut(y: np.ndarray, p: np.ndarray) -> tuple[float, float, float]:
    """``(travel, rate, cylinder pressure)`` of the sealed strut (its state in the slots of
    :class:`FX`, the oil density in ``p[FP.RHO]``): shared by every actuator beside it
    (:mod:`~suspension.actuators.semi_active`)."""
    travel = y[FX.Z_BODY] - y[FX.Z_WHEEL]
    rate = y[FX.V_BODY] - y[FX.V_WHEEL]
    p_cyl = strut_pressure_from_flow(-p[PP.A_PISTON] * rate, y[FX.V_GAS], p[FP.RHO], p)[0]
    return travel, rate, p_cyl


@njit(cache=True)
def _actuator_force(y: np.ndarray, u: np.ndarray, p: np.ndarray) -> float:
    """The force the actuator applies now, N: its lagged state, or the command if no lag."""
    if p[FP.TAU] > 0.0:
        return y[FX.F_ACT]
    return min(max(u[0], -p[FP.F_MAX]), p[FP.F_MAX])


@njit(cache=True)
def force_lag_rhs(y: np.ndarray, u: np.ndarray, p: np.ndarray, dy: np.ndarray) -> None:
    """Rates of the force-actuator plant (module docstring); ``u = [F_cmd, z_r, dz_r/dt]``."""
    travel, rate, p_cyl = sealed_strut(y, p)
    f_act = _actuator_force(y, u, p)
    if p[FP.TAU] > 0.0:
        dy[FX.F_ACT] = (min(max(u[0], -p[FP.F_MAX]), p[FP.F_MAX]) - f_act) / p[FP.TAU]
    else:
        dy[FX.F_ACT] = 0.0
    dy[FX.V_GAS] = p[PP.A_PISTON] * rate  # sealed: the piston displaces through the damper
    f_up = strut_force(p_cyl, travel, rate, p) + f_act
    f_tyre = tyre_contact_force(y[FX.Z_WHEEL], y[FX.V_WHEEL], u[1], u[2], p)
    car_rates(y, f_up, f_tyre, p, FX.Z_BODY, FX.V_BODY, FX.Z_WHEEL, FX.V_WHEEL, dy)


@njit(cache=True)
def force_lag_project(y: np.ndarray, y_old: np.ndarray, u: np.ndarray, p: np.ndarray) -> None:
    """Without a lag the force state is the (bounded) command itself."""
    if p[FP.TAU] <= 0.0:
        y[FX.F_ACT] = _actuator_force(y, u, p)


@njit(cache=True)
def force_lag_finish(y: np.ndarray, u: np.ndarray, p: np.ndarray) -> tuple[int, int]:
    """The end-of-call check: the car's range (:func:`~.corner_physics.car_range_status`)."""
    return car_range_status(y, FX.Z_BODY, FX.V_BODY, FX.Z_WHEEL, FX.V_WHEEL, FX.V_GAS, p)


@njit(cache=True)
def force_lag_outputs(y: np.ndarray, u: np.ndarray, p: np.ndarray, out: np.ndarray) -> None:
    """Outputs (slots :class:`~suspension.vehicle.layout.Y`) of the force-actuator plant.

    ``HYDRAULIC_POWER`` and ``STRUT_POWER`` are the power the actuator puts into the
    suspension, ``F d(travel)/dt`` (W, negative while it absorbs); ``PUMP_POWER`` its
    positive part over the supply's efficiency (an ideal supply that recovers nothing);
    there is no valve flow, supply pressure or coil (0).
    """
    travel, rate, p_cyl = sealed_strut(y, p)
    f_act = _actuator_force(y, u, p)
    f_up = strut_force(p_cyl, travel, rate, p) + f_act
    out[Y.BODY_ACCEL] = car_accelerations(f_up, 0.0, p)[0]
    out[Y.TRAVEL] = travel
    out[Y.TRAVEL_RATE] = rate
    out[Y.TYRE_LOAD] = tyre_contact_force(y[FX.Z_WHEEL], y[FX.V_WHEEL], u[1], u[2], p)
    out[Y.STRUT_PRESSURE] = p_cyl
    out[Y.HYDRAULIC_POWER] = f_act * rate
    out[Y.VALVE_FLOW] = 0.0
    out[Y.SUPPLY_PRESSURE] = 0.0
    out[Y.BODY_VELOCITY] = y[FX.V_BODY]
    out[Y.ACTUATOR_STATE] = f_act
    out[Y.PUMP_POWER] = max(f_act * rate, 0.0) / p[PP.PUMP_EFF]
    out[Y.STRUT_POWER] = f_act * rate
    out[Y.COIL_POWER] = 0.0


def valve_force_limit_N(params: PlantParams) -> float:
    """What the valve can deliver at the strut about rest, N (module docstring)."""
    p0 = params.static_pressure_Pa
    up = params.supply.relief_cracking_pressure_Pa - p0
    return params.strut.piston_area_m2 * min(up, p0)


class BesideSealedStrut(Actuator):
    """An element beside the sealed strut, on the RK4 stepper: what such an actuator shares.

    A subclass declares :attr:`kernels` (its tag and its compiled ``rhs``, ``project``,
    ``finish`` and ``outputs``: only its own element's physics, the strut's from
    :func:`sealed_strut`), its element's state in slot 0 of :class:`FX`, and
    :meth:`element_rest` and :meth:`element_pack`; the gas volume at rest, the packed
    strut and oil density, the kernels' calls and their warm-up are here.
    """

    state_names: ClassVar[tuple[str, ...]] = FORCE_STATES
    default_step_s = 1e-3
    road_sampling = "half_step"
    #: ``(tag, rhs, project, finish, outputs)`` of the element's compiled functions
    kernels: ClassVar[tuple]

    def element_rest(self, params: PlantParams) -> float:
        """The element's state and command at rest."""
        return 0.0

    def element_pack(self, params: PlantParams) -> list[float]:
        """The element's parameters, packed after the strut's and the oil density."""
        return []

    def pack(self, params: PlantParams) -> tuple[np.ndarray, ...]:
        pp = pack_plant_params(params)[1]
        extra = [params.valve.oil.density_kg_m3, *self.element_pack(params)]
        return (np.concatenate([pp, np.asarray(extra, dtype=float)]),)

    def rest(self, params: PlantParams) -> tuple[np.ndarray, float]:
        y = np.zeros(len(FX))
        y[FX.F_ACT] = self.element_rest(params)
        y[FX.V_GAS] = params.strut.gas_volume_at(params.static_pressure_Pa)
        return y, float(self.element_rest(params))

    def parked(self, params: PlantParams, filled_for: PlantParams) -> tuple[np.ndarray, float]:
        """Car ``params`` at rest on the sealed strut filled for ``filled_for``.

        The sealed oil fixes ``V_gas - A_p travel`` at the filled car's rest gas volume, so a
        heavier car compresses the gas until ``A_p P_gas + F_stop = m_s g`` (its stops
        included): the sag of a hydro-pneumatic strut without levelling.
        """
        y, command = self.rest(params)
        if filled_for == params:
            return y, command
        s, a_p = params.strut, params.strut.piston_area_m2
        v_fill = filled_for.strut.gas_volume_at(filled_for.static_pressure_Pa)
        _, pp = pack_plant_params(params)
        weight = params.car.sprung_mass_kg * params.car.gravity_m_s2

        def imbalance(travel: float) -> float:
            v_gas = v_fill + a_p * travel
            return a_p * gas_pressure(v_gas, pp) + travel_stop_force(travel, 0.0, pp) - weight

        lo, hi = -s.bump_travel_m - 0.05, s.rebound_travel_m + 0.05
        lo = max(lo, (0.02 * s.accumulator_volume_m3 - v_fill) / a_p)  # a gas volume left
        if imbalance(lo) * imbalance(hi) > 0:
            raise ValueError(
                f"parked: the car (sprung mass {params.car.sprung_mass_kg:g} kg) has no rest on "
                f"a strut filled for {filled_for.car.sprung_mass_kg:g} kg"
            )
        travel = brentq(imbalance, lo, hi, xtol=1e-12)
        y[FX.V_GAS] = v_fill + a_p * travel
        y[FX.Z_BODY] = travel
        return y, command

    def advance(self, y, command, road_m, road_rate_m_s, packed, h, t0, status, serial) -> None:
        tag, rhs, project, finish, _ = self.kernels
        batch, one_thread = rk4_kernels(tag, rhs, project, finish, tuple(range(len(FX))))
        (one_thread if serial else batch)(y, command, road_m, road_rate_m_s, packed[0], h, t0,
                                          status)  # fmt: skip

    def outputs(self, y, command, road_m, road_rate_m_s, packed, out, serial=True) -> None:
        tag, *_, outputs = self.kernels
        outputs_kernel(tag, outputs)(y, command, road_m, road_rate_m_s, packed[0], out)

    def warm_up(self) -> None:
        """Compile (or load) the RK4 rollouts and the output map on one step at rest."""
        params = PlantParams()
        y, c = self.rest(params)
        p = self.pack(params)[0][None, :]
        for serial in (True, False):
            self.advance(y[None, :].copy(), np.array([c]), np.zeros((1, 3)), np.zeros((1, 3)),
                         (p,), 1e-3, np.zeros(1), empty_status(1), serial)  # fmt: skip
        self.outputs(y[None, :], np.array([c]), np.zeros(1), np.zeros(1), (p,),
                     np.empty((1, len(Y))))  # fmt: skip


class IdentityForceMap(Realiser):
    """A force actuator is commanded in force: the demand itself, within the limit."""

    def __init__(self, command: Command) -> None:
        self.command = command
        self.rest_command = self.passive_command = 0.0

    def realise(self, force_N: np.ndarray, travel_rate_m_s=None) -> np.ndarray:
        return np.clip(np.asarray(force_N, dtype=float), self.command.low, self.command.high)


class ForceLag(BesideSealedStrut):
    """The sealed strut plus a lagged, bounded force actuator (module docstring).

    Parameters
    ----------
    bandwidth_Hz : float or None
        Corner frequency of the actuator's first-order lag, Hz, in (0, 1000];
        None for no lag.
    force_limit_N : float, optional
        Largest force either way, N, > 0; default :func:`valve_force_limit_N`.
    """

    name = "force_lag"
    kernels = ("force_lag", force_lag_rhs, force_lag_project, force_lag_finish,
               force_lag_outputs)  # fmt: skip
    capabilities = Capabilities(commands="force", supplies_power=True, design_model="force",
                                sealed_at_rest=True)  # fmt: skip

    def __init__(self, bandwidth_Hz: float | None = 10.0,
                 force_limit_N: float | None = None) -> None:  # fmt: skip
        if bandwidth_Hz is not None:
            v.in_range("bandwidth_Hz", bandwidth_Hz, 1e-3, 1000.0)
        if force_limit_N is not None:
            v.positive("force_limit_N", force_limit_N)
        self.bandwidth_Hz = None if bandwidth_Hz is None else float(bandwidth_Hz)
        self.force_limit_N = None if force_limit_N is None else float(force_limit_N)

    @property
    def time_constant_s(self) -> float:
        """The lag's time constant, s (0 without a lag)."""
        return 0.0 if self.bandwidth_Hz is None else 1.0 / (2.0 * math.pi * self.bandwidth_Hz)

    def limit_N(self, params: PlantParams) -> float:
        """The force limit in the car ``params``, N."""
        return self.force_limit_N if self.force_limit_N is not None else valve_force_limit_N(params)

    def command(self, params: PlantParams) -> Command:
        f = self.limit_N(params)
        return Command("force", "N", -f, f)

    def element_pack(self, params: PlantParams) -> list[float]:
        return [self.time_constant_s, self.limit_N(params)]  # FP.TAU, FP.F_MAX

    def prepare(self) -> None:
        first_use("compiling the RK4 kernels", 3, _warm_up, __name__, compiled_only=True)

    def state_scale(self) -> np.ndarray:
        s = np.ones(len(FX))
        s[FX.F_ACT] = 5e3
        s[FX.V_GAS] = 1e-4
        s[[FX.Z_BODY, FX.Z_WHEEL]] = 0.1
        return s

    def realiser(self, params: PlantParams) -> Realiser:
        return IdentityForceMap(self.command(params))

    def design_lag_s(self) -> float:
        return self.time_constant_s

    def __repr__(self) -> str:
        return f"{type(self).__name__}(bandwidth_Hz={self.bandwidth_Hz}, " \
               f"force_limit_N={self.force_limit_N})"  # fmt: skip


def _warm_up() -> None:
    ForceLag().warm_up()
