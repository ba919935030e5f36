"""The actuator models: the force actuators against closed forms, the registry's contract."""

import math

import numpy as np
import pytest

from suspension.actuators import ACTUATORS, make_actuator
from suspension.actuators.force_lag import FX, ForceLag
from suspension.fluid import P_ATM_PA
from suspension.road import FadeIn, Sinusoid
from suspension.simulator import BatchSimulator
from suspension.vehicle.corner import PlantParams
from suspension.vehicle.layout import Y


def closed_form_skyhook_transmissibility(car: PlantParams, c_sky: float, f_Hz: np.ndarray):
    """``|Z_body / Z_road|`` of the linear 2-DOF quarter car with a skyhook damper.

    Independent of the code under test: the gas spring linearised from the
    polytropic law, ``k = n p_abs A^2 / V``; the damping orifice's laminar
    slope, ``dp/dQ = sqrt(dp_cr) / (Cd A_d sqrt(2 / rho))``, as a damper
    ``c = A^2 dp/dQ``; the tyre's spring and damper; ``F = -c_sky v_body``.
    """
    s_ = car.strut
    p0 = car.car.sprung_mass_kg * car.car.gravity_m_s2 / s_.piston_area_m2
    p_pre = s_.precharge_Pa + P_ATM_PA
    v0 = s_.accumulator_volume_m3 * (p_pre / (p0 + P_ATM_PA)) ** (1.0 / s_.gas_polytropic_index)
    a = s_.piston_area_m2
    k = s_.gas_polytropic_index * (p0 + P_ATM_PA) / v0 * a * a
    area_d = math.pi / 4 * s_.damper_diameter_m**2
    kd = s_.damper_discharge_coefficient * area_d * math.sqrt(2.0 / car.valve.oil.density_kg_m3)
    c = a * a * math.sqrt(s_.damper_transition_pressure_Pa) / kd
    m_s, m_u = car.car.sprung_mass_kg, car.car.unsprung_mass_kg
    k_t, c_t = car.car.tyre_stiffness_N_m, car.car.tyre_damping_N_s_m
    s = 2j * np.pi * f_Hz
    spring = k + c * s
    tyre = k_t + c_t * s
    body = m_s * s * s + spring + c_sky * s
    # m_s s^2 Zs = -S (Zs - Zu) - c_sky s Zs;  m_u s^2 Zu = S (Zs - Zu) + c_sky s Zs + T (Zr - Zu)
    zu_per_zs = body / spring
    return np.abs(tyre / ((m_u * s * s + spring + tyre) * zu_per_zs - (spring + c_sky * s)))


