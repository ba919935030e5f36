"""``semi_active``: the sealed strut with a continuously variable damper beside it.

The most common production system: the same sealed hydro-pneumatic strut as
:mod:`~suspension.actuators.force_lag` (gas spring behind a damping orifice, stops, the
same quarter car and tyre), and in parallel a damper whose coefficient ``c`` is commanded
between ``c_min`` and ``c_max`` and follows the command through a first-order lag,

``dc/dt = (clamp(c_cmd, c_min, c_max) - c) / tau``,  force on the body ``F = -c v_rel``,

``v_rel`` the travel rate (positive in rebound). It puts no energy in: ``F v_rel <= 0``
always, so it cannot lift the car or hold a ride height (the gas spring does).
States: the damping (N s/m) in the force actuator's first slot, then the same gas volume
and car states (:class:`SX`). Command: the damping coefficient, N s/m, in
``[c_min, c_max]``; its passive command is ``c_passive``.

A controller's force demand is realised clipped-optimally (:class:`DamperRealiser`): the
coefficient whose force comes nearest to the demand with the strut at its measured rate,
``c = clamp(-F / v_rel, c_min, c_max)`` when the demand opposes the motion, ``c_min``
when it does not. Skyhook through it is the clipped-optimal semi-active skyhook.
"""

from __future__ import annotations

from enum import IntEnum
from typing import ClassVar

import numpy as np
from numba import njit

from suspension import _validate as v
from suspension.numerics.first_use import first_use
from suspension.vehicle.corner import PlantParams
from suspension.vehicle.corner_physics import (
    car_accelerations,
    car_range_status,
    car_rates,
    strut_force,
    tyre_contact_force,
)
from suspension.vehicle.layout import PP, Y

from .base import Capabilities, Command, Realiser
from .force_lag import FX, BesideSealedStrut, sealed_strut


class SX(IntEnum):
    """Slots of the damper plant's state: the force actuator's, the damping in the first."""

    C_ACT = FX.F_ACT  #: damping coefficient, N s/m
    V_GAS = FX.V_GAS
    Z_BODY = FX.Z_BODY
    V_BODY = FX.V_BODY
    Z_WHEEL = FX.Z_WHEEL
    V_WHEEL = FX.V_WHEEL


class DP(IntEnum):
    """Slots appended to the packed plant array: oil density, the lag, the damping range."""

    RHO = len(PP)  #: oil density, kg/m^3 (where the sealed strut reads it)
    TAU = len(PP) + 1  #: the damping's time constant, s
    C_MIN = len(PP) + 2  #: N s/m
    C_MAX = len(PP) + 3  #: N s/m


@njit(cache=True)
def semi_active_rhs(y: np.ndarray, u: np.ndarray, p: np.ndarray, dy: np.ndarray) -> None:
    """Rates of the damper plant (module docstring); ``u = [c_cmd, z_r, dz_r/dt]``."""
    travel, rate, p_cyl = sealed_strut(y, p)
    c_cmd = min(max(u[0], p[DP.C_MIN]), p[DP.C_MAX])
    dy[SX.C_ACT] = (c_cmd - y[SX.C_ACT]) / p[DP.TAU]
    dy[SX.V_GAS] = p[PP.A_PISTON] * rate
    f_up = strut_force(p_cyl, travel, rate, p) - y[SX.C_ACT] * rate
    f_tyre = tyre_contact_force(y[SX.Z_WHEEL], y[SX.V_WHEEL], u[1], u[2], p)
    car_rates(y, f_up, f_tyre, p, SX.Z_BODY, SX.V_BODY, SX.Z_WHEEL, SX.V_WHEEL, dy)


@njit(cache=True)
def semi_active_project(y: np.ndarray, y_old: np.ndarray, u: np.ndarray, p: np.ndarray) -> None:
    """The damping stays in its range (the lag cannot leave it)."""
    y[SX.C_ACT] = min(max(y[SX.C_ACT], p[DP.C_MIN]), p[DP.C_MAX])


@njit(cache=True)
def semi_active_finish(y: np.ndarray, u: np.ndarray, p: np.ndarray) -> tuple[int, int]:
    """The end-of-call check: the car's range."""
    return car_range_status(y, SX.Z_BODY, SX.V_BODY, SX.Z_WHEEL, SX.V_WHEEL, SX.V_GAS, p)


