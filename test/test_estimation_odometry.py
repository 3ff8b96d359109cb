"""Legged odometry, CoM/DCM from kinematics, joint-velocity filter."""
import numpy as np
import pinocchio as pin
import pytest

from dcm_walking.control import presets
from dcm_walking.estimation.legged_odometry import LeggedOdometry, LeggedOdometryConfig
from dcm_walking.estimation.state_estimator import EstimatorInput, StateEstimator
from dcm_walking.robot import icub

from helpers_robot import q0, robot  # noqa: F401 (pytest fixtures)


class Motion:
    """Random smooth joint motion s(t) = s0 + a sin(2 pi f t + phi), analytic sdot."""

    def __init__(self, robot, s0, seed):
        rng = np.random.default_rng(seed)
        self.s0 = s0
        self.a = rng.uniform(0.02, 0.15, robot.nj)
        self.f = rng.uniform(0.2, 1.5, robot.nj)
        self.phi = rng.uniform(0, 2 * np.pi, robot.nj)

    def s(self, t):
        return self.s0 + self.a * (np.sin(2 * np.pi * self.f * t + self.phi) - np.sin(self.phi))

    def sdot(self, t):
        return self.a * 2 * np.pi * self.f * np.cos(2 * np.pi * self.f * t + self.phi)


def T_base(robot, s, frame):
    q = robot.make_q(np.zeros(3), np.eye(3), s)
    robot.forward(q)
    return pin.SE3(robot.T_world(frame))


def true_base(robot, s, T_world_sole, frame):
    """Base pose that keeps `frame` at T_world_sole (the ground truth of a fixed foot)."""
    return T_world_sole * T_base(robot, s, frame).inverse()


def cfg(**kw):
    d = dict(base_source='legged_odometry', stance_source='force', stance_switch_hysteresis=20.0,
             use_imu_roll_pitch=False, flat_ground_reprojection=False)
    d.update(kw)
    return LeggedOdometryConfig(**d)


def pose_error(Ta, Tb):
    return np.linalg.norm(pin.log6(Ta.inverse() * Tb).vector)


def test_fixed_stance_recovers_base_pose_and_twist(robot, q0):
    m = Motion(robot, q0[7:], seed=3)
    T_wb0 = pin.XYZQUATToSE3(q0[:7])
    T_L = T_wb0 * T_base(robot, q0[7:], icub.L_SOLE)
    odo = LeggedOdometry(cfg(), robot)
    odo.reset_from_base(m.s(0.0), T_wb0, 'left')
    h = 1e-5
    for k in range(60):
        t = 0.01 * k
        odo.set_input(m.s(t), m.sdot(t))
        odo.advance()
        o = odo.output()
        T_true = true_base(robot, m.s(t), T_L, icub.L_SOLE)
        assert pose_error(o.T_world_base, T_true) < 1e-9
        np.testing.assert_allclose(o.q[7:], m.s(t))
        # twist against a central difference of the true base pose (LOCAL)
        Tm = true_base(robot, m.s(t - h), T_L, icub.L_SOLE)
        Tp = true_base(robot, m.s(t + h), T_L, icub.L_SOLE)
        v_fd = pin.log6(Tm.inverse() * Tp).vector / (2 * h)
        np.testing.assert_allclose(o.v[:6], v_fd, atol=1e-5)
        np.testing.assert_allclose(o.v_world_base, T_true.rotation @ v_fd[:3], atol=1e-5)
        assert o.stance == 'left' and o.stance_switches == 0


def test_contact_switch_by_force_with_hysteresis(robot, q0):
    m = Motion(robot, q0[7:], seed=5)
    T_wb0 = pin.XYZQUATToSE3(q0[:7])
    T_L = T_wb0 * T_base(robot, q0[7:], icub.L_SOLE)
    odo = LeggedOdometry(cfg(stance_switch_hysteresis=20.0), robot)
    odo.reset_from_base(m.s(0.0), T_wb0, 'left')
    T_R = None
    for k in range(80):
        t = 0.01 * k
        # right foot loaded progressively: below the hysteresis until k = 40
        fz_l, fz_r = 150.0, 150.0 + (10.0 if k < 40 else 30.0)
        odo.set_input(m.s(t), m.sdot(t))
        odo.advance()
        switched = odo.update_stance(fz_l, fz_r)
        o = odo.output()
        if T_R is None:
            T_true = true_base(robot, m.s(t), T_L, icub.L_SOLE)
        else:
            T_true = true_base(robot, m.s(t), T_R, icub.R_SOLE)
        assert pose_error(o.T_world_base, T_true) < 1e-9, k
        assert switched == (k == 40)
        if switched:   # from now on the right sole is the fixed one, where it is now
            T_R = T_true * T_base(robot, m.s(t), icub.R_SOLE)
            assert pose_error(o.T_world_stance, T_R) < 1e-12
        assert o.stance == ('left' if k < 40 else 'right')
    assert o.stance_switches == 1


