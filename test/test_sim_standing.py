"""Standing, F/T sign and ZMP, commands, pushes, determinism, velocity mode (no ROS)."""
import dataclasses

import numpy as np
import pinocchio as pin
import pytest

from dcm_walking.robot import icub
from sim_bridge.sim import IcubSim, default_sim_config

DT = 0.01
G = np.array([0.0, 0.0, -9.81])


@pytest.fixture(scope='module')
def robot():
    return icub.IcubModel('iCubGazeboV2_7')


def _tilt_deg(quat_xyzw_a, quat_xyzw_b):
    """Angle between the z axes of two orientations [deg]."""
    Ra = pin.Quaternion(np.asarray(quat_xyzw_a)).toRotationMatrix()
    Rb = pin.Quaternion(np.asarray(quat_xyzw_b)).toRotationMatrix()
    return np.degrees(np.arccos(np.clip(Ra[:, 2] @ Rb[:, 2], -1, 1)))


def _hold(sim, seconds):
    for _ in range(int(round(seconds / DT))):
        sim.step_control(DT)


def test_stands_10s(robot):
    sim = IcubSim(default_sim_config(), robot=robot)
    st0 = sim.state()
    soles0 = sim.sole_positions()
    assert abs(min(p[2] for p in soles0.values())) < 1e-12      # soles exactly on the floor
    assert sim.set_command(st0.joint_names, st0.joint_positions) is None
    _hold(sim, 10.0)
    st = sim.state()
    assert not st.fallen, st.fall_reason
    assert st.time == pytest.approx(10.0)
    assert _tilt_deg(st0.base_pose[3:], st.base_pose[3:]) < 2.0
    soles = sim.sole_positions()
    for s in 'lr':
        assert np.linalg.norm(soles[s][:2] - soles0[s][:2]) < 1e-3
    assert {c.geom2 for c in st.contacts} | {c.geom1 for c in st.contacts} == {
        'floor', 'l_sole_box', 'r_sole_box'}


def test_ft_sign_and_zmp(robot):
    """Fz < 0 (foot pushes the leg up, sensor z points down) ~ half weight each; the ZMP from
    the two sensors (world frame, foot mass compensated) is within 5 mm of the CoM projection."""
    sim = IcubSim(default_sim_config(), robot=robot)
    _hold(sim, 2.0)
    st = sim.state()
    m_foot = {s: robot.model.frames[robot.frame_id(f)].inertia.mass
              for s, f in (('l', icub.L_FOOT_FT), ('r', icub.R_FOOT_FT))}
    w_half = robot.mass * 9.81 / 2
    for s in 'lr':
        fz = st.ft_wrench[s][2]
        assert fz < 0
        assert fz == pytest.approx(-(w_half - m_foot[s] * 9.81), rel=0.05)
    # kinematics from the measured joints and the ground-truth base
    q = np.concatenate([st.base_pose, st.joint_positions])
    robot.forward(q)
    com = robot.data.com[0].copy()
    f_tot, tau_tot = np.zeros(3), np.zeros(3)
    for s, frame in (('l', icub.L_FOOT_FT), ('r', icub.R_FOOT_FT)):
        T = robot.T_world(frame)
        f_s, t_s = st.ft_wrench[s][:3], st.ft_wrench[s][3:]
        # ground on foot = (foot on leg) - gravity on foot, about the world origin
        inertia = robot.model.frames[robot.frame_id(frame)].inertia
        c_foot = T.act(inertia.lever)
        f = T.rotation @ f_s - m_foot[s] * G
        tau = np.cross(T.translation, T.rotation @ f_s) + T.rotation @ t_s \
            - np.cross(c_foot, m_foot[s] * G)
        f_tot += f
        tau_tot += tau
    zmp = np.array([-tau_tot[1] / f_tot[2], tau_tot[0] / f_tot[2]])
    assert f_tot[2] == pytest.approx(robot.mass * 9.81, rel=0.01)
    assert np.linalg.norm(zmp - com[:2]) < 5e-3, (zmp, com)
    # and it matches the CoP of MuJoCo's contact forces
    cf = [(c.pos, c.force_world if c.geom1 == 'floor' else -c.force_world) for c in st.contacts]
    cop = sum(p[:2] * f[2] for p, f in cf) / sum(f[2] for _, f in cf)
    assert np.linalg.norm(zmp - cop) < 1e-3


