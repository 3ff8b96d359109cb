"""Sample messages of the contract types, serialized with rosbags' typestore (tests, benchmarks)."""
from __future__ import annotations

import numpy as np

from ._meta import typestore

# iCub-sized joint list (the walking model drives ~ 23-32 joints).
JOINT_NAMES = ['torso_pitch', 'torso_roll', 'torso_yaw', 'neck_pitch', 'neck_roll', 'neck_yaw'] + [
    '%s_%s' % (side, j) for side in ('l', 'r') for j in (
        'shoulder_pitch', 'shoulder_roll', 'shoulder_yaw', 'elbow', 'wrist_prosup',
        'hip_pitch', 'hip_roll', 'hip_yaw', 'knee', 'ankle_pitch', 'ankle_roll')]


def _time(t_ns):
    T = typestore().types['builtin_interfaces/msg/Time']
    return T(sec=int(t_ns // 10**9), nanosec=int(t_ns % 10**9))


def _header(t_ns, frame=''):
    return typestore().types['std_msgs/msg/Header'](stamp=_time(t_ns), frame_id=frame)


def joint_state(t_ns: int, k: int = 0, n: int | None = None):
    ts = typestore()
    names = JOINT_NAMES if n is None else ['joint_%02d' % i for i in range(n)]
    m = len(names)
    x = np.arange(m, dtype=np.float64)
    return ts.types['sensor_msgs/msg/JointState'](
        header=_header(t_ns), name=list(names), position=np.sin(0.01 * k + x),
        velocity=np.cos(0.01 * k + x), effort=0.1 * x + k)


def wrench(t_ns: int, k: int = 0, frame='l_foot_ft_sensor'):
    ts = typestore()
    V = ts.types['geometry_msgs/msg/Vector3']
    return ts.types['geometry_msgs/msg/WrenchStamped'](
        header=_header(t_ns, frame),
        wrench=ts.types['geometry_msgs/msg/Wrench'](force=V(x=1.0, y=2.0, z=300.0 + k),
                                                    torque=V(x=0.1, y=0.2, z=0.3)))


def tf_message(t_ns: int, n: int = 3, frame='odom'):
    ts = typestore()
    V = ts.types['geometry_msgs/msg/Vector3']
    Q = ts.types['geometry_msgs/msg/Quaternion']
    TS = ts.types['geometry_msgs/msg/TransformStamped']
    Tr = ts.types['geometry_msgs/msg/Transform']
    return ts.types['tf2_msgs/msg/TFMessage'](transforms=[
        TS(header=_header(t_ns, frame), child_frame_id='link_%d' % i,
           transform=Tr(translation=V(x=float(i), y=0.0, z=0.5), rotation=Q(x=0.0, y=0.0, z=0.0, w=1.0)))
        for i in range(n)])


def string(text: str):
    return typestore().types['std_msgs/msg/String'](data=text)


def serialize(msg, msgtype: str) -> bytes:
    return bytes(typestore().serialize_cdr(msg, msgtype))


# (topic, type, contract-style offered QoS) used by tests / benchmarks
TOPICS = [
    ('/joint_states', 'sensor_msgs/msg/JointState',
     {'reliability': 'reliable', 'durability': 'volatile', 'history': 'keep_last', 'depth': 5}),
    ('/ft/l_foot/wrench', 'geometry_msgs/msg/WrenchStamped',
     {'reliability': 'reliable', 'durability': 'volatile', 'history': 'keep_last', 'depth': 5}),
    ('/tf', 'tf2_msgs/msg/TFMessage',
     {'reliability': 'reliable', 'durability': 'volatile', 'history': 'keep_last', 'depth': 10}),
    ('/tf_static', 'tf2_msgs/msg/TFMessage',
     {'reliability': 'reliable', 'durability': 'transient_local', 'history': 'keep_last', 'depth': 1}),
    ('/robot_description', 'std_msgs/msg/String',
     {'reliability': 'reliable', 'durability': 'transient_local', 'history': 'keep_last', 'depth': 1}),
]


def add_sample_topics(writer) -> None:
    for name, typ, qos in TOPICS:
        writer.add_topic(name, typ, qos)