def test_flat_ground_reprojection_on_switch(robot, q0):
    """With flat_ground_reprojection, the sole that takes over is stored flat on z = 0 with the
    planar pose (x, y, yaw) that kinematics gives it, whatever tilt / height kinematics says."""
    m = Motion(robot, q0[7:], seed=7)
    # a base pose that puts the right sole 1 cm up and tilted (as at a heel-first touch-down)
    T_wb = pin.XYZQUATToSE3(q0[:7]) * pin.SE3(pin.utils.rpyToMatrix(0.03, -0.05, 0.02),
                                             np.array([0.0, 0.0, 0.01]))
    odo = LeggedOdometry(cfg(flat_ground_reprojection=True), robot)
    odo.reset_from_base(m.s(0.0), T_wb, 'left')
    odo.set_input(m.s(0.0), m.sdot(0.0))
    odo.advance()
    T_kin = odo.output().T_world_base * T_base(robot, m.s(0.0), icub.R_SOLE)
    assert odo.update_stance(0.0, 300.0)
    T_st = odo.output().T_world_stance
    yaw = np.arctan2(T_kin.rotation[1, 0], T_kin.rotation[0, 0])
    assert abs(T_st.translation[2]) < 1e-12
    assert np.allclose(T_st.translation[:2], T_kin.translation[:2], atol=1e-12)
    assert np.allclose(T_st.rotation, pin.utils.rpyToMatrix(0.0, 0.0, yaw), atol=1e-12)
    # and the base now follows from the flat right sole
    odo.set_input(m.s(0.01), m.sdot(0.01))
    odo.advance()
    T_true = true_base(robot, m.s(0.01), T_st, icub.R_SOLE)
    assert pose_error(odo.output().T_world_base, T_true) < 1e-9


def test_contact_switch_from_schedule(robot, q0):
    odo = LeggedOdometry(cfg(stance_source='schedule'), robot)
    odo.reset_from_base(q0[7:], pin.XYZQUATToSE3(q0[:7]), 'left')
    seq = [((True, False), 'left'), ((True, True), 'left'), ((False, True), 'right'),
           ((True, True), 'right'), (None, 'right'), ((True, False), 'left')]
    for contact, stance in seq:
        odo.set_input(q0[7:], np.zeros(robot.nj))
        odo.advance()
        odo.update_stance(None, None, contact)
        assert odo.output().stance == stance
    with pytest.raises(ValueError, match='force'):
        LeggedOdometry(cfg(), robot).update_stance(None, None, (True, False))


def test_imu_roll_pitch(robot, q0):
    """Base roll/pitch from the IMU, yaw from odometry, stance sole origin kept."""
    s = q0[7:]
    T_wb = pin.XYZQUATToSE3(q0[:7])
    tilt = pin.SE3(pin.utils.rpyToMatrix(0.03, -0.02, 0.0), np.zeros(3))
    odo = LeggedOdometry(cfg(use_imu_roll_pitch=True), robot)
    odo.reset_from_base(s, tilt * T_wb, 'left')     # odometry starts with a wrong tilt
    T_imu = T_wb * T_base(robot, s, icub.IMU)
    R_imu_world = pin.utils.rpyToMatrix(0, 0, 0.7) @ T_imu.rotation  # IMU yaw is arbitrary
    odo.set_input(s, np.zeros(robot.nj), R_world_imu=R_imu_world)
    odo.advance()
    o = odo.output()
    rpy_true = pin.rpy.matrixToRpy(T_wb.rotation)
    rpy_est = pin.rpy.matrixToRpy(o.T_world_base.rotation)
    np.testing.assert_allclose(rpy_est[:2], rpy_true[:2], atol=1e-9)
    np.testing.assert_allclose(rpy_est[2], pin.rpy.matrixToRpy((tilt * T_wb).rotation)[2],
                               atol=1e-9)
    T_sole = o.T_world_base * T_base(robot, s, icub.L_SOLE)
    np.testing.assert_allclose(T_sole.translation, o.T_world_stance.translation, atol=1e-12)
    with pytest.raises(ValueError, match='IMU'):
        odo.set_input(s, np.zeros(robot.nj))
        odo.advance()