@pytest.mark.slow
def test_ideal_force_skyhook_matches_the_closed_form_2dof_transmissibility():
    """Within 2 % from 0.5 to 15 Hz, 0.2 mm road sines (gas spring and damper linear)."""
    car = PlantParams()
    c_sky = 2000.0
    freqs = np.array([0.5, 0.8, 1.0, 1.3, 1.7, 2.5, 4.0, 6.0, 8.0, 10.0, 11.5, 13.0, 15.0])
    amp = 2e-4
    dt = 2.5e-4  # the skyhook force is held over dt: a delay of dt/2, 1.4 deg at 15 Hz
    sim = BatchSimulator("ideal_force", freqs.size, car=car, control_period_s=dt,
                         physics_step_s=dt)  # fmt: skip
    roads = [FadeIn(Sinusoid.at_frequency(amp, f, 20.0), 1.0) for f in freqs]
    settle_s, n_meas = 5.0, round(4.0 / dt)
    n_settle = round(settle_s / dt)
    v_body = sim.model.slot("V_BODY")
    n_all = n_settle + n_meas
    t_in = np.arange(n_all)[:, None] * dt + sim.road_sample_offsets()[None, :]  # (steps, samples)
    t_end = (np.arange(n_all) + 1) * dt
    z = np.stack([r.elevation(t_in) for r in roads], axis=1)  # (steps, cars, samples)
    dz = np.stack([r.rate(t_in) for r in roads], axis=1)
    z_end = np.stack([r.elevation(t_end) for r in roads], axis=1)
    dz_end = np.stack([r.rate(t_end) for r in roads], axis=1)
    acc = np.empty((n_meas, freqs.size))
    for k in range(n_all):
        sim.advance(-c_sky * sim.y[:, v_body], z[k], dz[k])
        if k >= n_settle:
            out = sim.outputs(-c_sky * sim.y[:, v_body], z_end[k], dz_end[k])
            acc[k - n_settle] = out[:, Y.BODY_ACCEL]
    assert not sim.failed().any()
    t = settle_s + (np.arange(n_meas) + 1) * dt
    sim_t = np.empty(freqs.size)
    for b, f in enumerate(freqs):
        n_per = int(4.0 * f) / f  # whole periods of the last 4 s
        sel = t > t[-1] - n_per
        w = 2 * np.pi * f
        basis = np.stack([np.cos(w * t[sel]), np.sin(w * t[sel])], axis=1)
        coef = np.linalg.lstsq(basis, acc[sel, b], rcond=None)[0]
        sim_t[b] = np.hypot(*coef) / (w * w * amp)
    want = closed_form_skyhook_transmissibility(car, c_sky, freqs)
    np.testing.assert_allclose(sim_t, want, rtol=0.02)
    assert want.max() > 1.0 and want[-1] < 0.1  # the test spans the resonance and the roll-off


def test_the_force_lag_follows_its_first_order_law():
    """A step of the command: ``F(t) = F_cmd (1 - exp(-t / tau))``, tau = 1 / (2 pi f_b)."""
    model = ForceLag(bandwidth_Hz=5.0)
    sim = BatchSimulator(model, 1, control_period_s=1e-3)
    cmd = 0.5 * sim.command.high
    tau = 1.0 / (2 * np.pi * 5.0)
    for k in range(1, 101):
        tt = sim.road_sample_times()
        sim.advance(np.array([cmd]), np.zeros_like(tt), np.zeros_like(tt))
        if k % 20 == 0:
            want = cmd * (1.0 - math.exp(-k * 1e-3 / tau))
            assert sim.y[0, FX.F_ACT] == pytest.approx(want, rel=1e-6)


def test_force_commands_are_bounded_by_the_limit_and_the_ideal_one_acts_at_once():
    model = make_actuator("ideal_force")
    sim = BatchSimulator(model, 1, control_period_s=0.01)
    lim = sim.command.high
    tt = sim.road_sample_times()
    with pytest.raises(
        ValueError, match=r"command must be finite and within \[-3922.66, 3922.66\] N"
    ):
        sim.advance(np.array([5 * lim]), np.zeros_like(tt), np.zeros_like(tt))
    sim.advance(np.array([lim]), np.zeros_like(tt), np.zeros_like(tt))
    assert sim.y[0, FX.F_ACT] == lim
    out = sim.outputs(np.array([5 * lim]), np.zeros(1), np.zeros(1))[0]
    assert out[Y.ACTUATOR_STATE] == lim  # the model's own bound, inside the kernel


@pytest.mark.parametrize("name", sorted(ACTUATORS))
@pytest.mark.parametrize(
    ("slot", "value"), [("V_BODY", 25.0), ("V_WHEEL", -40.0), ("Z_BODY", 0.3), ("Z_BODY", -0.3)]
)
@pytest.mark.slow
def test_every_kernel_flags_a_car_that_left_physics(name, slot, value):
    """A runaway (travel past a stop by more than 0.1 m, or a speed over 20 m/s) is a failure.

    Before, the reduced kernel stepped such a car on: travel reached 63 m and the
    reward -3e139 on class G/H roads with random actions, neither flagged. (The wheel's
    excursion is -40 m/s: at -25 m/s the semi-active damper and the tyre bring a wheel of
    45 kg back to -7.5 m/s within the 10 ms period, which is no runaway.)
    """
    check_flags_a_car_that_left_physics(name, slot, value)


