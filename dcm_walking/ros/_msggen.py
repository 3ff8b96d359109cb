"""Cyclone DDS message classes generated at import time from rosbags' ROS 2 Jazzy typestore.

Nothing here is hand-written per message: every struct comes from
``get_typestore(Stores.ROS2_JAZZY).fielddefs``. Generated classes are cyclonedds ``IdlStruct``
dataclasses named ``pkg::msg::dds_::Name_`` (the rmw_cyclonedds mangling), all *final*, so they
serialize as XCDR1 (``00 01 00 00`` header), byte for byte like ``typestore.serialize_cdr``.

Field defaults are those of rclpy: 0 / 0.0 / False / '' / [] / fixed arrays of the right
length / nested default messages. The only non-zero default in the .msg files of the packages
we use is ``geometry_msgs/Quaternion.w = 1.0`` (rosbags' fielddefs do not carry defaults, so the
table ``_MSG_DEFAULTS`` holds it).

Speed: after cyclonedds builds its serializer, two machines are swapped in (only for the classes
made here):
- sequences / arrays of numbers accept numpy arrays (packed with ``ndarray.tobytes``);
- structs made only of numbers of one alignment (Time, Vector3, Quaternion, Transform, Twist,
  Pose, Wrench, ...) are packed with one ``struct`` call instead of one call per field.
These produce the same bytes (checked against rosbags in test/test_ros_msgs.py).
"""
from __future__ import annotations

import dataclasses
import functools
import struct
import threading

from cyclonedds.idl import IdlMeta, IdlStruct
from cyclonedds.idl import types as T
from cyclonedds.idl import _machinery as M

__all__ = ['typestore', 'get_message', 'dds_type_name', 'type_name_of', 'serialize', 'deserialize',
           'type_hash', 'closure']

_BASE = {'bool': bool, 'byte': T.byte, 'char': T.uint8, 'int8': T.int8, 'uint8': T.uint8,
         'int16': T.int16, 'uint16': T.uint16, 'int32': T.int32, 'uint32': T.uint32,
         'int64': T.int64, 'uint64': T.uint64, 'float32': T.float32, 'float64': T.float64}
_ZERO = {'bool': False, 'float32': 0.0, 'float64': 0.0}
# Non-zero defaults declared in the .msg files (rosbags' fielddefs have no defaults).
_MSG_DEFAULTS = {('geometry_msgs/msg/Quaternion', 'w'): 1.0}

_NUMPY_DTYPE = {'b': '<i1', 'h': '<i2', 'i': '<i4', 'q': '<i8', 'B': '<u1', 'H': '<u2',
                'I': '<u4', 'Q': '<u8', 'f': '<f4', 'd': '<f8', '?': '?'}

_lock = threading.RLock()
_classes: dict = {}
_by_class: dict = {}


from ._types import closure, dds_type_name, type_hash, typestore  # noqa: E402,F401


# --------------------------------------------------------------------------- fast machines
def _is_numpy(value) -> bool:
    return type(value).__module__ == 'numpy'


class _SeqOfNumbers(M.PlainCdrV2SequenceOfPrimitiveMachine):
    """Same bytes as cyclonedds' machine; also accepts numpy arrays and tuples."""

    def __init__(self, base):
        self.__dict__.update(base.__dict__)
        self.dtype = _NUMPY_DTYPE[self.code]

    def serialize(self, buffer, value, serialize_kind=M.SerializeKind.DataSample,
                  key_enabled=M.KeyEnabled.InKeylist):
        n = len(value)
        assert self.max_length is None or n <= self.max_length
        buffer.align(4)
        buffer.write('I', 4, n)
        if n:
            buffer.align(self.alignment)
            if _is_numpy(value):
                import numpy as np
                buffer.write_bytes(np.ascontiguousarray(value, dtype=self.dtype).tobytes())
            else:
                buffer.write_multi(f'{n}{self.code}', self.size * n, *value)


class _ArrayOfNumbers(M.PlainCdrV2ArrayOfPrimitiveMachine):
    def __init__(self, base):
        self.__dict__.update(base.__dict__)
        self.dtype = _NUMPY_DTYPE[self.code[-1]]

    def serialize(self, buffer, value, serialize_kind=M.SerializeKind.DataSample,
                  key_enabled=M.KeyEnabled.InKeylist):
        if len(value) != self.length:
            raise ValueError(f'fixed array needs {self.length} elements, got {len(value)}')
        buffer.align(self.alignment)
        if _is_numpy(value):
            import numpy as np
            buffer.write_bytes(np.ascontiguousarray(value, dtype=self.dtype).tobytes())
        else:
            buffer.write_multi(self.code, self.size, *value)


