"""The planner node's lockstep gating on /imu/data (heading hold), driven by calling its callbacks
with hand-made messages in this process (no other node): a walking replan tick waits for the IMU
sample with its stamp; a standing one does not; a lost sample is replanned at the next tick with
a warning; a bad sample is skipped but still releases the tick."""
import math

import numpy as np
import pytest

from helpers_graph import PARAMS, ros_domain

from dcm_walking import ros
from dcm_walking.nodes import planner as planner_mod
from dcm_walking.messages.reference import decode_reference_cdr
from dcm_walking.ros import serialize as serialize_message
from geometry_msgs.msg import TwistStamped
from sensor_msgs.msg import Imu, JointState

NS = 1_000_000_000


def _stamp(msg, t_ns):
    msg.header.stamp.sec, msg.header.stamp.nanosec = int(t_ns // NS), int(t_ns % NS)
    return msg


def _js(t_ns):          # the node reads /joint_states and /imu/data raw (serialized, as delivered)
    return serialize_message(_stamp(JointState(), t_ns))


def _imu(t_ns, q_xyzw=(0.0, 0.0, 0.0, 1.0)):
    m = _stamp(Imu(), t_ns)
    m.orientation.x, m.orientation.y, m.orientation.z, m.orientation.w = q_xyzw
    return serialize_message(m)


def _goal(t_ns, vx):
    m = _stamp(TwistStamped(), t_ns)
    m.twist.linear.x = vx
    return m


@pytest.fixture
def node():
    with ros_domain(ros.pick_domain_id(), 'planner_node_test') as r:
        r.shutdown()
        # no recorder here: the first /diagnostics must not wait for its reader (60 s per test)
        r.init(['planner_node_test', '--ros-args', '--params-file', PARAMS,
                '-p', 'startup_wait_diagnostics_subscribers:=0'])
        p = planner_mod.PlannerNode()
        published, warnings = [], []
        p.p_ref.publish = lambda data: published.append(decode_reference_cdr(data).t0_ns)
        p.throttle.warn = lambda reason, key=None: warnings.append(reason)
        try:
            yield p, published, warnings
        finally:
            p.node.destroy_node()


def test_standing_ticks_do_not_wait_for_the_imu(node):
    p, published, _ = node
    p._on_tick(_js(0))                       # goal zero: replanned at once, no IMU yet
    assert published == [0]


def test_walking_tick_waits_for_its_imu_sample(node):
    p, published, warnings = node
    p._on_goal(_goal(0, 0.3))
    p._on_imu(_imu(0))
    p._on_tick(_js(0))
    assert published == [0]
    for k in range(1, 50):                   # ticks between replans: nothing to wait for
        p._on_imu(_imu(k * 10_000_000))
        p._on_tick(_js(k * 10_000_000))
    p._on_tick(_js(500_000_000))             # replan tick 0.5 s, its IMU sample not in yet
    assert published == [0]
    p._on_imu(_imu(500_000_000))             # arrives: the replan runs now
    assert published == [0, 500_000_000]
    assert not warnings


def test_lost_imu_sample_replans_at_the_next_tick_with_a_warning(node):
    p, published, warnings = node
    p._on_goal(_goal(0, 0.3))
    p._on_imu(_imu(0))
    p._on_tick(_js(0))
    p._on_tick(_js(500_000_000))             # no IMU since 0: the 0.5 s replan waits
    assert published == [0]
    p._on_tick(_js(510_000_000))             # a later tick: that sample was lost
    assert published == [0, 500_000_000]
    assert any('no sample stamped 0.500' in w for w in warnings)


def test_bad_imu_sample_is_skipped_but_releases_the_tick(node):
    p, published, warnings = node
    p._on_goal(_goal(0, 0.3))
    p._on_imu(_imu(0))
    p._on_tick(_js(0))
    h0 = p.tick.heading.heading
    p._on_tick(_js(500_000_000))
    p._on_imu(_imu(500_000_000, (math.nan, 0.0, 0.0, 1.0)))
    assert published == [0, 500_000_000]
    assert p.tick.heading.heading == h0           # held
    p._on_tick(_js(1_000_000_000))
    p._on_imu(_imu(1_000_000_000, (0.0, 0.0, 0.0, 0.0)))   # not a unit quaternion
    assert published == [0, 500_000_000, 1_000_000_000]
    assert any('NaN' in w or 'finite' in w for w in warnings)
    assert any('unit quaternion' in w for w in warnings)
    assert np.isfinite(p.tick.heading.heading)


def test_tick_and_imu_bytes_of_another_encoding_are_refused_with_a_warning(node):
    p, published, warnings = node
    big_endian = b'\x00\x00' + bytes(_js(0)[2:])
    p._on_tick(big_endian)
    p._on_imu(b'\x00\x00' + bytes(_imu(0)[2:]))
    p._on_imu(_imu(0)[:30])                                  # truncated
    assert published == []
    assert sum('/joint_states' in w and 'little-endian' in w for w in warnings) == 1
    assert sum('/imu/data' in w for w in warnings) == 2
    p._on_tick(_js(0))                                       # a good tick still plans
    assert published == [0]
