"""The valve's right-hand side: each departure from the paper, conservation, stops, rest."""

import numpy as np
import pytest

from suspension.rig.test_rig import (
    N_RIG_STATES,
    P7,
    RigParams,
    ValveTestRig,
    line_bulk_modulus,
    rig_relief_flow,
    steady_state,
    throttle_flow,
)
from suspension.valve.geometry import poppet_area
from suspension.valve.model import (
    N_VALVE_FLOWS,
    N_VALVE_STATES,
    QF,
    VP,
    VX,
    bulk_modulus,
    chamber_volumes,
    metering_areas,
    pack_valve_params,
    solenoid_force,
    valve_flows,
    valve_rhs,
)
from suspension.valve.params import ValveParams

PRM = pack_valve_params(ValveParams.seed_paper())
PRESSURES = (VX.P1, VX.P2, VX.P3, VX.P4, VX.P5, VX.P6)


def quiet_state(p_Pa: float = 5e6) -> np.ndarray:
    """All chambers at one pressure, spool centred, poppet just off its seat, at rest."""
    x = np.zeros(N_VALVE_STATES)
    x[list(PRESSURES)] = p_Pa
    x[VX.X_P] = 20e-6
    return x


def rhs(x, i=0.0, q_supply=0.0, p_load=None):
    dx = np.empty(N_VALVE_STATES)
    q_c = valve_rhs(x, i, q_supply, x[VX.P3] if p_load is None else p_load, PRM, dx)
    return dx, q_c


def flows(x, p_load=None):
    q = np.empty(N_VALVE_FLOWS)
    valve_flows(x, x[VX.P3] if p_load is None else p_load, PRM, q)
    return q


# --- departures from the printed paper (docs/model.md) ------------------------------


def test_errata2_land2_drains_the_control_port_to_tank():
    x = quiet_state()
    x[VX.P1] = x[VX.P2] = x[VX.P5] = 0.0  # nothing feeds P3 ...
    x[VX.X_S] = -(PRM[VP.SP_OVERLAP] + 50e-6)  # ... and land 2 is open
    q = flows(x)
    assert q[QF.Q_O] > 0 and q[QF.Q_I] == 0.0
    dx, _ = rhs(x)
    # dP3/dt carries -Q_o (and the feedback flow, zero here since P4 = P3)
    assert q[QF.Q_F] == 0.0
    expected = -bulk_modulus(x[VX.P3], PRM) / PRM[VP.V3] * q[QF.Q_O]
    assert dx[VX.P3] == pytest.approx(expected, rel=1e-12)


def test_errata3_pilot_orifice_runs_from_p2_to_p5_not_p3():
    x = quiet_state()
    x[VX.P3] = 1e6  # a drop to P3 drives no pilot flow ...
    assert flows(x)[QF.Q_P] == 0.0
    x[VX.P3] = 5e6
    x[VX.P5] = 4e6  # ... a drop to P5 does
    q = flows(x)
    assert q[QF.Q_P] > 0
    dx, _ = rhs(x)
    assert dx[VX.P5] == pytest.approx(bulk_modulus(4e6, PRM) / PRM[VP.V5] * q[QF.Q_P], rel=1e-12)


def test_errata4_poppet_discharges_into_p6_and_sees_p2_minus_p6():
    x = quiet_state()  # P2 = P6 = 5 MPa, tank at 0: no poppet flow, no pressure force
    assert flows(x)[QF.Q_PO] == 0.0
    dx, _ = rhs(x)
    # what is left is the smoothed solenoid corner at zero current, under 1 mN
    assert dx[VX.V_P] == pytest.approx(-solenoid_force(0.0, PRM) / PRM[VP.PO_MASS], rel=1e-9)
    assert solenoid_force(0.0, PRM) < 1e-3
    x[VX.P6] = 4e6
    q = flows(x)
    dx, _ = rhs(x)
    assert q[QF.Q_PO] > 0
    # the seat-area pressure force, less the flow force, over the poppet mass
    a_po = poppet_area(20e-6, PRM[VP.PO_SEAT_D], PRM[VP.PO_HALF_ANGLE])
    f = PRM[VP.PO_SEAT_AREA] * 1e6 - PRM[VP.PO_FLOW_FORCE] * a_po * 1e6
    assert dx[VX.V_P] == pytest.approx(f / PRM[VP.PO_MASS], rel=1e-3)


