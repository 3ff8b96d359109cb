"""/tf as CDR bytes, without tf2_msgs.

tf2_msgs is not on the package index, so rclpy may have no TFMessage class. The bytes are built
with rosbags' Jazzy typestore (which has tf2_msgs), so the same code serves the bridge's live
/tf (published raw where `tf2_msgs` is importable) and the recorder, which writes /tf into every
bag from the /joint_states and /ground_truth/odom it records (see docs/design.md, "/tf").
"""
from __future__ import annotations

import functools

import numpy as np
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState

from dcm_walking.messages.common import NS, cdr_header_stamp_ns
from dcm_walking.ros import deserialize_message


@functools.lru_cache(maxsize=1)
def _typestore():
    from rosbags.typesys import Stores, get_typestore
    return get_typestore(Stores.ROS2_JAZZY)


def tf2_msgs_available() -> bool:
    """True when rclpy can create /tf endpoints (tf2_msgs is importable)."""
    try:
        import tf2_msgs.msg  # noqa: F401  (rclpy's type support for /tf)
        return True
    except ImportError:
        return False


def tf_message_cdr(t_ns: int, placements, parent: str = 'odom') -> bytes:
    """tf2_msgs/msg/TFMessage CDR: one transform parent -> link per (name, p, q_xyzw), built
    with rosbags' typestore (the reference encoding; TfEncoder is the fast one)."""
    ts = _typestore()
    T = ts.types
    stamp = T['builtin_interfaces/msg/Time'](sec=int(t_ns // NS), nanosec=int(t_ns % NS))
    V, Q = T['geometry_msgs/msg/Vector3'], T['geometry_msgs/msg/Quaternion']
    H, TS, TR = T['std_msgs/msg/Header'], T['geometry_msgs/msg/TransformStamped'], T['geometry_msgs/msg/Transform']
    tfs = [TS(header=H(stamp=stamp, frame_id=parent), child_frame_id=name,
              transform=TR(translation=V(x=float(p[0]), y=float(p[1]), z=float(p[2])),
                           rotation=Q(x=float(q[0]), y=float(q[1]), z=float(q[2]), w=float(q[3]))))
           for name, p, q in placements]
    msg = T['tf2_msgs/msg/TFMessage'](transforms=tfs)
    return bytes(ts.serialize_cdr(msg, 'tf2_msgs/msg/TFMessage'))


class TfEncoder:
    """TFMessage CDR (little endian) for a fixed list of child frames under one parent, written
    with numpy into a template: the layout depends only on the names, so the per-call cost is
    two fancy-index assignments (about 30 us for iCub's 40 links, against 3 ms through the
    typestore). Byte-identical to tf_message_cdr (test/test_tf.py)."""

    def __init__(self, names, parent: str = 'odom'):
        import struct
        self.names = tuple(names)
        buf = bytearray(b'\x00\x01\x00\x00')          # CDR_LE encapsulation
        body = bytearray()

        def align(n):
            body.extend(b'\x00' * (-len(body) % n))

        def string(x):
            align(4)
            b = x.encode() + b'\x00'
            body.extend(struct.pack('<I', len(b)) + b)
        body.extend(struct.pack('<I', len(self.names)))
        stamp_at, value_at = [], []
        for name in self.names:
            align(4)
            stamp_at.append(len(body))
            body.extend(b'\x00' * 8)
            string(parent)
            string(name)
            align(8)
            value_at.append(len(body))
            body.extend(b'\x00' * 56)
        self._template = np.frombuffer(bytes(buf + body), np.uint8).copy()
        self._stamp_idx = (4 + np.asarray(stamp_at, int)[:, None] + np.arange(8)).ravel()
        self._value_idx = (4 + np.asarray(value_at, int)[:, None] + np.arange(56)).ravel()

    def encode(self, t_ns: int, p_world_link: np.ndarray, q_world_link_xyzw: np.ndarray) -> bytes:
        """p_world_link (n, 3), q_world_link_xyzw (n, 4), rows in the order of `names`."""
        out = self._template.copy()
        stamp = np.array([t_ns // NS, t_ns % NS], '<u4').view(np.uint8)
        out[self._stamp_idx] = np.tile(stamp, len(self.names))
        vals = np.hstack([np.asarray(p_world_link, '<f8').reshape(-1, 3),
                          np.asarray(q_world_link_xyzw, '<f8').reshape(-1, 4)])
        out[self._value_idx] = np.ascontiguousarray(vals).view(np.uint8).ravel()
        return out.tobytes()


def q_from_state(robot, names, positions, p_world_base, q_world_base_xyzw) -> np.ndarray:
    """pinocchio q = [p, quat xyzw, s] from a JointState (any order, by name) and a base pose."""
    s = robot.s_from_named(names, positions, robot.neutral_s())
    return np.concatenate([np.asarray(p_world_base, float), np.asarray(q_world_base_xyzw, float), s])


class TfFromStates:
    """/tf bytes from a /joint_states and a /ground_truth/odom of the same stamp, at most every
    period_ns of sim time (stamps on the period grid, so runs are reproducible)."""

    def __init__(self, robot, period_ns: int):
        self.robot, self.period_ns = robot, period_ns
        self.encoder = TfEncoder(robot.body_names())
        self.pending = {}     # stamp -> {'js': msg, 'odom': msg}
        self.next_ns = 0

    def put(self, key, raw: bytes):
        """raw: the CDR of a /joint_states ('js') or /ground_truth/odom ('odom'); only those on
        the period grid are deserialized."""
        t = cdr_header_stamp_ns(raw)
        if t < self.next_ns:
            return None
        got = self.pending.setdefault(t, {})
        got[key] = deserialize_message(raw, JointState if key == 'js' else Odometry)
        if len(got) < 2:
            return None
        for old in [k for k in self.pending if k <= t]:
            del self.pending[old]
        self.next_ns = (t // self.period_ns + 1) * self.period_ns
        js, od = got['js'], got['odom']
        p, q = od.pose.pose.position, od.pose.pose.orientation
        names, pos = list(js.name), list(js.position)
        if len(pos) != len(names) or not np.isfinite(pos).all():
            return None
        try:
            qv = q_from_state(self.robot, names, pos, (p.x, p.y, p.z), (q.x, q.y, q.z, q.w))
        except ValueError:     # unknown joint name: the bridge's own warning says which
            return None
        return self.encoder.encode(t, *self.robot.body_poses(qv))
