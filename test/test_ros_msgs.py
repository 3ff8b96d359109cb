"""Generated DDS message classes: byte-identical CDR with rosbags for every contract type."""
import random

import numpy as np
import pytest

import helpers_ros  # noqa: F401  (puts the repo on sys.path)
from helpers_ros.msgfill import build

from dcm_walking import contract, ros

pytestmark = pytest.mark.skipif(ros.BACKEND != 'dds', reason='DDS backend only')

if ros.BACKEND == 'dds':
    from dcm_walking.ros import _msggen

CONTRACT_TYPES = sorted({s.type for s in contract.load().values()})


def all_types():
    return _msggen.closure(CONTRACT_TYPES)


@pytest.mark.parametrize('type_name', CONTRACT_TYPES + ['geometry_msgs/msg/TransformStamped',
                                                        'diagnostic_msgs/msg/KeyValue'])
def test_cdr_matches_rosbags(type_name):
    ts = _msggen.typestore()
    rng = random.Random(type_name)
    lengths = [0, 1, 3, None, None, None]  # empty, singleton and random sequences
    for k in range(24):
        d, r = build(type_name, rng, seq_len=lengths[k % len(lengths)])
        ours = ros.serialize(d)
        ref = bytes(ts.serialize_cdr(r, type_name))
        assert ours[:4] == b'\x00\x01\x00\x00'
        assert ours == ref, f'{type_name} sample {k}'
        assert ros.deserialize(ours, type_name) == d
        # rosbags reads our bytes back to the same values
        back = ts.deserialize_cdr(ours, type_name)
        assert bytes(ts.serialize_cdr(back, type_name)) == ref


def test_every_nested_type_generated_and_named_like_rmw():
    for t in all_types():
        cls = ros.get_message(t)
        pkg, _, name = t.split('/')
        assert cls.__idl_typename__ == f'{pkg}::msg::dds_::{name}_'
        assert cls.__idl__.xcdrv1_head == 0  # final -> XCDR1
        cls()  # default-constructible


def test_defaults_and_attribute_access():
    from dcm_walking.ros.msg import Imu, JointState, Quaternion, MultiDOFJointTrajectory, DiagnosticStatus
    m = JointState()
    assert m.name == [] and m.position == [] and m.header.stamp.sec == 0 and m.header.frame_id == ''
    m.name = ['a']
    m.header.stamp.sec = 3
    assert JointState().name == [] and JointState().header.stamp.sec == 0  # no shared defaults
    imu = Imu()
    assert imu.orientation_covariance == [0.0] * 9 and imu.orientation.w == 1.0
    assert Quaternion().w == 1.0
    assert MultiDOFJointTrajectory().points == []
    assert DiagnosticStatus.ERROR == 2
    assert ros.get_message('sensor_msgs/JointState') is JointState


def test_numpy_assignment():
    from dcm_walking.ros.msg import Imu, JointState
    ts = _msggen.typestore()
    m = JointState(name=['a', 'b', 'c'], position=np.array([1.0, 2.0, 3.0]), velocity=np.zeros(3),
                   effort=[0.5, 0.25, 0.125])
    R = ts.types
    ref = R['sensor_msgs/msg/JointState'](
        header=R['std_msgs/msg/Header'](stamp=R['builtin_interfaces/msg/Time'](sec=0, nanosec=0), frame_id=''),
        name=['a', 'b', 'c'], position=np.array([1.0, 2.0, 3.0]), velocity=np.zeros(3),
        effort=np.array([0.5, 0.25, 0.125]))
    assert ros.serialize(m) == bytes(ts.serialize_cdr(ref, 'sensor_msgs/msg/JointState'))
    imu = Imu()
    imu.orientation_covariance = np.eye(3).ravel()
    back = ros.deserialize(ros.serialize(imu), 'sensor_msgs/msg/Imu')
    assert back.orientation_covariance == list(np.eye(3).ravel())
    with pytest.raises(Exception):
        imu.linear_acceleration_covariance = [0.0] * 8
        ros.serialize(imu)


def test_large_trajectory_roundtrip():
    from dcm_walking.ros.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint, Transform, Twist
    m = MultiDOFJointTrajectory(joint_names=['dcm', 'com', 'zmp', 'l_sole', 'r_sole', 'torso', 'contact'])
    for k in range(300):
        p = MultiDOFJointTrajectoryPoint(transforms=[Transform() for _ in range(7)],
                                         velocities=[Twist() for _ in range(7)],
                                         accelerations=[Twist() for _ in range(7)])
        p.transforms[0].translation.x = k * 1e-3
        p.time_from_start.nanosec = k * 10_000_000 % 1_000_000_000
        p.time_from_start.sec = k // 100
        m.points.append(p)
    data = ros.serialize(m)
    back = ros.deserialize(data, 'trajectory_msgs/msg/MultiDOFJointTrajectory')
    assert back == m and back.points[299].transforms[0].translation.x == pytest.approx(0.299)