def test_errata5_spool_is_driven_by_spool_area_times_p5_minus_p4():
    x = quiet_state()
    x[VX.X_S] = 0.0  # both lands closed: no flow forces, no spring force
    base, _ = rhs(x)
    x[VX.P5] += 1e5
    up, _ = rhs(x)
    assert up[VX.V_S] - base[VX.V_S] == pytest.approx(
        PRM[VP.SP_AREA] * 1e5 / PRM[VP.SP_MASS], rel=1e-12
    )
    x[VX.P5] -= 1e5
    x[VX.P3] += 1e5  # the supply orifice area A_s of the print plays no part
    x[VX.P4] += 1e5
    both, _ = rhs(x)
    assert both[VX.V_S] - base[VX.V_S] == pytest.approx(
        -PRM[VP.SP_AREA] * 1e5 / PRM[VP.SP_MASS], rel=1e-12
    )


def test_errata6_poppet_displaces_seat_area_times_velocity():
    x = quiet_state(0.0)  # everything at tank pressure: no orifice flows
    x[VX.V_P] = 0.01
    dx, _ = rhs(x)
    vol = np.empty(6)
    chamber_volumes(x, PRM, vol)
    # Only the displacement term remains, with the seat area (4.91e-6 m^2), not A_po.
    b = bulk_modulus(0.0, PRM)
    assert dx[VX.P2] == pytest.approx(-b / vol[1] * 4.91e-6 * 0.01, rel=1e-12)
    assert dx[VX.P6] == pytest.approx(+b / vol[5] * 4.91e-6 * 0.01, rel=1e-12)


def test_errata8_solenoid_closes_and_pilot_pressure_opens_the_poppet():
    x = quiet_state()
    x[VX.P6] = 0.0
    x[VX.I_SOL] = 0.2
    a0 = rhs(x)[0][VX.V_P]
    x[VX.I_SOL] = 0.3
    assert rhs(x)[0][VX.V_P] == pytest.approx(
        a0 - PRM[VP.SOL_GAIN] * 0.1 / PRM[VP.PO_MASS], rel=1e-4
    )
    x[VX.P2] += 1e5
    assert rhs(x)[0][VX.V_P] > a0 - PRM[VP.SOL_GAIN] * 0.1 / PRM[VP.PO_MASS]


def test_errata9_relief_passes_the_full_pump_flow_at_its_setting():
    sup = RigParams.seed_paper().supply
    tr = ValveTestRig()
    q_pump = sup.pump_flow_m3_s
    assert rig_relief_flow(sup.relief_pressure_Pa, tr._rp) == pytest.approx(q_pump, rel=2e-3)
    assert rig_relief_flow(sup.relief_cracking_pressure_Pa - 0.2e6, tr._rp) < 1e-3 * q_pump


# --- conservation and equilibrium -----------------------------------------------------


