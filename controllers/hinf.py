"""H-infinity output feedback on the benchmark's score, synthesised by SLICOT (slycot).

The generalised plant is :class:`~controllers.h2.ShapedDesign`'s continuous
design plant (the design model with the score's band filters and the
ride-height integral), its exogenous inputs the road velocity (scaled by the
design road's intensity) and the noise of every measurement, its performance
outputs the H2 design's weighted outputs and the command over its reference, its
measurements the env's five sensors, the filter states and the travel integral
(the controller computes the last two from measured signals, as LQG does).
:func:`synthesise` finds the controller minimising the largest gain from those inputs
to the outputs, by a bisection on gamma whose every candidate is checked (SLICOT's own
gamma iteration returned 0.055 on one machine and 0.255 on another for the same
plant); it is discretised at the control period (Tustin) and runs per car.
Defaults from :mod:`controllers.tuning`.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from .base import Controller, Sensors
from .conditioning import DesignError, checked_stable, scale_system
from .design_choice import design_model_for
from .estimation import SENSOR_SIGMA, checked_sensor_sigma, road_velocity_intensity
from .h2 import ScoreWeights, ShapedDesign

#: The design model's regulation (design_model_for). On the identified constants every
#: H-infinity design the tuning tried let the travel grow past the margin or ended runs
#: early (its worst-case design trusts the slow identified regulation lag); on the
#: derived secant it stays within the margin.
DESIGN_REGULATION = "derived"

HINF_TRAVEL_REF_M = 0.325
HINF_TYRE_REF_N = 2.0e3
HINF_CURRENT_REF_A = 0.0137
HINF_HEIGHT_REF_M_S = 0.042
#: noise of the computed filter states and travel integral, in their units
COMPUTED_SIGMA = 1e-3
#: the regularising disturbance of every state, in units of its RMS (module docstring)
STATE_DISTURBANCE = 1e-3


#: The bisection on gamma stops when its bracket is within this ratio.
GAMMA_TOLERANCE = 1e-3
#: A candidate controller whose X or Y Riccati equation SLICOT estimates worse conditioned
#: than this is not accepted (near the optimum the solutions blow up; a solve at that edge
#: returned gamma 0.055 on one machine and 0.255 on another for the same plant).
RICCATI_RCOND_MIN = 1e-10


@dataclass(frozen=True)
class Synthesis:
    """A verified H-infinity controller ``(Ak, Bk, Ck, Dk)`` for the scaled plant."""

    Ak: np.ndarray
    Bk: np.ndarray
    Ck: np.ndarray
    Dk: np.ndarray
    gamma: float
    #: the closed loop's largest gain measured on a frequency grid (<= gamma)
    measured_gain: float
    closed_loop_poles: np.ndarray


def _peak_gain(a, b, c, d, w_rad_s: np.ndarray) -> float:
    """The largest singular value of ``C (jw - A)^-1 B + D`` over ``w_rad_s``."""
    eye = np.eye(a.shape[0])
    return max(np.linalg.norm(c @ np.linalg.solve(1j * w * eye - a, b) + d, 2) for w in w_rad_s)


def _try(a, b, c, d, n_meas: int, gamma: float) -> Synthesis | None:
    """The suboptimal controller at ``gamma`` if SLICOT finds one that passes every check."""
    from slycot import sb10ad

    n, m, p = a.shape[0], b.shape[1], c.shape[0]
    try:
        out = sb10ad(n, m, p, 1, n_meas, gamma, a, b, c, d, job=4)
    except ArithmeticError:
        return None
    ak, bk, ck, dk, ac, bc, cc, dc, rcond = out[1:10]
    if min(rcond[2], rcond[3]) < RICCATI_RCOND_MIN:
        return None
    if not all(np.all(np.isfinite(x)) for x in (ak, bk, ck, dk, ac)):
        return None
    poles = np.linalg.eigvals(ac)
    if np.max(poles.real) >= 0.0:
        return None
    gain = _peak_gain(ac, bc, cc, dc, np.geomspace(1e-3, 1e4, 281))
    if gain > gamma * (1.0 + 1e-6):
        return None
    return Synthesis(ak, bk, ck, dk, float(gamma), float(gain), poles)


def synthesise(who: str, a, b, c, d, n_meas: int) -> Synthesis:
    """The H-infinity controller of the smallest gamma, found by bisection (one command).

    ``(a, b, c, d)`` is the generalised plant in scaled units (inputs ``[w, u]``, outputs
    ``[z, y]``, the last ``n_meas`` outputs measured). Every candidate is SLICOT's
    suboptimal controller at a fixed gamma (``sb10ad``, job 4), accepted only if its two
    Riccati equations are well conditioned (:data:`RICCATI_RCOND_MIN`), its closed loop is
    stable and that loop's gain, measured on a frequency grid, is within gamma: so the
    result depends on the plant, not on where a library's own gamma iteration happens to
    stop. DesignError if no gamma up to 1e6 gives one.
    """
    hi, best = 1.0, None
    while hi <= 1e6:
        best = _try(a, b, c, d, n_meas, hi)
        if best is not None:
            break
        hi *= 4.0
    if best is None:
        raise DesignError(f"{who}: no H-infinity controller passes its checks for gamma up to "
                          "1e6 (stabilising, well-conditioned Riccati solutions)")  # fmt: skip
    lo = 0.0
    while hi - lo > GAMMA_TOLERANCE * hi:
        mid = 0.5 * (lo + hi) if lo > 0 else 0.25 * hi
        cand = _try(a, b, c, d, n_meas, mid)
        if cand is None:
            lo = mid
        else:
            hi, best = mid, cand
    return best


def hinf_available() -> bool:
    """True if slycot (SLICOT's H-infinity synthesis) can be imported."""
    try:
        import slycot  # noqa: F401
    except ImportError:
        return False
    return True


class HInfinity(Controller):
    """The H-infinity controller of the module docstring."""

    name = "hinf"
    requires = ("design_model",)

    def __init__(self, config=None, travel_ref_m: float = HINF_TRAVEL_REF_M,
                 tyre_ref_N: float = HINF_TYRE_REF_N, current_ref_A: float = HINF_CURRENT_REF_A,
                 height_ref_m_s: float = HINF_HEIGHT_REF_M_S, design_road: tuple = ("C", 20.0),
                 sensor_sigma=SENSOR_SIGMA) -> None:  # fmt: skip
        super().__init__(config)
        if not hinf_available():
            raise RuntimeError("hinf needs slycot (SLICOT's sb10ad): pip install slycot")
        if isinstance(current_ref_A, (bool, str)) or not (np.isfinite(current_ref_A)
                                                          and current_ref_A > 0):  # fmt: skip
            raise ValueError(f"current_ref_A must be finite and > 0, got {current_ref_A!r}")
        sig = checked_sensor_sigma(sensor_sigma)
        command_ref = self.command_for_current_share(current_ref_A)
        weights = ScoreWeights(travel_ref_m, tyre_ref_N, command_ref, height_ref_m_s)
        self.model = design_model_for(self.actuator, self.car, self.dt, DESIGN_REGULATION)
        d = ShapedDesign(self.model, weights, self.dt)
        self.design = d
        a, b, g, cz = d.continuous
        # in units of each state's physical magnitude (conditioning.state_scales; SLICOT's
        # rank tests need states of one scale: the gas volume is ~1e-5 m^3, the pressure
        # error ~1e5 Pa), independent of the control period
        t = d.scales
        a, b, g = scale_system(t, a, b, g)
        cz = cz * t[None, :]
        na, ns = a.shape[0], len(sig)
        n, nf = d.n_plant, d.n_filter
        cy = np.vstack([np.hstack([self.model.C, np.zeros((ns, na - n))]), np.eye(na)[n:]])
        cy = cy * t[None, :]
        ny = cy.shape[0]
        noise = np.concatenate([sig, np.full(ny - ns, COMPUTED_SIGMA)])
        cy = cy / noise[:, None]  # measurements in units of their noise
        road = np.sqrt(road_velocity_intensity(*design_road))
        nz = cz.shape[0]
        # inputs [road velocity, measurement noise (ny), a small disturbance of every state],
        # then the command (over its reference); the last keeps the neutral travel mode
        # (driven by the valve's flow alone, not by the road) from being a mode on the
        # imaginary axis that no exogenous input reaches, which H-infinity synthesis refuses
        b1 = np.hstack([g * road, np.zeros((na, ny)), STATE_DISTURBANCE * np.eye(na)])
        b2 = b * weights.command_ref
        nw = b1.shape[1]
        c1 = np.vstack([cz, np.zeros((1, na))])
        d11 = np.zeros((nz + 1, nw))
        d12 = np.zeros((nz + 1, 1))
        d12[-1, 0] = 1.0
        d21 = np.hstack([np.zeros((ny, 1)), np.eye(ny), np.zeros((ny, na))])
        plant = (a, np.hstack([b1, b2]), np.vstack([c1, cy]),
                 np.block([[d11, d12], [d21, np.zeros((ny, 1))]]))  # fmt: skip
        syn = synthesise(self.name, *plant, n_meas=ny)
        #: the scaled generalised plant (A, B, C, D; inputs [w, u], outputs [z, y]) and the
        #: number of its performance outputs, and the controller on it
        self.generalised_plant, self.n_performance = plant, nz + 1
        self.scaled_controller = control.ss(syn.Ak, syn.Bk, syn.Ck, syn.Dk)
        self.gamma = syn.gamma
        #: the closed loop's largest gain on a frequency grid (<= gamma; synthesise)
        self.measured_gain = syn.measured_gain
        # back to raw units: the controller reads y (raw) and returns the command (raw)
        ak, bk = syn.Ak, syn.Bk / noise[None, :]
        ck, dk = syn.Ck * weights.command_ref, syn.Dk / noise[None, :] * weights.command_ref
        k = control.ss(ak, bk, ck, dk)
        kd = control.c2d(k, self.dt, method="tustin")
        self._A, self._B = np.asarray(kd.A), np.asarray(kd.B)
        self._C, self._D = np.asarray(kd.C), np.asarray(kd.D)
        checked_stable(self.name, self._A, True, "the controller, discretised")
        #: the closed loop's poles with the design plant (continuous), all in the left half-plane
        self.closed_loop_poles = syn.closed_loop_poles
        self._nf = nf
        self.reset()

    def closed_loop(self) -> control.StateSpace:
        """From the exogenous inputs to the performance outputs: the generalised plant with the
        controller, closed by ``control.feedback`` (positive feedback of ``y`` into ``u``)."""
        a, b, c, d = self.generalised_plant
        k = self.scaled_controller
        nz, ny, nu = self.n_performance, k.ninputs, k.noutputs
        nw = b.shape[1] - nu
        # the controller as a map from all outputs [z, y] to all inputs [w, u]
        big = control.ss(k.A, np.hstack([np.zeros((k.nstates, nz)), k.B]),
                         np.vstack([np.zeros((nw, k.nstates)), k.C]),
                         np.block([[np.zeros((nw, nz + ny))],
                                   [np.zeros((nu, nz)), k.D]]))  # fmt: skip
        cl = control.feedback(control.ss(a, b, c, d), big, sign=1)
        return control.ss(cl.A, cl.B[:, :nw], cl.C[:nz], cl.D[:nz, :nw])

    def act(self, s: Sensors, episode_start: np.ndarray) -> np.ndarray:
        n = s.travel_m.size
        if self._x.shape[0] != n:
            self._x = np.zeros((n, self._A.shape[0]))
            self._f, self._q = np.zeros((n, self._nf)), np.zeros(n)
        for arr in (self._x, self._f, self._q):
            arr[episode_start] = 0.0
        d = self.design
        self._f = self._f @ d.filter_A.T + s.body_accel_m_s2[:, None] * d.filter_B[:, 0]
        self._q += s.travel_m * self.dt
        i0 = self.model.rest_command
        y = np.hstack([np.stack([s.body_accel_m_s2, s.travel_m, s.travel_rate_m_s,
                                 s.pressure_dev_Pa, s.actuator_state - i0], axis=1),
                       self._f, self._q[:, None]])  # fmt: skip
        du = (self._x @ self._C.T + y @ self._D.T)[:, 0]
        self._x = self._x @ self._A.T + y @ self._B.T
        return np.clip(i0 + du, self.command.low, self.command.high)

    def reset(self) -> None:
        self._x = np.zeros((0, self._A.shape[0]))
        self._f, self._q = np.zeros((0, self._nf)), np.zeros(0)
