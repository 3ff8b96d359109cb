"""rclpy (Fast CDR) serialized bytes as the recorder stores them: what rosbags and mcap_ros2 read.

For every contract type (plus visualization_msgs/msg/MarkerArray and, for a nested 8-byte
sequence, trajectory_msgs/msg/JointTrajectory) rclpy messages are filled generically by
introspection (all sequences empty, all non-empty, alternately empty/non-empty; string lengths
varied so that fields fall on both 8-byte phases), serialized with
``rclpy.serialization.serialize_message`` and decoded by rosbags' Jazzy typestore and by
mcap_ros2.  Decoded values must equal the values put in, field by field, floats exactly.

Raw Fast CDR bytes: rosbags may refuse them ("CDR message size mismatch": uninitialized bytes
after the message when a sequence of 8-byte primitives is empty), but nobody may misread them.
After ``dcm_walking.bag.cdr.make_cdr_normalizer`` every case decodes in both readers, and the
normalizer is the identity (the same object) for types without a sequence of 8-byte primitives.
"""
import importlib
import os
import sys

import numpy as np
import pytest
import yaml

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

from rosidl_parser import definition as idl  # noqa: E402  (comes with rclpy)

from mcap.records import Schema  # noqa: E402
from mcap_ros2.decoder import DecoderFactory  # noqa: E402
from rosbags.serde import SerdeError  # noqa: E402
from rosbags.typesys import Stores, get_typestore  # noqa: E402

from dcm_walking.bag import cdr  # noqa: E402

from dcm_walking.ros import serialize as serialize_message  # noqa: E402  (rclpy's)

with open(os.path.join(ROOT, 'msgs_spec', 'contract.yaml'), encoding='utf-8') as _f:
    CONTRACT_TYPES = sorted({t['type'] for t in yaml.safe_load(_f)['topics'].values()})
EXTRA_TYPES = ['visualization_msgs/msg/MarkerArray',   # to be added to the contract
               'trajectory_msgs/msg/JointTrajectory']  # 8-byte sequences nested in a sequence
TYPES = CONTRACT_TYPES + [t for t in EXTRA_TYPES if t not in CONTRACT_TYPES]
MODES = ['empty', 'full', 'mixed0', 'mixed1']  # sequences: none / all / every other one filled
SALTS = range(4)                               # string lengths shift the alignment phase
CASES = ['%s-%d' % (m, s) for m in MODES for s in SALTS]

TS = get_typestore(Stores.ROS2_JAZZY)
_DECODERS = {}


# --------------------------------------------------------------------------- message building
def _rclpy_class(type_name):
    pkg, _, name = type_name.split('/')
    try:
        mod = importlib.import_module(pkg + '.msg')
    except ImportError as exc:
        if pkg == 'tf2_msgs':
            pytest.skip('tf2_msgs is not importable in this rclpy install (%s): it is not on the '
                        'package index (docs/design.md, "rclpy and the ROS 2 wheels"). TFMessage has no sequence of '
                        '8-byte primitives, see test_classification.' % exc)
        raise
    return getattr(mod, name)


def _nested_class(t):
    return getattr(importlib.import_module('.'.join(t.namespaces)), t.name)


