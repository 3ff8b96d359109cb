"""Writing fixed-layout messages straight as CDR bytes (a raw publish), without rclpy's message
objects: building one and converting it costs 25-45 us per message on every tick (a JointState of
32 joints: 12 us to build, 13 us more to publish typed than raw). No ROS import.

A message whose strings and sequence lengths are fixed (the bridge's joint names, a frame id) has
a fixed layout: `CdrTemplate` writes it once with zeros and remembers where the stamp and each
block of doubles sit; `encode` copies the template and writes the values there. Little-endian
CDR (XCDR1), as rclpy's serializer writes it: byte-identical (test/test_cdr_write.py)."""
from __future__ import annotations

import numpy as np

from dcm_walking.messages.cdr_read import NS, STAMP, U32, align


def write_doubles(out: bytearray, blocks, values, who: str) -> None:
    """Write each value block (None: leave it) over the bytes at its (offset, count) in out."""
    for (off, n), v in zip(blocks, values):
        if v is None:
            continue
        a = np.asarray(v, '<f8').reshape(-1)
        if a.size != n:
            raise ValueError('%s: a block of %d values, expected %d' % (who, a.size, n))
        out[off:off + 8 * n] = a.tobytes()


class CdrTemplate:
    """Build a layout field by field (`stamp`, `string`, `strings`, `doubles`), then `encode`.
    Each `doubles` call is one block that `encode` fills in the order of the calls."""

    def __init__(self):
        self._b = bytearray(b'\x00\x01\x00\x00')     # little-endian CDR encapsulation
        self._stamp = None
        self._blocks: list = []                       # (offset, count)

    def _pad(self, a: int) -> None:
        self._b.extend(bytes(align(len(self._b), a) - len(self._b)))

    def stamp(self) -> 'CdrTemplate':
        """A builtin_interfaces/Time (a Header's stamp, a Clock), written by encode()."""
        self._pad(4)
        self._stamp = len(self._b)
        self._b.extend(bytes(STAMP.size))
        return self

    def string(self, text: str) -> 'CdrTemplate':
        self._pad(4)
        b = text.encode() + b'\x00'
        self._b.extend(U32.pack(len(b)))
        self._b.extend(b)
        return self

    def strings(self, texts) -> 'CdrTemplate':
        self._pad(4)
        self._b.extend(U32.pack(len(texts)))
        for t in texts:
            self.string(t)
        return self

    def doubles(self, n: int, sequence: bool = False) -> 'CdrTemplate':
        """n float64 (a fixed array or struct members; `sequence`: a float64[] of length n)."""
        if sequence:
            self._pad(4)
            self._b.extend(U32.pack(n))
        if n or not sequence:          # an empty sequence has no alignment after its length
            self._pad(8)
        self._blocks.append((len(self._b), int(n)))
        self._b.extend(bytes(8 * n))
        return self

    def header(self, frame_id: str) -> 'CdrTemplate':
        """std_msgs/Header: stamp, frame_id."""
        return self.stamp().string(frame_id)

    def encode(self, t_ns: int, *blocks) -> bytes:
        """The bytes with stamp t_ns and the blocks' values (None keeps the template's zeros)."""
        if len(blocks) > len(self._blocks):
            raise ValueError('CdrTemplate: %d blocks, the layout has %d' % (len(blocks), len(self._blocks)))
        out = bytearray(self._b)
        if self._stamp is not None:
            STAMP.pack_into(out, self._stamp, *divmod(int(t_ns), NS))
        write_doubles(out, self._blocks, blocks, 'CdrTemplate')
        return bytes(out)


class JointStateEncoder:
    """sensor_msgs/JointState for fixed names: position, velocity and effort each either absent
    (an empty sequence) or one value per name. One template per combination, made on first use."""

    def __init__(self, names, frame_id: str = ''):
        self.names, self.frame_id = list(names), frame_id
        self._templates: dict = {}

    def encode(self, t_ns: int, position=None, velocity=None, effort=None) -> bytes:
        fields = (position, velocity, effort)
        key = tuple(f is not None for f in fields)
        t = self._templates.get(key)
        if t is None:
            t = CdrTemplate().header(self.frame_id).strings(self.names)
            for present in key:
                t.doubles(len(self.names) if present else 0, sequence=True)
            self._templates[key] = t
        return t.encode(t_ns, *fields)


def clock_template() -> CdrTemplate:
    """rosgraph_msgs/Clock."""
    return CdrTemplate().stamp()


def wrench_stamped_template(frame_id: str) -> CdrTemplate:
    """geometry_msgs/WrenchStamped; one block: force, torque (6)."""
    return CdrTemplate().header(frame_id).doubles(6)


def imu_template(frame_id: str) -> CdrTemplate:
    """sensor_msgs/Imu; blocks: orientation x y z w (4), its covariance (9), angular velocity (3),
    its covariance (9), linear acceleration (3), its covariance (9)."""
    t = CdrTemplate().header(frame_id)
    for n in (4, 9, 3, 9, 3, 9):
        t.doubles(n)
    return t


def odometry_template(frame_id: str, child_frame_id: str) -> CdrTemplate:
    """nav_msgs/Odometry; blocks: position (3), orientation x y z w (4), pose covariance (36),
    linear velocity (3), angular velocity (3), twist covariance (36)."""
    t = CdrTemplate().header(frame_id).string(child_frame_id)
    for n in (3, 4, 36, 3, 3, 36):
        t.doubles(n)
    return t
