"""Make rclpy's (Fast CDR) serialized bytes readable by every bag reader.

Why: rmw_fastrtps sizes a serialized message with the generated ``get_serialized_size`` code,
which adds the 8-byte alignment of a sequence of 8-byte primitives (float64/int64/uint64) even
when the sequence is EMPTY, while Fast CDR itself (correctly) writes no alignment for zero
elements.  ``rclpy.serialization.serialize_message`` (rmw_serialize) reports the *estimated*
length, so its output ends with 4*k uninitialized bytes after the real message (JointState with
``effort=[]``: 100 bytes against 96).  The layout of the message itself is identical to rosbags'
(no field is shifted); only the tail is extra.  rosbags' ``deserialize_cdr`` rejects more than 3
trailing bytes ("CDR message size mismatch"); mcap_ros2 / Foxglove ignore them.

Messages published as message objects travel with their exact length (Fast DDS sets the payload
length from the serializer), but bytes from ``serialize_message`` published with
``publish(bytes)`` keep the tail on the wire, and a ``raw=True`` subscriber (the recorder)
receives it as is.

``make_cdr_normalizer(type_name)`` returns what the recorder applies to each raw message before
writing it: the identity (same object, zero copy) for types that contain no sequence of 8-byte
primitives anywhere (their size estimate is exact), and otherwise a function that measures the
message with rosbags' generated CDR walker (``getsize_cdr_to_ros1``: no Python objects are built)
and cuts the extra tail (a copy only when there is one).

No ROS import: rosbags only.
"""
from __future__ import annotations

import functools
import struct
from typing import Callable, Union

from rosbags.interfaces import Nodetype
from rosbags.serde import SerdeError

Buffer = Union[bytes, bytearray, memoryview]

EIGHT_BYTE_PRIMITIVES = frozenset({'float64', 'int64', 'uint64', 'double'})

__all__ = ['EIGHT_BYTE_PRIMITIVES', 'cdr_message_size', 'deserialize_cdr_lenient',
           'eight_byte_sequence_fields', 'make_cdr_normalizer', 'needs_normalization',
           'normalize_cdr']


@functools.lru_cache(maxsize=1)
def _jazzy():
    from rosbags.typesys import Stores, get_typestore
    return get_typestore(Stores.ROS2_JAZZY)


def _store(typestore):
    return _jazzy() if typestore is None else typestore


def eight_byte_sequence_fields(type_name: str, typestore=None) -> list[str]:
    """Paths of every (bounded or unbounded) sequence of 8-byte primitives reachable in a type.

    E.g. ``['position', 'velocity', 'effort']`` for sensor_msgs/msg/JointState,
    ``['points[].positions', ...]`` for trajectory_msgs/msg/JointTrajectory, ``[]`` for
    trajectory_msgs/msg/MultiDOFJointTrajectory.  Raises KeyError for a type unknown to the
    typestore.  Fixed-size arrays (e.g. covariance float64[9]) never count: they are never empty.
    """
    ts = _store(typestore)
    return list(_paths(ts, type_name, frozenset()))


def _paths(ts, type_name, seen):
    if type_name in seen:  # recursive types cannot occur in ROS 2 IDL; guard anyway
        return
    seen = seen | {type_name}
    for fname, (nodetype, desc) in ts.fielddefs[type_name][1]:
        if nodetype == Nodetype.NAME:
            for p in _paths(ts, desc, seen):
                yield '%s.%s' % (fname, p)
        elif nodetype in (Nodetype.ARRAY, Nodetype.SEQUENCE):
            (subtype, subdesc), _n = desc
            if subtype == Nodetype.BASE:
                if nodetype == Nodetype.SEQUENCE and subdesc[0] in EIGHT_BYTE_PRIMITIVES:
                    yield fname
            elif subtype == Nodetype.NAME:
                for p in _paths(ts, subdesc, seen):
                    yield '%s[].%s' % (fname, p)


def needs_normalization(type_name: str, typestore=None) -> bool:
    """True when rclpy's serialized bytes of this type can carry extra trailing bytes."""
    return bool(eight_byte_sequence_fields(type_name, typestore))


