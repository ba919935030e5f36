"""The random-excitation identification (controllers/random_identification.py) against known
linear systems: the pipeline that estimates the car's gains recovers a linear model's own
gains, through the same sampling, command hold and delay; the added current has the coil
RMS asked for behind the coil's lag."""

import numpy as np
import pytest
import scipy.signal as sps
from scipy.linalg import expm

from controllers.design_model import design_model
from controllers.design_validation import (
    closed_loop,
    derived_constants,
    height_hold_gains,
)
from controllers.random_identification import (
    FREQUENCIES_HZ,
    OUTPUTS,
    gains_from_records,
    model_gains,
    random_current,
)
from suspension.vehicle.corner import PlantParams

PERIOD_S = 0.01


def test_the_added_current_has_its_coil_rms_behind_the_lag():
    car = PlantParams()
    tau = car.valve.solenoid.time_constant_s
    u = random_current(20000, PERIOD_S, 0.025, seed=3, car=car)
    t = np.arange(u.size) * PERIOD_S
    _, coil, _ = sps.lsim(([1.0], [tau, 1.0]), u, t)  # the coil's L/R lag, independently
    assert np.std(coil[500:]) == pytest.approx(0.025, rel=0.03)
    f, p = sps.welch(u, fs=1 / PERIOD_S, nperseg=2048)
    inside = p[(f > 1.0) & (f < 10.0)].mean()
    assert p[(f > 25.0)].mean() < 1e-3 * inside  # band-limited to 0.3-12 Hz
    # flat at the coil: its PSD in 1-2 Hz and in 8-10 Hz alike (the command's 8-10 Hz
    # share raised by |1 + j w tau|^2, 20-40 at tau = 78 ms)
    fc, pc = sps.welch(coil[500:], fs=1 / PERIOD_S, nperseg=1024)
    low, high = pc[(fc > 1.0) & (fc < 2.0)].mean(), pc[(fc > 8.0) & (fc < 10.0)].mean()
    assert high == pytest.approx(low, rel=0.25)
    assert p[(f > 8.0) & (f < 10.0)].mean() > 10 * p[(f > 1.0) & (f < 2.0)].mean()
    assert not np.array_equal(u, random_current(20000, PERIOD_S, 0.025, seed=4, car=car))


def test_the_pipeline_recovers_a_linear_models_gains():
    """The design model with passive's height hold closed, simulated finely (1 ms, exact
    discretisation) under a random road velocity and a random command held over 10 ms
    periods, sampled as the car is: its gains from :func:`gains_from_records` are the
    model's own (:func:`model_gains`: the road's continuous, the command's sampled) within
    3.5 %, 3 deg, at every frequency of 0.5-10 Hz (measured: 2.9 %, 2.5 deg; with tapers
    twice as wide, 5 % at 0.7 Hz, their smoothing across the body's resonance)."""
    car = PlantParams()
    model = design_model(car, **derived_constants(car))
    hold = height_hold_gains("full_valve", car)
    a, b, g, c = closed_loop(model, hold)
    fine, sub = 0.001, 10
    n_periods, runs = 12000, 4
    rng = np.random.default_rng(7)
    ad = expm(a * fine)
    bgd = np.linalg.solve(a, (ad - np.eye(a.shape[0])) @ np.column_stack([b, g]))
    rows = [row for _, row in OUTPUTS.values()]
    road, cmd, outs = [], [], {name: [] for name in OUTPUTS}
    for _ in range(runs):
        w = sps.lfilter(*sps.butter(2, 15.0, fs=1 / fine), rng.normal(size=n_periods * sub))
        w *= 0.2 / np.std(w)  # road velocity, m/s
        u = random_current(n_periods, PERIOD_S, 0.025, int(rng.integers(1 << 30)), car)
        x = np.zeros(a.shape[0])
        z = 0.0
        zs, ys = np.empty(n_periods), np.empty((n_periods, len(rows)))
        for k in range(n_periods):
            for j in range(sub):
                i = k * sub + j
                x = ad @ x + bgd @ np.array([u[k], w[i]])
                z += w[i] * fine
            zs[k], ys[k] = z, c[rows] @ x
        road.append(zs)
        cmd.append(u)
        for m, name in enumerate(OUTPUTS):
            outs[name].append(ys[:, m])
    records = {k: np.array(v) for k, v in outs.items()}
    f, gains, coherence = gains_from_records(np.array(road), np.array(cmd), records, PERIOD_S)
    assert np.allclose(f, FREQUENCIES_HZ)
    expected = model_gains(model, f, hold, PERIOD_S)
    for inp in ("road", "command"):
        for name in OUTPUTS:
            ratio = gains[inp][name] / expected[inp][name]
            assert np.max(np.abs(np.abs(ratio) - 1.0)) < 0.035, (inp, name, ratio)
            assert np.max(np.abs(np.degrees(np.angle(ratio)))) < 3.0, (inp, name, ratio)
    for name in OUTPUTS:
        assert np.all(coherence[name] > 0.98)


