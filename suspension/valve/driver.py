"""The valve's current driver: the controller's current command plus the driver's dither.

A proportional valve's amplifier adds a small periodic current to the command, a
*dither*, so that the pilot's poppet never comes to rest in its friction's stiction
and the solenoid's dead zone is crossed on every cycle; the valve's static
characteristic then loses much of its hysteresis (the seed paper's Fig. 10 measures
under 4.5 % without one, from the friction the pilot's poppet has to overcome). The
driver generates it itself, above the controller's update rate, so that the
controller's command need not do that job.

Here the driver's output current is

``i_drive(t) = clip(i_cmd + a sin(2 pi f t), 0, i_rated)``

(a unidirectional amplifier: it cannot drive the coil negative, nor past its rated
current), and the coil follows it through its L/R lag, ``di/dt = (i_drive - i) / tau``
(:func:`~suspension.valve.model.valve_rhs`): at the coil, the dither's amplitude is
``a / sqrt(1 + (2 pi f tau)^2)``. The time ``t`` is the car's simulation time, so the
dither's phase runs on across control periods. The kernel evaluates it at the middle of
each physics step, as it does the road.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from numba import njit

from suspension import _validate as v

#: The fastest dither the driver takes, Hz: 10 physics steps a cycle at the full valve's
#: default 0.4 ms step (the held midpoint value then loses 1.6 % of its amplitude).
MAX_DITHER_HZ = 250.0
#: The slowest, Hz: a dither slower than this is the controller's business.
MIN_DITHER_HZ = 1.0


@dataclass(frozen=True)
class Dither:
    """The driver's dither: a sine of ``amplitude_A`` at ``frequency_Hz``, added to the
    current command (0 A: off).

    Parameters
    ----------
    amplitude_A : float
        Amplitude of the driver's added current, A, >= 0 (at the driver's output, before
        the coil's L/R lag).
    frequency_Hz : float
        Its frequency, Hz, in [:data:`MIN_DITHER_HZ`, :data:`MAX_DITHER_HZ`].
    """

    amplitude_A: float = 0.0
    frequency_Hz: float = 40.0

    def __post_init__(self) -> None:
        v.check_dataclass(
            self,
            {
                "amplitude_A": (v.non_negative,),
                "frequency_Hz": (v.in_range, MIN_DITHER_HZ, MAX_DITHER_HZ),
            },
        )

    @property
    def on(self) -> bool:
        """Is there a dither at all?"""
        return self.amplitude_A > 0.0

    def at_coil_A(self, time_constant_s: float) -> float:
        """The dither's amplitude in the coil current behind an L/R lag of
        ``time_constant_s``, A (the first-order lag's gain at ``frequency_Hz``)."""
        w_tau = 2.0 * math.pi * self.frequency_Hz * v.positive("time_constant_s", time_constant_s)
        return self.amplitude_A / math.sqrt(1.0 + w_tau * w_tau)


@njit(cache=True, inline="always")
def driver_current(
    command_A: float, t_s: float, amplitude_A: float, frequency_Hz: float, max_A: float
) -> float:
    """The driver's output current at time ``t_s``, A (module docstring): the command plus
    the dither, within ``[0, max_A]``; the command itself, bit for bit, with no dither."""
    if amplitude_A == 0.0:
        return command_A
    i = command_A + amplitude_A * math.sin(2.0 * math.pi * frequency_Hz * t_s)
    return min(max(i, 0.0), max_A)
