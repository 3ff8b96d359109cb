"""The numpy codec of /walking/reference (messages/reference.py) against rclpy's own serializer and
rosbags': the same layout both ways, every value back exactly, malformed bytes refused."""
import numpy as np
import pytest
from rosbags.typesys import Stores, get_typestore
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

from dcm_walking.ros import deserialize_message, serialize as serialize_message
from dcm_walking.messages.reference import (CdrError, Reference, decode_reference_cdr, encode_reference_cdr,
                                    read_reference)

NS = 1_000_000_000


def _ref(n, names, seed=0, t0_ns=12_340_000_000, dt_ns=10_000_000):
    rng = np.random.default_rng(seed)
    return Reference(t0_ns=t0_ns, dt_ns=dt_ns, names=list(names),
                     pos={k: rng.normal(size=(n, 3)) for k in names},
                     quat={k: rng.normal(size=(n, 4)) for k in names},
                     lin={k: rng.normal(size=(n, 3)) for k in names},
                     ang={k: rng.normal(size=(n, 3)) for k in names},
                     acc={k: rng.normal(size=(n, 3)) for k in names})


def _assert_same(a: Reference, b: Reference):
    assert (a.t0_ns, a.names) == (b.t0_ns, b.names)
    if a.n > 1:
        assert a.dt_ns == b.dt_ns
    for field in ('pos', 'quat', 'lin', 'ang', 'acc'):
        for k in a.names:
            np.testing.assert_array_equal(getattr(a, field)[k], getattr(b, field)[k], err_msg=(field, k))


# names of several lengths: the points then start at both alignments (mod 8)
@pytest.mark.parametrize('names', [['dcm', 'com', 'zmp', 'l_sole', 'r_sole', 'torso', 'contact'],
                                   ['a'], ['abcd', 'e'], ['xy', 'z', 'uvw']])
