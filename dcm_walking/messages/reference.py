"""/walking/reference as numpy arrays (with a vectorized CDR codec), and the tick gate.

The reference is a MultiDOFJointTrajectory of ~300 points x 7 names. Built or read as rosidl
Python objects it costs 15 ms to serialize and 56 ms to deserialize with rclpy (an object per
transform); `encode_reference_cdr` / `decode_reference_cdr` write and read the same CDR bytes
(XCDR1, little endian, as rmw_fastrtps) straight from / into numpy arrays, so the planner publishes
raw bytes and the consumers subscribe with raw=True (test/test_refs_cdr.py checks both ways
against rclpy's own serializer and rosbags').

`TickGate` is how lockstep stays deterministic: a consumer computes tick t_k only when it holds
every input stamped t_k and the reference that the planner publishes for it (stamped with the
last reference tick <= t_k; or an 'unchanged' one with that stamp, keep_reference_cdr). In
real-time mode it uses the newest reference it has.
"""
from __future__ import annotations

import struct
from typing import Optional
import time
from dataclasses import dataclass

import numpy as np

from dcm_walking.messages.common import NS
from dcm_walking.messages.cdr_write import write_doubles


@dataclass
class Reference:
    """A /walking/reference message as arrays: t0_ns + k * dt_ns, per joint name."""
    t0_ns: int
    dt_ns: int
    names: list
    pos: dict      # name -> (N, 3)
    quat: dict     # name -> (N, 4) xyzw
    lin: dict      # name -> (N, 3) linear velocity
    ang: dict      # name -> (N, 3) angular velocity
    acc: dict      # name -> (N, 3) linear acceleration
    finite: bool | None = None   # set by decode_reference_cdr (one check of the whole block)

    @property
    def n(self) -> int:
        return next(iter(self.pos.values())).shape[0] if self.pos else 0

    @property
    def is_keep(self) -> bool:
        """No names and no points: 'the reference of t0_ns is the one before' (keep_reference_cdr)."""
        return not self.names and self.n == 0

    def index(self, t_ns: int) -> int:
        """Sample index of time t (clamped to the last sample)."""
        k = (t_ns - self.t0_ns) // self.dt_ns
        return int(min(max(k, 0), self.n - 1))

    def end_ns(self) -> int:
        return self.t0_ns + (self.n - 1) * self.dt_ns


_U32 = struct.Struct('<I')
_STAMP = struct.Struct('<iI')
_CDR_LE = b'\x00\x01\x00\x00'   # encapsulation: CDR, little endian


def _pad(pos: int, align: int) -> int:
    return (-pos) % align


def _string_bytes(s: str) -> bytes:
    b = s.encode() + b'\x00'
    return _U32.pack(len(b)) + b


#: doubles per name in a point's three blocks: transforms (x y z qx qy qz qw), velocities and
#: accelerations (linear, angular)
_WIDTHS = (7, 6, 6)


def _one_point(start: int, m: int):
    """Offsets of one point's parts relative to `start`, and its size."""
    cnt, dbl = [], []
    pos = start
    for width in _WIDTHS:
        pos += _pad(pos, 4)
        cnt.append(pos - start)
        pos += 4
        if m:
            pos += _pad(pos, 8)
        dbl.append(pos - start)
        pos += 8 * width * m
    pos += _pad(pos, 4)
    return cnt, dbl, pos - start, pos + 8 - start


def _point_layout(start: int, n: int, m: int):
    """Offsets (from the end of the encapsulation) of each point's parts when the points begin
    at `start` (a multiple of 4): the 3 sequence lengths, the 3 double blocks (7m, 6m, 6m
    values) and the stamp, and the end. A point's padding depends only on where it begins mod 8,
    so the two cases are computed once and the points chained."""
    case = {r: _one_point(r, m) for r in (0, 4)}
    starts = np.empty(n, np.int64)
    residue = np.empty(n, np.int64)
    pos = start
    for i in range(n):
        r = pos % 8
        starts[i], residue[i] = pos, r
        pos += case[r][3]
    rel_cnt = np.array([case[0][0], case[4][0]])
    rel_dbl = np.array([case[0][1], case[4][1]])
    rel_stamp = np.array([case[0][2], case[4][2]])
    sel = residue // 4
    return (starts[:, None] + rel_cnt[sel], starts[:, None] + rel_dbl[sel],
            starts + rel_stamp[sel], pos)


