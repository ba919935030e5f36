"""The sealed and passive baselines, and skyhook, groundhook and hybrid control of the strut.

- sealed: the conventional hydro-pneumatic car, the valve's ports blocked (gas
  spring and damping orifice only); it holds its height by itself, so it needs
  no height hold. It is a different plant, the force actuators' sealed strut
  with no force (:attr:`Sealed.runs_on_actuator`), which the benchmark drives on
  the same roads as the rest;
- passive: the valve at its static current (the spool regulates by itself),
  with the height hold;

Each asks for a strut force and turns it into the actuator's command through
the actuator's own realiser (:attr:`~controllers.base.Controller.realiser`: the
valve's static characteristic, or the identity for a force actuator); a slow
ride height hold (:class:`~controllers.base.HeightHold`) is added to every
one, the passive car included, since a pressure-controlled strut at a
constant current has no static stiffness of its own (on the sealed strut of
the force actuators it only trims the gas spring's sag). Default gains come from
:mod:`controllers.tuning` (``python -m controllers.tuning``: a search that
converges, on roads disjoint from the benchmark's).

- skyhook (Karnopp et al. 1974): ``F = -c_sky v_body``, a damper to the sky;
- groundhook: ``F = +c_ground v_wheel``, a damper from the wheel to the ground
  (the strut pushes the body up by what it pushes the wheel down);
- hybrid: ``F = alpha F_sky + (1 - alpha) F_ground``.

The body velocity is the env's ECU estimate (a leaky integral of the
measured acceleration); the wheel velocity is it less the travel rate.
"""

from __future__ import annotations

import numpy as np

from .base import Controller, HeightHold, Sensors

#: Defaults produced by controllers.tuning: dampers in N s/m, the ride-height
#: hold's stiffness in N/m (its integral gain is half of it, per s).
SKYHOOK_C_SKY = 12000.0
SKYHOOK_HEIGHT_N_M = 47600.0
GROUNDHOOK_C_GROUND = 841.0
HYBRID_ALPHA = 0.9
HYBRID_HEIGHT_N_M = 43600.0
PASSIVE_HEIGHT_N_M = 4000.0


class Sealed(Controller):
    """The valve's ports blocked: the sealed strut, gas spring and damping orifice, no force.

    It runs on the force actuators' plant (:attr:`runs_on_actuator`), whose strut is
    the same gas spring and orifice with the oil volume sealed; at zero force that
    plant *is* the conventional car. Built for an env with another actuator it
    refuses (it would be a different car).
    """

    name = "sealed"
    #: the actuator model that, commanded nothing, is this plant (the benchmark runs
    #: a controller that names one on that actuator, on the same roads)
    runs_on_actuator = "ideal_force"
    requires = ("sealed_at_rest",)

    def act(self, s: Sensors, episode_start: np.ndarray) -> np.ndarray:
        return np.zeros_like(s.travel_m)


class Passive(Controller):
    """The constant current that holds the static pressure, with the height hold."""

    name = "passive"

    def __init__(self, config=None, height_hold: bool = True,
                 height_stiffness_N_m: float = PASSIVE_HEIGHT_N_M) -> None:  # fmt: skip
        super().__init__(config)
        if not (height_stiffness_N_m >= 0):
            raise ValueError(f"height_stiffness_N_m must be >= 0, got {height_stiffness_N_m}")
        k = height_stiffness_N_m
        # an actuator that supplies no power (a damper) cannot hold a ride height: the gas
        # spring does
        holds = height_hold and self.actuator.capabilities.supplies_power
        self.height = HeightHold(k, 0.5 * k) if holds else None

    def act(self, s: Sensors, episode_start: np.ndarray) -> np.ndarray:
        if self.height is None:
            return np.full_like(s.travel_m, self.realiser.passive_command)
        f = self.height.force(s.travel_m, episode_start, self.dt)
        return self.realiser.realise(f, s.travel_rate_m_s)

    def reset(self) -> None:
        if self.height is not None:
            self.height.reset()


class Hybrid(Passive):
    """``F = alpha (-c_sky v_body) + (1 - alpha) (c_ground v_wheel)`` plus the height hold."""

    name = "hybrid"
    levels_payload = True  # its stiff height hold (tests/test_levelling.py)

    def __init__(self, config=None, c_sky_N_s_m: float = SKYHOOK_C_SKY,
                 c_ground_N_s_m: float = GROUNDHOOK_C_GROUND, alpha: float = HYBRID_ALPHA,
                 height_hold: bool = True,
                 height_stiffness_N_m: float = HYBRID_HEIGHT_N_M) -> None:  # fmt: skip
        super().__init__(config, height_hold, height_stiffness_N_m)
        for name, val in (("c_sky_N_s_m", c_sky_N_s_m), ("c_ground_N_s_m", c_ground_N_s_m)):
            if not (np.isfinite(val) and val >= 0):
                raise ValueError(f"{name} must be finite and >= 0, got {val}")
        if not 0.0 <= alpha <= 1.0:
            raise ValueError(f"alpha must lie in [0, 1], got {alpha}")
        self.c_sky, self.c_ground, self.alpha = c_sky_N_s_m, c_ground_N_s_m, alpha

    def act(self, s: Sensors, episode_start: np.ndarray) -> np.ndarray:
        v_body = s.body_velocity_m_s
        v_wheel = v_body - s.travel_rate_m_s
        f = self.alpha * (-self.c_sky * v_body) + (1 - self.alpha) * self.c_ground * v_wheel
        if self.height is not None:
            f = f + self.height.force(s.travel_m, episode_start, self.dt)
        return self.realiser.realise(f, s.travel_rate_m_s)


class Skyhook(Hybrid):
    """``F = -c_sky v_body`` plus the height hold."""

    name = "skyhook"

    def __init__(self, config=None, c_sky_N_s_m: float = SKYHOOK_C_SKY,
                 height_hold: bool = True,
                 height_stiffness_N_m: float = SKYHOOK_HEIGHT_N_M) -> None:  # fmt: skip
        super().__init__(config, c_sky_N_s_m, 0.0, 1.0, height_hold, height_stiffness_N_m)


class Groundhook(Hybrid):
    """``F = c_ground v_wheel`` plus the height hold."""

    name = "groundhook"
    levels_payload = False  # its height hold is passive's (tests/test_levelling.py)

    def __init__(self, config=None, c_ground_N_s_m: float = GROUNDHOOK_C_GROUND,
                 height_hold: bool = True,
                 height_stiffness_N_m: float = PASSIVE_HEIGHT_N_M) -> None:  # fmt: skip
        super().__init__(config, 0.0, c_ground_N_s_m, 0.0, height_hold, height_stiffness_N_m)