def test_the_schedule_interpolates_each_constant_log_linearly_in_the_road_rms():
    from controllers.design_validation import IDENTIFIED
    from controllers.random_identification import scheduled_constants

    low = dict.fromkeys(IDENTIFIED, 1.0)
    high = {k: 4.0 * (i + 1) for i, k in enumerate(IDENTIFIED)}
    schedule = [(0.016, high), (0.004, low)]  # in any order
    assert scheduled_constants(schedule, 0.004) == pytest.approx(low)
    assert scheduled_constants(schedule, 0.016) == pytest.approx(high)
    mid = scheduled_constants(schedule, 0.008)  # halfway in log RMS: the geometric mean
    assert mid == pytest.approx({k: np.sqrt(high[k]) for k in IDENTIFIED})
    assert scheduled_constants(schedule, 0.001) == pytest.approx(low)  # held at the ends
    assert scheduled_constants(schedule, 0.1) == pytest.approx(high)
    with pytest.raises(ValueError, match="road_rms_m"):
        scheduled_constants(schedule, -1.0)
    with pytest.raises(ValueError, match="at least one"):
        scheduled_constants([], 0.01)


@pytest.mark.slow
def test_the_random_identified_constants_are_reproduced_and_hold_at_their_point():
    """``regulation="random"``'s stored constants are what the fit finds on ISO C at 20 m/s
    (this pins the calibration: the stored values are the fit's), and the fitted structure
    follows the car: within 10 % of its four gains at every trusted frequency of 0.5-10 Hz
    there, the data it was fitted to, where the sine-identified model, fitted to other
    data, misses by more than 30 % (about 45 s). The pipeline's independent check is
    test_the_pipeline_recovers_a_linear_models_gains."""
    from controllers.design_model import IDENTIFIED_DEFAULT_CAR, RANDOM_IDENTIFIED_DEFAULT_CAR
    from controllers.random_identification import (
        DESIGN_POINT,
        fit_random,
        model_errors,
        random_gains,
    )

    measured = random_gains(*DESIGN_POINT)
    found = fit_random([measured])
    for k, v in RANDOM_IDENTIFIED_DEFAULT_CAR.items():
        assert found[k] == pytest.approx(v, rel=0.02), k

    def worst(constants):
        e = model_errors(design_model(**constants), measured)
        return max(float(np.max(np.abs(e[i][o])[e["trusted"][o]]))
                   for i in ("road", "command") for o in OUTPUTS)  # fmt: skip

    for o in OUTPUTS:
        assert measured.coherence[o].min() >= 0.8, o  # every frequency trusted
    assert worst(RANDOM_IDENTIFIED_DEFAULT_CAR) < 0.10
    assert worst(IDENTIFIED_DEFAULT_CAR) > 0.3
