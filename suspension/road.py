"""Road profiles: seeded, reproducible, as elevation and its rate against time.

Random roads follow ISO 8608: the displacement PSD ``Gd(n) = Gd(n0) (n /
n0)^-2`` with ``n0 = 0.1`` cycles/m and the class's geometric-mean
``Gd(n0)`` (16e-6 m^3 for class A, four times more per class). Discrete
events (a bump, a pothole, a step) and test signals (a sinusoid, a sine
sweep) complete the set. Each road object gives ``elevation(t)`` (m) and
``rate(t)`` (m/s) at its vehicle speed, vectorised over numpy arrays, and
lists the times where its input is not smooth (``breakpoints_s``).

Roads are built by name through :func:`make_road`, which rejects unknown
names and keywords.
"""

from __future__ import annotations

import functools
import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.interpolate import CubicSpline

from suspension import _validate as v

ISO8608_CLASSES = "ABCDEFGH"
#: Reference spatial frequency of ISO 8608, cycles/m.
ISO8608_N0 = 0.1
#: Spatial frequency range over which ISO 8608 defines the classes, cycles/m.
ISO8608_N_RANGE = (0.011, 2.83)


def iso8608_gd0(road_class: str) -> float:
    """Geometric-mean ``Gd(n0)`` of an ISO 8608 class, m^3 (A: 16e-6, x4 per class)."""
    return 16e-6 * 4.0 ** _class_index(road_class)


def iso8608_class_bounds(road_class: str) -> tuple[float, float]:
    """Lower and upper ``Gd(n0)`` of a class, m^3: half and twice its geometric mean."""
    g = iso8608_gd0(road_class)
    return g / 2.0, g * 2.0


def _class_index(road_class: str) -> int:
    if not isinstance(road_class, str) or road_class.upper() not in ISO8608_CLASSES:
        raise ValueError(
            f"road_class must be one of {', '.join(ISO8608_CLASSES)}, got {road_class!r}"
        )
    return ISO8608_CLASSES.index(road_class.upper())


