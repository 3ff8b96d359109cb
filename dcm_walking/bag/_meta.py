"""rosbag2 metadata helpers: QoS profiles and metadata.yaml (rosbag2 version 9, as Jazzy writes).

Pure Python (PyYAML), no ROS import.
"""
from __future__ import annotations

import functools
import os
from typing import Any, Iterable, Mapping

import yaml

from dcm_walking.contract import safe_dump, safe_load

ROSBAG2_VERSION = 9
STORAGE_IDENTIFIER = 'mcap'
ROS_DISTRO = 'jazzy'

# RMW_DURATION_INFINITE as rosbag2 (Jazzy) serializes it: {sec: 9223372036, nsec: 854775807}.
INFINITE = {'sec': 9223372036, 'nsec': 854775807}

_HISTORY = {'keep_last', 'keep_all', 'system_default', 'unknown'}
_RELIABILITY = {'reliable', 'best_effort', 'system_default', 'best_available', 'unknown'}
_DURABILITY = {'volatile', 'transient_local', 'system_default', 'best_available', 'unknown'}
_LIVELINESS = {'automatic', 'manual_by_topic', 'system_default', 'best_available', 'unknown'}


def _get(obj: Any, key: str, default: Any = None) -> Any:
    if isinstance(obj, Mapping):
        return obj.get(key, default)
    return getattr(obj, key, default)


def _duration(v: Any) -> dict:
    if v is None:
        return dict(INFINITE)
    if isinstance(v, Mapping):
        return {'sec': int(v.get('sec', 0)), 'nsec': int(v.get('nsec', 0))}
    raise TypeError('QoS duration must be {sec, nsec}, got %r' % (v,))


def _enum(value: Any, allowed: set, what: str) -> str:
    s = str(getattr(value, 'name', value)).lower()
    if s not in allowed:
        raise ValueError('unknown QoS %s %r (expected one of %s)' % (what, value, sorted(allowed)))
    return s


def qos_profile(q: Any) -> dict:
    """One rosbag2 v9 QoS dict from a contract-style profile.

    `q` is a mapping or object with reliability, durability, history, depth (the contract's
    `qos_profiles` entries, or `dcm_walking.contract.QosSpec`), optionally deadline, lifespan,
    liveliness, liveliness_lease_duration ({sec, nsec}) and avoid_ros_namespace_conventions.
    """
    return {
        'history': _enum(_get(q, 'history', 'keep_last'), _HISTORY, 'history'),
        'depth': int(_get(q, 'depth', 10)),
        'reliability': _enum(_get(q, 'reliability', 'reliable'), _RELIABILITY, 'reliability'),
        'durability': _enum(_get(q, 'durability', 'volatile'), _DURABILITY, 'durability'),
        'deadline': _duration(_get(q, 'deadline')),
        'lifespan': _duration(_get(q, 'lifespan')),
        'liveliness': _enum(_get(q, 'liveliness', 'automatic'), _LIVELINESS, 'liveliness'),
        'liveliness_lease_duration': _duration(_get(q, 'liveliness_lease_duration')),
        'avoid_ros_namespace_conventions': bool(_get(q, 'avoid_ros_namespace_conventions', False)),
    }


def qos_profiles(q: Any) -> list:
    """Normalize what add_topic accepts into a list of rosbag2 v9 QoS dicts.

    Accepts: None (-> rosbag2 default: reliable, volatile, keep_last 10), one profile
    (mapping/object, see qos_profile), a list of profiles, or a YAML string as stored in
    MCAP channel metadata `offered_qos_profiles`.
    """
    if q is None:
        return [qos_profile({})]
    if isinstance(q, str):
        loaded = safe_load(q) if q.strip() else []
        return [qos_profile(x) for x in (loaded or [])]
    if isinstance(q, (list, tuple)):
        return [qos_profile(x) for x in q]
    return [qos_profile(q)]