class _Filler:
    """Deterministic, non-trivial values; sequence emptiness chosen by the mode."""

    def __init__(self, mode, salt):
        self.mode, self.salt, self.k, self.nseq = mode, salt, 0, 0

    def _next(self):
        self.k += 1
        return self.k

    def scalar(self, t):
        k = self._next()
        if isinstance(t, (idl.UnboundedString, idl.BoundedString,
                          idl.UnboundedWString, idl.BoundedWString)):
            n = (k + self.salt) % 6  # 0..5 characters: both alignment phases, empty strings too
            s = ''.join(chr(ord('a') + (k + i) % 26) for i in range(n))
            if isinstance(t, (idl.BoundedString, idl.BoundedWString)):
                s = s[:t.maximum_size]
            return s
        n = t.typename
        if n == 'boolean':
            return k % 2 == 1
        if n == 'octet':
            return bytes([(17 * k + self.salt) % 256])
        if n == 'char':
            return chr(ord('A') + k % 26)
        if n == 'float':
            return float(np.float32(k * 1.37 + 0.001 * self.salt - 50.0))
        if n in ('double', 'long double'):
            return k * 0.1234567890123 - 7.0 / 3.0 + 1e-9 * self.salt
        if n.startswith('uint'):
            bits = int(n[4:])
            return (k * 2654435761 + self.salt) % (2 ** bits)
        if n.startswith('int'):
            bits = int(n[3:])
            return (k * 40503 + self.salt) % (2 ** (bits - 1)) - (2 ** (bits - 2))
        raise NotImplementedError(n)

    def value(self, t, depth):
        if isinstance(t, idl.NamespacedType):
            return self.message(_nested_class(t), depth + 1)
        if isinstance(t, idl.Array):
            return self.elements(t.value_type, t.size, depth)
        if isinstance(t, idl.AbstractSequence):
            self.nseq += 1
            if self.mode == 'empty':
                n = 0
            elif self.mode == 'full':
                n = 1 + (self.salt + self.nseq) % 3 if depth < 2 else 1 + self.nseq % 2
            else:
                filled = (self.nseq + (self.mode == 'mixed1')) % 2 == 0
                n = (1 + (self.salt + self.nseq) % 3) if filled else 0
            if isinstance(t, idl.BoundedSequence):
                n = min(n, t.maximum_size)
            return self.elements(t.value_type, n, depth)
        return self.scalar(t)

    def elements(self, vt, n, depth):
        if isinstance(vt, idl.NamespacedType):
            return [self.message(_nested_class(vt), depth + 1) for _ in range(n)]
        return [self.scalar(vt) for _ in range(n)]

    def message(self, cls, depth=0):
        m = cls()
        for name, t in zip(cls.get_fields_and_field_types(), cls.SLOT_TYPES):
            setattr(m, name, self.value(t, depth))
        return m


def build(type_name, case):
    mode, salt = case.rsplit('-', 1)
    return _Filler(mode, int(salt)).message(_rclpy_class(type_name))


# --------------------------------------------------------------------------- comparison
def _plain(v, t):
    n = t.typename
    if n == 'octet':  # rosbags reads ROS 2 `byte` as a signed int8: compare the byte itself
        return v[0] if isinstance(v, (bytes, bytearray)) else int(v) & 0xff
    if n == 'char':
        return ord(v) if isinstance(v, str) else int(v)
    if n == 'boolean':
        return bool(v)
    if n in ('float', 'double', 'long double'):
        return float(v)
    return int(v)


def compare(expected, got, path, errors):
    """Field-by-field equality of an rclpy message and a decoded one (rosbags / mcap_ros2)."""
    cls = type(expected)
    for name, t in zip(cls.get_fields_and_field_types(), cls.SLOT_TYPES):
        p = '%s.%s' % (path, name) if path else name
        e = getattr(expected, name)
        try:
            g = getattr(got, name)
        except AttributeError:
            errors.append('%s: missing' % p)
            continue
        if isinstance(t, idl.NamespacedType):
            compare(e, g, p, errors)
        elif isinstance(t, idl.AbstractNestedType):
            vt = t.value_type
            e, g = list(e), list(g)
            if len(e) != len(g):
                errors.append('%s: %d elements, decoded %d' % (p, len(e), len(g)))
            elif isinstance(vt, idl.NamespacedType):
                for i, (ei, gi) in enumerate(zip(e, g)):
                    compare(ei, gi, '%s[%d]' % (p, i), errors)
            elif isinstance(vt, idl.BasicType):
                ep, gp = [_plain(x, vt) for x in e], [_plain(x, vt) for x in g]
                if ep != gp:
                    errors.append('%s: %r != decoded %r' % (p, ep, gp))
            elif e != g:
                errors.append('%s: %r != decoded %r' % (p, e, g))
        elif isinstance(t, idl.BasicType):
            if _plain(e, t) != _plain(g, t):
                errors.append('%s: %r != decoded %r' % (p, e, g))
        elif e != g:  # strings
            errors.append('%s: %r != decoded %r' % (p, e, g))
    return errors


