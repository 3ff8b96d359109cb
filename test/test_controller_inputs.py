"""dcm_controller's and the wbc's raw sensor inputs (their callbacks take the serialized bytes, as
a raw subscription delivers them), driven in this process: a good sample reaches the tick gate,
a bad one (non-finite values, an unknown joint, another CDR encoding, truncated bytes) is refused
with a warning and never reaches it; the node keeps its last input."""
import math

import numpy as np
import pytest

from helpers_graph import PARAMS, ros_domain

from dcm_walking import ros
from dcm_walking.messages.reference import PointEncoder
from dcm_walking.nodes import dcm_controller as dcm_mod, wbc as wbc_mod
from dcm_walking.nodes.dcm_controller_io import CMD_NAMES
from dcm_walking.ros import serialize as serialize_message
from geometry_msgs.msg import WrenchStamped
from sensor_msgs.msg import Imu, JointState

T = 2_010_000_000


def _stamp(msg, t_ns=T):
    msg.header.stamp.sec, msg.header.stamp.nanosec = int(t_ns // 10**9), int(t_ns % 10**9)
    return msg


def _js(robot, **bad):
    m = _stamp(JointState())
    m.name = list(robot.joint_names)
    m.position = [0.01 * i for i in range(robot.nj)]
    m.velocity = [0.0] * robot.nj
    if 'nan' in bad:
        m.position[3] = math.nan
    if 'unknown' in bad:
        m.name[0] = 'no_such_joint'
    return serialize_message(m)


def _wrench(fz=300.0):
    m = _stamp(WrenchStamped())
    m.header.frame_id = 'l_foot_ft_sensor'
    m.wrench.force.z, m.wrench.torque.x = fz, 0.5
    return serialize_message(m)


def _big_endian(raw):
    return b'\x00\x00' + bytes(raw[2:])


@pytest.fixture
def nodes():
    with ros_domain(ros.pick_domain_id(), 'controller_inputs_test') as r:
        r.shutdown()
        r.init(['controller_inputs_test', '--ros-args', '--params-file', PARAMS])
        made = []
        try:
            def make(mod, cls):
                n = getattr(mod, cls)()
                made.append(n)
                put, warnings = [], []
                n.gate.put = lambda key, t_ns, value: put.append((key, t_ns, value))
                n.throttle.warn = lambda reason, key=None: warnings.append(reason)
                n._run = lambda: None
                return n, put, warnings
            yield make
        finally:
            for n in made:
                n.node.destroy_node()


def test_dcm_controller_reads_its_sensors_raw_and_refuses_bad_samples(nodes):
    d, put, warnings = nodes(dcm_mod, 'DcmControllerNode')
    d._on_js(_js(d.robot))
    d._on_wrench('wl', '/ft/l_foot/wrench', _wrench())
    assert [(k, t) for k, t, _ in put] == [('js', T), ('wl', T)]
    s, sd = put[0][2]
    assert np.allclose(s[d.robot.joint_indices(list(d.robot.joint_names))], 0.01 * np.arange(d.robot.nj))
    assert np.allclose(put[1][2], [0, 0, 300.0, 0.5, 0, 0])
    imu = _stamp(Imu())
    imu.orientation.z, imu.orientation.w = math.sin(0.1), math.cos(0.1)
    imu.angular_velocity.z = 0.7
    d._on_imu(serialize_message(imu))
    R, gyro = put[2][2]
    assert put[2][:2] == ('imu', T) and np.allclose(gyro, [0, 0, 0.7])
    assert math.isclose(math.atan2(R[1, 0], R[0, 0]), 0.2, abs_tol=1e-12)
    assert not warnings
    del put[:]
    d._on_js(_js(d.robot, nan=True))
    d._on_js(_js(d.robot, unknown=True))
    d._on_js(_big_endian(_js(d.robot)))
    d._on_wrench('wr', '/ft/r_foot/wrench', _wrench(math.inf))
    d._on_wrench('wr', '/ft/r_foot/wrench', _wrench()[:30])
    imu.orientation.x = math.nan
    d._on_imu(serialize_message(imu))
    d._on_imu(b'\x00\x01\x00\x00' + bytes(8))
    assert put == []                                   # nothing reached the tick
    assert len(warnings) == 7, warnings
    assert any('no_such_joint' in w for w in warnings)
    assert sum('/ft/r_foot/wrench' in w for w in warnings) == 2
    assert sum('/imu/data' in w for w in warnings) == 2


def test_wbc_reads_joint_states_and_com_command_raw_and_refuses_bad_samples(nodes):
    w, put, warnings = nodes(wbc_mod, 'WbcNode')
    enc = PointEncoder(CMD_NAMES)
    tf = np.tile([0.0, 0.0, 0.52, 0.0, 0.0, 0.0, 1.0], (len(CMD_NAMES), 1))
    tf[CMD_NAMES.index('com'), :3] = [0.01, -0.02, 0.52]
    vel = np.zeros((len(CMD_NAMES), 6))
    vel[CMD_NAMES.index('com'), :3] = [0.3, 0.0, 0.0]
    w._on_js(_js(w.robot))
    w._on_cmd(enc.encode(T, tf, vel))
    assert [(k, t) for k, t, _ in put] == [('js', T), ('cmd', T)]
    x, xd, p_base, q_base = put[1][2]
    assert np.allclose(x, [0.01, -0.02, 0.52]) and np.allclose(xd, [0.3, 0, 0]) and np.allclose(q_base, [0, 0, 0, 1])
    # another name order goes through the general decoder, with the same values
    names = list(reversed(CMD_NAMES))
    w._on_cmd(PointEncoder(names).encode(T, tf[::-1], vel[::-1]))
    assert np.allclose(put[2][2][0], x) and np.allclose(put[2][2][1], xd)
    assert not warnings
    del put[:]
    tf[CMD_NAMES.index('com'), 0] = math.nan
    w._on_cmd(enc.encode(T, tf, vel))
    w._on_cmd(b'\x00\x01\x00\x00' + bytes(10))
    w._on_js(_js(w.robot, nan=True))
    assert put == [] and len(warnings) == 3, warnings
