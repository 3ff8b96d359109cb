"""Reading fields straight from a message's CDR bytes (a raw subscription), without rclpy's
message objects: making those cost 25-130 us per message on every tick. No ROS import.

Offsets count from the start of the bytes; CDR aligns from the end of the 4-byte encapsulation.
Only little-endian CDR is read (what every x86 / ARM publisher writes); other bytes raise
ValueError, and the callers refuse the message with a warning."""
from __future__ import annotations

import struct

NS = 1_000_000_000
U32 = struct.Struct('<I')
STAMP = struct.Struct('<iI')


def align(pos: int, a: int) -> int:
    """pos moved up to CDR alignment a (counted from the end of the encapsulation)."""
    return pos + (-(pos - 4)) % a


def check_little_endian(raw, what: str = 'message') -> None:
    if bytes(raw[:2]) != b'\x00\x01':
        raise ValueError('%s: not little-endian CDR' % what)


def cdr_header_stamp_ns(raw) -> int:
    """header.stamp [ns] of a message's CDR whose first field is a std_msgs/Header (read after
    the 4-byte encapsulation, without deserializing)."""
    sec, nsec = STAMP.unpack_from(raw, 4)
    return sec * NS + nsec


def cdr_stamped_doubles(raw, n: int):
    """(header.stamp [ns], the first n float64 after the std_msgs/Header) of a message's CDR:
    a sensor_msgs/Imu's orientation (4), its covariance (9) and angular_velocity (3); a
    geometry_msgs/WrenchStamped's force and torque (6); n = 0 for the stamp alone, checked. 3-6 us
    against 55-60 us for rclpy's message object. The doubles are 8-aligned after frame_id.
    ValueError on other encodings and on short bytes."""
    check_little_endian(raw)
    try:
        (k,) = U32.unpack_from(raw, 12)
        off = align(16 + k, 8)
        if off + 8 * n > len(raw):
            raise struct.error('%d bytes, the values end at %d' % (len(raw), off + 8 * n))
        return cdr_header_stamp_ns(raw), struct.unpack_from('<%dd' % n, raw, off)
    except struct.error as e:
        raise ValueError('truncated CDR (%s)' % e) from None