@njit(cache=True)
def semi_active_outputs(y: np.ndarray, u: np.ndarray, p: np.ndarray, out: np.ndarray) -> None:
    """Outputs of the damper plant; ``HYDRAULIC_POWER`` is the damper's power into the
    suspension, ``-c v_rel^2`` (W, never positive)."""
    travel, rate, p_cyl = sealed_strut(y, p)
    f_damper = -y[SX.C_ACT] * rate
    f_up = strut_force(p_cyl, travel, rate, p) + f_damper
    out[Y.BODY_ACCEL] = car_accelerations(f_up, 0.0, p)[0]
    out[Y.TRAVEL] = travel
    out[Y.TRAVEL_RATE] = rate
    out[Y.TYRE_LOAD] = tyre_contact_force(y[SX.Z_WHEEL], y[SX.V_WHEEL], u[1], u[2], p)
    out[Y.STRUT_PRESSURE] = p_cyl
    out[Y.HYDRAULIC_POWER] = f_damper * rate
    out[Y.VALVE_FLOW] = 0.0
    out[Y.SUPPLY_PRESSURE] = 0.0
    out[Y.BODY_VELOCITY] = y[SX.V_BODY]
    out[Y.ACTUATOR_STATE] = y[SX.C_ACT]
    out[Y.PUMP_POWER] = 0.0  # a damper draws no hydraulic power
    out[Y.STRUT_POWER] = f_damper * rate
    out[Y.COIL_POWER] = 0.0  # its valve's few watts are not modelled


class DamperRealiser(Realiser):
    """A force demand to the damping that comes nearest to it (module docstring)."""

    def __init__(self, command: Command, passive_N_s_m: float) -> None:
        self.command = command
        self.rest_command = self.passive_command = passive_N_s_m

    def realise(self, force_N: np.ndarray, travel_rate_m_s: np.ndarray) -> np.ndarray:
        f = np.asarray(force_N, dtype=float)
        rate = np.broadcast_to(np.asarray(travel_rate_m_s, dtype=float), f.shape)
        opposes = f * rate < 0.0
        with np.errstate(divide="ignore", invalid="ignore"):
            c = np.where(opposes, -f / np.where(opposes, rate, 1.0), self.command.low)
        return np.clip(c, self.command.low, self.command.high)


class SemiActive(BesideSealedStrut):
    """The sealed strut with a continuously variable damper beside it (module docstring).

    Parameters
    ----------
    c_min_N_s_m, c_max_N_s_m : float
        The damper's range, N s/m, ``0 <= c_min < c_max <= 2e4``.
    c_passive_N_s_m : float
        Its passive setting (what ``passive`` holds), in the range.
    time_constant_s : float
        The damping's first-order lag, s, in (0, 1].
    """

    name = "semi_active"
    state_names: ClassVar[tuple[str, ...]] = tuple(m.name for m in SX)
    kernels = ("semi_active", semi_active_rhs, semi_active_project, semi_active_finish,
               semi_active_outputs)  # fmt: skip
    capabilities = Capabilities(commands="damping", supplies_power=False, design_model=None)

    def __init__(self, c_min_N_s_m: float = 100.0, c_max_N_s_m: float = 4000.0,
                 c_passive_N_s_m: float = 1000.0,
                 time_constant_s: float = 0.01) -> None:  # fmt: skip
        lo = v.in_range("c_min_N_s_m", c_min_N_s_m, 0.0, 2e4)
        hi = v.in_range("c_max_N_s_m", c_max_N_s_m, 0.0, 2e4)
        if not lo < hi:
            raise ValueError(f"c_max_N_s_m must exceed c_min_N_s_m ({lo}), got {hi}")
        self.c_min, self.c_max = lo, hi
        self.c_passive = v.in_range("c_passive_N_s_m", c_passive_N_s_m, lo, hi)
        self.time_constant_s = v.in_range("time_constant_s", time_constant_s, 0.0, 1.0,
                                          lo_open=True)  # fmt: skip

    def command(self, params: PlantParams) -> Command:
        return Command("damping", "N s/m", self.c_min, self.c_max)

    def element_pack(self, params: PlantParams) -> list[float]:
        return [self.time_constant_s, self.c_min, self.c_max]  # DP.TAU, DP.C_MIN, DP.C_MAX

    def element_rest(self, params: PlantParams) -> float:
        return self.c_passive

    def prepare(self) -> None:
        first_use("compiling the semi-active damper's kernels", 3, _warm_up, __name__,
                  compiled_only=True)  # fmt: skip

    def state_scale(self) -> np.ndarray:
        s = np.ones(len(SX))
        s[SX.C_ACT] = self.c_max - self.c_min
        s[SX.V_GAS] = 1e-4
        s[[SX.Z_BODY, SX.Z_WHEEL]] = 0.1
        return s

    def realiser(self, params: PlantParams) -> Realiser:
        return DamperRealiser(self.command(params), self.c_passive)

    def __repr__(self) -> str:
        return (
            f"SemiActive(c_min_N_s_m={self.c_min}, c_max_N_s_m={self.c_max}, "
            f"c_passive_N_s_m={self.c_passive}, time_constant_s={self.time_constant_s})"
        )


def _warm_up() -> None:
    SemiActive().warm_up()
