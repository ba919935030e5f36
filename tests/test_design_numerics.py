"""The model-based designs do not depend on a linear-algebra library's luck.

Each design is solved in scaled states and checked where it is made
(:mod:`controllers.conditioning`). Checked here against independent references: the
LQ and Kalman gains equal the textbook solves of python-control on well-posed problems
whatever the scaling (a similarity transform changes no gain in raw units); the
H-infinity controller's closed loop, computed by python-control from the controller and
the plant, has the H-infinity norm SLICOT's norm routine (``ab13dd``, not the synthesis)
measures, equal to gamma; gamma, a property of the continuous plant, is the same at
every control period; and every model-based controller builds at 1, 2, 5, 10 and 20 ms
(their runs on a quick-suite road are in ``tests/test_control_periods.py``).
"""

import control
import numpy as np
import pytest

from controllers import conditioning as cd
from controllers.design_model import IDENTIFIED_DEFAULT_CAR, design_model, force_design_model
from controllers.hinf import HInfinity
from controllers.lqg import LQG, Preview
from controllers.lqr import LQR
from envs.config import EnvConfig

PERIODS_S = (0.001, 0.002, 0.005, 0.01, 0.02)


def test_the_lq_gain_is_python_controls_on_a_well_posed_plant_whatever_the_scaling():
    m = force_design_model(None, 0.02)  # no neutral mode: the sealed strut has a gas spring
    n = m.A.shape[0]
    q = np.diag(1.0 / cd.state_scales(m.states) ** 2)
    r = np.array([[1e-6]])
    ref, _, _ = control.lqr(m.A, m.B, q, r, method="scipy")
    for t in (np.ones(n), cd.state_scales(m.states), np.geomspace(1e-3, 1e3, n)):
        k, lam = cd.lq_gain("test", m.A, m.B, q, r, t, 1e3, discrete=False)
        assert np.allclose(k, ref, rtol=1e-6, atol=0), t
        assert np.all(lam.real < 0)
    ad, bd = cd.zoh(m.A, m.B, 0.01, cd.state_scales(m.states))
    sys_d = control.c2d(control.ss(m.A, m.B, np.eye(n), 0), 0.01, "zoh")
    assert np.allclose(ad, sys_d.A, rtol=1e-9, atol=1e-12)
    ref_d, _, _ = control.dlqr(ad, bd, q, r, method="scipy")
    k_d, lam_d = cd.lq_gain("test", ad, bd, q, r, cd.state_scales(m.states), 1e3, discrete=True)
    assert np.allclose(k_d, ref_d, rtol=1e-6, atol=0)
    assert np.all(np.abs(lam_d) < 1)


def test_the_kalman_gain_is_python_controls_with_the_same_noise():
    m = design_model(None, **IDENTIFIED_DEFAULT_CAR)
    t = cd.state_scales(m.states)
    sig = np.array([0.05, 1e-3, 0.01, 2e4, 1e-3])
    qn, rn = np.array([[1e-3]]), np.diag(sig**2) * 0.01
    gain = cd.kalman_gain("test", m.A, m.G, m.C, qn, rn, t, sig)
    # the same problem in raw units: the road, and the regularising disturbance of every
    # state (cd.STATE_DISTURBANCE in scaled units is T W T in raw units)
    g_raw = np.hstack([m.G, np.diag(t) * np.sqrt(cd.STATE_DISTURBANCE)])
    q_raw = np.diag(np.concatenate([qn[0], np.ones(len(t))]))
    ref, _, _ = control.lqe(m.A, g_raw, m.C, q_raw, rn, method="scipy")
    assert np.allclose(gain, ref, rtol=1e-5, atol=1e-9 * np.max(np.abs(ref)))
    assert np.all(np.linalg.eigvals(m.A - gain @ m.C).real < 0)


def test_without_the_regularising_disturbance_the_neutral_travel_mode_is_unreachable():
    """Why the filter needs it: the travel is in no equation (a pressure valve holds no
    height), an eigenvalue at 0 that the road cannot excite."""
    m = design_model(None, **IDENTIFIED_DEFAULT_CAR)
    lam, left = np.linalg.eig(m.A.T)
    k = int(np.argmin(np.abs(lam)))
    assert abs(lam[k]) < 1e-9
    v = left[:, k] / np.linalg.norm(left[:, k])
    assert abs(v @ m.G[:, 0]) < 1e-12 * np.linalg.norm(m.G)