class _FlatStruct(M.StructMachine):
    """A struct whose leaves are numbers of one alignment: one struct.pack / unpack."""

    def __init__(self, base, code, alignment, size, getter, maker):
        self.__dict__.update(base.__dict__)
        self.code, self.alignment, self.size = code, alignment, size
        self._getter, self._maker = getter, maker

    def serialize(self, buffer, value, serialize_kind=M.SerializeKind.DataSample,
                  key_enabled=M.KeyEnabled.InKeylist):
        if serialize_kind != M.SerializeKind.DataSample:
            return M.StructMachine.serialize(self, buffer, value, serialize_kind, key_enabled)
        buffer.align(self.alignment)
        buffer.write_multi(self.code, self.size, *self._getter(value))

    def deserialize(self, buffer, deserialize_kind=M.DeserializeKind.DataSample,
                    key_enabled=M.KeyEnabled.InKeylist):
        if deserialize_kind != M.DeserializeKind.DataSample:
            return M.StructMachine.deserialize(self, buffer, deserialize_kind, key_enabled)
        buffer.align(self.alignment)
        return self._maker(buffer.read_multi(self.code, self.size))


class _SeqOfFlat(M.Machine):
    """sequence<FlatStruct>: elements need no padding between them (size % alignment == 0),
    so the whole sequence is one struct.pack / unpack."""

    def __init__(self, flat: _FlatStruct, maxlen):
        self.flat, self.maxlen = flat, maxlen
        self.alignment = 4
        self.n_fields = len(flat.code)

    def serialize(self, buffer, value, serialize_kind=M.SerializeKind.DataSample,
                  key_enabled=M.KeyEnabled.InKeylist):
        n = len(value)
        assert self.maxlen is None or n <= self.maxlen
        buffer.align(4)
        buffer.write('I', 4, n)
        if n:
            f = self.flat
            buffer.align(f.alignment)
            g = f._getter
            flat = [x for v in value for x in g(v)]
            buffer.write_multi(f.code * n, f.size * n, *flat)

    def deserialize(self, buffer, deserialize_kind=M.DeserializeKind.DataSample,
                    key_enabled=M.KeyEnabled.InKeylist):
        buffer.align(4)
        n = buffer.read('I', 4)
        if not n:
            return []
        f = self.flat
        buffer.align(f.alignment)
        t = buffer.read_multi(f.code * n, f.size * n)
        k, mk = self.n_fields, f._maker
        return [mk(t[i:i + k]) for i in range(0, n * k, k)]

    def key_scan(self):
        return M.KeyScanner.infinity()

    def default_initialize(self):
        return []


def _flat_layout(type_name):
    """(codes, alignment, getter_exprs, maker_expr_builder) or None if not flat."""
    ts = typestore()
    codes, getters = [], []
    aligns = set()

    def walk(t, prefix):
        parts = []
        for fn, (nt, desc) in ts.fielddefs[t][1]:
            n = int(nt)
            if n == 1 and desc[0] in _BASE:
                code, align, _, _ = T._type_code_align_size_default_mapping[_BASE[desc[0]]]
                aligns.add(align)
                idx = len(codes)
                codes.append(code)
                getters.append(prefix + fn)
                parts.append(f'{fn!r}: t[{idx}]')
            elif n == 2:
                sub = walk(desc, prefix + fn + '.')
                if sub is None:
                    return None
                parts.append(f'{fn!r}: N(C[{desc!r}], {{{sub}}})')
            else:
                return None
        return ', '.join(parts)
    maker = walk(type_name, 'v.')
    if maker is None or len(aligns) != 1:
        return None
    return ''.join(codes), aligns.pop(), getters, maker


def _new(cls, fields):
    """Make a message without running the dataclass __init__ (all fields are given)."""
    o = object.__new__(cls)
    o.__dict__ = fields
    return o