def check_flags_a_car_that_left_physics(actuator, slot: str, value: float) -> None:
    sim = BatchSimulator(actuator, 2, control_period_s=0.01)
    sim.y[0, sim.model.slot(slot)] += value
    tt = sim.road_sample_times()
    sim.advance(np.full(2, sim.rest_command), np.zeros_like(tt), np.zeros_like(tt))
    assert sim.failed().tolist() == [True, False]
    ((car, why),) = sim.failures()
    assert car == 0 and "left its travel or speed range" in why


@pytest.mark.parametrize("name", sorted(ACTUATORS))
def test_every_actuator_rests_at_its_rest_state_and_names_its_states(name):
    check_rests_at_its_rest_state(name)


def check_rests_at_its_rest_state(actuator) -> None:
    """An actuator (a name or a model object) held at its rest command stays at rest."""
    sim = BatchSimulator(actuator, 2, control_period_s=0.01)
    assert len(sim.model.state_names) == sim.y.shape[1]
    assert sim.model.name == make_actuator(actuator).name
    for _ in range(50):
        tt = sim.road_sample_times()
        sim.advance(np.full(2, sim.rest_command), np.zeros_like(tt), np.zeros_like(tt))
    out = sim.outputs(np.full(2, sim.rest_command), np.zeros(2), np.zeros(2))
    assert np.all(np.abs(out[:, Y.TRAVEL]) < 1e-5)
    assert np.all(np.abs(out[:, Y.BODY_ACCEL]) < 1e-3)
    car = PlantParams()
    assert out[0, Y.STRUT_PRESSURE] == pytest.approx(car.static_pressure_Pa, rel=1e-3)
    assert out[0, Y.TYRE_LOAD] == pytest.approx(car.car.static_tyre_load_N, rel=1e-4)


def test_an_unknown_actuator_is_refused_with_the_valid_names():
    with pytest.raises(ValueError, match="ideal_force"):
        make_actuator("hydraulic_magic")
    with pytest.raises(ValueError, match="bandwidth_Hz"):
        ForceLag(bandwidth_Hz=0.0)
    with pytest.raises(ValueError, match="force_limit_N"):
        ForceLag(force_limit_N=-1.0)


def test_a_randomised_cars_rest_from_the_anchor_is_the_rig_guessed_equilibrium():
    """A randomised car's rest starts its Newton solve from the default corner's (about 1 ms)
    instead of the valve's steady state on the rig (2.4 s): the same equilibrium, to the
    solver's tolerance, for cars +-30 % around the default."""
    import dataclasses

    from suspension.actuators.full_valve import full_valve_rest
    from suspension.vehicle.corner import PlantParams
    from suspension.vehicle.plant import N_INPUTS, U
    from suspension.vehicle.plant_model import Plant

    p0 = PlantParams()
    rng = np.random.default_rng(3)
    for _ in range(3):
        f = rng.uniform(0.7, 1.3, 3)
        car = dataclasses.replace(p0, car=dataclasses.replace(
            p0.car, sprung_mass_kg=400 * f[0], tyre_stiffness_N_m=220e3 * f[1]),
            strut=dataclasses.replace(p0.strut, precharge_Pa=1.6e6 * f[2]))  # fmt: skip
        y, i = full_valve_rest(car)
        eq = Plant(car).equilibrium()  # from the rig's guess
        assert abs(i - eq.current_A) < 1e-5
        assert np.all(np.abs(y - eq.state) <= 0.1 * Plant(car).scale)
        u = np.zeros(N_INPUTS)
        u[U.CURRENT] = i
        plant = Plant(car)
        rates = plant.rhs(y, u) * plant._residual_weights(y)  # 1 = each equation's tolerance
        assert np.max(np.abs(rates)) < 1.0
