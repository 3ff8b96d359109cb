"""Unicycle footstep planner (Sec. III-A, after Dafarra et al. 2018).

The robot is a unicycle whose wheels are the feet, separated by the nominal step width:
``p_world_lsole = c + R(theta) [0, +w/2]``, ``p_world_rsole = c + R(theta) [0, -w/2]``.
Footsteps are sampled on the wheel trajectories; the impact time is the decision variable:
for every step the duration closest to the nominal one in [min, max] such that the new
footprint satisfies the constraints (length, width, yaw change, no collision with the stance
foot) is chosen.

Lateral speed: a unicycle cannot move sideways. We extend its kinematics with a body-frame
lateral velocity (holonomic approximation): the wheel trajectories translate sideways, so
sampling them gives *side steps* (the width alternates w + vy*dt / w - vy*dt), bounded by
the min/max width constraints. This keeps the heading (the robot does not turn to go
sideways) and reduces to the plain unicycle when vy = 0.

Saturation: when no duration in [min, max] is feasible with the goal (e.g. too fast),
the unicycle motion of that step is scaled by the largest alpha in [0, 1] that is feasible
(bisection): v, w, vy are scaled together, i.e. the robot moves along the same arc, slower.
alpha = 0 always yields a feasible step: the swing foot lands parallel to the stance foot.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Optional

import numpy as np

from .config import FootGeometryConfig, FootstepConfig
from .geometry import foot_corners, rectangles_intersect, wrap_angle

__all__ = ["VelocityGoal", "PoseGoal", "Footstep", "UnicycleState", "UnicycleFootstepPlanner",
           "other_side"]



def other_side(side: str) -> str:
    return "right" if side == "left" else "left"


@dataclass(frozen=True)
class VelocityGoal:
    """Velocity goal in the unicycle (robot heading) frame."""

    forward: float  # [m/s]
    yaw_rate: float  # [rad/s]
    lateral: float  # [m/s], see module docstring

    def __post_init__(self) -> None:
        for n in ("forward", "yaw_rate", "lateral"):
            v = getattr(self, n)
            if not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError(f"VelocityGoal.{n} must be a finite number, got {v!r}")

    def is_zero(self, tol: float = 1e-9) -> bool:
        return abs(self.forward) <= tol and abs(self.yaw_rate) <= tol and abs(self.lateral) <= tol

    def scaled(self, alpha: float) -> "VelocityGoal":
        return VelocityGoal(forward=self.forward * alpha, yaw_rate=self.yaw_rate * alpha,
                            lateral=self.lateral * alpha)


@dataclass(frozen=True)
class PoseGoal:
    """Goal-pose mode: walk the unicycle (mid feet) to (x, y) then turn to yaw, then stop."""

    x: float
    y: float
    yaw: float

    def __post_init__(self) -> None:
        for n in ("x", "y", "yaw"):
            v = getattr(self, n)
            if not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError(f"PoseGoal.{n} must be a finite number, got {v!r}")


POSE_WALK_HEADING = 0.35      # [rad] goal-pose mode: turn on the spot above this heading error
POSE_BACKWARD_DISTANCE = 0.5  # [m] goal-pose mode: a target behind and closer is walked to backwards


@dataclass(frozen=True)
class Footstep:
    """A footprint: sole pose (world frame) held from ``impact_time`` until the next lift-off.

    ``lift_off_time`` is None and ``duration`` nan for the initial stance footprints.
    ``duration`` is the step duration decision variable (impact-to-impact time);
    the swing lasts ``(1 - double_support_ratio) * duration``.
    """

    foot: str  # "left" | "right"
    impact_time: float
    lift_off_time: Optional[float]
    duration: float
    x: float
    y: float
    z: float
    yaw: float
    #: mid-swing retargets of this landing by step adjustment: ((t, dx, dy), ...); x, y above
    #: already include them (planning/step_adjustment.py; the swing blends each in from its t)
    retargets: tuple = ()
    #: a mid-swing retime by step adjustment (step timing): (t, impact time before it), or ();
    #: impact_time above is the new one (the swing runs faster from t on, planning/swing.py)
    retime: tuple = ()
    #: a late touchdown (WalkingPlanner.hold_landing): the impact time first planned, or None;
    #: impact_time above is later, and the foot waits at its landing pose from the first one on
    held_from: Optional[float] = None

    @property
    def position(self) -> np.ndarray:
        return np.array([self.x, self.y, self.z])

    @property
    def frame(self) -> str:
        return "l_sole" if self.foot == "left" else "r_sole"


@dataclass(frozen=True)
class UnicycleState:
    x: float
    y: float
    theta: float


GoalFn = Callable[[UnicycleState], Optional[VelocityGoal]]


def integrate_unicycle(u: UnicycleState, goal: VelocityGoal, dt) -> tuple:
    """Closed-form unicycle (+ body lateral velocity) integration over dt (array ok).

    xdot = R(theta) [v, vy], thetadot = w with constant (v, vy, w).
    """
    dt = np.asarray(dt, dtype=float)
    v, vy, w = goal.forward, goal.lateral, goal.yaw_rate
    th1 = u.theta + w * dt
    if abs(w) < 1e-9:
        c, s = math.cos(u.theta), math.sin(u.theta)
        ax, ay = c * dt, s * dt
        bx, by = -s * dt, c * dt
    else:
        ax = (np.sin(th1) - math.sin(u.theta)) / w
        ay = (math.cos(u.theta) - np.cos(th1)) / w
        bx, by = -ay, ax  # integral of (-sin, cos)
    return u.x + v * ax + vy * bx, u.y + v * ay + vy * by, th1


class UnicycleFootstepPlanner:
    """Samples footsteps on the unicycle wheel trajectories (impact time as decision variable)."""

    def __init__(self, foot: FootGeometryConfig, cfg: FootstepConfig) -> None:
        self.foot = foot
        self.cfg = cfg
        n = cfg.duration_candidates
        dts = np.unique(np.append(np.linspace(cfg.min_step_duration, cfg.max_step_duration, n),
                                  cfg.nominal_step_duration))
        order = np.argsort(np.abs(dts - cfg.nominal_step_duration), kind="stable")
        self._dts = dts[order]  # candidates, nominal first

    # ---- goal handling ------------------------------------------------------------------
    def saturate(self, goal: VelocityGoal) -> tuple[VelocityGoal, bool]:
        """Clip a velocity goal to the configured speed limits; returns (goal, was_clipped)."""
        c = self.cfg
        v = min(max(goal.forward, -c.max_backward_speed), c.max_forward_speed)
        w = min(max(goal.yaw_rate, -c.max_yaw_rate), c.max_yaw_rate)
        vy = min(max(goal.lateral, -c.max_lateral_speed), c.max_lateral_speed)
        out = VelocityGoal(forward=v, yaw_rate=w, lateral=vy)
        return out, out != goal

    def first_swing_side(self, goal: Optional[VelocityGoal]) -> str:
        """First-step side rule: configured side, or 'auto' = side of the turn, else of the
        lateral motion, else left."""
        rule = self.cfg.first_step_side
        if rule != "auto":
            return rule
        if goal is not None:
            if abs(goal.yaw_rate) > 1e-6:
                return "left" if goal.yaw_rate > 0 else "right"
            if abs(goal.lateral) > 1e-6:
                return "left" if goal.lateral > 0 else "right"
        return "left"

    # ---- unicycle <-> feet -------------------------------------------------------------
    def _offset(self, side: str) -> float:
        return (0.5 if side == "left" else -0.5) * self.cfg.nominal_step_width

    def unicycle_from_foot(self, side: str, x: float, y: float, yaw: float) -> UnicycleState:
        o = self._offset(side)
        return UnicycleState(x + o * math.sin(yaw), y - o * math.cos(yaw), yaw)

    def foot_from_unicycle(self, side: str, ux, uy, uth) -> tuple:
        o = self._offset(side)
        return ux - o * np.sin(uth), uy + o * np.cos(uth), uth

    # ---- constraints -------------------------------------------------------------------
    def step_metrics(self, swing_side: str, stance: tuple, x, y, yaw) -> dict:
        """Length, width, yaw change of new footprint(s) w.r.t. the stance footprint."""
        xs, ys, ths = stance
        c, s = math.cos(ths), math.sin(ths)
        dxw, dyw = np.asarray(x) - xs, np.asarray(y) - ys
        dx = c * dxw + s * dyw
        dy = -s * dxw + c * dyw
        sign = 1.0 if swing_side == "left" else -1.0
        return {"length": dx, "width": sign * dy, "yaw_change": wrap_angle(np.asarray(yaw) - ths)}

    def feasible(self, swing_side: str, stance: tuple, x, y, yaw, tol: float = 1e-9) -> np.ndarray:
        c = self.cfg
        m = self.step_metrics(swing_side, stance, x, y, yaw)
        ok = ((np.abs(m["length"]) <= c.max_step_length + tol)
              & (m["width"] >= c.min_step_width - tol) & (m["width"] <= c.max_step_width + tol)
              & (np.abs(m["yaw_change"]) <= c.max_yaw_change + tol))
        if np.any(ok):
            a = foot_corners(x, y, yaw, self.foot)
            b = foot_corners(*stance, self.foot)
            ok &= ~rectangles_intersect(a, b)
        return ok

    def violations(self, swing_side: str, stance: tuple, x: float, y: float, yaw: float,
                   duration: float, tol: float = 1e-9) -> list[str]:
        """Names of the constraints a footprint violates (diagnostics, tests)."""
        c = self.cfg
        m = self.step_metrics(swing_side, stance, x, y, yaw)
        out = []
        if abs(float(m["length"])) > c.max_step_length + tol:
            out.append(f"max_step_length ({float(m['length']):.4f})")
        if float(m["width"]) < c.min_step_width - tol:
            out.append(f"min_step_width ({float(m['width']):.4f})")
        if float(m["width"]) > c.max_step_width + tol:
            out.append(f"max_step_width ({float(m['width']):.4f})")
        if abs(float(m["yaw_change"])) > c.max_yaw_change + tol:
            out.append(f"max_yaw_change ({float(m['yaw_change']):.4f})")
        if not (c.min_step_duration - tol <= duration <= c.max_step_duration + tol):
            out.append(f"step_duration ({duration:.4f})")
        if rectangles_intersect(foot_corners(x, y, yaw, self.foot), foot_corners(*stance, self.foot)):
            out.append("feet_collision")
        return out

    # ---- sampling ----------------------------------------------------------------------
    def _choose(self, side: str, stance: tuple, u: UnicycleState, goal: VelocityGoal):
        """Returns (alpha, dt, pose) of the next footprint."""
        def try_alpha(alpha):
            px, py, pth = self.foot_from_unicycle(side, *integrate_unicycle(u, goal.scaled(alpha), self._dts))
            ok = self.feasible(side, stance, px, py, pth)
            if not np.any(ok):
                return None
            i = int(np.argmax(ok))  # first feasible = closest to nominal
            return self._dts[i], (float(px[i]), float(py[i]), float(pth[i]))

        r = try_alpha(1.0)
        if r is not None:
            return 1.0, r[0], r[1]
        lo, hi, best = 0.0, 1.0, None
        for _ in range(14):
            mid = 0.5 * (lo + hi)
            r = try_alpha(mid)
            if r is None:
                hi = mid
            else:
                lo, best = mid, r
        if best is None:
            px, py, pth = self.foot_from_unicycle(side, u.x, u.y, u.theta)
            return 0.0, self.cfg.nominal_step_duration, (float(px), float(py), float(pth))
        return lo, best[0], best[1]

    def plan(self, t_start: float, feet: dict, swing_side: str, from_standing: bool,
             goal_fn: GoalFn, t_until: float, ground_z: float,
             max_steps: int = 10000) -> tuple[list[Footstep], bool]:
        """Footsteps from ``t_start`` (both feet on the ground, poses ``feet[side] = (x, y, yaw)``).

        Walking steps are sampled while the impact time is before ``t_until`` and the goal is
        non-zero; then a closing step brings the feet side by side (skipped if already).
        Returns (steps, stopped_by_goal): ``stopped_by_goal`` is True when the walk ended because
        the goal is zero / reached (not because of ``t_until``).
        """
        c = self.cfg
        rho = c.double_support_ratio
        steps: list[Footstep] = []
        side = swing_side
        stance = feet[other_side(side)]
        swing_pose = feet[side]
        u = self.unicycle_from_foot(other_side(side), *stance)
        t_prev = t_start
        first = True
        stopped = False

        def timing(dt):
            if first and from_standing:
                lift = t_start + c.initial_double_support_duration
                return lift, lift + (1.0 - rho) * dt
            return t_prev + rho * dt, t_prev + dt

        while len(steps) < max_steps:
            if t_prev >= t_until and not first:
                break
            goal = goal_fn(u)
            if goal is None or goal.is_zero():
                stopped = True
                break
            alpha, dt, pose = self._choose(side, stance, u, goal)
            lift, imp = timing(dt)
            steps.append(Footstep(side, float(imp), float(lift), float(dt), pose[0], pose[1], float(ground_z), pose[2]))
            u = UnicycleState(*[float(v) for v in integrate_unicycle(u, goal.scaled(alpha), dt)])
            swing_pose, stance = stance, pose
            side = other_side(side)
            t_prev = imp
            first = False
        # closing step: the swing foot lands parallel to the stance foot
        px, py, pth = (float(v) for v in self.foot_from_unicycle(side, u.x, u.y, u.theta))
        already = (math.hypot(px - swing_pose[0], py - swing_pose[1]) < 1e-4
                   and abs(float(wrap_angle(pth - swing_pose[2]))) < 1e-4)
        if not already:
            dt = c.nominal_step_duration
            lift, imp = timing(dt)
            steps.append(Footstep(side, float(imp), float(lift), float(dt), px, py, float(ground_z), pth))
        return steps, stopped

    def pose_goal_fn(self, target: PoseGoal, tolerance: float, speed: float = math.inf,
                     yaw_rate: float = math.inf) -> GoalFn:
        """Goal-pose mode, evaluated once per step: a unicycle that turns on the spot towards the
        target while it points more than POSE_WALK_HEADING away, then walks to it (speed
        min(`speed`, distance / step time) x cos(heading error), steering proportionally), walks
        backwards to a target behind it that is closer than POSE_BACKWARD_DISTANCE, and within
        `tolerance` turns to the target heading and stops. All saturated to the step limits and
        to `speed`, `yaw_rate`. (Walking while turning hard made the unicycle orbit the target.)"""
        c = self.cfg
        v_fwd, v_back = min(c.max_forward_speed, speed), min(c.max_backward_speed, speed)
        w_max = min(c.max_yaw_rate, yaw_rate)

        def turn(e: float) -> float:
            return min(max(e / c.nominal_step_duration, -w_max), w_max)

        def fn(u: UnicycleState) -> Optional[VelocityGoal]:
            dx, dy = target.x - u.x, target.y - u.y
            d = math.hypot(dx, dy)
            if d > tolerance:
                e = float(wrap_angle(math.atan2(dy, dx) - u.theta))
                backwards = abs(e) > math.pi / 2 and d < POSE_BACKWARD_DISTANCE
                if backwards:
                    e = float(wrap_angle(e + math.pi))
                if abs(e) > POSE_WALK_HEADING:
                    return VelocityGoal(forward=0.0, yaw_rate=turn(e), lateral=0.0)
                v = min(v_back if backwards else v_fwd, d / c.nominal_step_duration) * math.cos(e)
                return VelocityGoal(forward=-v if backwards else v, yaw_rate=turn(e), lateral=0.0)
            e = float(wrap_angle(target.yaw - u.theta))
            if abs(e) > 0.02:
                return VelocityGoal(forward=0.0, yaw_rate=turn(e), lateral=0.0)
            return None

        return fn