def test_reset_on_ground(robot, q0):
    s = q0[7:]
    odo = LeggedOdometry(cfg(), robot)
    odo.reset_on_ground(s, 'right', p_world_mid=(0.3, -0.2), yaw=0.4)
    odo.set_input(s, np.zeros(robot.nj))
    odo.advance()
    o = odo.output()
    Tl = o.T_world_base * T_base(robot, s, icub.L_SOLE)
    Tr = o.T_world_base * T_base(robot, s, icub.R_SOLE)
    assert abs(Tr.translation[2]) < 1e-12
    np.testing.assert_allclose(Tr.rotation[:, 2], [0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(0.5 * (Tl.translation + Tr.translation)[:2], [0.3, -0.2],
                               atol=1e-12)
    assert abs(np.arctan2(Tr.rotation[1, 0], Tr.rotation[0, 0]) - 0.4) < 1e-9


def test_ground_truth_source(robot, q0):
    odo = LeggedOdometry(cfg(base_source='ground_truth'), robot)
    odo.reset_from_base(q0[7:], pin.SE3.Identity(), 'left')
    T = pin.SE3(pin.utils.rpyToMatrix(0.1, 0.2, 0.3), np.array([1.0, 2.0, 3.0]))
    v = np.arange(6.0)
    odo.set_input(q0[7:], np.zeros(robot.nj), T_world_base_gt=T, v_base_gt=v)
    odo.advance()
    assert pose_error(odo.output().T_world_base, T) < 1e-15
    np.testing.assert_array_equal(odo.output().v[:6], v)


def test_com_and_dcm_from_kinematics(robot, q0):
    # the raw joint velocities (the params file low-passes them; the filter has its own test)
    est = StateEstimator(presets.estimator(filter_joint_velocities=False), robot)
    m = Motion(robot, q0[7:], seed=9)
    T_wb0 = pin.XYZQUATToSE3(q0[:7])
    T_L = T_wb0 * T_base(robot, q0[7:], icub.L_SOLE)
    est.reset_from_base(m.s(0.0), T_wb0, 'left')
    w = np.sqrt(presets.GRAVITY / presets.COM_HEIGHT)
    h = 1e-5

    def com_true(t):
        T = true_base(robot, m.s(t), T_L, icub.L_SOLE)
        return robot.com(robot.make_q(T.translation, T.rotation, m.s(t)))

    for t in (0.0, 0.13, 0.42):
        # wrenches: all weight on the left foot keeps the left foot as stance
        inp = EstimatorInput(s=m.s(t), sdot=m.sdot(t), wrench_left=np.zeros(6),
                             wrench_right=np.zeros(6))
        assert est.update(inp) == ''
        o = est.output()
        np.testing.assert_allclose(o.p_world_com, com_true(t), atol=1e-12)
        v_fd = (com_true(t + h) - com_true(t - h)) / (2 * h)
        np.testing.assert_allclose(o.v_world_com, v_fd, atol=1e-6)
        np.testing.assert_allclose(o.xi, o.p_world_com[:2] + o.v_world_com[:2] / w, atol=1e-15)


def test_joint_velocity_low_pass(robot, q0):
    fc, dt = 5.0, 0.01
    est = StateEstimator(presets.estimator(filter_joint_velocities=True,
                                           joint_velocity_cutoff_hz=fc), robot)
    est.reset_from_base(q0[7:], pin.XYZQUATToSE3(q0[:7]), 'left')
    z = np.zeros(robot.nj)
    est.update(EstimatorInput(q0[7:], z, np.zeros(6), np.zeros(6)))
    step = np.ones(robot.nj)
    for k in range(1, 30):
        est.update(EstimatorInput(q0[7:], step, np.zeros(6), np.zeros(6)))
        expected = 1 - np.exp(-2 * np.pi * fc * dt * k)   # first-order step response
        np.testing.assert_allclose(est.output().sdot_used, expected * step, rtol=1e-12)
    with pytest.raises(ValueError, match='joint_velocity_cutoff_hz'):
        presets.estimator(joint_velocity_cutoff_hz=60.0)


def test_imu_gyro_sees_a_sole_rolling_on_its_edge(robot, q0):
    """The whole robot (joints still) tips about the outer edge of the left sole at w: the true
    base velocity is w x (p_base - p_edge). The flat-sole twist says 0; the gyro twist holds the
    sole origin instead of the edge, wrong only by w x (edge - origin) (4.5 cm lever)."""
    s = q0[7:]
    T_wb = pin.XYZQUATToSE3(q0[:7])
    T_L = T_wb * T_base(robot, s, icub.L_SOLE)
    edge = T_L.translation + T_L.rotation @ np.array([0.0, 0.045, 0.0])   # outer (left) edge
    w_world = T_L.rotation @ np.array([0.6, 0.0, 0.0])                     # roll outwards, rad/s
    v_true = np.cross(w_world, T_wb.translation - edge)
    T_imu = T_wb * T_base(robot, s, icub.IMU)
    gyro = T_imu.rotation.T @ w_world
    out = {}
    for gyro_on in (False, True):
        odo = LeggedOdometry(cfg(use_imu_roll_pitch=True, use_imu_gyro=gyro_on), robot)
        odo.reset_from_base(s, T_wb, 'left')
        odo.set_input(s, np.zeros(robot.nj), R_world_imu=T_imu.rotation, gyro_imu=gyro)
        odo.advance()
        out[gyro_on] = odo.output()
    np.testing.assert_allclose(out[True].w_world_base, w_world, atol=1e-12)
    np.testing.assert_allclose(out[False].v_world_base, 0.0, atol=1e-9)
    lever = np.cross(w_world, edge - T_L.translation)
    np.testing.assert_allclose(out[True].v_world_base, v_true + lever, atol=1e-9)
    assert np.linalg.norm(lever) < 0.1 * np.linalg.norm(v_true)
    with pytest.raises(ValueError, match='use_imu_roll_pitch'):
        cfg(use_imu_gyro=True)