def _gather(f64, offsets, count):
    """(len(offsets), count) doubles starting at the byte offsets (multiples of 8)."""
    return f64[(offsets // 8)[:, None] + np.arange(count)]


def encode_reference_cdr(ref: Reference, frame_id: str = 'odom') -> bytes:
    """The CDR of trajectory_msgs/MultiDOFJointTrajectory for `ref`: header stamped t0_ns,
    joint_names = ref.names, point i at time_from_start i * dt_ns with transforms (pos, quat),
    velocities (lin, ang) and accelerations (acc, 0) per name. Byte-identical to rclpy's
    serialize_message of the same message (test/test_refs_cdr.py)."""
    names, n = ref.names, ref.n
    m = len(names)
    head = bytearray(_STAMP.pack(*divmod(ref.t0_ns, NS)))
    for part in (_string_bytes(frame_id), _U32.pack(m)):
        head += b'\x00' * _pad(len(head), 4) + part
    for name in names:
        head += b'\x00' * _pad(len(head), 4) + _string_bytes(name)
    head += b'\x00' * _pad(len(head), 4) + _U32.pack(n)
    cnt, dbl, stamp, end = _point_layout(len(head), n, m)
    body = np.zeros(-(-end // 8) * 8, np.uint8)
    body[:len(head)] = np.frombuffer(bytes(head), np.uint8)
    u32, i32, f64 = body.view(np.uint32), body.view(np.int32), body.view(np.float64)
    u32[cnt.ravel() // 4] = m
    t = np.arange(n, dtype=np.int64) * ref.dt_ns
    i32[stamp // 4] = t // NS
    u32[stamp // 4 + 1] = t % NS
    if m and n:
        tf = np.concatenate([np.concatenate([ref.pos[k], ref.quat[k]], axis=1)[:, None] for k in names], 1)
        vel = np.concatenate([np.concatenate([ref.lin[k], ref.ang[k]], axis=1)[:, None] for k in names], 1)
        acc = np.zeros((n, m, 6))
        for j, k in enumerate(names):
            acc[:, j, :3] = ref.acc[k]
        for col, blk in enumerate((tf, vel, acc)):
            f64[(dbl[:, col] // 8)[:, None] + np.arange(blk.shape[1] * blk.shape[2])] = blk.reshape(n, -1)
    return _CDR_LE + body[:end].tobytes()


def keep_reference_cdr(t_ns: int, frame_id: str = 'odom') -> bytes:
    """A /walking/reference without names and points, stamped t_ns: the planner's reference for
    tick t_ns is the last one it sent (a reference tick where the plan did not change; the
    consumers wait for it in lockstep as for a full one, and keep theirs)."""
    return encode_reference_cdr(Reference(t_ns, 1, [], {}, {}, {}, {}, {}), frame_id)


class PointEncoder:
    """CDR of a MultiDOFJointTrajectory with one point at time_from_start 0 for fixed joint
    names (/walking/com_command, /walking/measured): the layout depends only on the names, so
    the bytes are a template and each call writes the stamp and the doubles (about 15 us, against
    330 us for rclpy to convert the 12-name rosidl message). Byte-identical to
    encode_reference_cdr with one point (test/test_refs_cdr.py)."""

    def __init__(self, names, frame_id: str = 'odom'):
        self.names = list(names)
        m = len(self.names)
        z = {k: np.zeros((1, 3)) for k in self.names}
        quat = {k: np.array([[0.0, 0.0, 0.0, 1.0]]) for k in self.names}
        tmpl = encode_reference_cdr(Reference(0, 1, self.names, dict(z), quat, dict(z), dict(z), dict(z)),
                                    frame_id)
        start = self._points_start(m, frame_id)
        _, dbl, _, _ = _point_layout(start, 1, m)
        self._tmpl = bytearray(tmpl)
        self._dbl = [4 + int(o) for o in dbl[0]]
        self._sizes = tuple(w * m for w in _WIDTHS)

    def _points_start(self, m: int, frame_id: str) -> int:
        pos = _STAMP.size
        pos += _pad(pos, 4) + len(_string_bytes(frame_id))
        pos += _pad(pos, 4) + 4
        for name in self.names:
            pos += _pad(pos, 4) + len(_string_bytes(name))
        return pos + _pad(pos, 4) + 4

    def encode(self, t_ns: int, transforms, velocities=None, accelerations=None) -> bytes:
        """transforms (m, 7) [x y z qx qy qz qw]; velocities, accelerations (m, 6) [linear
        angular] (zeros when None), rows in the order of `names`."""
        out = bytearray(self._tmpl)
        _STAMP.pack_into(out, 4, *divmod(int(t_ns), NS))
        write_doubles(out, zip(self._dbl, self._sizes), (transforms, velocities, accelerations), 'PointEncoder')
        return bytes(out)


class PointDecoder:
    """The reader's side of PointEncoder: a one-point MultiDOFJointTrajectory with these names
    in this order (/walking/com_command) has the encoder's layout, so decode() checks the bytes
    that are not values against its template and reads the doubles at fixed offsets (about 20 us,
    against 80-90 us for decode_reference_cdr and 130 us for rclpy's message object). It returns None
    for any other layout (names, order, point count, frame): then decode_reference_cdr reads it."""

    def __init__(self, names, frame_id: str = 'odom'):
        enc = PointEncoder(names, frame_id)
        self.names = enc.names
        self._tmpl = bytes(enc._tmpl)
        ends = [o + 8 * size for o, size in zip(enc._dbl, enc._sizes)]
        # the spans between the value blocks (counts, padding, the point's time_from_start)
        self._fixed = [(12, enc._dbl[0]), (ends[0], enc._dbl[1]), (ends[1], enc._dbl[2]), (ends[2], len(self._tmpl))]
        self._blocks = list(zip(enc._dbl, _WIDTHS))

    def decode(self, raw) -> Optional[Reference]:
        t = self._tmpl
        if len(raw) != len(t) or bytes(raw[:4]) != t[:4]:
            return None
        mv = memoryview(raw)
        if any(mv[a:b] != t[a:b] for a, b in self._fixed):
            return None
        sec, nsec = _STAMP.unpack_from(mv, 4)
        m = len(self.names)
        tf, vel, acc = (np.frombuffer(mv, '<f8', w * m, off).reshape(m, w) for off, w in self._blocks)
        ref = Reference(sec * NS + nsec, 1, list(self.names),
                        {k: tf[j:j + 1, 0:3] for j, k in enumerate(self.names)},
                        {k: tf[j:j + 1, 3:7] for j, k in enumerate(self.names)},
                        {k: vel[j:j + 1, 0:3] for j, k in enumerate(self.names)},
                        {k: vel[j:j + 1, 3:6] for j, k in enumerate(self.names)},
                        {k: acc[j:j + 1, 0:3] for j, k in enumerate(self.names)})
        ref.finite = bool(np.isfinite(tf).all() and np.isfinite(vel).all() and np.isfinite(acc).all())
        return ref


class CdrError(ValueError):
    """Bytes that are not a well-formed /walking/reference."""


def decode_reference_cdr(data) -> Reference:
    """A /walking/reference from its CDR bytes (rclpy raw=True), without rosidl objects. Raises
    CdrError on truncated or malformed bytes, or on points whose sequence lengths differ from
    len(joint_names)."""
    buf = bytes(data)
    if len(buf) < 12 or buf[:2] != b'\x00\x01':
        raise CdrError('/walking/reference: not little-endian CDR')
    body = buf[4:]
    end = len(body)
    pos = 8

    def u32():
        nonlocal pos
        pos += _pad(pos, 4)
        if pos + 4 > end:
            raise CdrError('/walking/reference: truncated message')
        v = _U32.unpack_from(body, pos)[0]
        pos += 4
        return v

    def string():
        nonlocal pos
        k = u32()
        if k == 0 or pos + k > end:
            raise CdrError('/walking/reference: bad string')
        s = body[pos:pos + k - 1].decode()
        pos += k
        return s

    sec, nsec = _STAMP.unpack_from(body, 0)
    string()                                   # frame_id
    count = u32()
    if count > end // 5:
        raise CdrError('/walking/reference: bad name count %d' % count)
    names = [string() for _ in range(count)]
    m = len(names)
    n = u32()
    if n > end // 20:
        raise CdrError('/walking/reference: bad point count %d' % n)
    cnt, dbl, stamp, last = _point_layout(pos, n, m)
    if last > end:
        raise CdrError('/walking/reference: truncated message (%d bytes, %d expected)' % (end, last))
    padded = body + b'\x00' * _pad(end, 8)
    u32v = np.frombuffer(padded, np.uint32)
    if n and not np.all(u32v[cnt.ravel() // 4] == m):
        raise CdrError('/walking/reference: a point has a sequence length other than %d names' % m)
    f64 = np.frombuffer(padded, np.float64)
    tf = _gather(f64, dbl[:, 0], 7 * m).reshape(n, m, 7)
    vel = _gather(f64, dbl[:, 1], 6 * m).reshape(n, m, 6)
    acc = _gather(f64, dbl[:, 2], 6 * m).reshape(n, m, 6)
    i32v = np.frombuffer(padded, np.int32)
    t_ns = i32v[stamp // 4].astype(np.int64) * NS + u32v[stamp // 4 + 1]
    dt_ns = int(t_ns[1] - t_ns[0]) if n > 1 else 0
    finite = bool(np.isfinite(tf).all() and np.isfinite(vel).all() and np.isfinite(acc[:, :, :3]).all())
    return Reference(t0_ns=int(sec) * NS + int(nsec), dt_ns=max(dt_ns, 1), names=names,
                     pos={k: tf[:, j, :3] for j, k in enumerate(names)},
                     quat={k: tf[:, j, 3:] for j, k in enumerate(names)},
                     lin={k: vel[:, j, :3] for j, k in enumerate(names)},
                     ang={k: vel[:, j, 3:] for j, k in enumerate(names)},
                     acc={k: acc[:, j, :3] for j, k in enumerate(names)}, finite=finite)


def read_reference(data, required) -> tuple:
    """(Reference, None) from /walking/reference bytes that decode, carry every name of
    `required` and are finite; else (None, the reason)."""
    try:
        ref = decode_reference_cdr(data)
    except CdrError as e:
        return None, str(e)
    if ref.is_keep:
        return ref, None
    missing = [k for k in required if k not in ref.names]
    if missing:
        return None, '/walking/reference: missing %s' % ', '.join(missing)
    if not reference_is_finite(ref):
        return None, '/walking/reference: non-finite values'
    return ref, None


def take_reference(data, required, gate, warn, accept=None) -> None:
    """A consumer's /walking/reference callback: decode and check it (read_reference), let
    `accept(ref)` take a full one (returns a refusal reason or None), and hand it to the tick
    gate; a refused one is dropped with warn(reason), the last good one stays in force."""
    ref, reason = read_reference(data, required)
    if ref is not None and not ref.is_keep and accept is not None:
        reason = accept(ref)
        reason = reason and '/walking/reference: ' + reason
    if reason:
        warn(reason + '; reference dropped')
    else:
        gate.put_reference(ref)


def reference_is_finite(ref: Reference) -> bool:
    if ref.finite is not None:
        return ref.finite
    return all(np.isfinite(d[k]).all() for d in (ref.pos, ref.quat, ref.lin, ref.ang, ref.acc)
               for k in ref.names)


class TickGate:
    """Holds the inputs of pending ticks; `ready()` yields ticks that can be computed, in order."""

    def __init__(self, required: tuple, reference_ns: int, lockstep: bool, wait_timeout_s: float):
        self.required = tuple(required)
        self.reference_ns = reference_ns
        self.kept: list = []          # stamps of 'unchanged' references (keep_reference_cdr), newest last
        self.lockstep = lockstep
        self.wait_timeout_s = wait_timeout_s
        self.pending: dict = {}
        self.refs: list = []          # newest last
        self.last_done = -1
        self._waiting_since = None
        self._first_wait_done = lockstep   # real time: the first reference is waited for, once
        self.reference_timeouts = 0

    def put(self, key: str, t_ns: int, value) -> None:
        if t_ns <= self.last_done:
            return
        self.pending.setdefault(t_ns, {})[key] = value

    def put_reference(self, ref: Reference) -> None:
        """A reference, or an 'unchanged' one (ref.is_keep): the last one stands for its stamp."""
        if ref.is_keep:
            self.kept = self.kept[-7:] + [ref.t0_ns]
            return
        self.refs = [r for r in self.refs if r.t0_ns < ref.t0_ns][-1:] + [ref]

    def reference_for(self, t_ns: int):
        """The reference to use at t (None if none), and whether it is the scheduled one (stamped
        with the last reference tick <= t, or confirmed for it as unchanged)."""
        cands = [r for r in self.refs if r.t0_ns <= t_ns]
        if not cands:
            return None, False
        r = cands[-1]
        scheduled = (t_ns // self.reference_ns) * self.reference_ns
        return r, r.t0_ns == scheduled or (r.t0_ns < scheduled and scheduled in self.kept)

    def ready(self):
        """Ticks whose inputs are complete (and whose reference is there, in lockstep; in real
        time only before the first reference ever came: the start waits for the planner's first
        plan, up to wait_timeout_s once, instead of walking off without one)."""
        out = []
        order = sorted(self.pending, reverse=not self.lockstep)  # real-time: newest first
        for t in order:
            inputs = self.pending[t]
            if not all(k in inputs for k in self.required):
                continue
            ref, scheduled = self.reference_for(t)
            if not self._first_wait_done and ref is not None:
                self._first_wait_done = True
            if (self.lockstep and not scheduled) or not self._first_wait_done:
                now = time.monotonic()
                if self._waiting_since is None:
                    self._waiting_since = now
                if now - self._waiting_since < self.wait_timeout_s:
                    break   # wait for the planner's reference of this tick
                self.reference_timeouts += 1
                self._first_wait_done = True
            self._waiting_since = None
            out.append((t, inputs, ref))
            self.last_done = t
            for old in [k for k in self.pending if k <= t]:
                del self.pending[old]
            if not self.lockstep:
                break
        return out
