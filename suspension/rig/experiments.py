"""The seed paper's two valve experiments on its test rig.

* :func:`static_characteristic`: the current ramped 0 -> 0.7 A -> 0 slowly
  enough to be quasi-static (Fig. 10).
* :func:`step_response`: a current step to the current that gives 5 MPa
  (Figs. 5, 6 and 11).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from suspension import _validate as v
from suspension.rig.response_measures import (
    NotSettledError,
    StaticMeasures,
    overshoot_pct,
    settling_time,
    static_measures,
)
from suspension.rig.test_rig import RigTrajectory, ValveTestRig
from suspension.valve.current_profile import CurrentProfile


@dataclass(frozen=True)
class StaticResult:
    """A quasi-static characteristic: the rig's solution and its figures."""

    solution: RigTrajectory
    current_up_A: np.ndarray
    pressure_up_Pa: np.ndarray
    current_down_A: np.ndarray
    pressure_down_Pa: np.ndarray
    measures: StaticMeasures

    def current_for_pressure(self, pressure_Pa: float) -> float:
        """Current that gives ``pressure_Pa`` on the rising branch, A."""
        p = self.pressure_up_Pa
        if not p.min() <= pressure_Pa <= p.max():
            raise ValueError(
                f"pressure_Pa must lie in the characteristic's range [{p.min():.4g}, "
                f"{p.max():.4g}] Pa, got {pressure_Pa}"
            )
        k = int(np.nonzero(p >= pressure_Pa)[0][0])
        return float(np.interp(pressure_Pa, p[k - 1 : k + 1], self.current_up_A[k - 1 : k + 1]))


def static_characteristic(
    rig: ValveTestRig,
    peak_current_A: float = 0.7,
    ramp_time_s: float = 60.0,
    samples_per_ramp: int = 701,
) -> StaticResult:
    """Ramp the current 0 -> ``peak_current_A`` -> 0 and record P7 (Fig. 10).

    The ramps last ``ramp_time_s`` each. At the default 60 s the valve's own
    lag (its 2 % settling time is about 0.3 s) adds under 0.3 % of full scale
    to the measured hysteresis, the rest is friction.
    """
    rig.params.valve.solenoid.check_current("peak_current_A", peak_current_A)
    v.positive("ramp_time_s", ramp_time_s)
    profile = CurrentProfile.triangle(peak_current_A, ramp_time_s)
    t = np.linspace(0.0, 2.0 * ramp_time_s, 2 * samples_per_ramp - 1)
    sol = rig.simulate(profile, t, rig.rest_state(0.0))
    i_cmd = sol["current_cmd_A"]
    p7 = sol["P7_Pa"]
    up = slice(0, samples_per_ramp)
    down = slice(samples_per_ramp - 1, None)
    meas = static_measures(i_cmd[up], p7[up], i_cmd[down], p7[down])
    return StaticResult(sol, i_cmd[up], p7[up], i_cmd[down], p7[down], meas)


@dataclass(frozen=True)
class StepResult:
    """A current step: the rig's solution and its figures."""

    solution: RigTrajectory
    t_step_s: float
    current_A: float
    settling_time_s: float
    final_pressure_Pa: float
    initial_pressure_Pa: float
    overshoot_pct: float


def step_response(
    rig: ValveTestRig,
    current_A: float,
    *,
    t_step_s: float = 0.05,
    duration_s: float = 1.5,
    sample_step_s: float = 5e-4,
    require_settled: bool = True,
) -> StepResult:
    """Step the current from 0 to ``current_A`` and record P7 (Figs. 5, 6, 11).

    The settling time is that of the 2 % band around the final value of P7,
    counted from the step. If P7 has not settled (see
    :func:`~suspension.rig.response_measures.settling_time`) this raises
    :class:`~suspension.rig.response_measures.NotSettledError`, unless
    ``require_settled`` is false, when the settling time is reported as
    ``inf``.
    """
    rig.params.valve.solenoid.check_current("current_A", current_A)
    v.positive("duration_s", duration_s)
    profile = CurrentProfile.step(t_step_s, 0.0, current_A)
    t = np.arange(0.0, duration_s + 0.5 * sample_step_s, sample_step_s)
    sol = rig.simulate(profile, t, rig.rest_state(0.0))
    p7 = sol["P7_Pa"]
    p_init = float(p7[0])
    try:
        ts = settling_time(t, p7, t_step_s, 0.02)
    except NotSettledError:
        if require_settled:
            raise
        ts = float("inf")
    return StepResult(
        solution=sol,
        t_step_s=t_step_s,
        current_A=current_A,
        settling_time_s=ts,
        final_pressure_Pa=float(p7[-1]),
        initial_pressure_Pa=p_init,
        overshoot_pct=overshoot_pct(p7[t >= t_step_s], p_init),
    )