@pytest.mark.parametrize('n', [1, 2, 3, 301])
def test_encode_is_rclpys_bytes_and_decodes_back(names, n):
    ref = _ref(n, names, seed=n)
    data = encode_reference_cdr(ref)
    msg = deserialize_message(data, MultiDOFJointTrajectory)      # rclpy reads our bytes
    assert msg.joint_names == names and len(msg.points) == n
    again = serialize_message(msg)     # the same layout (Fast CDR leaves padding bytes unset)
    assert len(again) == len(data)
    _assert_same(ref, decode_reference_cdr(again))
    p = msg.points[-1]
    assert p.transforms[0].rotation.w == ref.quat[names[0]][-1, 3]
    assert p.accelerations[-1].linear.z == ref.acc[names[-1]][-1, 2]
    assert p.accelerations[-1].angular.x == 0.0
    t = (n - 1) * ref.dt_ns
    assert (p.time_from_start.sec, p.time_from_start.nanosec) == (t // NS, t % NS)
    _assert_same(ref, decode_reference_cdr(data))
    ts = get_typestore(Stores.ROS2_JAZZY)                         # and so do the bag readers
    m2 = ts.deserialize_cdr(data, 'trajectory_msgs/msg/MultiDOFJointTrajectory')
    assert m2.points[-1].velocities[0].angular.y == ref.ang[names[0]][-1, 1]


def test_decode_reads_rclpy_serialized_messages():
    """Built as rosidl objects by someone else (a user's planner): the same arrays come out."""
    ref = _ref(5, ['dcm', 'com'], seed=3)
    msg = deserialize_message(encode_reference_cdr(ref), MultiDOFJointTrajectory)
    _assert_same(ref, decode_reference_cdr(serialize_message(msg)))


def test_empty_reference():
    ref = _ref(0, ['dcm'], seed=1)
    data = encode_reference_cdr(ref)
    assert deserialize_message(data, MultiDOFJointTrajectory).points == []
    out = decode_reference_cdr(data)
    assert out.names == ['dcm'] and out.pos['dcm'].shape == (0, 3)


def test_malformed_bytes_refused():
    data = encode_reference_cdr(_ref(4, ['dcm', 'com']))
    for bad in (b'', data[:3], b'\x01\x00\x00\x00' + data[4:], data[:len(data) // 2], data[:-1]):
        with pytest.raises(CdrError):
            decode_reference_cdr(bad)
    # a point with fewer transforms than names
    msg = deserialize_message(data, MultiDOFJointTrajectory)
    msg.points[2].transforms = msg.points[2].transforms[:1]
    with pytest.raises(CdrError):
        decode_reference_cdr(serialize_message(msg))
    msg.points = [MultiDOFJointTrajectoryPoint()]
    with pytest.raises(CdrError):
        decode_reference_cdr(serialize_message(msg))


def test_read_reference_checks_names_and_values():
    ref = _ref(3, ['dcm', 'com'])
    got, reason = read_reference(encode_reference_cdr(ref), ('dcm',))
    assert reason is None and got.names == ['dcm', 'com']
    assert read_reference(encode_reference_cdr(ref), ('dcm', 'zmp'))[1] == '/walking/reference: missing zmp'
    ref.pos['com'][1, 2] = float('nan')
    assert read_reference(encode_reference_cdr(ref), ())[1] == '/walking/reference: non-finite values'
    assert read_reference(b'\x00\x01\x00\x00', ())[0] is None


# -- one-point trajectories and diagnostics, written without rosidl objects -------------------
@pytest.mark.parametrize('names', [['com', 'zmp', 'base'], ['dcm'] + ['n%d' % i for i in range(11)], ['x' * 7]])
def test_point_encoder_matches_rclpy(names):
    from geometry_msgs.msg import Transform, Twist
    from dcm_walking.messages.reference import PointEncoder
    m = len(names)
    rng = np.random.default_rng(m)
    T, V, A = rng.normal(size=(m, 7)), rng.normal(size=(m, 6)), rng.normal(size=(m, 6))
    data = PointEncoder(names).encode(1_234_567_890_123, T, V, A)
    msg = deserialize_message(data, MultiDOFJointTrajectory)
    assert list(msg.joint_names) == names and msg.header.frame_id == 'odom'
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (1234, 567_890_123)
    (pt,) = msg.points
    for i in range(m):
        tr, tw, ac = pt.transforms[i], pt.velocities[i], pt.accelerations[i]
        assert [tr.translation.x, tr.translation.y, tr.translation.z, tr.rotation.x, tr.rotation.y,
                tr.rotation.z, tr.rotation.w] == list(T[i])
        assert [tw.linear.x, tw.linear.y, tw.linear.z, tw.angular.x, tw.angular.y, tw.angular.z] == list(V[i])
        assert [ac.linear.x, ac.angular.z] == [A[i, 0], A[i, 5]]
    # without velocities / accelerations: zeros, as rosidl's default Twist
    msg = deserialize_message(PointEncoder(names).encode(0, T), MultiDOFJointTrajectory)
    assert msg.points[0].velocities[0] == Twist() and msg.points[0].transforms[-1] != Transform()
    with pytest.raises(ValueError):
        PointEncoder(names).encode(0, T[:, :3])


@pytest.mark.parametrize('pairs', [[], [('a', 1)], [('kk', 'v' * 5), ('x', 3.5), ('yyy', '')] * 7])
@pytest.mark.parametrize('level', [0, 1, 2])
def test_diag_cdr_matches_rclpy(pairs, level):
    from diagnostic_msgs.msg import DiagnosticArray
    from dcm_walking.messages.common import diag_cdr, diag_msg
    data = diag_cdr('sim_bridge', 12_345_000_000, 'running', level, pairs)
    ref = diag_msg('sim_bridge', 12_345_000_000, 'running', level, pairs)
    assert deserialize_message(data, DiagnosticArray) == ref
    assert len(data) == len(serialize_message(ref))   # same layout (padding bytes may differ)


@pytest.mark.parametrize('frame', ['', 'o', 'odom', 'odom_frame', 'ödöm'])
def test_diagnostics_and_odometry_read_from_cdr_match_rclpy(frame):
    """walk.py's monitor reads these raw (rosbags) against rclpy's serializer: every status of a foreign
    DiagnosticArray (several statuses, odd string lengths), and an Odometry's stamp and x, y for
    frame ids of every length modulo 4 (the alignment of the pose after them)."""
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from nav_msgs.msg import Odometry
    from dcm_walking.bag.cdr import SerdeError
    from dcm_walking.tools.monitor import diag_statuses, odom_stamp_xy
    arr = DiagnosticArray()
    arr.header.stamp.sec, arr.header.stamp.nanosec, arr.header.frame_id = 7, 250_000_000, frame
    for i, name in enumerate(['sim_bridge', 'x', frame + 'zz']):
        st = DiagnosticStatus(level=bytes([i]), name=name, message='m' * i, hardware_id=frame)
        st.values = [KeyValue(key='k%d' % j, value='v' * j + frame) for j in range(i * 3)]
        arr.status.append(st)
    t_ns, statuses = diag_statuses(serialize_message(arr))
    assert t_ns == 7_250_000_000
    assert statuses == [(s.name, s.message, {kv.key: kv.value for kv in s.values}) for s in arr.status]
    od = Odometry()
    od.header.stamp.sec, od.header.stamp.nanosec = 3, 5
    od.header.frame_id, od.child_frame_id = frame, frame + 'b'
    od.pose.pose.position.x, od.pose.pose.position.y, od.pose.pose.position.z = 1.25, -0.5, 0.6
    assert odom_stamp_xy(serialize_message(od)) == (3_000_000_005, 1.25, -0.5)
    with pytest.raises(SerdeError):
        diag_statuses(serialize_message(arr)[:30])


def test_measured_points_read_from_cdr_match_rclpy():
    """The recorder's /walking/markers input: the measured paths' points of a /walking/measured
    message, read from its CDR with the reference's decoder, equal rclpy's deserialization;
    truncated bytes or a missing name give None (the sample is skipped)."""
    from dcm_walking.messages.markers import measured_points_cdr
    from dcm_walking.messages.reference import PointEncoder
    from dcm_walking.nodes.dcm_controller_io import MEAS_NAMES
    from dcm_walking.viz.markers import MEASURED_NAMES
    T = np.random.default_rng(3).normal(size=(len(MEAS_NAMES), 7))
    raw = PointEncoder(list(MEAS_NAMES)).encode(5_010_000_000, T)
    msg = deserialize_message(raw, MultiDOFJointTrajectory)
    names = list(msg.joint_names)
    got = measured_points_cdr(raw)
    assert set(got) == set(MEASURED_NAMES)
    for name in MEASURED_NAMES:
        v = msg.points[0].transforms[names.index(name)].translation
        assert got[name] == (v.x, v.y, v.z)
    assert measured_points_cdr(raw[:40]) is None
    other = [n for n in MEAS_NAMES if n != MEASURED_NAMES[0]]
    assert measured_points_cdr(PointEncoder(other).encode(0, T[:len(other)])) is None


def test_footsteps_from_path_read_each_pose_as_a_sole_with_its_yaw():
    """The recorder's footprints: each pose of /walking/footsteps with frame l_sole / r_sole,
    its stamp as the time, its yaw (also from a quaternion that is not unit length, and past
    +-pi/2); a pose with another frame or a non-finite value is skipped."""
    from nav_msgs.msg import Path
    from geometry_msgs.msg import PoseStamped
    from dcm_walking.messages.markers import footsteps_from_path
    msg = Path()
    for frame, t, xyz, yaw, scale in [('l_sole', 1.5, (0.1, 0.05, 0.0), 0.3, 1.0),
                                       ('r_sole', 2.25, (0.2, -0.05, 0.01), -2.5, 2.0),
                                       ('base', 3.0, (0.0, 0.0, 0.0), 0.0, 1.0),
                                       ('l_sole', 3.5, (float('nan'), 0.0, 0.0), 0.0, 1.0)]:
        ps = PoseStamped()
        ps.header.frame_id = frame
        ps.header.stamp.sec, ps.header.stamp.nanosec = int(t), int(round((t % 1) * 1e9))
        ps.pose.position.x, ps.pose.position.y, ps.pose.position.z = xyz
        ps.pose.orientation.z, ps.pose.orientation.w = scale * np.sin(yaw / 2), scale * np.cos(yaw / 2)
        msg.poses.append(ps)
    got = footsteps_from_path(msg)
    assert [(s.foot, s.impact_time) for s in got] == [('left', 1.5), ('right', 2.25)]
    assert [s.yaw for s in got] == pytest.approx([0.3, -2.5], abs=1e-12)
    assert (got[1].x, got[1].y, got[1].z) == (0.2, -0.05, 0.01)


@pytest.mark.parametrize('frame_id', ['', 'a', 'ab', 'abc', 'abcd', 'root_link_imu_acc'])
def test_imu_stamp_orientation_and_gyro_read_from_rclpys_cdr(frame_id):
    """The planner's raw /imu/data read (stamp, quaternion) against rclpy's serializer, for every
    alignment of the quaternion after frame_id; NaN passes through (the planner warns on it)."""
    from sensor_msgs.msg import Imu
    from dcm_walking.messages.common import cdr_stamped_doubles
    m = Imu()
    m.header.frame_id = frame_id
    m.header.stamp.sec, m.header.stamp.nanosec = 1234, 567_000_001
    m.orientation.x, m.orientation.y, m.orientation.z, m.orientation.w = 0.1, -0.2, 0.3, float('nan')
    m.angular_velocity.x = 9.0
    m.angular_velocity.z = -7.0
    t_ns, d = cdr_stamped_doubles(serialize_message(m), 16)
    assert t_ns == 1234_567_000_001
    assert d[:3] == (0.1, -0.2, 0.3) and np.isnan(d[3]) and d[13:16] == (9.0, 0.0, -7.0)
    with pytest.raises(ValueError):
        cdr_stamped_doubles(b'\x01\x00\x00\x00' + bytes(60), 4)     # big-endian: refused
    with pytest.raises(ValueError):
        cdr_stamped_doubles(serialize_message(m)[:40], 16)               # truncated
    assert cdr_stamped_doubles(serialize_message(m), 0) == (1234_567_000_001, ())   # the stamp alone


@pytest.mark.parametrize('frame_id', ['', 'l_foot_ft_sensor', 'abc'])
def test_wrench_read_from_rclpys_cdr(frame_id):
    from geometry_msgs.msg import WrenchStamped
    from dcm_walking.messages.common import cdr_stamped_doubles
    m = WrenchStamped()
    m.header.frame_id = frame_id
    m.header.stamp.sec, m.header.stamp.nanosec = 7, 10_000_000
    (m.wrench.force.x, m.wrench.force.y, m.wrench.force.z, m.wrench.torque.x, m.wrench.torque.y,
     m.wrench.torque.z) = (1.5, -2.0, 330.0, 0.25, -0.5, 1e-9)
    assert cdr_stamped_doubles(serialize_message(m), 6) == (7_010_000_000, (1.5, -2.0, 330.0, 0.25, -0.5, 1e-9))


def test_joint_state_read_from_rclpys_cdr_with_the_names_parsed_once():
    """JointStateCdr against rclpy's serializer: every alignment of the name block, empty and
    missing efforts, a changed name order (parsed again), and bad bytes refused."""
    from sensor_msgs.msg import JointState
    from dcm_walking.messages.joint_states import JointStateCdr
    d = JointStateCdr()
    cases = [(['a', 'bb', 'ccc', 'dddd'], True), (['j%d' % i for i in range(32)], False),
             (['j%d' % i for i in range(32)], True), (['j%d' % i for i in reversed(range(32))], False),
             ([], False), (['x'], True)]
    for names, effort in cases:
        m = JointState()
        m.header.stamp.sec, m.header.stamp.nanosec = 3, 5
        m.header.frame_id = 'f' * len(names)
        m.name = names
        m.position = [0.5 * i - 1.0 for i in range(len(names))]
        m.velocity = [-1.0 * i for i in range(len(names))]
        m.effort = [2.0] * len(names) if effort else []
        raw = serialize_message(m)
        for _ in range(2):                       # parsed, then from the cached name block
            t_ns, got, p, v = d.decode(raw)
            assert t_ns == 3_000_000_005 and got == names
            assert list(p) == list(m.position) and list(v) == list(m.velocity)
    with pytest.raises(ValueError):
        d.decode(raw[:20])
    with pytest.raises(ValueError):
        d.decode(b'\x01\x00\x00\x00' + bytes(raw[4:]))


def test_point_decoder_reads_the_point_encoders_bytes_and_declines_other_layouts():
    from dcm_walking.messages.reference import PointDecoder, PointEncoder
    names = ['com', 'zmp', 'base']
    rng = np.random.default_rng(2)
    tf, vel, acc = rng.normal(size=(3, 7)), rng.normal(size=(3, 6)), np.zeros((3, 6))
    acc[:, :3] = rng.normal(size=(3, 3))
    raw = PointEncoder(names).encode(12_345_678_901, tf, vel, acc)
    a, b = PointDecoder(names).decode(raw), decode_reference_cdr(raw)
    _assert_same(a, b)
    assert a.finite and a.n == 1
    tf[1, 2] = np.nan
    assert not PointDecoder(names).decode(PointEncoder(names).encode(1, tf, vel, acc)).finite
    assert PointDecoder(['zmp', 'com', 'base']).decode(raw) is None      # another order
    assert PointDecoder(names).decode(encode_reference_cdr(_ref(2, names))) is None   # two points
    assert PointDecoder(names, frame_id='world').decode(raw) is None
