"""H2 design on the benchmark's score: shaping filters, a discrete LQ gain, and its bound.

The ride index (:mod:`suspension.score`) is the root mean square of the body
acceleration's RMS in 0-2 Hz and in 2-6 Hz over their references; its square is
an H2 cost once each band is a shaping filter on the acceleration. The design
plant is a design model (:mod:`~controllers.design_model`: the valve regulating,
coil lag and spool regulation included) augmented with

- a second-order Butterworth low-pass at 2 Hz and a second-order Butterworth
  band-pass 2-6 Hz on the body acceleration (2 states each), each output over its
  band's reference (:data:`~suspension.score.REFERENCE_BAND_RMS_M_S2`);
- the travel's integral ``q`` (the ride height, which a pressure valve does not hold);

and the cost per second is

``(a_02 / r_02)^2 + (b a_26 / r_26)^2 + (s / s_ref)^2 + (dF_tyre / F_ref)^2 + (q / q_ref)^2
+ (du / u_ref)^2``,

so that the travel and tyre weights are the constraints' Lagrange multipliers
(``b = 1`` is the ride index itself; another ``b`` leans the design to one band,
where the design model misjudges what the valve can do in the other).
The plant is discretised at the control period (zero-order hold of the command
and of the road velocity ``w``, which is white for ISO 8608 roads) and the gain is
the discrete LQ gain, solved in scaled states and checked
(:func:`~controllers.conditioning.lq_gain`). With ``preview_steps = N`` the state also
holds the road velocities of the next ``N`` control periods (a shift register fed at its far end:
LQ preview control, Tomizuka 1976); its feedback part equals the gain without
preview.

:meth:`ShapedDesign.predicted` is the closed loop with the full state on the
linear design model, driven by the road of a class and speed: the band RMS
(``int 2 q |H(e^{j w dt})|^2 df`` over each band, ``q`` the road velocity's
two-sided intensity), the RMS travel and dynamic tyre load (discrete Lyapunov
equation). :func:`h2_front` sweeps the travel weight: the best a linear controller
with the full state reaches on the design model, ride index against RMS travel.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np
from scipy import linalg, signal

from suspension.score import REFERENCE_BAND_RMS_M_S2, ride_index

from .conditioning import STATE_MAGNITUDE, filter_scales, lq_gain, state_scales, zoh
from .design_model import DesignModel

#: The magnitude of a previewed road velocity (a control period's mean), m/s.
PREVIEW_MAGNITUDE_M_S = 0.1

#: Band edges of the ride index's shaping filters, Hz.
LOWPASS_HZ = 2.0
BANDPASS_HZ = (2.0, 6.0)


def band_filters() -> tuple[tuple[np.ndarray, ...], tuple[np.ndarray, ...]]:
    """``(A, B, C, D)`` of the 0-2 Hz low-pass and of the 2-6 Hz band-pass (Butterworth)."""
    lp = signal.butter(2, 2 * np.pi * LOWPASS_HZ, "lowpass", analog=True)
    bp = signal.butter(1, [2 * np.pi * f for f in BANDPASS_HZ], "bandpass", analog=True)
    return signal.tf2ss(*lp), signal.tf2ss(*bp)


def _positive(name: str, value) -> float:
    if isinstance(value, (bool, str)) or not (np.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be finite and > 0, got {value!r}")
    return float(value)


@dataclass(frozen=True)
class ScoreWeights:
    """The H2 cost's references (module docstring); each finite and > 0.

    ``command_ref`` is in the actuator's command unit (A for the valves, N for a
    force actuator).
    """

    travel_ref_m: float = 0.03
    tyre_ref_N: float = 2.0e3
    command_ref: float = 0.1
    height_ref_m_s: float = 0.05
    #: the 2-6 Hz band's weight relative to the 0-2 Hz band's (1: the ride index's own)
    band_2_6_weight: float = 1.0

    def __post_init__(self) -> None:
        for name in ("travel_ref_m", "tyre_ref_N", "command_ref", "height_ref_m_s",
                     "band_2_6_weight"):  # fmt: skip
            _positive(name, getattr(self, name))


@dataclass
class ShapedDesign:
    """The score-shaped design plant, discretised, and its LQ (preview) gain.

    Parameters
    ----------
    model : DesignModel
        The linear plant (states ``x``), input the command less its rest value.
    weights : ScoreWeights
        The cost's references.
    dt : float
        Control period, s (> 0).
    preview_steps : int
        Road velocities known ahead, in control periods (0: none), at most 500.
    """

    model: DesignModel
    weights: ScoreWeights
    dt: float
    preview_steps: int = 0
    #: who the design is for, named in a failed check's message
    who: str = "H2 design"
    K: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        _positive("dt", self.dt)
        n_p = self.preview_steps
        if isinstance(n_p, bool) or not isinstance(n_p, (int, np.integer)) or not 0 <= n_p <= 500:
            raise ValueError(f"preview_steps must be an integer in [0, 500], got {n_p!r}")
        m, w = self.model, self.weights
        (alp, blp, clp, dlp), (abp, bbp, cbp, dbp) = band_filters()
        n, nl, nb = m.A.shape[0], alp.shape[0], abp.shape[0]
        self.n_plant, self.n_filter = n, nl + nb
        na = n + nl + nb + 1  # plant, filters, travel integral
        accel, travel = m.C[0], m.C[1]
        a = np.zeros((na, na))
        a[:n, :n] = m.A
        a[n : n + nl, :n] = blp @ accel[None, :]
        a[n : n + nl, n : n + nl] = alp
        a[n + nl : na - 1, :n] = bbp @ accel[None, :]
        a[n + nl : na - 1, n + nl : na - 1] = abp
        a[na - 1, :n] = travel
        b = np.zeros((na, 1))
        b[:n] = m.B
        g = np.zeros((na, 1))
        g[:n] = m.G
        #: the states' magnitudes: the plant's physical ones, the filters' RMS under a white
        #: acceleration of unit intensity, the travel integral's over 1 s (conditioning)
        t_f = np.concatenate([filter_scales(alp, blp, 1.0), filter_scales(abp, bbp, 1.0)])
        self.scales = np.concatenate([state_scales(m.states), t_f, [STATE_MAGNITUDE["travel"]]])
        #: the filters alone, discretised: the controller runs them on the measured acceleration
        self.filter_A, self.filter_B = zoh(linalg.block_diag(alp, abp), np.vstack([blp, bbp]),
                                           self.dt, t_f)  # fmt: skip
        if abs(dlp[0, 0]) + abs(dbp[0, 0]) > 1e-12:
            raise RuntimeError("the band filters must be strictly proper")
        z = np.zeros((5, na))
        z[0, n : n + nl] = clp[0]
        z[1, n + nl : na - 1] = cbp[0]
        z[0] /= REFERENCE_BAND_RMS_M_S2["0-2Hz"]
        z[1] *= w.band_2_6_weight / REFERENCE_BAND_RMS_M_S2["2-6Hz"]
        z[2, :n] = travel / w.travel_ref_m
        z[3, m.index("tyre_defl")] = m.tyre_stiffness_N_m / w.tyre_ref_N
        z[4, na - 1] = 1.0 / w.height_ref_m_s
        #: the continuous design plant: (A, B command, G road velocity, weighted outputs)
        self.continuous = (a, b, g, z)
        ad, bgd = zoh(a, np.hstack([b, g]), self.dt, self.scales)
        bd, gd = bgd[:, :1], bgd[:, 1:]
        #: the design plant's outputs (body acceleration, travel, tyre deflection) over its state
        pad = np.zeros(na - n)
        self._out = np.vstack([np.append(accel, pad), np.append(travel, pad),
                               np.eye(na)[m.index("tyre_defl")]])  # fmt: skip
        q = z.T @ z * self.dt
        r = np.array([[self.dt / w.command_ref**2]])
        t = self.scales
        if n_p:  # the road velocities of the next n_p periods, shifted one a period
            shift = np.eye(n_p, k=1)
            ad = np.block([[ad, gd @ np.eye(1, n_p)], [np.zeros((n_p, na)), shift]])
            bd = np.vstack([bd, np.zeros((n_p, 1))])
            noise = np.zeros((na + n_p, 1))
            noise[-1, 0] = 1.0
            q = linalg.block_diag(q, np.zeros((n_p, n_p)))
            self._out = np.hstack([self._out, np.zeros((3, n_p))])
            t = np.concatenate([t, np.full(n_p, PREVIEW_MAGNITUDE_M_S)])
        else:
            noise = gd
        self.Ad, self.Bd, self.noise = ad, bd, noise
        #: the stage cost ``z' Q z + u' R u`` the LQ gain minimises, and the states'
        #: magnitudes (:attr:`scales`, then the road velocities ahead): model predictive
        #: control (:mod:`controllers.mpc`) minimises the same over its horizon
        self.Q, self.R, self.magnitudes = q, r, t
        self.n_aug = na
        k, _ = lq_gain(self.who, ad, bd, q, r, t, w.command_ref, discrete=True)
        #: the gain over [plant state, filter states, travel integral, road velocities ahead]
        self.K = np.asarray(k)

    @property
    def travel_row(self) -> np.ndarray:
        """The suspension travel (m) as a row over the full design state."""
        return self._out[1]

    @property
    def closed_loop(self) -> np.ndarray:
        """The discrete closed loop's state matrix with the full state fed back."""
        return self.Ad - self.Bd @ self.K

    def predicted(self, road_intensity_m2_s: float, bands: dict | None = None) -> dict:
        """The full-state closed loop on a road of two-sided velocity intensity ``q`` (m^2/s).

        Returns the body acceleration's RMS per band (m/s^2; default the score's
        bands and 6-20 Hz), the ride index, the RMS travel (m) and dynamic tyre
        load (N) and the RMS command (its unit).
        """
        q = _positive("road_intensity_m2_s", road_intensity_m2_s)
        acl = self.closed_loop
        if np.max(np.abs(np.linalg.eigvals(acl))) >= 1.0:
            raise RuntimeError("the design's closed loop is unstable")
        bands = bands or {"0-2Hz": (0.0, 2.0), "2-6Hz": (2.0, 6.0), "6-20Hz": (6.0, 20.0)}
        var_w = q / self.dt  # a period's mean road velocity, white
        sigma = _dlyap(acl, self.noise @ self.noise.T * var_w)
        out = {}
        c_a = self._out[0]
        top = min(max(hi for _, hi in bands.values()), 0.5 / self.dt)
        f_all = np.linspace(0.0, top, 801)[1:]  # 0.025 Hz apart up to 20 Hz
        h = self._response(acl, c_a, f_all)
        for name, (lo, hi) in bands.items():
            sel = (f_all >= lo) & (f_all <= hi)
            out[name] = float(np.sqrt(np.trapezoid(2 * q * np.abs(h[sel]) ** 2, f_all[sel])))
        tyre = self._out[2] * self.model.tyre_stiffness_N_m
        k = self.K[0]
        return {
            "accel_band_rms_m_s2": out,
            "ride_index": ride_index(out),
            "travel_rms_m": float(np.sqrt(self._out[1] @ sigma @ self._out[1])),
            "tyre_load_rms_N": float(np.sqrt(tyre @ sigma @ tyre)),
            "command_rms": float(np.sqrt(k @ sigma @ k)),
        }

    def _response(self, acl: np.ndarray, c: np.ndarray, f_Hz: np.ndarray) -> np.ndarray:
        """``c (zI - A_cl)^-1 g`` at ``z = exp(2 pi i f dt)``: a small loop's every frequency
        in one stacked solve (several times faster), a long preview's through the complex
        Schur form of the balanced loop, ``D^-1 A_cl D = U T U^H`` (unitary ``U``):
        one O(n^3) factorisation, then a back substitution, O(n^2) per frequency, not an
        O(n^3) solve (a preview at 1 ms has hundreds of states: 800 dense solves took 10 s)."""
        n = acl.shape[0]
        zs = np.exp(2j * np.pi * f_Hz * self.dt)
        g = self.noise[:, 0]
        if n > 40:
            # balanced first (the states span Pa to m^3): unbalanced, the Schur vectors lost
            # 8 digits of the response; balanced, it is the dense solve's to 1e-13
            b, (scale, _) = linalg.matrix_balance(acl, permute=False, separate=True)
            t, u = linalg.schur(b, output="complex")
            gt = u.conj().T @ (g / scale)
            x = np.empty((n, zs.size), dtype=complex)  # (zI - T) x = U^H g, every z at once
            for k in range(n - 1, -1, -1):  # back substitution, a row for all frequencies
                x[k] = (gt[k] + t[k, k + 1 :] @ x[k + 1 :]) / (zs - t[k, k])
            return ((c * scale) @ u) @ x
        m = zs[:, None, None] * np.eye(n) - acl
        rhs = np.broadcast_to(g.astype(complex), (zs.size, n))[..., None]
        return np.linalg.solve(m, rhs)[..., 0] @ c