def test_bad_commands_rejected(robot):
    sim = IcubSim(default_sim_config(), robot=robot)
    names = list(sim.joint_names)
    good = sim.command
    assert sim.set_command(names, good) is None
    i_knee = names.index('l_knee')
    bad = [
        (names[:-1] + ['no_such_joint'], good, 'unknown'),
        (names, good[:-1], 'names'),
        (names[:3], [0.1, float('nan'), 0.0], 'non-finite'),
        (names[:3], [0.1, float('inf'), 0.0], 'non-finite'),
        (['l_knee'], [robot.upper[i_knee] + 0.2], 'outside'),
        (['l_knee', 'l_knee'], [-1.0, -1.0], 'duplicated'),
    ]
    for n, v, word in bad:
        reason = sim.set_command(n, v)
        assert isinstance(reason, str) and word in reason, reason
        np.testing.assert_array_equal(sim.command, good)
        sim.step_control(DT)
    _hold(sim, 1.0)
    assert not sim.state().fallen
    # a valid partial command changes only that joint
    assert sim.set_command(['neck_yaw'], [0.2]) is None
    cmd = sim.command
    assert cmd[names.index('neck_yaw')] == 0.2
    np.testing.assert_array_equal(np.delete(cmd, names.index('neck_yaw')),
                                  np.delete(good, names.index('neck_yaw')))
    with pytest.raises(ValueError, match='no_body'):
        sim.apply_wrench('no_body', [1, 0, 0], [0, 0, 0])


