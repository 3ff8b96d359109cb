"""/walking/markers, ROS-free: what to draw, and its visualization_msgs/MarkerArray CDR.

WalkingMarkers keeps the planned footsteps (from /walking/footsteps) and a rolling history of
the DCM, ZMP and CoM, desired and measured (from /walking/measured), and turns them into a few
line markers in the odom frame:

  ns footsteps      LINE_LIST  each planned sole rectangle (the support polygon of that foot),
                               id 0 left (blue), id 1 right (red); the stance feet are drawn too
  ns dcm / zmp / com LINE_STRIP id 0 desired (light), id 1 measured (dark), the last history_s

Per sample: add(t_ns, values) with the points of /walking/measured; due(t_ns) says when the next
MarkerArray is on the period grid (so lockstep runs are reproducible); markers() returns them.
"""
from __future__ import annotations

import functools
import struct
from dataclasses import dataclass
from typing import Dict, List, Sequence, Tuple

import numpy as np

from dcm_walking.control.polygon import foot_rectangle

NS = 1_000_000_000
#: (name in /walking/measured, marker namespace, id): desired id 0, measured id 1
PATHS = (('dcm_ref', 'dcm', 0), ('dcm', 'dcm', 1), ('zmp_des', 'zmp', 0), ('zmp', 'zmp', 1),
         ('com_ref', 'com', 0), ('com', 'com', 1))
MEASURED_NAMES = tuple(p[0] for p in PATHS)
COLORS = {('footsteps', 0): (0.1, 0.3, 1.0, 1.0), ('footsteps', 1): (1.0, 0.2, 0.1, 1.0),
          ('dcm', 0): (1.0, 0.6, 0.6, 0.8), ('dcm', 1): (0.8, 0.0, 0.0, 1.0),
          ('zmp', 0): (0.6, 1.0, 0.6, 0.8), ('zmp', 1): (0.0, 0.6, 0.0, 1.0),
          ('com', 0): (0.6, 0.6, 1.0, 0.8), ('com', 1): (0.0, 0.0, 0.8, 1.0)}
LINE_STRIP, LINE_LIST = 4, 5          # visualization_msgs/msg/Marker types
ADD = 0


@dataclass(frozen=True)
class MarkersConfig:
    period_s: float        #: a MarkerArray every this much sim time [s]
    history_s: float       #: length of the DCM / ZMP / CoM paths [s]
    sample_period_s: float  #: path points this far apart [s]
    line_width: float      #: [m]

    def __post_init__(self):
        for name in ('period_s', 'history_s', 'sample_period_s', 'line_width'):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ValueError('markers.%s must be > 0, got %r' % (name, v))
        if self.sample_period_s > self.history_s:
            raise ValueError('markers.sample_period_s (%g) must not exceed markers.history_s (%g)'
                             % (self.sample_period_s, self.history_s))


@dataclass
class Marker:
    ns: str
    id: int
    type: int
    rgba: Tuple[float, float, float, float]
    points: np.ndarray     #: (n, 3) [m], odom frame


@dataclass(frozen=True)
class PlannedStep:
    foot: str              #: 'left' | 'right'
    impact_time: float     #: [s]
    x: float
    y: float
    z: float
    yaw: float