def _dlyap(a: np.ndarray, q: np.ndarray) -> np.ndarray:
    """``X = A X A' + Q``, solved in a balanced basis (the states span Pa to m^3).

    Small systems are solved directly; the bilinear method, which loses precision
    with near-cancelling eigenvalues, only for large ones (a long preview).
    """
    b, (t, _) = linalg.matrix_balance(a, permute=False, separate=True)
    qb = q / t[:, None] / t[None, :]
    method = "direct" if a.shape[0] <= 40 else "bilinear"
    xb = linalg.solve_discrete_lyapunov(b, qb, method=method)
    return xb * t[:, None] * t[None, :]


#: The report's front: the command cheap (its reference the rated current of the default
#: valve, 0.8 A) and the tyre load weighed lightly, so that only the travel is traded.
FRONT_WEIGHTS = {"command_ref": 0.8, "tyre_ref_N": 1.0e4}


def h2_front(model: DesignModel, dt: float, road_intensity_m2_s: float,
             travel_refs_m=None, preview_steps: int = 0, **weights) -> list[dict]:  # fmt: skip
    """The full-state H2 front on the design model: :meth:`ShapedDesign.predicted` per travel
    weight (``travel_refs_m``, default 1.5 mm to 0.3 m), each with its ``travel_ref_m``.

    ``weights`` are the other :class:`ScoreWeights` (the report's front: a cheap command,
    :data:`FRONT_WEIGHTS`).
    """
    refs = np.geomspace(0.0015, 0.3, 14) if travel_refs_m is None else travel_refs_m
    out = []
    for s_ref in refs:
        d = ShapedDesign(model, ScoreWeights(travel_ref_m=float(s_ref), **weights), dt,
                         preview_steps)  # fmt: skip
        out.append(d.predicted(road_intensity_m2_s) | {"travel_ref_m": float(s_ref)})
    return out