def cdr_message_size(data: Buffer, type_name: str, typestore=None) -> int:
    """Bytes the CDR message really occupies (4-byte encapsulation header included).

    Walks the data with rosbags' generated walker (little endian; big endian falls back to a
    rosbags deserialization).  Raises SerdeError when the data does not hold a whole message.
    """
    ts = _store(typestore)
    return _size(ts, ts.get_msgdef(type_name), data)


def _size(ts, msgdef, data) -> int:
    n = len(data)
    if n < 4:
        raise SerdeError('CDR message shorter than its encapsulation header')
    kind = bytes(data[:2])
    try:
        if kind == b'\x00\x01':
            ipos, _ = msgdef.getsize_cdr_to_ros1(memoryview(data)[4:], 0, None, 0, ts)
        elif kind == b'\x00\x00':
            _, ipos = msgdef.deserialize_cdr_be(memoryview(data)[4:], 0, msgdef.cls, ts)
        else:
            raise SerdeError('unsupported CDR encapsulation %s' % kind.hex())
    except (struct.error, ValueError, IndexError, UnicodeDecodeError) as exc:
        raise SerdeError('cannot walk %s: %s' % (msgdef.name, exc)) from exc
    size = ipos + 4
    if size > n:
        raise SerdeError('CDR message of %s cut short (%d of %d bytes)' % (msgdef.name, n, size))
    return size


def _identity(data):
    return data


def make_cdr_normalizer(type_name: str, typestore=None, *, unknown: str = 'raise'
                        ) -> Callable[[Buffer], Buffer]:
    """A function ``f(raw_cdr) -> cdr`` for messages of ``type_name``, to apply before writing.

    * Types without a sequence of 8-byte primitives: ``f`` is the identity (returns its argument,
      the same object).
    * Other types: ``f`` returns its argument itself when it carries at most 3 trailing bytes
      (what rosbags accepts), else ``data[:size]``, the message without the extra tail.  Data that
      cannot be walked (damaged, cut short, wrong type) is returned unchanged: a recorder never
      loses a message because of this function.

    ``typestore``: a rosbags typestore (default: ROS2_JAZZY) that knows ``type_name``.
    ``unknown``: 'raise' (KeyError) or 'identity' for a type the typestore does not know.
    ``f.needs_normalization`` tells which of the two cases it is.
    """
    ts = _store(typestore)
    if type_name not in ts.fielddefs:
        if unknown == 'identity':
            return _identity
        raise KeyError('message type %r is unknown to the typestore' % type_name)
    if not needs_normalization(type_name, ts):
        return _identity
    msgdef = ts.get_msgdef(type_name)
    walk = msgdef.getsize_cdr_to_ros1
    size_of = _size

    def normalize(data):
        n = len(data)
        try:
            if n >= 4 and data[0] == 0 and data[1] == 1:  # little endian: the fast path
                size = walk(memoryview(data)[4:], 0, None, 0, ts)[0] + 4
                if size > n:
                    return data
            else:
                size = size_of(ts, msgdef, data)
        except Exception:  # noqa: BLE001 - damaged data is kept as received
            return data
        if n - size <= 3:
            return data
        return data[:size]

    normalize.needs_normalization = True
    normalize.type_name = type_name
    return normalize


_identity.needs_normalization = False


@functools.lru_cache(maxsize=256)
def _cached_normalizer(type_name):
    return make_cdr_normalizer(type_name)


def normalize_cdr(data: Buffer, type_name: str) -> Buffer:
    """``make_cdr_normalizer(type_name)(data)`` with a cached normalizer (Jazzy typestore)."""
    return _cached_normalizer(type_name)(data)


def deserialize_cdr_lenient(data: Buffer, type_name: str, typestore=None):
    """rosbags' deserialize_cdr that ignores trailing bytes (for bags recorded without the fix)."""
    ts = _store(typestore)
    if len(data) < 4 or bytes(data[:2]) not in (b'\x00\x00', b'\x00\x01'):
        raise SerdeError('Invalid or unsupported CDR encapsulation.')
    msgdef = ts.get_msgdef(type_name)
    func = msgdef.deserialize_cdr_le if data[1] else msgdef.deserialize_cdr_be
    try:
        msg, _pos = func(memoryview(data)[4:], 0, msgdef.cls, ts)
    except (struct.error, UnicodeDecodeError, ValueError) as exc:
        raise SerdeError('Could not deserialize %r: %s' % (type_name, exc)) from exc
    return msg
