"""Measured ZMP from the foot F/T wrenches (iCub convention), validity flags, input rejection."""
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

from dcm_walking.control import presets
from dcm_walking.estimation.state_estimator import EstimatorInput, StateEstimator
from dcm_walking.estimation.zmp import (ZmpEstimator, ZmpEstimatorConfig, ZmpValidity,
                                        inertia_below_sensor)
from dcm_walking.robot import icub

from helpers_robot import q0, robot  # noqa: F401 (pytest fixtures)

G = 9.81


def urdf_foot_inertial(robot, link):
    """(mass, CoM in the link frame) read from the URDF text, independently of pinocchio."""
    root = ET.fromstring(icub.urdf_text(robot.robot_name))
    el = [l for l in root.findall('link') if l.get('name') == link][0].find('inertial')
    return (float(el.find('mass').get('value')),
            np.array([float(v) for v in el.find('origin').get('xyz').split()]))


def sensor_wrench(robot, q, sensor, link, cop, f, tau_n):
    """iCub-convention sensor wrench (foot on leg = URDF child_to_parent, sensor frame) for a ground reaction f applied
    at the world point cop with normal torque tau_n, on a foot in static balance."""
    robot.forward(q)
    T_s = robot.T_world(sensor)   # the URDF child link frame of the fixed joint is the sensor's
    m, c_link = urdf_foot_inertial(robot, link)
    c_world = T_s.act(c_link)
    g = np.array([0, 0, -G * m])
    tau_O = np.cross(cop, f) + np.array([0, 0, tau_n])
    f_leg = -(f + g)
    tau_leg = -(tau_O + np.cross(c_world, g))
    R, p = T_s.rotation, T_s.translation
    # the sensor reports the foot on the leg: the opposite of the leg on the foot
    return -np.concatenate([R.T @ f_leg, R.T @ (tau_leg - np.cross(p, f_leg))])


def sole(robot, q, frame):
    robot.forward(q)
    return pin.SE3(robot.T_world(frame))


def make_estimator(robot, **kw):
    d = dict(gravity=G, contact_force_threshold=20.0, support_margin=0.01, frozen_ticks=5,
             compensate_foot_mass=True)
    d.update(kw)
    return ZmpEstimator(ZmpEstimatorConfig(**d), robot.model, icub.L_FOOT_FT, icub.R_FOOT_FT)


def run(est, robot, q, wl, wr):
    robot.forward(q)
    Ts = [pin.SE3(robot.T_world(f)) for f in (icub.L_FOOT_FT, icub.R_FOOT_FT, icub.L_SOLE,
                                                icub.R_SOLE)]
    est.set_input(wl, wr, *Ts)
    est.advance()
    return est.output()


def test_foot_inertia_matches_urdf(robot):
    for sensor, link in ((icub.L_FOOT_FT, 'l_foot'), (icub.R_FOOT_FT, 'r_foot')):
        I = inertia_below_sensor(robot.model, sensor)
        m, c = urdf_foot_inertial(robot, link)
        assert abs(I.mass - m) < 1e-12
        np.testing.assert_allclose(I.lever, c, atol=1e-12)


def test_zmp_equals_weighted_analytic_cop(robot, q0):
    est = make_estimator(robot)
    Tl, Tr = sole(robot, q0, icub.L_SOLE), sole(robot, q0, icub.R_SOLE)
    rng = np.random.default_rng(0)
    for _ in range(5):
        cl = Tl.translation + np.array([rng.uniform(-0.05, 0.1), rng.uniform(-0.04, 0.04), 0])
        cr = Tr.translation + np.array([rng.uniform(-0.05, 0.1), rng.uniform(-0.04, 0.04), 0])
        fl = np.array([rng.normal(0, 5), rng.normal(0, 5), rng.uniform(50, 250)])
        fr = np.array([rng.normal(0, 5), rng.normal(0, 5), rng.uniform(50, 250)])
        wl = sensor_wrench(robot, q0, icub.L_FOOT_FT, 'l_foot', cl, fl, rng.normal(0, 0.5))
        wr = sensor_wrench(robot, q0, icub.R_FOOT_FT, 'r_foot', cr, fr, rng.normal(0, 0.5))
        o = run(est, robot, q0, wl, wr)
        expected = (fl[2] * cl[:2] + fr[2] * cr[:2]) / (fl[2] + fr[2])
        np.testing.assert_allclose(o.p_world_zmp, expected, atol=1e-9)
        np.testing.assert_allclose(o.cop_left, cl[:2], atol=1e-9)
        np.testing.assert_allclose(o.cop_right, cr[:2], atol=1e-9)
        assert abs(o.fz_left - fl[2]) < 1e-9 and abs(o.fz_right - fr[2]) < 1e-9
        assert o.validity == ZmpValidity.OK and o.contact_left and o.contact_right


def test_sign_convention_standing(robot, q0):
    """All weight on the left foot: in iCub convention (child_to_parent) the foot pushes the
    leg up, and the published Fz is negative (sensor z axis points down)."""
    Tl = sole(robot, q0, icub.L_SOLE)
    W = robot.mass * G
    wl = sensor_wrench(robot, q0, icub.L_FOOT_FT, 'l_foot', Tl.translation, np.array([0, 0, W]),
                       0.0)
    robot.forward(q0)
    f_world = robot.T_world(icub.L_FOOT_FT).rotation @ wl[:3]
    assert f_world[2] > 0.95 * W       # foot on leg: upward, weight minus the foot's
    assert wl[2] < -0.95 * W           # sensor z points down
    # without foot-mass compensation the normal force is off by the foot's weight
    o = run(make_estimator(robot, compensate_foot_mass=False), robot, q0, wl, np.zeros(6))
    m, _ = urdf_foot_inertial(robot, 'l_foot')
    assert abs(o.fz_left - (W - m * G)) < 1e-9