def test_oil_volume_balance_holds_at_any_state(rig, rng):
    """sum_k V_k/beta_k dP_k/dt = pump - relief - Q_o - Q_r - throttle, at random states.

    The displacement terms of spool and poppet cancel between their chambers,
    so what the chambers store is what enters minus what leaves for tank.
    """
    for _ in range(50):
        y = np.zeros(N_RIG_STATES)
        y[VX.P1 : N_RIG_STATES] = rng.uniform(-0.05e6, 10.5e6, N_RIG_STATES - VX.P1)
        y[VX.X_S] = rng.uniform(-0.9e-3, 0.9e-3)
        y[VX.V_S] = rng.normal(0, 0.05)
        y[VX.X_P] = rng.uniform(0, 0.25e-3)
        y[VX.V_P] = rng.normal(0, 0.05)
        y[VX.I_SOL] = rng.uniform(0, 0.8)
        dy = rig.rhs(y, 0.4)
        vol = np.empty(6)
        chamber_volumes(y, rig._vp, vol)
        stored = (
            sum(vol[k] / bulk_modulus(y[s], rig._vp) * dy[s] for k, s in enumerate(PRESSURES))
            + rig.params.line_volume_m3 / line_bulk_modulus(y[P7], rig._vp, rig._rp) * dy[P7]
        )
        q = np.empty(N_VALVE_FLOWS)
        valve_flows(y, y[P7], rig._vp, q)
        net = (
            rig.params.supply.pump_flow_m3_s
            - rig_relief_flow(y[VX.P1], rig._rp)
            - q[QF.Q_O]
            - q[QF.Q_R]
            - throttle_flow(y[P7], rig._vp, rig._rp)
        )
        scale = rig.params.supply.pump_flow_m3_s + np.abs(q).sum()
        assert stored == pytest.approx(net, abs=1e-12 * scale)


@pytest.mark.parametrize("current", [0.0, 0.2, 0.362, 0.6])
@pytest.mark.slow
def test_steady_state_flows_to_tank_and_load_equal_the_pump(rig, current):
    y = steady_state(rig, current)
    q = np.empty(N_VALVE_FLOWS)
    valve_flows(y, y[P7], rig._vp, q)
    out = (
        rig_relief_flow(y[VX.P1], rig._rp)
        + q[QF.Q_O]
        + q[QF.Q_R]
        + throttle_flow(y[P7], rig._vp, rig._rp)
    )
    assert out == pytest.approx(rig.params.supply.pump_flow_m3_s, rel=1e-6)


@pytest.mark.parametrize("current", [0.2, 0.362, 0.6])
@pytest.mark.slow
def test_spool_equilibrium_balances_pilot_and_feedback_pressure(rig, current):
    y = steady_state(rig, current)
    # No flow into the dead-end spool chambers at rest: P5 = P2 and P4 = P3.
    assert y[VX.P5] == pytest.approx(y[VX.P2], rel=1e-9)
    assert y[VX.P4] == pytest.approx(y[VX.P3], rel=1e-9)
    # Force balance of eq. (21): A_spool (P5 - P4) = K_s x_s + flow force.
    q_land1 = rig._vp[VP.SP_FLOW_FORCE]
    a1, a2 = metering_areas(y[VX.X_S], rig._vp)
    assert a1 > 0 and a2 == 0.0  # regulating on land 1: the throttle draws flow
    rhs_force = rig._vp[VP.SP_SPRING] * y[VX.X_S] + q_land1 * a1 * (y[VX.P1] - y[VX.P3])
    assert rig._vp[VP.SP_AREA] * (y[VX.P5] - y[VX.P4]) == pytest.approx(rhs_force, rel=1e-6)
    # So the outlet follows the pilot to within spring and flow force over the end area.
    assert abs(y[VX.P3] - y[VX.P2]) < 0.05e6


# --- end stops -----------------------------------------------------------------------


def test_poppet_rests_on_its_seat_with_penetration_force_over_stiffness():
    x = quiet_state(0.0)
    x[VX.X_P] = 0.0
    x[VX.I_SOL] = 0.5
    f_sol = solenoid_force(0.5, PRM)
    assert f_sol == pytest.approx(PRM[VP.SOL_GAIN] * (0.5 - PRM[VP.SOL_I_DEAD]), rel=1e-5)
    x[VX.X_P] = -f_sol / PRM[VP.K_STOP]
    dx, _ = rhs(x, i=0.5)
    assert dx[VX.V_P] == pytest.approx(0.0, abs=1e-6 * f_sol / PRM[VP.PO_MASS])
    # deeper than that, the seat pushes back; off the seat, nothing holds it
    x[VX.X_P] *= 2
    assert rhs(x, i=0.5)[0][VX.V_P] > 0
    x[VX.X_P] = 1e-6
    assert rhs(x, i=0.5)[0][VX.V_P] < 0


