"""Type information from rosbags' ROS 2 Jazzy typestore (no middleware import here)."""
from __future__ import annotations

import functools

__all__ = ['typestore', 'dds_type_name', 'type_hash', 'closure']


@functools.lru_cache(maxsize=1)
def typestore():
    from rosbags.typesys import Stores, get_typestore
    return get_typestore(Stores.ROS2_JAZZY)


def dds_type_name(type_name: str) -> str:
    """'sensor_msgs/msg/JointState' -> 'sensor_msgs::msg::dds_::JointState_'."""
    pkg, kind, name = type_name.split('/')
    return f'{pkg}::{kind}::dds_::{name}_'


@functools.lru_cache(maxsize=None)
def type_hash(type_name: str) -> str:
    """RIHS01 type hash (as ROS 2 Jazzy computes it)."""
    return typestore().hash_rihs01(type_name)


def closure(type_names) -> list:
    """All message types reachable from `type_names` (including them), sorted."""
    ts = typestore()
    seen = set()

    def walk(t):
        if t in seen:
            return
        seen.add(t)
        for _, (nt, desc) in ts.fielddefs[t][1]:
            n = int(nt)
            if n == 2:
                walk(desc)
            elif n in (3, 4) and int(desc[0][0]) == 2:
                walk(desc[0][1])
    for t in type_names:
        walk(t)
    return sorted(seen)
