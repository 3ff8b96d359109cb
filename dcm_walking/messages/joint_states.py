"""Message conversions shared by several nodes (the per-node ones sit beside each node)."""
from __future__ import annotations

import struct
from typing import Tuple, Union

import numpy as np

from dcm_walking import validation
from dcm_walking.messages.cdr_read import U32, align, cdr_header_stamp_ns, check_little_endian


class JointStateReader:
    """A /joint_states message's (name, position, velocity) -> (s, sdot) in the model's joint
    order, or the reason it is refused: sizes differ, non-finite values, unknown names, a joint
    count that is not the model's. The name order is checked once per new order."""

    def __init__(self, robot):
        self.robot = robot
        self._order = None
        self._idx = None
        self._cdr = JointStateCdr()

    def read_cdr(self, raw):
        """read() of a /joint_states message's CDR (a raw subscription): (t_ns, (s, sdot)), or
        the reason it is refused."""
        try:
            t_ns, names, position, velocity = self._cdr.decode(raw)
        except ValueError as e:
            return '%s; message dropped' % e
        r = self.read(names, position, velocity)
        return r if isinstance(r, str) else (t_ns, r)

    def read(self, names, position, velocity) -> Union[Tuple[np.ndarray, np.ndarray], str]:
        n = len(names)
        reason = validation.first(
            validation.length(position, n, '/joint_states', 'position'),
            validation.length(velocity, n, '/joint_states', 'velocity'),
            validation.finite(position, '/joint_states', 'position'),
            validation.finite(velocity, '/joint_states', 'velocity'))
        if reason is None and list(names) != self._order:
            reason = validation.known_names(names, self.robot.joint_names, '/joint_states')
            if reason is None and n != self.robot.nj:
                reason = ('/joint_states: %d joints, the model has %d; message dropped'
                          % (n, self.robot.nj))
            if reason is None:
                self._order = list(names)
                self._idx = self.robot.joint_indices(self._order)
        if reason is not None:
            return reason
        s = np.empty(self.robot.nj)
        s[self._idx] = position
        sd = np.empty(self.robot.nj)
        sd[self._idx] = velocity
        return s, sd



class JointStateCdr:
    """(header.stamp [ns], name, position, velocity) of a sensor_msgs/JointState's CDR (little
    endian), without rclpy's message object. The names are parsed once: later messages whose
    name block has the same bytes reuse the list (the bridge's order does not change), so a
    message costs one bytes compare and two numpy views. ValueError on other encodings and on
    malformed or short bytes; the reader then refuses the message as JointStateReader does."""

    def __init__(self, topic: str = '/joint_states'):
        self.topic = topic
        self._block = None
        self._names: list = []

    def decode(self, raw):
        check_little_endian(raw, self.topic)
        mv = memoryview(raw)
        try:
            t_ns = cdr_header_stamp_ns(mv)
            (k,) = U32.unpack_from(mv, 12)
            start = align(16 + k, 4)                  # the name count, then the names
            (n,) = U32.unpack_from(mv, start)
            if self._block is not None and bytes(mv[start:start + len(self._block)]) == self._block:
                pos = start + len(self._block)
            else:
                names, pos = [], start + 4
                for _ in range(n):
                    pos = align(pos, 4)
                    (m,) = U32.unpack_from(mv, pos)
                    if m < 1 or pos + 4 + m > len(mv):
                        raise ValueError('bad name length')
                    names.append(bytes(mv[pos + 4:pos + 3 + m]).decode())
                    pos += 4 + m
                self._block, self._names = bytes(mv[start:pos]), names
            arrays = []
            for _ in range(2):                        # position, velocity (effort is not read)
                pos = align(pos, 4)
                (c,) = U32.unpack_from(mv, pos)
                pos += 4
                if c:
                    pos = align(pos, 8)
                arrays.append(np.frombuffer(mv, '<f8', c, pos))
                pos += 8 * c
        except (struct.error, UnicodeDecodeError) as e:
            raise ValueError('%s: malformed CDR (%s)' % (self.topic, e)) from None
        return t_ns, self._names, arrays[0], arrays[1]
