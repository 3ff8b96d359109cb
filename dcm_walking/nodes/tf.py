"""/tf as CDR bytes, without tf2_msgs.

tf2_msgs is not on the package index, so rclpy may have no TFMessage class. The bytes are built
with rosbags' Jazzy typestore (which has tf2_msgs), so the same code serves the bridge's live
/tf (published raw where `tf2_msgs` is importable) and the recorder, which writes /tf into every
bag from the /joint_states and /ground_truth/odom it records (see docs/design.md, "/tf").
"""
from __future__ import annotations

import functools

import numpy as np

from dcm_walking.nodes.common import NS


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
    """tf2_msgs/msg/TFMessage CDR: one transform parent -> link per (name, p, q_xyzw)."""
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


def q_from_state(robot, names, positions, p_world_base, q_world_base_xyzw) -> np.ndarray:
    """pinocchio q = [p, quat xyzw, s] from a JointState (any order, by name) and a base pose."""
    s = robot.s_from_named(names, positions, robot.neutral_s())
    return np.concatenate([np.asarray(p_world_base, float), np.asarray(q_world_base_xyzw, float), s])