def mcap_decoder(type_name):
    if type_name not in _DECODERS:
        text, _ = TS.generate_msgdef(type_name, ros_version=2)  # what the bag's schema holds
        schema = Schema(id=1, name=type_name, encoding='ros2msg', data=text.encode())
        _DECODERS[type_name] = DecoderFactory().decoder_for('cdr', schema)
    return _DECODERS[type_name]


def rosbags_outcome(data, type_name, msg):
    """'ok' | 'refused: ...' | 'MISREAD: ...' for rosbags' deserialize_cdr."""
    try:
        back = TS.deserialize_cdr(data, type_name)
    except SerdeError as exc:
        return 'refused: %s' % exc
    errors = compare(msg, back, '', [])
    return 'MISREAD: %s' % '; '.join(errors[:3]) if errors else 'ok'


def mcap_outcome(data, type_name, msg):
    try:
        back = mcap_decoder(type_name)(bytes(data))
    except Exception as exc:  # noqa: BLE001
        return 'refused: %r' % exc
    errors = compare(msg, back, '', [])
    return 'MISREAD: %s' % '; '.join(errors[:3]) if errors else 'ok'


# --------------------------------------------------------------------------- tests
RAW_RESULTS = {}  # (type, case) -> (rosbags outcome, mcap_ros2 outcome, raw length)


def check_case(type_name, case, failures):
    msg = build(type_name, case)
    raw = serialize_message(msg)
    where = '%s %s' % (type_name, case)
    # (1) raw Fast CDR bytes: rosbags may refuse them (8-byte-sequence types only), nobody misreads
    rb, mc = rosbags_outcome(raw, type_name, msg), mcap_outcome(raw, type_name, msg)
    RAW_RESULTS[(type_name, case)] = (rb, mc, len(raw))
    if rb.startswith('MISREAD') or (rb != 'ok' and not (
            'size mismatch' in rb and cdr.needs_normalization(type_name))):
        failures.append('%s raw, rosbags: %s' % (where, rb))
    if mc != 'ok':
        failures.append('%s raw, mcap_ros2: %s' % (where, mc))
    # (2) after the normalizer: both readers read the values put in
    norm = cdr.make_cdr_normalizer(type_name)
    out = norm(raw)
    if not cdr.needs_normalization(type_name) and out is not raw:
        failures.append('%s: normalizer is not the identity' % where)
    if raw[:len(out)] != out:
        failures.append('%s: normalizer changed more than the tail' % where)
    if norm(out) is not out:
        failures.append('%s: normalizer copies clean bytes' % where)
    for reader, outcome in (('rosbags', rosbags_outcome(out, type_name, msg)),
                            ('mcap_ros2', mcap_outcome(out, type_name, msg))):
        if outcome != 'ok':
            failures.append('%s normalized, %s: %s' % (where, reader, outcome))
            return
    # exactly the length rosbags itself serializes these values to
    ref = TS.serialize_cdr(TS.deserialize_cdr(out, type_name), type_name)
    if not len(out) == len(ref) == cdr.cdr_message_size(raw, type_name):
        failures.append('%s: normalized %d bytes, rosbags %d' % (where, len(out), len(ref)))


@pytest.mark.parametrize('type_name', TYPES)
def test_fastcdr_bytes_raw_and_normalized(type_name):
    """Raw: refused at most, never misread. Normalized: rosbags and mcap_ros2 read every case."""
    failures = []
    for case in CASES:
        check_case(type_name, case, failures)
    assert not failures, '\n'.join(failures)