def _push_run(robot, seed, push):
    sim = IcubSim(default_sim_config('realistic', seed=seed), robot=robot)
    log = []
    for k in range(100):
        if push and k == 20:
            sim.apply_wrench('root_link', [0.0, 50.0, 0.0], [0.0, 0.0, 0.0])
        if push and k == 40:
            sim.apply_wrench('root_link', [0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
        sim.step_control(DT)
        st = sim.state()
        log.append(np.concatenate([st.joint_positions, st.joint_velocities, st.ft_wrench['l'],
                                   st.ft_wrench['r'], st.imu_acc, st.imu_gyro,
                                   st.imu_quat_xyzw, st.base_pose]))
    return np.array(log), sim.state()


def test_push_and_determinism(robot):
    a, st_a = _push_run(robot, 7, True)
    b, _ = _push_run(robot, 7, True)
    c, st_c = _push_run(robot, 8, True)
    n, st_n = _push_run(robot, 7, False)
    assert not st_a.fallen
    assert np.array_equal(a, b)                       # bit-identical for the same seed
    nj = len(robot.joint_names)
    ft = slice(2 * nj, 2 * nj + 12)
    assert not np.array_equal(a[:, ft], c[:, ft])    # another seed: other sensor noise
    np.testing.assert_array_equal(a[:, -7:], c[:, -7:])  # noise does not touch the physics
    # the push moved the base (ground truth) sideways, w.r.t. the unpushed run
    dy = np.max(np.abs(a[:, -6] - n[:, -6]))
    assert dy > 2e-3, dy


def test_realistic_sensor_properties(robot):
    sim = IcubSim(default_sim_config('realistic', seed=3), robot=robot)
    _hold(sim, 0.5)
    st = sim.state()
    res = sim.cfg.sensors.encoder_resolution
    np.testing.assert_allclose(st.joint_positions / res, np.round(st.joint_positions / res),
                               atol=1e-6)
    true_s = st.base_q[7:]
    assert np.max(np.abs(st.joint_positions - true_s)) <= res / 2 + 1e-12


def test_velocity_mode_stands(robot):
    """Velocity actuators (kv 50) with a posture-holding law u = k (s0 - s) do not fall."""
    sim = IcubSim(default_sim_config(actuation='velocity'), robot=robot)
    s0 = sim.q0[7:].copy()
    st0 = sim.state()
    for _ in range(300):
        st = sim.state()
        u = np.clip(10.0 * (s0 - st.joint_positions), -3.0, 3.0)
        assert sim.set_command(st.joint_names, u) is None
        sim.step_control(DT)
    st = sim.state()
    assert not st.fallen, st.fall_reason
    assert _tilt_deg(st0.base_pose[3:], st.base_pose[3:]) < 3.0
    assert 'above the joint velocity limit' in sim.set_command(['l_knee'], [100.0])


@pytest.mark.parametrize('height, word', [(0.35, 'base height'), (0.0, 'touches the floor')])
def test_fall_detected(robot, height, word):
    """A strong push topples the robot: fallen, with the time and the reason (base too low, or
    a link other than the soles touching the floor when the height check is disabled)."""
    cfg = dataclasses.replace(default_sim_config(), fall_base_height=height)
    sim = IcubSim(cfg, robot=robot)
    sim.apply_wrench('chest', [0.0, 200.0, 0.0], [0.0, 0.0, 0.0])
    for _ in range(300):
        sim.step_control(DT)
        if sim.fallen:
            break
    st = sim.state()
    assert st.fallen and 0.05 < st.fall_time < 3.0 and word in st.fall_reason, st.fall_reason


def test_one_tick_delay(robot):
    base = default_sim_config('realistic', seed=5)
    delayed = dataclasses.replace(base, sensors=dataclasses.replace(base.sensors, delay_ticks=1))
    a, b = IcubSim(base, robot=robot), IcubSim(delayed, robot=robot)
    prev = a.state()
    for _ in range(5):
        a.step_control(DT)
        b.step_control(DT)
        sa, sb = a.state(), b.state()
        np.testing.assert_array_equal(sb.joint_positions, prev.joint_positions)
        np.testing.assert_array_equal(sb.ft_wrench['l'], prev.ft_wrench['l'])
        np.testing.assert_array_equal(sb.imu_gyro, prev.imu_gyro)
        np.testing.assert_array_equal(sb.base_pose, sa.base_pose)   # ground truth not delayed
        prev = sa


def test_friction_cone_stops_creep(robot):
    """MuJoCo's soft friction lets a loaded contact creep below the Coulomb limit. A 5 N m yaw
    torque on the pelvis (about a fifth of what the soles' friction can hold) turns the standing
    feet steadily with the pyramidal cone; the params' elliptic cone with impratio 10 cuts that
    creep more than tenfold (measured 0.021 vs 0.0013 rad/s)."""
    import os
    import yaml
    here = os.path.dirname(os.path.abspath(__file__))
    with open(os.path.join(here, '..', 'params', 'dcm_walking.yaml')) as f:
        p = yaml.safe_load(f)['sim_bridge']['ros__parameters']
    contact = dict(foot_condim=p['foot_condim'], contact_solref=tuple(p['contact_solref']),
                   contact_friction=tuple(p['contact_friction']))

    def creep_rate(cone, impratio):
        sim = IcubSim(default_sim_config(friction_cone=cone, impratio=impratio, **contact), robot=robot)
        st0 = sim.state()
        sim.set_command(st0.joint_names, st0.joint_positions)
        _hold(sim, 0.5)
        sim.apply_wrench('root_link', [0.0, 0.0, 0.0], [0.0, 0.0, 5.0])
        _hold(sim, 1.0)   # leg compliance settles
        q = sim.data.xquat[sim.model.body('l_foot').id]
        y1 = pin.rpy.matrixToRpy(pin.Quaternion(*q).toRotationMatrix())[2]
        _hold(sim, 2.0)
        assert not sim.state().fallen
        q = sim.data.xquat[sim.model.body('l_foot').id]
        return (pin.rpy.matrixToRpy(pin.Quaternion(*q).toRotationMatrix())[2] - y1) / 2.0

    soft = creep_rate('pyramidal', 1.0)
    ours = creep_rate(p['friction_cone'], p['impratio'])
    assert soft > 0.01                      # the artefact is there with MuJoCo's defaults
    assert abs(ours) < soft / 10.0


def test_command_arriving_within_the_period_acts_from_its_physics_step(robot):
    """Real-time bridge: a command arriving `elapsed` into the period acts from the next physics
    step (ceil(elapsed / timestep)); the steps before hold the previous command. Split at 0 or
    with the same command, the period is bitwise the unsplit one (lockstep unchanged); a command
    taken later moves the joint less by the period's end, in proportion to the steps it missed."""
    n = IcubSim(default_sim_config(), robot=robot).physics_steps_per_control(DT)
    assert n == 5
    sim = IcubSim(default_sim_config(), robot=robot)
    assert [sim.physics_steps_due(e, DT) for e in (0.0, 0.0001, 0.002, 0.0021, 0.0079, 0.0095, 0.02)] \
        == [0, 1, 1, 2, 4, 5, 5]
    with pytest.raises(ValueError, match='6 physics steps done of 5'):
        sim.step_control(DT, done=6)
    st0 = sim.state()
    names, q0 = st0.joint_names, st0.joint_positions
    j = names.index('l_shoulder_pitch')
    q1 = q0.copy()
    q1[j] -= 0.2

    def period(done):
        s = IcubSim(default_sim_config(), robot=robot)
        s.set_command(names, q0)
        s.step_physics(done)
        s.set_command(names, q1)
        s.step_control(DT, done=done)
        return s.state()

    ref = IcubSim(default_sim_config(), robot=robot)
    ref.set_command(names, q1)
    ref.step_control(DT)
    np.testing.assert_array_equal(period(0).joint_positions, ref.state().joint_positions)
    same = IcubSim(default_sim_config(), robot=robot)
    same.set_command(names, q0)
    same.step_physics(3)
    same.step_control(DT, done=3)
    whole = IcubSim(default_sim_config(), robot=robot)
    whole.set_command(names, q0)
    whole.step_control(DT)
    np.testing.assert_array_equal(same.state().joint_positions, whole.state().joint_positions)
    q_held = whole.state().joint_positions[j]
    moved = [q_held - period(d).joint_positions[j] for d in range(n + 1)]
    assert all(a > b for a, b in zip(moved, moved[1:])), moved       # later: less motion
    assert moved[0] > 0.005 and moved[-1] == 0.0                     # all 5 held: none of it
