"""When an episode ends early, and why: the car outside the model's range, a stop strike,
the tyre off the road (``info["end_cause"]``).

:func:`end_cause` is compiled and called for every car after every step; what an ended
episode costs is the reward's (:data:`envs.reward.TERMINATION_STEP_COST`).
"""

from __future__ import annotations

from numba import njit

#: The car has left the range the model describes, and the episode is terminated (as a stop
#: strike), when its travel is more than this past a stop, m: the stop, a 2e5 N/m rubber,
#: would carry 6 kN more than the strut, 1.4 times the corner's static load, and is solid
#: beyond (in the benchmark's roads, classes A-D, a strike reaches 2 cm);
STOP_PENETRATION_LIMIT_M = 0.03
#: or its body faster than this, m/s (a body launched: its free fall from 0.46 m; on
#: classes A-D random actions stay below 1 m/s);
BODY_SPEED_LIMIT_M_S = 3.0
#: or its wheel faster than this, m/s (on classes A-D below 2 m/s; a point-contact tyre on
#: classes G-H at 40 m/s meets road rates of several m/s that no tyre follows).
WHEEL_SPEED_LIMIT_M_S = 5.0
#: Why an episode was terminated (``info["end_cause"]``): not, a bump-stop strike (the
#: bump stop met faster than ``stop_impact_speed_m_s``), the tyre off the road for longer
#: than ``max_lift_off_s``, the car outside the model's range (the limits above), or the
#: kernel's own range checks (``info["diverged"]``: a state the integrator cannot follow).
END_NONE, END_STOP_STRIKE, END_LIFT_OFF, END_OUT_OF_RANGE, END_DIVERGED = range(5)
END_CAUSES = ("", "bump-stop strike", "tyre off the road", "outside the model's range",
              "diverged")  # fmt: skip


@njit(cache=True)
def end_cause(
    travel_m: float, rate_m_s: float, v_body_m_s: float, lift_off_s: float, bump_m: float,
    rebound_m: float, stop_speed_m_s: float, max_lift_off_s: float,
) -> int:  # fmt: skip
    """Why one car's episode ends after this step (``END_*``), or :data:`END_NONE`.

    Outside the model's range first (travel more than :data:`STOP_PENETRATION_LIMIT_M`
    past a stop, the body or the wheel too fast), then a bump-stop strike (the bump
    stop met faster than ``stop_speed_m_s``), then the tyre off the road for longer
    than ``max_lift_off_s``.
    """
    hit = travel_m <= -bump_m and rate_m_s < -stop_speed_m_s
    past_stop = max(-bump_m - travel_m, travel_m - rebound_m)
    v_wheel = v_body_m_s - rate_m_s
    outside = (past_stop > STOP_PENETRATION_LIMIT_M or abs(v_body_m_s) > BODY_SPEED_LIMIT_M_S
               or abs(v_wheel) > WHEEL_SPEED_LIMIT_M_S)  # fmt: skip
    lifted = lift_off_s > max_lift_off_s
    return (END_OUT_OF_RANGE if outside else END_STOP_STRIKE if hit
            else END_LIFT_OFF if lifted else END_NONE)  # fmt: skip