def _speed_up(cls, type_name):
    idl = cls.__idl__
    idl.populate()
    mach = idl.v1_machine
    for member, m in list(mach.members_machines.items()):
        if isinstance(m, M.PlainCdrV2SequenceOfPrimitiveMachine) and not isinstance(m, _SeqOfNumbers):
            mach.members_machines[member] = _SeqOfNumbers(m)
        elif isinstance(m, M.PlainCdrV2ArrayOfPrimitiveMachine) and not isinstance(m, _ArrayOfNumbers):
            mach.members_machines[member] = _ArrayOfNumbers(m)
        elif type(m) is M.SequenceMachine and isinstance(m.submachine, M.InstanceMachine) \
                and not m.add_size_header:
            sub = getattr(m.submachine.type, '__idl__', None)
            if sub is not None and isinstance(sub.v1_machine, _FlatStruct):
                mach.members_machines[member] = _SeqOfFlat(sub.v1_machine, m.maxlen)
    lay = _flat_layout(type_name)
    if lay is not None:
        codes, align, getters, maker = lay
        size = struct.calcsize('<' + codes)
        getter = eval('lambda v: (%s,)' % ', '.join(getters))  # noqa: S307 (generated from typestore)
        make = eval('lambda t: N(C[%r], {%s})' % (type_name, maker), {'C': _classes, 'N': _new})  # noqa: S307
        idl.v1_machine = _FlatStruct(mach, codes, align, size, getter, make)


# --------------------------------------------------------------------------- generation
def _base(type_name, field, desc):
    name, bound = desc
    if name == 'string':
        return (T.bounded_str[bound] if bound else str), (lambda: '')
    if name == 'wstring':
        raise TypeError(f'{type_name}.{field}: wstring is not supported')
    d = _MSG_DEFAULTS.get((type_name, field), _ZERO.get(name, 0))
    return _BASE[name], (lambda d=d: d)


def _resolve(type_name, field, nt, desc):
    n = int(nt)
    if n == 1:
        return _base(type_name, field, desc)
    if n == 2:
        c = _generate(desc)
        return c, c
    sub, cnt = desc
    st, sd = _resolve(type_name, field, *sub)
    if n == 3:
        return T.array[st, cnt], (lambda: [sd() for _ in range(cnt)])
    return (T.sequence[st, cnt] if cnt else T.sequence[st]), list


def _generate(type_name):
    c = _classes.get(type_name)
    if c is not None:
        return c
    ts = typestore()
    if type_name not in ts.fielddefs:
        raise KeyError(f'unknown message type {type_name!r} (not in rosbags Stores.ROS2_JAZZY)')
    consts, fields = ts.fielddefs[type_name]
    name = type_name.split('/')[-1]
    bases = (IdlStruct,)
    ns = IdlMeta.__prepare__(name, bases, typename=dds_type_name(type_name))
    for fn, (nt, desc) in fields:
        t, factory = _resolve(type_name, fn, nt, desc)
        ns['__annotations__'][fn] = t
        ns[fn] = dataclasses.field(default_factory=factory)
    ns['__module__'] = 'dcm_walking.ros.msg'
    ns['__qualname__'] = name
    cls = IdlMeta(name, bases, ns)
    cls = dataclasses.dataclass(cls)
    for cname, _ctype, cvalue in consts:
        setattr(cls, cname, cvalue)
    cls._type = type_name  # rosbags-style, and what type_name_of() returns
    _classes[type_name] = cls
    _by_class[cls] = type_name
    _speed_up(cls, type_name)
    return cls


def get_message(type_name: str):
    """The generated class of 'pkg/msg/Name' (also accepts 'pkg/Name')."""
    parts = type_name.split('/')
    if len(parts) == 2:
        type_name = f'{parts[0]}/msg/{parts[1]}'
    with _lock:
        return _generate(type_name)


def type_name_of(msg_or_class) -> str:
    cls = msg_or_class if isinstance(msg_or_class, type) else type(msg_or_class)
    try:
        return _by_class[cls]
    except KeyError:
        raise TypeError(f'{cls!r} is not a dcm_walking.ros.msg class') from None


def serialize(msg) -> bytes:
    """CDR (XCDR1, little endian, with the 4-byte encapsulation header), as ROS 2 and rosbags."""
    return msg.serialize(use_version_2=False)


def deserialize(data, type_name: str):
    return get_message(type_name).deserialize(bytes(data), has_header=True)