def iso8608(
    road_class: str,
    length_m: float,
    dx_m: float,
    seed: int,
    n_range: tuple[float, float] = ISO8608_N_RANGE,
) -> np.ndarray:
    """A random ISO 8608 road profile, elevations in m sampled every ``dx_m``.

    The profile is a sum of cosines at the FFT frequencies ``k / L`` inside
    ``n_range``, each with the amplitude ``sqrt(2 Gd(n) dn)`` that gives it
    its share of the variance and a uniformly random phase (the spectral
    method of ISO 8608 Annex C / Cebon). The same seed gives the same profile.

    Parameters
    ----------
    road_class : str
        'A' (very good) to 'H' (very poor).
    length_m : float
        Profile length, m.
    dx_m : float
        Sample spacing, m.
    seed : int
        Seed of the phases.
    n_range : (float, float)
        Spatial frequency band, cycles/m.
    """
    gd0 = iso8608_gd0(road_class)
    length_m = v.positive("length_m", length_m)
    dx_m = v.positive("dx_m", dx_m)
    if 2.0 * dx_m > length_m:
        raise ValueError(
            f"dx_m must be at most half of length_m ({length_m}) for a profile of at least "
            f"two samples, got {dx_m}"
        )
    n_lo = v.positive("n_range[0]", n_range[0])
    n_hi = v.positive("n_range[1]", n_range[1])
    if n_hi <= n_lo:
        raise ValueError(f"n_range must be increasing, got {n_range}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    n_samples = round(length_m / dx_m)
    rng = np.random.default_rng(seed)
    n = np.fft.rfftfreq(n_samples, dx_m)
    dn = 1.0 / (n_samples * dx_m)
    phase = rng.uniform(0.0, 2.0 * np.pi, n.size)
    band = (n >= n_lo) & (n <= n_hi)
    gd = np.zeros_like(n)
    gd[band] = gd0 * (n[band] / ISO8608_N0) ** -2
    amp = np.sqrt(2.0 * gd * dn)
    spectrum = 0.5 * n_samples * amp * np.exp(1j * phase)
    return np.fft.irfft(spectrum, n_samples)


def _checked_time(method):
    """``method(self, t_s)`` that refuses a NaN or infinite time with a ValueError."""

    @functools.wraps(method)
    def checked(self, t_s):
        t = np.asarray(t_s, dtype=float)
        if not np.all(np.isfinite(t)):
            raise ValueError(f"{type(self).__name__}.{method.__name__}: t_s must be finite")
        return method(self, t_s)

    return checked


class Road(ABC):
    """A road under the tyre, as a function of time.

    Every subclass's ``elevation`` and ``rate`` refuse a NaN or infinite time.
    """

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        for name in ("elevation", "rate"):
            if name in cls.__dict__ and not getattr(cls.__dict__[name], "__isabstractmethod__", 0):
                setattr(cls, name, _checked_time(cls.__dict__[name]))

    @abstractmethod
    def elevation(self, t_s: np.ndarray | float) -> np.ndarray | float:
        """Road elevation under the tyre at time ``t_s``, m."""

    @abstractmethod
    def rate(self, t_s: np.ndarray | float) -> np.ndarray | float:
        """Its time derivative, m/s."""

    @property
    def breakpoints_s(self) -> tuple[float, ...]:
        """Times where the elevation's derivatives jump."""
        return ()


@dataclass(frozen=True)
class Flat(Road):
    """A level road."""

    def elevation(self, t_s):
        return np.zeros_like(np.asarray(t_s, dtype=float))[()]

    def rate(self, t_s):
        return np.zeros_like(np.asarray(t_s, dtype=float))[()]


@dataclass(frozen=True)
class RandomRoad(Road):
    """An ISO 8608 random road driven at a constant speed.

    ``interpolation="cubic"`` (default): a cubic spline through the samples,
    so that elevation and rate are smooth. ``"linear"``: straight between
    samples, the rate the slope of each piece (cheaper to build: what the
    environments use, drawing a road per episode). ``periodic=True``: the
    profile repeats (the spectral method makes it periodic in its length, so
    the repetition is seamless) and the road is defined at any time ``t >= 0``;
    otherwise past ``duration_s`` is a ValueError.
    """

    road_class: str = "C"
    speed_m_s: float = 20.0
    length_m: float = 1000.0
    dx_m: float = 0.05
    seed: int = 0
    interpolation: str = "cubic"
    periodic: bool = False
    _spline: Any = field(init=False, repr=False, compare=False)
    _profile: Any = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        v.positive("speed_m_s", self.speed_m_s)
        if self.interpolation not in ("cubic", "linear"):
            raise ValueError(
                f"interpolation must be 'cubic' or 'linear', got {self.interpolation!r}"
            )
        profile = iso8608(self.road_class, self.length_m, self.dx_m, self.seed)
        if self.periodic:
            profile = np.append(profile, profile[0])  # close the period
        x = np.arange(profile.size) * self.dx_m
        object.__setattr__(self, "_profile", (x, profile, np.diff(profile) / self.dx_m))
        spline = None
        if self.interpolation == "cubic":
            spline = CubicSpline(x, profile, bc_type="periodic" if self.periodic else "not-a-knot")
        object.__setattr__(self, "_spline", spline)

    @property
    def duration_s(self) -> float:
        """Time to drive the profile, s (one period, if periodic)."""
        x = self._profile[0]
        return x[-1] / self.speed_m_s

    def _x(self, t_s):
        x = self.speed_m_s * np.asarray(t_s, dtype=float)
        end = self._profile[0][-1]
        lo, hi = (x.min(), x.max()) if x.size else (0.0, 0.0)
        if self.periodic:
            if lo < 0:
                raise ValueError("t_s must be >= 0")
            return np.mod(x, end) if hi >= end else x
        if hi > end or lo < 0:
            raise ValueError(
                f"t_s must lie in [0, {self.duration_s:.4g}] s for a {self.length_m} m "
                f"profile at {self.speed_m_s} m/s"
            )
        return x

    def elevation(self, t_s):
        x = self._x(t_s)
        if self._spline is not None:
            return self._spline(x)[()]
        xs, prof, _ = self._profile
        return np.interp(x, xs, prof)[()]

    def rate(self, t_s):
        x = self._x(t_s)
        if self._spline is not None:
            return (self.speed_m_s * self._spline(x, 1))[()]
        slope = self._profile[2]
        k = np.clip((x / self.dx_m).astype(np.int64), 0, slope.size - 1)
        return (self.speed_m_s * slope[k])[()]


def _raised_cosine(x: np.ndarray, length: float) -> tuple[np.ndarray, np.ndarray]:
    """Unit raised-cosine pulse over ``[0, length]`` and its derivative in x."""
    inside = (x >= 0) & (x <= length)
    w = 2.0 * np.pi / length
    z = np.where(inside, 0.5 * (1.0 - np.cos(w * x)), 0.0)
    dz = np.where(inside, 0.5 * w * np.sin(w * x), 0.0)
    return z, dz


@dataclass(frozen=True)
class Bump(Road):
    """A single raised-cosine bump of ``height_m`` over ``length_m``, reached at ``start_s``."""

    height_m: float = 0.05
    length_m: float = 0.5
    speed_m_s: float = 10.0
    start_s: float = 0.5

    def __post_init__(self) -> None:
        v.finite("height_m", self.height_m)
        v.positive("length_m", self.length_m)
        v.positive("speed_m_s", self.speed_m_s)
        v.non_negative("start_s", self.start_s)

    def _pulse(self, t_s):
        x = self.speed_m_s * (np.asarray(t_s, dtype=float) - self.start_s)
        return _raised_cosine(x, self.length_m)

    def elevation(self, t_s):
        return (self.height_m * self._pulse(t_s)[0])[()]

    def rate(self, t_s):
        return (self.height_m * self.speed_m_s * self._pulse(t_s)[1])[()]

    @property
    def breakpoints_s(self) -> tuple[float, ...]:
        return (self.start_s, self.start_s + self.length_m / self.speed_m_s)


@dataclass(frozen=True)
class Pothole(Bump):
    """A raised-cosine dip of ``depth_m``: a bump of negative height."""

    depth_m: float = 0.04
    height_m: float = field(init=False, default=0.0)

    def __post_init__(self) -> None:
        v.positive("depth_m", self.depth_m)
        object.__setattr__(self, "height_m", -self.depth_m)
        super().__post_init__()


@dataclass(frozen=True)
class Step(Road):
    """A step of ``height_m`` (a kerb), its edge rounded over ``rise_length_m``."""

    height_m: float = 0.03
    rise_length_m: float = 0.1
    speed_m_s: float = 5.0
    start_s: float = 0.5

    def __post_init__(self) -> None:
        v.finite("height_m", self.height_m)
        v.positive("rise_length_m", self.rise_length_m)
        v.positive("speed_m_s", self.speed_m_s)
        v.non_negative("start_s", self.start_s)

    def _xi(self, t_s):
        x = self.speed_m_s * (np.asarray(t_s, dtype=float) - self.start_s)
        return np.clip(x / self.rise_length_m, 0.0, 1.0), (x >= 0) & (x <= self.rise_length_m)

    def elevation(self, t_s):
        xi, _ = self._xi(t_s)
        return (self.height_m * 0.5 * (1.0 - np.cos(np.pi * xi)))[()]

    def rate(self, t_s):
        xi, inside = self._xi(t_s)
        d = 0.5 * np.pi * np.sin(np.pi * xi) * self.speed_m_s / self.rise_length_m
        return (self.height_m * np.where(inside, d, 0.0))[()]

    @property
    def breakpoints_s(self) -> tuple[float, ...]:
        return (self.start_s, self.start_s + self.rise_length_m / self.speed_m_s)


@dataclass(frozen=True)
class Sinusoid(Road):
    """A sinusoidal road of ``wavelength_m`` at ``speed_m_s``: frequency speed/wavelength."""

    amplitude_m: float = 0.01
    wavelength_m: float = 10.0
    speed_m_s: float = 10.0

    def __post_init__(self) -> None:
        v.non_negative("amplitude_m", self.amplitude_m)
        v.positive("wavelength_m", self.wavelength_m)
        v.positive("speed_m_s", self.speed_m_s)

    @property
    def frequency_Hz(self) -> float:
        """Excitation frequency, Hz."""
        return self.speed_m_s / self.wavelength_m

    @classmethod
    def at_frequency(cls, amplitude_m: float, frequency_Hz: float, speed_m_s: float = 10.0):
        """The sinusoid that excites ``frequency_Hz`` at ``speed_m_s``."""
        v.positive("frequency_Hz", frequency_Hz)
        return cls(amplitude_m, speed_m_s / frequency_Hz, speed_m_s)

    def elevation(self, t_s):
        w = 2 * math.pi * self.frequency_Hz
        return (self.amplitude_m * np.sin(w * np.asarray(t_s, dtype=float)))[()]

    def rate(self, t_s):
        w = 2 * math.pi * self.frequency_Hz
        return (self.amplitude_m * w * np.cos(w * np.asarray(t_s, dtype=float)))[()]


@dataclass(frozen=True)
class SineSweep(Road):
    """A logarithmic sine sweep from ``f_start_Hz`` to ``f_end_Hz`` over ``duration_s``.

    The spatial wavelength shortens along the road so that, at the vehicle's
    speed, the tyre sees the instantaneous frequency
    ``f(t) = f0 (f1/f0)^(t/T)``: a shaker-rig test driven as a road.
    """

    amplitude_m: float = 0.005
    f_start_Hz: float = 0.5
    f_end_Hz: float = 20.0
    duration_s: float = 20.0

    def __post_init__(self) -> None:
        v.non_negative("amplitude_m", self.amplitude_m)
        v.positive("f_start_Hz", self.f_start_Hz)
        v.positive("f_end_Hz", self.f_end_Hz)
        v.positive("duration_s", self.duration_s)
        if self.f_end_Hz <= self.f_start_Hz:
            raise ValueError(
                f"f_end_Hz must exceed f_start_Hz ({self.f_start_Hz}), got {self.f_end_Hz}"
            )

    def _k(self) -> float:
        return math.log(self.f_end_Hz / self.f_start_Hz) / self.duration_s

    def frequency_at(self, t_s):
        """Instantaneous frequency, Hz."""
        t = np.clip(np.asarray(t_s, dtype=float), 0.0, self.duration_s)
        return self.f_start_Hz * np.exp(self._k() * t)

    def _phase(self, t):
        k = self._k()
        return 2 * math.pi * self.f_start_Hz * (np.exp(k * t) - 1.0) / k

    def elevation(self, t_s):
        t = np.asarray(t_s, dtype=float)
        inside = (t >= 0) & (t <= self.duration_s)
        return (self.amplitude_m * np.where(inside, np.sin(self._phase(t)), 0.0))[()]

    def rate(self, t_s):
        t = np.asarray(t_s, dtype=float)
        inside = (t >= 0) & (t <= self.duration_s)
        w = 2 * math.pi * self.frequency_at(t)
        return (self.amplitude_m * np.where(inside, w * np.cos(self._phase(t)), 0.0))[()]

    @property
    def breakpoints_s(self) -> tuple[float, ...]:
        return (0.0, self.duration_s)


@dataclass(frozen=True)
class FadeIn(Road):
    """Another road faded in from level over its first ``fade_s`` seconds.

    ``z(t) = s(t / fade_s) z_road(t)`` with the smoothstep ``s = 3 tau^2 - 2 tau^3``
    (zero slope at both ends), so that a car at rest on a level road is not
    struck by the profile's first sample as by a step.
    """

    road: Road = field(default_factory=Flat)
    fade_s: float = 0.5

    def __post_init__(self) -> None:
        v.positive("fade_s", self.fade_s)
        if not isinstance(self.road, Road):
            raise ValueError(f"road must be a Road, got {type(self.road).__name__}")

    def _s(self, t_s):
        tau = np.clip(np.asarray(t_s, dtype=float) / self.fade_s, 0.0, 1.0)
        return tau * tau * (3.0 - 2.0 * tau), 6.0 * tau * (1.0 - tau) / self.fade_s

    def elevation(self, t_s):
        s, _ = self._s(t_s)
        return (s * self.road.elevation(t_s))[()]

    def rate(self, t_s):
        s, ds = self._s(t_s)
        return (ds * self.road.elevation(t_s) + s * self.road.rate(t_s))[()]

    @property
    def breakpoints_s(self) -> tuple[float, ...]:
        return tuple(sorted({self.fade_s, *self.road.breakpoints_s}))


ROADS: dict[str, type[Road]] = {
    "flat": Flat,
    "iso8608": RandomRoad,
    "bump": Bump,
    "pothole": Pothole,
    "step": Step,
    "sinusoid": Sinusoid,
    "sine_sweep": SineSweep,
}


def make_road(name: str, **kwargs: Any) -> Road:
    """Build a road by its registry name.

    Raises
    ------
    ValueError
        For an unknown name (the message lists the valid ones).
    TypeError
        For a keyword the road does not take (the message names it).
    """
    try:
        cls = ROADS[name]
    except KeyError:
        raise ValueError(f"unknown road {name!r}; roads are {', '.join(sorted(ROADS))}") from None
    import dataclasses

    allowed = {f.name for f in dataclasses.fields(cls) if f.init}
    unknown = sorted(set(kwargs) - allowed)
    if unknown:
        raise TypeError(
            f"road {name!r} got unknown keyword(s) {unknown}; it takes {sorted(allowed)}"
        )
    return cls(**kwargs)


def road_speed_m_s(road: Road) -> float | None:
    """The forward speed a road is driven at, m/s, or None for a road without one (a flat
    road, a sine sweep: a rig's input, not a distance); through a :class:`FadeIn`."""
    while isinstance(road, FadeIn):
        road = road.road
    speed = getattr(road, "speed_m_s", None)
    return None if speed is None else float(speed)
