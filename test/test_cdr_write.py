"""The CDR writers of dcm_walking/messages/cdr_write.py against rclpy and rosbags: the bytes of the
bridge's state messages and the wbc's /joint_command read back as the message they stand for, in
rclpy (every node) and in rosbags (the bag readers), whatever the values and string lengths.
(rclpy's own bytes cannot be compared as they are: Fast CDR leaves padding bytes unset, and
adds 8 to a JointState.)"""
import numpy as np
import pytest

from dcm_walking.messages.cdr_write import (CdrTemplate, JointStateEncoder, clock_template, imu_template,
                                            odometry_template, wrench_stamped_template)
from dcm_walking.ros import deserialize_message, full_name
from rosbags.typesys import Stores, get_typestore
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState

NS = 1_000_000_000
TS = get_typestore(Stores.ROS2_JAZZY)
RNG = np.random.default_rng(7)
STAMPS = [0, 10_000_000, 13_410_000_000, 1_798_059_479_848_812_471]


def same(data: bytes, msg) -> bool:
    """data is msg for rclpy (every node), and exactly what rosbags (the bag readers) writes for
    the message it reads from data (rosbags zeroes the padding)."""
    name = full_name(type(msg))
    return (deserialize_message(data, type(msg)) == msg
            and TS.serialize_cdr(TS.deserialize_cdr(data, name), name) == data)


def _stamp(s, t_ns):
    s.sec, s.nanosec = divmod(t_ns, NS)


@pytest.mark.parametrize('t_ns', STAMPS)
def test_clock(t_ns):
    m = Clock()
    _stamp(m.clock, t_ns)
    assert same(clock_template().encode(t_ns), m)


@pytest.mark.parametrize('frame', ['', 'l_foot_ft_sensor', 'abc', 'abcd'])   # each padding
def test_wrench_stamped(frame):
    for t_ns in STAMPS:
        v = RNG.normal(size=6) * 100
        m = WrenchStamped()
        _stamp(m.header.stamp, t_ns)
        m.header.frame_id = frame
        (m.wrench.force.x, m.wrench.force.y, m.wrench.force.z,
         m.wrench.torque.x, m.wrench.torque.y, m.wrench.torque.z) = v.tolist()
        assert same(wrench_stamped_template(frame).encode(t_ns, v), m)


@pytest.mark.parametrize('frame', ['', 'root_link', 'head_imu_0'])
def test_imu(frame):
    q, gyro, acc, cov = RNG.normal(size=4), RNG.normal(size=3), RNG.normal(size=3), RNG.normal(size=9)
    m = Imu()
    _stamp(m.header.stamp, STAMPS[2])
    m.header.frame_id = frame
    m.orientation.x, m.orientation.y, m.orientation.z, m.orientation.w = q.tolist()
    m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z = gyro.tolist()
    m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z = acc.tolist()
    m.angular_velocity_covariance = cov.tolist()
    assert same(imu_template(frame).encode(STAMPS[2], q, None, gyro, cov, acc), m)


@pytest.mark.parametrize('frame, child', [('odom', 'root_link'), ('', 'a'), ('odom1', '')])
def test_odometry(frame, child):
    p, q, lin, ang = RNG.normal(size=3), RNG.normal(size=4), RNG.normal(size=3), RNG.normal(size=3)
    m = Odometry()
    _stamp(m.header.stamp, STAMPS[1])
    m.header.frame_id, m.child_frame_id = frame, child
    pp, tt = m.pose.pose, m.twist.twist
    pp.position.x, pp.position.y, pp.position.z = p.tolist()
    pp.orientation.x, pp.orientation.y, pp.orientation.z, pp.orientation.w = q.tolist()
    tt.linear.x, tt.linear.y, tt.linear.z = lin.tolist()
    tt.angular.x, tt.angular.y, tt.angular.z = ang.tolist()
    assert same(odometry_template(frame, child).encode(STAMPS[1], p, q, None, lin, ang), m)


@pytest.mark.parametrize('names', [['a'], ['l_hip_pitch', 'l_hip_roll', 'torso_yaw'],
                                   ['joint_%02d' % i for i in range(32)]])