def dump_qos_yaml(profiles: list) -> str:
    """The `offered_qos_profiles` string of MCAP channel metadata (a YAML block sequence)."""
    if not profiles:
        return ''
    return safe_dump(profiles, default_flow_style=False, sort_keys=False).rstrip('\n')


def build_metadata(*, relative_file: str, topics: Iterable[dict], counts: Mapping[str, int],
                   start_ns: int | None, end_ns: int | None,
                   custom_data: Mapping[str, str] | None = None) -> dict:
    """The metadata.yaml document (rosbag2 v9).

    topics: dicts with name, type, qos (list of v9 QoS dicts), hash (RIHS01 string or '').
    """
    total = int(sum(counts.values()))
    start = int(start_ns) if (start_ns is not None and total) else 0
    duration = int(max(0, (end_ns or 0) - (start_ns or 0))) if total else 0
    info = {
        'version': ROSBAG2_VERSION,
        'storage_identifier': STORAGE_IDENTIFIER,
        'duration': {'nanoseconds': duration},
        'starting_time': {'nanoseconds_since_epoch': start},
        'message_count': total,
        'topics_with_message_count': [
            {
                'topic_metadata': {
                    'name': t['name'],
                    'type': t['type'],
                    'serialization_format': 'cdr',
                    'offered_qos_profiles': list(t['qos']),
                    'type_description_hash': t.get('hash') or '',
                },
                'message_count': int(counts.get(t['name'], 0)),
            }
            for t in topics
        ],
        # Per-chunk compression is MCAP storage-level: rosbag2 records no bag-level compression.
        'compression_format': '',
        'compression_mode': '',
        'relative_file_paths': [relative_file],
        'files': [{
            'path': relative_file,
            'starting_time': {'nanoseconds_since_epoch': start},
            'duration': {'nanoseconds': duration},
            'message_count': total,
        }],
        'custom_data': dict(custom_data) if custom_data else None,
        'ros_distro': ROS_DISTRO,
    }
    return {'rosbag2_bagfile_information': info}


def dump_metadata(doc: dict) -> str:
    return safe_dump(doc, default_flow_style=False, sort_keys=False)


def write_metadata_atomic(bag_dir: str, doc: dict, *, fsync: bool = True) -> None:
    """Write bag_dir/metadata.yaml via a temp file + rename (never a half-written metadata.yaml)."""
    path = os.path.join(bag_dir, 'metadata.yaml')
    tmp = path + '.tmp'
    text = dump_metadata(doc)
    with open(tmp, 'w', encoding='utf-8') as f:
        f.write(text)
        f.flush()
        if fsync:
            os.fsync(f.fileno())
    os.replace(tmp, path)
    if fsync:
        try:
            dfd = os.open(bag_dir, os.O_RDONLY)
            try:
                os.fsync(dfd)
            finally:
                os.close(dfd)
        except OSError:  # pragma: no cover (e.g. platforms without directory fsync)
            pass


def read_metadata(bag_dir: str) -> dict | None:
    path = os.path.join(bag_dir, 'metadata.yaml')
    if not os.path.isfile(path):
        return None
    try:
        with open(path, encoding='utf-8') as f:
            doc = safe_load(f)
        return doc.get('rosbag2_bagfile_information') if isinstance(doc, dict) else None
    except (OSError, yaml.YAMLError):
        return None


@functools.lru_cache(maxsize=1)
def typestore():
    """rosbags' ROS 2 Jazzy typestore (created once)."""
    from rosbags.typesys import Stores, get_typestore
    return get_typestore(Stores.ROS2_JAZZY)


def msgdef_for(msgtype: str) -> tuple[str, str]:
    """(full concatenated ros2msg definition, RIHS01 hash) of a Jazzy type, as ros2 bag stores it."""
    ts = typestore()
    if msgtype not in ts.types:
        raise KeyError('message type %r is not in the rosbags ROS2_JAZZY typestore; pass msgdef=' %
                       msgtype)
    text, _ = ts.generate_msgdef(msgtype, ros_version=2)
    return text, ts.hash_rihs01(msgtype)
