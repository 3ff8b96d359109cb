"""Instantaneous DCM law, eq. (7), closed loop on the LIPM (3); error dynamics vs eq. (8)."""
import numpy as np
import pytest

from dcm_walking.control import presets
from dcm_walking.control.dcm_instantaneous import DcmInstantaneousController
from dcm_walking.control.lipm import lipm_step
from dcm_walking.control.polygon import halfspaces, support_polygon
from dcm_walking.control.synthetic import straight_walk


def walk(dt):
    return straight_walk(n_steps=10, step_length=0.1, step_width=0.14, step_time=0.85,
                         ds_time=0.2, dt=dt, com_height=presets.COM_HEIGHT,
                         gravity=presets.GRAVITY, t_start=1.0, t_end=1.0)


def closed_loop(ctrl, W, e0):
    """LIPM with perfect measurements, ZMP held over each tick; returns errors, ZMPs."""
    x = W.com[0].copy()
    xi = W.xi[0] + e0
    errs, zmps = [], []
    for k in range(len(W.t)):
        ctrl.set_input(xi, W.xi[k], W.xi_dot[k])
        ctrl.advance()
        r = ctrl.output().r_zmp_ref
        errs.append(xi - W.xi[k])
        zmps.append(r)
        x, _, xi = lipm_step(x, xi, r, ctrl.omega, W.dt)
    return np.array(errs), np.array(zmps)


def analytic_error(t, e0, omega, kp, ki):
    """Solution of eq. (8) per axis: e' = w(1-kp) e - w ki I, I' = e, e(0)=e0, I(0)=0,
    by the roots of s^2 + w(kp-1) s + w ki = 0 (closed form, complex or real)."""
    a, b = omega * (kp - 1.0), omega * ki
    disc = a * a - 4 * b
    if disc < 0:
        sig, wd = -a / 2, np.sqrt(-disc) / 2
        # e = e0 e^{sig t} (cos wd t + c sin wd t), with e'(0) = -a e0  => c = (-a - sig)/wd
        c = (-a - sig) / wd
        return e0 * np.exp(sig * t) * (np.cos(wd * t) + c * np.sin(wd * t))
    s1, s2 = (-a + np.sqrt(disc)) / 2, (-a - np.sqrt(disc)) / 2
    c1 = e0 * (-a - s2) / (s1 - s2)
    return c1 * np.exp(s1 * t) + (e0 - c1) * np.exp(s2 * t)


def test_tracks_the_plan_with_perfect_measurements():
    W = walk(presets.DT)
    ctrl = DcmInstantaneousController(presets.instantaneous())
    errs, _ = closed_loop(ctrl, W, np.zeros(2))
    assert W.t[-1] >= 10.0
    # the residual comes from holding the planned ZMP over each 10 ms tick (fast ZMP motion in
    # double support) and is slowly corrected with the paper's Kp = 1.1
    assert np.max(np.linalg.norm(errs, axis=1)) < 0.01


@pytest.mark.parametrize('dt,tol', [(0.001, 2e-4), (0.01, 1e-3)])
def test_initial_error_decays_as_eq8(dt, tol):
    """2 cm initial DCM error on both axes; paper gains kDCM 1.1, kIDCM 0.042 and stiffer ones."""
    W = walk(dt)
    e0 = np.array([0.02, -0.02])
    for kp, ki in ((1.1, 0.042), (2.0, 0.5)):
        ctrl = DcmInstantaneousController(presets.instantaneous(dt=dt, kp=(kp, kp), ki=(ki, ki),
                                                                integral_limit=(1.0, 1.0)))
        errs, _ = closed_loop(ctrl, W, e0)
        ctrl.reset()
        errs_forced, _ = closed_loop(ctrl, W, np.zeros(2))
        homogeneous = errs - errs_forced   # linear loop: response to e0 alone
        for ax in range(2):
            ea = analytic_error(W.t, e0[ax], ctrl.omega, kp, ki)
            assert np.max(np.abs(homogeneous[:, ax] - ea)) < tol, (kp, ki, ax)
            assert np.max(np.abs(errs[:, ax] - ea)) < 0.005
        # converges: the envelope of (8) decays as exp(-w(kp-1)/2 t)
        t_end = W.t[-100]
        envelope = 3 * 0.02 * np.exp(-ctrl.omega * (kp - 1) / 2 * t_end)
        assert np.max(np.abs(homogeneous[-100:])) < envelope + tol
        assert np.max(np.abs(errs[-100:])) < 0.005


def test_gain_validation_names_the_gain():
    with pytest.raises(ValueError, match='kp'):
        presets.instantaneous(kp=(1.0, 1.2))
    with pytest.raises(ValueError, match='ki'):
        presets.instantaneous(ki=(0.0, 0.1))
    with pytest.raises(ValueError, match='integral_limit'):
        presets.instantaneous(integral_limit=(0.0, 0.1))
    with pytest.raises(ValueError, match='com_height'):
        presets.instantaneous(com_height=-1.0)


def test_anti_windup_and_reset():
    c = presets.instantaneous(integral_limit=(0.01, 0.02))
    ctrl = DcmInstantaneousController(c)
    for _ in range(1000):
        ctrl.set_input([0.1, -0.1], [0.0, 0.0], [0.0, 0.0])
        ctrl.advance()
    np.testing.assert_allclose(ctrl.integral, [0.01, -0.02])
    r = ctrl.output().r_zmp_ref
    np.testing.assert_allclose(r, 1.1 * np.array([0.1, -0.1]) + 0.042 * np.array([0.01, -0.02]))
    ctrl.reset()
    np.testing.assert_array_equal(ctrl.integral, [0.0, 0.0])


def test_feedforward_is_planned_zmp():
    """With zero error eq. (7) returns xi_ref - xidot_ref / omega, the planned ZMP."""
    W = walk(presets.DT)
    ctrl = DcmInstantaneousController(presets.instantaneous())
    for k in (0, 150, 400, 700):
        ctrl.set_input(W.xi[k], W.xi[k], W.xi_dot[k])
        ctrl.advance()
        np.testing.assert_allclose(ctrl.output().r_zmp_ref, W.zmp[k], atol=1e-12)


def test_optional_saturation_keeps_zmp_in_polygon():
    ctrl = DcmInstantaneousController(presets.instantaneous(saturate_zmp=True))
    poly = support_polygon((0, 0.07, 0), (0, -0.07, 0), True, False, 0.01)
    ctrl.set_input([0.3, 0.07], [0.03, 0.07], [0, 0], poly)
    ctrl.advance()
    o = ctrl.output()
    A, b = halfspaces(poly)
    assert o.saturated and np.all(A @ o.r_zmp_ref <= b + 1e-12)
    np.testing.assert_array_equal(o.integral, [0, 0])   # conditional integration
    with pytest.raises(ValueError, match='support_polygon'):
        ctrl.set_input([0.3, 0.07], [0.03, 0.07], [0, 0])
        ctrl.advance()
