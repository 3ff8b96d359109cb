"""/walking/markers from the recorded /walking/measured and /walking/footsteps (the recorder's
side of dcm_walking/viz/markers.py): the recorder writes the MarkerArray into the bag and
publishes it live, so every bag and every live view has it without another process."""
from __future__ import annotations

from typing import Optional, Tuple

import numpy as np
from nav_msgs.msg import Path

from dcm_walking.messages.common import cdr_header_stamp_ns
from dcm_walking.messages.reference import CdrError, decode_reference_cdr
from dcm_walking.planning.geometry import quat_xyzw_to_yaw
from dcm_walking.ros import deserialize_message
from dcm_walking.viz.markers import (MEASURED_NAMES, MarkersConfig, PlannedStep, WalkingMarkers,
                                     marker_array_cdr)

TOPIC = '/walking/markers'
SOURCES = ('/walking/measured', '/walking/footsteps')


class MarkersFromTopics:
    """put(topic, raw CDR) -> (t_ns, MarkerArray CDR) when one is due, else None. Only the
    /walking/measured samples on the marker sample grid are deserialized. A message without the
    expected names or with the wrong sizes is skipped (the publishers warn about their inputs)."""

    def __init__(self, config: MarkersConfig):
        self.config = config
        self.markers = WalkingMarkers(config)

    def put(self, topic: str, raw: bytes) -> Optional[Tuple[int, bytes]]:
        if topic == '/walking/footsteps':
            self.markers.set_footsteps(footsteps_from_path(deserialize_message(raw, Path)))
            return None
        t_ns = cdr_header_stamp_ns(raw)
        if self.markers.wants(t_ns):
            values = measured_points_cdr(raw)
            if values is not None:
                self.markers.add(t_ns, values)
        if self.markers.due(t_ns):
            return t_ns, marker_array_cdr(t_ns, self.markers.markers(), self.config.line_width)
        return None


def measured_points_cdr(raw) -> Optional[dict]:
    """measured_points of a /walking/measured message's CDR bytes, read with the reference's numpy
    decoder (104 us against 365 us through rclpy's rosidl objects); None if malformed."""
    try:
        r = decode_reference_cdr(raw)
    except CdrError:
        return None
    if r.n < 1 or any(name not in r.pos for name in MEASURED_NAMES):
        return None
    return {name: tuple(float(v) for v in r.pos[name][0]) for name in MEASURED_NAMES}


def footsteps_from_path(msg) -> list:
    """PlannedSteps from a /walking/footsteps Path (frame_id l_sole / r_sole per pose)."""
    steps = []
    for ps in msg.poses:
        foot = {'l_sole': 'left', 'r_sole': 'right'}.get(ps.header.frame_id)
        p, q = ps.pose.position, ps.pose.orientation
        if foot is None or not np.isfinite([p.x, p.y, p.z, q.x, q.y, q.z, q.w]).all():
            continue
        q_xyzw = np.array([q.x, q.y, q.z, q.w])
        yaw = float(quat_xyzw_to_yaw(q_xyzw / np.linalg.norm(q_xyzw)))
        t = ps.header.stamp.sec + ps.header.stamp.nanosec * 1e-9
        steps.append(PlannedStep(foot, t, p.x, p.y, p.z, yaw))
    return steps