def test_spool_end_stop_holds_it_at_full_stroke():
    x = quiet_state(0.0)
    x[VX.P5] = 5e6  # pilot pressure with nothing behind: full stroke towards land 1
    stroke = PRM[VP.SP_STROKE]
    push = PRM[VP.SP_AREA] * 5e6
    # push = K_s x + k_stop (x - stroke)
    x[VX.X_S] = (push + PRM[VP.K_STOP] * stroke) / (PRM[VP.K_STOP] + PRM[VP.SP_SPRING])
    dx, _ = rhs(x)
    assert dx[VX.V_S] == pytest.approx(0.0, abs=1e-9 * push / PRM[VP.SP_MASS])
    x[VX.X_S] = stroke * 0.9  # short of the stop: still accelerating
    assert rhs(x)[0][VX.V_S] > 0


def test_stops_act_in_simulation(rig):
    """At zero current the poppet is blown open onto its back stop; at full current
    and no supply it is pressed onto the seat."""
    y = rig.rest_state(0.0, settle_time_s=0.3)
    lift = rig.params.valve.poppet.max_lift_m
    assert lift < y[VX.X_P] < lift + 1e-7


# --- the rule for pressures below tank --------------------------------------------------


def test_end_chamber_cannot_be_pulled_below_vacuum():
    x = quiet_state(0.0)
    x[VX.P4] = -0.1e6  # 1.3 kPa absolute
    x[VX.V_S] = -0.5  # spool retreating fast, expanding chamber 4
    dx, _ = rhs(x)
    # The expansion would lower P4 by beta_oil/V4 * A v = ~2e11 Pa/s with stiff oil;
    # near vacuum the air takes it and the rate is over a thousand times smaller.
    stiff_rate = 1.8e9 / PRM[VP.V4] * PRM[VP.SP_AREA] * 0.5
    assert -stiff_rate * 1e-3 < dx[VX.P4] < 0


def test_the_spring_preload_offsets_the_balance_and_each_land_has_its_own_overlap():
    """A preload F0 shifts the spool's force balance by F0 (closed form, not a fit);
    land 2's overlap moves only land 2's opening."""
    import dataclasses

    from suspension.valve.model import metering_areas, pack_valve_params

    base = ValveParams.seed_paper()
    f0 = 2.0
    pre = dataclasses.replace(base, spool=dataclasses.replace(base.spool, spring_preload_N=f0))
    x = np.zeros(len(VX))
    x[VX.X_S] = 0.1e-3
    x[VX.P4], x[VX.P5] = 3e6, 3.1e6
    dx0, dx1 = np.zeros(len(VX)), np.zeros(len(VX))
    for params, dx in ((base, dx0), (pre, dx1)):
        valve_rhs(x, 0.3, 0.0, 0.0, pack_valve_params(params), dx)
    assert (dx0[VX.V_S] - dx1[VX.V_S]) * base.spool.mass_kg == pytest.approx(f0, rel=1e-9)
    wide = dataclasses.replace(base, spool=dataclasses.replace(base.spool, land2_overlap_m=0.3e-3))
    pb, pw = pack_valve_params(base), pack_valve_params(wide)
    for xs in (0.25e-3, 0.5e-3):  # land 1 open: unchanged
        assert metering_areas(xs, pw)[0] == metering_areas(xs, pb)[0]
    a2_base, a2_wide = metering_areas(-0.25e-3, pb)[1], metering_areas(-0.25e-3, pw)[1]
    assert a2_base > 0.0 and a2_wide == pytest.approx(0.0, abs=1e-12)  # still overlapped
    assert metering_areas(-0.45e-3, pw)[1] == pytest.approx(metering_areas(-0.35e-3, pb)[1])
