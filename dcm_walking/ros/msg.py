"""Message classes: ``from dcm_walking.ros.msg import JointState, Header, ...``.

Any message of std_msgs, builtin_interfaces, geometry_msgs, sensor_msgs, nav_msgs,
trajectory_msgs, tf2_msgs, rosgraph_msgs and diagnostic_msgs is available by its short name
(looked up in that package order). With the rclpy backend these are the real rclpy classes;
with the DDS backend they are cyclonedds IdlStruct classes generated from rosbags' Jazzy
typestore (see _msggen.py). `get_message('pkg/msg/Name')` works for any type.
"""
from __future__ import annotations

from dcm_walking.ros import BACKEND, get_message

PACKAGES = ('std_msgs', 'builtin_interfaces', 'geometry_msgs', 'sensor_msgs', 'nav_msgs',
            'trajectory_msgs', 'tf2_msgs', 'rosgraph_msgs', 'diagnostic_msgs')

# Names used by the contract (and their nested types); importable with `import *`.
__all__ = ['Clock', 'DiagnosticArray', 'DiagnosticStatus', 'Duration', 'Header', 'Imu',
           'JointState', 'KeyValue', 'MultiDOFJointTrajectory', 'MultiDOFJointTrajectoryPoint',
           'Odometry', 'Path', 'Point', 'Pose', 'PoseStamped', 'PoseWithCovariance', 'Quaternion',
           'String', 'TFMessage', 'Time', 'Transform', 'TransformStamped', 'Twist', 'TwistStamped',
           'TwistWithCovariance', 'Vector3', 'Wrench', 'WrenchStamped', 'get_message', 'full_name']


def _short_index():
    from dcm_walking.ros import _types
    idx = {}
    for t in sorted(_types.typestore().fielddefs, key=lambda t: (PACKAGES.index(t.split('/')[0])
                                                                    if t.split('/')[0] in PACKAGES else 99, t)):
        pkg, kind, name = t.split('/')
        if pkg in PACKAGES and kind == 'msg':
            idx.setdefault(name, t)
    return idx


_INDEX = None


def full_name(short: str) -> str:
    """'JointState' -> 'sensor_msgs/msg/JointState'."""
    global _INDEX
    if _INDEX is None:
        _INDEX = _short_index()
    return _INDEX[short]


def __getattr__(name):
    if name.startswith('__'):
        raise AttributeError(name)
    try:
        t = full_name(name)
    except KeyError:
        raise AttributeError(f'dcm_walking.ros.msg has no message {name!r}') from None
    cls = get_message(t)
    globals()[name] = cls
    return cls


def __dir__():
    return sorted(set(globals()) | set(__all__))


if BACKEND == 'dds':  # generate the contract's types now, so errors show at import
    for _n in __all__[:-2]:
        __getattr__(_n)