def test_a_failed_check_names_the_controller_and_the_check():
    a = np.array([[1.0, 0.0], [0.0, -1.0]])  # an unstable mode the input cannot reach
    b = np.array([[0.0], [1.0]])
    with pytest.raises(cd.DesignError, match=r"^lqg: the LQ"):
        cd.lq_gain("lqg", a, b, np.eye(2), np.eye(1), np.ones(2), 1.0, discrete=False)
    with pytest.raises(cd.DesignError, match=r"^lqr: the Kalman filter"):  # unobservable
        cd.kalman_gain("lqr", a, np.ones((2, 1)), np.array([[0.0, 1.0]]), np.eye(1),
                       np.eye(1), np.ones(2), np.ones(1))  # fmt: skip
    with pytest.raises(cd.DesignError, match=r"^hinf: the controller, discretised is not stable"):
        cd.checked_stable("hinf", np.diag([0.5, 1.2]), True, "the controller, discretised")
    with pytest.raises(cd.DesignError, match="not positive semi-definite"):
        cd.checked_covariance("lqg", np.diag([1.0, -1.0]))


@pytest.mark.parametrize("dt", PERIODS_S)
@pytest.mark.parametrize("cls", [LQR, LQG, Preview, HInfinity], ids=lambda c: c.name)
def test_every_model_based_controller_builds_at_every_control_period(cls, dt):
    kw = {"preview_s": 0.5, "preview_points": 50} if cls is Preview else {}
    c = cls(EnvConfig(actuator="full_valve", control_period_s=dt, **kw))
    gains = [getattr(c, k) for k in ("K", "_A", "_B", "_C", "_D") if hasattr(c, k)]
    if hasattr(c, "design"):
        gains.append(c.design.K)
    if hasattr(c, "estimator"):
        gains += [c.estimator.L, c.estimator.Ad]
        assert np.max(np.abs(np.linalg.eigvals(c.estimator.Ad))) < 1.0
    assert gains and all(np.all(np.isfinite(g)) for g in gains)


def test_gamma_is_the_closed_loops_norm_and_the_same_at_every_control_period():
    gammas = [HInfinity(EnvConfig(control_period_s=dt)).gamma for dt in PERIODS_S]
    assert max(gammas) / min(gammas) - 1 < 2e-3, gammas
    h = HInfinity()
    assert h.measured_gain <= h.gamma * (1 + 1e-6)
    # the closed loop of the design plant and the controller, by python-control, its norm
    # by SLICOT's ab13dd (not by the synthesis): gamma within the bisection's tolerance
    cl = h.closed_loop()
    assert np.all(np.linalg.eigvals(cl.A).real < 0)
    norm = control.linfnorm(cl)[0]
    assert norm == pytest.approx(h.gamma, rel=1e-2)


def test_a_long_previews_frequency_response_is_the_dense_solves():
    """The preview's loop (62 states at 10 ms) answers through its balanced Schur form; at
    every frequency it equals the dense solve of ``(zI - A_cl) x = g``, to 1e-11 of the peak,
    and python-control's frequency response of the same discrete loop (unbalanced: to 1e-6)."""
    des = Preview(EnvConfig(actuator="full_valve", preview_s=0.5, preview_points=50)).design
    acl, c, g = des.closed_loop, des._out[0], des.noise[:, 0]
    assert acl.shape[0] > 40  # the Schur branch
    f = np.linspace(0.05, 20.0, 57)
    h = des._response(acl, c, f)
    zs = np.exp(2j * np.pi * f * des.dt)
    dense = np.array([c @ np.linalg.solve(z * np.eye(acl.shape[0]) - acl, g) for z in zs])
    assert np.max(np.abs(h - dense)) <= 1e-11 * np.max(np.abs(dense))
    loop = control.ss(acl, g[:, None], c[None, :], 0, des.dt)
    ref = np.ravel(loop(zs))
    assert np.max(np.abs(h - ref)) <= 1e-6 * np.max(np.abs(ref))