def front_at(points, travel_m: float) -> float:
    """The ride index of a front (``(RMS travel, ride index)`` points) at ``travel_m``:
    linear between its points, flat past its ends (the front falls with travel)."""
    x, y = zip(*sorted(points), strict=True)
    return float(np.interp(travel_m, x, y))


#: The weights the envelope is taken over (:func:`h2_envelope`): the travel's reference
#: from 1.5 mm to 0.3 m, the command's from a tenth of a typical range to twice the rated
#: current's share, the tyre load's, the height hold's and the 2-6 Hz band's relative weight.
ENVELOPE_GRID = {
    "travel_ref_m": tuple(float(x) for x in np.geomspace(0.0015, 0.3, 14)),
    "command_ref": (0.025, 0.05, 0.1, 0.2, 0.4, 0.8),
    "tyre_ref_N": (1.0e4,),
    "height_ref_m_s": (0.05, 0.5),
    "band_2_6_weight": (0.5, 1.0, 2.0),
}
#: The preview envelope's grid (a preview design is several times costlier).
PREVIEW_ENVELOPE_GRID = ENVELOPE_GRID | {"height_ref_m_s": (0.5,), "band_2_6_weight": (1.0,)}


def h2_envelope(model: DesignModel, dt: float, road_intensity_m2_s: float,
                command_rms_limit: float, preview_steps: int = 0,
                grid: dict | None = None) -> list[dict]:  # fmt: skip
    """The lower envelope over weights of what a full-state linear controller reaches on the
    design model, its command within the actuator's range: ``(RMS travel, ride index)``
    points, each the design that reaches it.

    Every weight set of ``grid`` (:data:`ENVELOPE_GRID`; ``command_ref`` in the command's
    unit: scaled by the caller for a force actuator) is designed (:class:`ShapedDesign`)
    and predicted on the road; a design whose RMS command exceeds ``command_rms_limit``
    (it would leave the range) or whose loop is unstable is dropped, and of the rest the
    envelope keeps those that no design with less travel rides better than (the Pareto
    set, by travel). Between its points the envelope is linear; beyond its last design
    there is none (:func:`envelope_at` gives None there, never a flat extrapolation).
    """
    limit = _positive("command_rms_limit", command_rms_limit)
    grid = ENVELOPE_GRID if grid is None else grid
    keys = list(grid)
    designs = []
    for values in itertools.product(*(grid[k] for k in keys)):
        w = dict(zip(keys, values, strict=True))
        try:
            d = ShapedDesign(model, ScoreWeights(**w), dt, preview_steps)
            p = d.predicted(road_intensity_m2_s)
        except (RuntimeError, ValueError, np.linalg.LinAlgError):
            continue
        if p["command_rms"] <= limit:
            designs.append(p | {"weights": w})
    designs.sort(key=lambda p: (p["travel_rms_m"], p["ride_index"]))
    out, best = [], np.inf
    for p in designs:
        if p["ride_index"] < best:
            out.append(p)
            best = p["ride_index"]
    return out