def test_raw_failures_summary():
    """The raw failures are the empty-8-byte-sequence cases only (JointState reproduces them)."""
    for t in TYPES:  # when run on its own (or the per-type tests were deselected)
        for c in CASES:
            if (t, c) not in RAW_RESULTS:
                try:
                    m = build(t, c)
                except pytest.skip.Exception:
                    continue
                raw = serialize_message(m)
                RAW_RESULTS[(t, c)] = (rosbags_outcome(raw, t, m), mcap_outcome(raw, t, m),
                                       len(raw))
    refused = sorted(k for k, v in RAW_RESULTS.items() if v[0] != 'ok')
    lines = ['%s %s: rosbags %s; mcap_ros2 %s (%d bytes)' % (t, c, *RAW_RESULTS[(t, c)])
             for t, c in refused]
    print('\nraw Fast CDR bytes refused by rosbags: %d of %d cases\n  %s' % (
        len(refused), len(RAW_RESULTS), '\n  '.join(lines)))
    assert all(cdr.needs_normalization(t) for t, _ in refused)
    assert not any(v[0].startswith('MISREAD') or v[1] != 'ok' for v in RAW_RESULTS.values())
    # Reproduction of the problem the normalizer exists for (rclpy 7.1.6 / Fast CDR 2):
    assert ('sensor_msgs/msg/JointState', 'empty-0') in refused


def test_classification():
    needing = ['sensor_msgs/msg/JointState', 'trajectory_msgs/msg/JointTrajectory']
    identity = ['trajectory_msgs/msg/MultiDOFJointTrajectory',
                'diagnostic_msgs/msg/DiagnosticArray', 'visualization_msgs/msg/MarkerArray',
                'tf2_msgs/msg/TFMessage', 'nav_msgs/msg/Path', 'nav_msgs/msg/Odometry',
                'sensor_msgs/msg/Imu', 'geometry_msgs/msg/WrenchStamped', 'std_msgs/msg/String',
                'rosgraph_msgs/msg/Clock']
    assert cdr.eight_byte_sequence_fields('sensor_msgs/msg/JointState') == [
        'position', 'velocity', 'effort']
    assert 'points[].positions' in cdr.eight_byte_sequence_fields(
        'trajectory_msgs/msg/JointTrajectory')
    for t in needing + identity + TYPES:
        n = cdr.make_cdr_normalizer(t)
        assert n.needs_normalization == cdr.needs_normalization(t) == (t in needing or (
            t not in identity and bool(cdr.eight_byte_sequence_fields(t)))), t
        if not n.needs_normalization:
            data = b'\x00\x01\x00\x00' + bytes(64)
            assert n(data) is data
    with pytest.raises(KeyError):
        cdr.make_cdr_normalizer('nope_msgs/msg/Nope')
    assert cdr.make_cdr_normalizer('nope_msgs/msg/Nope', unknown='identity')(b'x') == b'x'


def test_damaged_data_is_kept():
    from sensor_msgs.msg import JointState
    norm = cdr.make_cdr_normalizer('sensor_msgs/msg/JointState')
    raw = serialize_message(JointState(name=['a', 'b'], position=[1.0, 2.0]))
    for bad in (raw[:17], b'', b'\x00\x01', b'\x07\x07\x00\x00' + raw[4:], raw[:4] + b'\xff' * 40):
        assert norm(bad) is bad
    with pytest.raises(SerdeError):
        cdr.cdr_message_size(raw[:17], 'sensor_msgs/msg/JointState')


def test_big_endian_and_lenient_reader():
    from sensor_msgs.msg import JointState
    t = 'sensor_msgs/msg/JointState'
    msg = JointState(name=['a'], position=[], velocity=[0.5], effort=[])
    msg.header.frame_id = 'base'
    raw = serialize_message(msg)
    assert compare(msg, cdr.deserialize_cdr_lenient(raw, t), '', []) == []
    be = bytes(TS.serialize_cdr(cdr.deserialize_cdr_lenient(raw, t), t, little_endian=False))
    assert cdr.normalize_cdr(be + bytes(8), t) == be
    assert cdr.normalize_cdr(be, t) is be