def test_contact_threshold_and_validity_flags(robot, q0):
    est = make_estimator(robot, frozen_ticks=5)
    Tl, Tr = sole(robot, q0, icub.L_SOLE), sole(robot, q0, icub.R_SOLE)
    cl = Tl.translation + np.array([0.02, 0.01, 0])
    # right foot below the threshold (swing foot): ZMP = left CoP
    wl = sensor_wrench(robot, q0, icub.L_FOOT_FT, 'l_foot', cl, np.array([0, 0, 300.0]), 0)
    wr = sensor_wrench(robot, q0, icub.R_FOOT_FT, 'r_foot', Tr.translation,
                       np.array([0, 0, 15.0]), 0)
    o = run(est, robot, q0, wl, wr)
    assert o.contact_left and not o.contact_right and o.validity == ZmpValidity.OK
    np.testing.assert_allclose(o.p_world_zmp, cl[:2], atol=1e-9)
    # no contact (both feet in the air): flagged, last contact value kept
    w0l = sensor_wrench(robot, q0, icub.L_FOOT_FT, 'l_foot', cl, np.zeros(3), 0)
    w0r = sensor_wrench(robot, q0, icub.R_FOOT_FT, 'r_foot', cl, np.zeros(3), 0)
    o = run(est, robot, q0, w0l, w0r)
    assert o.validity == ZmpValidity.NO_CONTACT and not (o.contact_left or o.contact_right)
    np.testing.assert_allclose(o.p_world_zmp, cl[:2], atol=1e-9)
    # CoP 3 cm in front of the toes of the only foot in contact: outside the support
    out = Tl.translation + np.array([icub.FOOT_X_MAX + 0.03, 0, 0])
    wl2 = sensor_wrench(robot, q0, icub.L_FOOT_FT, 'l_foot', out, np.array([0, 0, 300.0]), 0)
    o = run(est, robot, q0, wl2, wr)
    assert o.validity == ZmpValidity.OUTSIDE_SUPPORT and abs(o.distance_outside - 0.03) < 1e-9
    # within the margin: ok
    edge = Tl.translation + np.array([icub.FOOT_X_MAX + 0.005, 0, 0])
    wl3 = sensor_wrench(robot, q0, icub.L_FOOT_FT, 'l_foot', edge, np.array([0, 0, 300.0]), 0)
    assert run(est, robot, q0, wl3, wr).validity == ZmpValidity.OK
    # frozen: bit-identical wrenches for frozen_ticks ticks
    flags = [run(est, robot, q0, wl, wr).validity for _ in range(8)]
    assert flags[:5] == [ZmpValidity.OK] * 5 and flags[5:] == [ZmpValidity.FROZEN] * 3
    assert run(est, robot, q0, wl + 1e-6, wr).validity == ZmpValidity.OK


def test_config_validation():
    with pytest.raises(ValueError, match='contact_force_threshold'):
        ZmpEstimatorConfig(G, 0.0, 0.01, 5, True)
    with pytest.raises(ValueError, match='frozen_ticks'):
        ZmpEstimatorConfig(G, 20.0, 0.01, -1, True)


def test_state_estimator_rejects_bad_inputs_and_keeps_last_estimate(robot, q0):
    est = StateEstimator(presets.estimator(), robot)
    est.reset_from_base(q0[7:], pin.XYZQUATToSE3(q0[:7]), 'left')
    Tl = sole(robot, q0, icub.L_SOLE)
    wl = sensor_wrench(robot, q0, icub.L_FOOT_FT, 'l_foot', Tl.translation,
                       np.array([0, 0, 300.0]), 0)
    good = EstimatorInput(q0[7:], np.zeros(robot.nj), wl, np.zeros(6))
    assert est.update(good) == ''
    last = est.output()
    s_nan = q0[7:].copy()
    s_nan[3] = np.nan
    bad = [
        (EstimatorInput(s_nan, np.zeros(robot.nj), wl, np.zeros(6)), 'joint positions'),
        (EstimatorInput(q0[7:], np.full(robot.nj, np.inf), wl, np.zeros(6)), 'joint velocities'),
        (EstimatorInput(q0[7:-1], np.zeros(robot.nj), wl, np.zeros(6)), 'joint positions'),
        (EstimatorInput(q0[7:], np.zeros(robot.nj), wl * np.nan, np.zeros(6)), 'wrench_left'),
        (EstimatorInput(q0[7:], np.zeros(robot.nj), wl, np.zeros(5)), 'wrench_right'),
        (EstimatorInput(q0[7:], np.zeros(robot.nj), wl, None), 'wrench_right'),
    ]
    for i, (inp, word) in enumerate(bad):
        reason = est.update(inp)
        assert word in reason, reason
        assert est.output() is last
        assert est.rejected_count == i + 1
    np.testing.assert_allclose(last.p_world_com, robot.com(q0), atol=1e-12)
