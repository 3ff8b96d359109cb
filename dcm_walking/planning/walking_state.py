"""Goal poses and the walking state, without ROS (the planner node publishes them).

- `check_goal_pose`: a /walking/goal_pose (position, quaternion, frame) refused when malformed
  (non-finite, non-unit quaternion, not a floor pose, wrong frame) or unreachable (farther than
  a maximum distance from the robot), else its (x, y, yaw).
- `WalkingStateTracker`: the state machine's state -- preparing, standing, walking, stopping,
  fallen -- and the active goal with the time it was accepted; `update` returns the new
  /walking/state record only when something changed (the topic is transient-local and
  published on every change).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

STATES = ('preparing', 'standing', 'walking', 'stopping', 'fallen')


def check_goal_pose(x, y, z, q_xyzw, frame_id: str, expected_frame: str, p_robot_xy,
                    max_distance: float, max_tilt: float = 0.05):
    """((x, y, yaw), None) for a goal pose the planner can walk to, else (None, the reason)."""
    vals = [x, y, z] + list(q_xyzw)
    if not all(isinstance(v, (int, float)) and math.isfinite(v) for v in vals):
        return None, 'non-finite value'
    if frame_id != expected_frame:
        return None, 'frame %r, expected %r' % (frame_id, expected_frame)
    qx, qy, qz, qw = (float(v) for v in q_xyzw)
    n = math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
    if abs(n - 1.0) > 1e-3:
        return None, 'quaternion norm %.4f, not a unit quaternion' % n
    qx, qy, qz, qw = qx / n, qy / n, qz / n, qw / n
    # tilt of the pose's z axis: a goal on the floor turns about the vertical only
    up_z = 1.0 - 2.0 * (qx * qx + qy * qy)
    tilt = math.acos(min(1.0, max(-1.0, up_z)))
    if tilt > max_tilt:
        return None, 'not a floor pose: its z axis is tilted %.3f rad (max %.3f)' % (tilt, max_tilt)
    d = math.hypot(float(x) - p_robot_xy[0], float(y) - p_robot_xy[1])
    if d > max_distance:
        return None, 'unreachable: %.2f m away (goal_pose.max_distance %.2f m)' % (d, max_distance)
    yaw = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
    return (float(x), float(y), yaw), None


@dataclass(frozen=True)
class Goal:
    """The active goal: kind 'velocity' (vx, vy, wz) or 'pose' (x, y, yaw), accepted at t."""
    kind: str
    values: tuple
    accepted_s: float

    def as_dict(self) -> dict:
        keys = ('vx', 'vy', 'wz') if self.kind == 'velocity' else ('x', 'y', 'yaw')
        d = {'type': self.kind, 'accepted_s': round(self.accepted_s, 6)}
        d.update({k: round(float(v), 6) for k, v in zip(keys, self.values)})
        return d


class WalkingStateTracker:
    """state(t) = fallen (latched) | preparing (t < prepare_duration) | walking (a goal that
    moves: not yet reached, or a non-zero velocity) | standing (the plan stands for good) |
    stopping; `update` returns the record to publish when the state or the goal changed."""

    def __init__(self, prepare_duration: float) -> None:
        self.prepare_duration = float(prepare_duration)
        self.fallen_at: Optional[float] = None
        self.goal: Optional[Goal] = None
        self._last: Optional[tuple] = None

    def set_goal(self, goal: Goal) -> None:
        self.goal = goal

    def set_fallen(self, t: float) -> None:
        if self.fallen_at is None:
            self.fallen_at = float(t)

    def state(self, t: float, plan_standing: bool, moving_goal: bool) -> str:
        if self.fallen_at is not None:
            return 'fallen'
        if t < self.prepare_duration - 1e-9:
            return 'preparing'
        if moving_goal:
            return 'walking'
        return 'standing' if plan_standing else 'stopping'

    def update(self, t: float, plan_standing: bool, moving_goal: bool) -> Optional[dict]:
        st = self.state(t, plan_standing, moving_goal)
        key = (st, self.goal)
        if key == self._last:
            return None
        self._last = key
        rec = {'state': st, 'stamp_s': round(float(t), 6),
               'goal': self.goal.as_dict() if self.goal is not None else None}
        if self.fallen_at is not None:
            rec['fallen_at_s'] = round(self.fallen_at, 6)
        return rec