def cached_envelope(model: DesignModel, dt: float, road_intensity_m2_s: float,
                    command_rms_limit: float, preview_steps: int = 0,
                    command_scale: float = 1.0) -> list[dict]:  # fmt: skip
    """:func:`h2_envelope` on its default grid (:data:`PREVIEW_ENVELOPE_GRID` with preview;
    its ``command_ref`` times ``command_scale``, the command unit's share of the valve's
    rated current: 1 on a valve, newtons per ampere on a force actuator), kept on disk
    (:func:`suspension.cache_dir`, keyed by the sources, the model and the road: its
    hundreds of designs take tens of seconds)."""
    import hashlib

    from suspension import cache_dir
    from suspension._artefacts import cached_json
    from suspension.numerics.first_use import say, ticking

    grid = dict(PREVIEW_ENVELOPE_GRID if preview_steps else ENVELOPE_GRID)
    grid["command_ref"] = tuple(command_scale * c for c in grid["command_ref"])
    h = hashlib.sha1()
    for a in (model.A, model.B, model.G, model.C):
        h.update(np.ascontiguousarray(a, dtype=float).tobytes())
    h.update(repr((dt, road_intensity_m2_s, command_rms_limit, preview_steps, grid,
                   model.states)).encode())  # fmt: skip
    path = cache_dir("h2_envelope", __name__) / f"{h.hexdigest()[:20]}.json"

    def compute() -> list[dict]:
        n = int(np.prod([len(v) for v in grid.values()]))
        what = f"the H2 envelope ({n} designs{', with preview' if preview_steps else ''})"
        say(f"{what}: computing, about 8 s, then kept on disk")
        with ticking(what):
            env = h2_envelope(model, dt, road_intensity_m2_s, command_rms_limit, preview_steps,
                              grid)  # fmt: skip
        return [
            {k: p[k] for k in ("travel_rms_m", "ride_index", "command_rms", "tyre_load_rms_N")}
            | {"weights": {k: float(x) for k, x in p["weights"].items()}}
            for p in env
        ]

    return cached_json(path, compute, "the H2 envelope")


def envelope_at(points, travel_m: float) -> float | None:
    """The envelope's ride index at ``travel_m`` (linear between its ``(RMS travel, ride
    index)`` points; None below its first design's travel or beyond its last's: it bounds
    nothing there)."""
    x, y = zip(*sorted(points), strict=True)
    if not x[0] <= travel_m <= x[-1]:
        return None
    return float(np.interp(travel_m, x, y))