class WalkingMarkers:
    def __init__(self, config: MarkersConfig):
        self.c = config
        self._n = int(round(config.history_s / config.sample_period_s)) + 1
        self._sample_ns = int(round(config.sample_period_s * NS))
        self._period_ns = int(round(config.period_s * NS))
        self._paths = {name: np.full((self._n, 3), np.nan) for name in MEASURED_NAMES}
        self._count = 0
        self._next_sample_ns = 0
        self._next_out_ns = 0
        self._steps: List[PlannedStep] = []

    def set_footsteps(self, steps: Sequence[PlannedStep]) -> None:
        self._steps = list(steps)

    def wants(self, t_ns: int) -> bool:
        """True when a sample at t_ns is kept (on the sample grid): decode only those."""
        return t_ns >= self._next_sample_ns

    def add(self, t_ns: int, values: Dict[str, Sequence[float]]) -> None:
        """values: name -> (x, y, z) for MEASURED_NAMES; the measured ZMP's z is its validity
        (1 valid, 0 not), as on /walking/measured: an invalid ZMP leaves a gap."""
        if not self.wants(t_ns):
            return
        self._next_sample_ns = (t_ns // self._sample_ns + 1) * self._sample_ns
        i = self._count % self._n
        for name in MEASURED_NAMES:
            p = np.asarray(values[name], float)
            if name == 'zmp':
                p = p.copy() if p[2] > 0.5 else np.full(3, np.nan)
                p[2] = 0.0
            elif name in ('zmp_des', 'dcm', 'dcm_ref'):
                p = np.array([p[0], p[1], 0.0])
            self._paths[name][i] = p
        self._count += 1

    def due(self, t_ns: int) -> bool:
        """True once per period_s of sim time (on the period grid); then call markers()."""
        if t_ns < self._next_out_ns:
            return False
        self._next_out_ns = (t_ns // self._period_ns + 1) * self._period_ns
        return True

    def _ordered(self, name: str) -> np.ndarray:
        a = self._paths[name]
        if self._count < self._n:
            out = a[:self._count]
        else:
            i = self._count % self._n
            out = np.vstack([a[i:], a[:i]])
        return out[np.all(np.isfinite(out), axis=1)]

    def markers(self) -> List[Marker]:
        out = []
        for fid, foot in enumerate(('left', 'right')):
            segs = []
            for s in self._steps:
                if s.foot != foot:
                    continue
                c = foot_rectangle(s.x, s.y, s.yaw, 0.0)
                corners = np.column_stack([c, np.full(4, s.z)])
                segs.append(np.stack([corners, np.roll(corners, -1, axis=0)], axis=1).reshape(-1, 3))
            pts = np.vstack(segs) if segs else np.zeros((0, 3))
            out.append(Marker('footsteps', fid, LINE_LIST, COLORS[('footsteps', fid)], pts))
        for name, ns, mid in PATHS:
            out.append(Marker(ns, mid, LINE_STRIP, COLORS[(ns, mid)], self._ordered(name)))
        return out


class _CdrWriter:
    """Little-endian CDR (XCDR1, as ROS 2 writes it): alignment relative to the payload after the
    4-byte encapsulation header."""

    def __init__(self):
        self.buf = bytearray(b'\x00\x01\x00\x00')

    def align(self, n: int) -> None:
        self.buf.extend(b'\x00' * (-(len(self.buf) - 4) % n))

    def pack(self, fmt: str, *values, align: int) -> None:
        self.align(align)
        self.buf.extend(struct.pack('<' + fmt, *values))

    def string(self, text: str) -> None:
        b = text.encode() + b'\x00'
        self.pack('I', len(b), align=4)
        self.buf.extend(b)

    def doubles(self, a: np.ndarray) -> None:
        self.align(8)
        self.buf.extend(np.ascontiguousarray(a, '<f8').tobytes())


def marker_array_cdr(t_ns: int, markers: Sequence[Marker], line_width: float,
                     frame_id: str = 'odom') -> bytes:
    """visualization_msgs/msg/MarkerArray CDR (little endian), written field by field: ~0.1 ms
    for the 8 markers of 251 points (rosbags' typestore: ~7 ms, rclpy's messages: ~12 ms).
    Byte-identical to marker_array_cdr_reference (test/test_viz_markers.py)."""
    w = _CdrWriter()
    sec, nsec = int(t_ns // NS), int(t_ns % NS)
    w.pack('I', len(markers), align=4)
    for m in markers:
        w.pack('iI', sec, nsec, align=4)                       # header.stamp
        w.string(frame_id)
        w.string(m.ns)
        w.pack('iii', int(m.id), int(m.type), ADD, align=4)     # id, type, action
        w.doubles(np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]))   # pose: identity
        w.doubles(np.array([float(line_width), 0.0, 0.0]))       # scale
        w.pack('ffff', *(float(c) for c in m.rgba), align=4)     # color
        w.pack('iI', 0, 0, align=4)                              # lifetime: forever
        w.pack('?', False, align=1)                              # frame_locked
        pts = np.asarray(m.points, float).reshape(-1, 3)
        w.pack('I', len(pts), align=4)
        if len(pts):
            w.doubles(pts)
        w.pack('I', 0, align=4)                                  # colors: none
        w.string('')                                             # texture_resource
        w.pack('iI', sec, nsec, align=4)                         # texture.header.stamp
        w.string('')                                             # texture.header.frame_id
        w.string('')                                             # texture.format
        w.pack('I', 0, align=4)                                  # texture.data
        w.pack('I', 0, align=4)                                  # uv_coordinates
        w.string('')                                             # text
        w.string('')                                             # mesh_resource
        w.string('')                                             # mesh_file.filename
        w.pack('I', 0, align=4)                                  # mesh_file.data
        w.pack('?', False, align=1)                              # mesh_use_embedded_materials
    return bytes(w.buf)


@functools.lru_cache(maxsize=1)
def _typestore():
    from rosbags.typesys import Stores, get_typestore
    return get_typestore(Stores.ROS2_JAZZY)


def marker_array_cdr_reference(t_ns: int, markers: Sequence[Marker], line_width: float,
                               frame_id: str = 'odom') -> bytes:
    """The same MarkerArray through rosbags' Jazzy typestore (the reference encoding, for tests)."""
    ts = _typestore()
    T = ts.types
    stamp = T['builtin_interfaces/msg/Time'](sec=int(t_ns // NS), nanosec=int(t_ns % NS))
    H = T['std_msgs/msg/Header']
    P, Q = T['geometry_msgs/msg/Point'], T['geometry_msgs/msg/Quaternion']
    Pose, V3 = T['geometry_msgs/msg/Pose'], T['geometry_msgs/msg/Vector3']
    C = T['std_msgs/msg/ColorRGBA']
    D = T['builtin_interfaces/msg/Duration']
    M = T['visualization_msgs/msg/Marker']
    msgs = []
    for m in markers:
        pts = [P(x=float(a), y=float(b), z=float(c)) for a, b, c in np.asarray(m.points, float)]
        fields = dict(
            header=H(stamp=stamp, frame_id=frame_id), ns=m.ns, id=int(m.id), type=int(m.type),
            action=ADD, pose=Pose(position=P(x=0.0, y=0.0, z=0.0),
                                  orientation=Q(x=0.0, y=0.0, z=0.0, w=1.0)),
            scale=V3(x=float(line_width), y=0.0, z=0.0),
            color=C(r=m.rgba[0], g=m.rgba[1], b=m.rgba[2], a=m.rgba[3]),
            lifetime=D(sec=0, nanosec=0), frame_locked=False, points=pts, colors=[], texture_resource='',
            texture=T['sensor_msgs/msg/CompressedImage'](header=H(stamp=stamp, frame_id=''), format='',
                                                         data=np.zeros(0, np.uint8)),
            uv_coordinates=[], text='', mesh_resource='',
            mesh_file=T['visualization_msgs/msg/MeshFile'](filename='', data=np.zeros(0, np.uint8)),
            mesh_use_embedded_materials=False)
        msgs.append(M(**fields))
    msg = T['visualization_msgs/msg/MarkerArray'](markers=msgs)
    return bytes(ts.serialize_cdr(msg, 'visualization_msgs/msg/MarkerArray'))