@pytest.mark.parametrize('present', [(1, 1, 1), (1, 0, 0), (0, 1, 0), (1, 1, 0), (0, 0, 0), (0, 0, 1)])
def test_joint_state(names, present):
    enc = JointStateEncoder(names)
    for t_ns in STAMPS[:2]:
        arrays = [RNG.normal(size=len(names)) if p else None for p in present]
        m = JointState()
        _stamp(m.header.stamp, t_ns)
        m.name = names
        for field, a in zip(('position', 'velocity', 'effort'), arrays):
            if a is not None:
                setattr(m, field, a.tolist())
        assert same(enc.encode(t_ns, *arrays), m)


def test_wrong_sizes_are_refused():
    with pytest.raises(ValueError, match='expected 6'):
        wrench_stamped_template('x').encode(0, np.zeros(5))
    with pytest.raises(ValueError, match='blocks'):
        clock_template().encode(0, np.zeros(1))
    with pytest.raises(ValueError, match='expected 3'):
        JointStateEncoder(['a', 'b', 'c']).encode(0, np.zeros(4))
    t = CdrTemplate().header('f').doubles(2, sequence=True)
    assert len(t.encode(0, [1.0, 2.0])) == len(t.encode(0))


def _state_messages(st, t_ns):
    """The bridge's state messages built as rosidl objects (how sim_bridge made them before)."""
    from dcm_walking.robot import icub
    clk = Clock()
    _stamp(clk.clock, t_ns)
    js = JointState()
    _stamp(js.header.stamp, t_ns)
    js.name = list(st.joint_names)
    js.position, js.velocity, js.effort = (st.joint_positions.tolist(), st.joint_velocities.tolist(),
                                           st.joint_efforts.tolist())
    ft = {}
    for side in 'lr':
        w = ft[side] = WrenchStamped()
        _stamp(w.header.stamp, t_ns)
        w.header.frame_id = st.ft_frames[side]
        f, tq = st.ft_wrench[side][:3].tolist(), st.ft_wrench[side][3:].tolist()
        w.wrench.force.x, w.wrench.force.y, w.wrench.force.z = f
        w.wrench.torque.x, w.wrench.torque.y, w.wrench.torque.z = tq
    imu = Imu()
    _stamp(imu.header.stamp, t_ns)
    imu.header.frame_id = icub.IMU
    o = imu.orientation
    o.x, o.y, o.z, o.w = st.imu_quat_xyzw.tolist()
    imu.angular_velocity.x, imu.angular_velocity.y, imu.angular_velocity.z = st.imu_gyro.tolist()
    a = imu.linear_acceleration
    a.x, a.y, a.z = st.imu_acc.tolist()
    od = Odometry()
    _stamp(od.header.stamp, t_ns)
    od.header.frame_id, od.child_frame_id = 'odom', icub.BASE
    pp, tt = od.pose.pose, od.twist.twist
    pp.position.x, pp.position.y, pp.position.z = st.base_pose[:3].tolist()
    pp.orientation.x, pp.orientation.y, pp.orientation.z, pp.orientation.w = st.base_pose[3:].tolist()
    tt.linear.x, tt.linear.y, tt.linear.z = st.base_twist_local[:3].tolist()
    tt.angular.x, tt.angular.y, tt.angular.z = st.base_twist_local[3:].tolist()
    return clk, js, ft, imu, od


def test_the_bridge_state_encoder_writes_the_bridge_messages():
    from types import SimpleNamespace
    from sim_bridge.bridge_io import StateEncoder
    enc = StateEncoder()
    for n, frames in ((32, ('l_foot_ft_sensor', 'r_foot_ft_sensor')), (3, ('l_ft', 'r_foot_ft'))):
        names = ['joint_%02d' % i for i in range(n)]
        for t_ns in STAMPS[:3]:
            st = SimpleNamespace(joint_names=names, joint_positions=RNG.normal(size=n),
                                 joint_velocities=RNG.normal(size=n), joint_efforts=RNG.normal(size=n),
                                 ft_frames=dict(zip('lr', frames)),
                                 ft_wrench={s: RNG.normal(size=6) for s in 'lr'},
                                 imu_quat_xyzw=RNG.normal(size=4), imu_gyro=RNG.normal(size=3),
                                 imu_acc=RNG.normal(size=3), base_pose=RNG.normal(size=7),
                                 base_twist_local=RNG.normal(size=6))
            got, want = enc.encode(st, t_ns), _state_messages(st, t_ns)
            for i in (0, 1, 3, 4):
                assert same(got[i], want[i]), (n, i)
            for side in 'lr':
                assert same(got[2][side], want[2][side]), (n, side)
