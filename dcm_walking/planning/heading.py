"""Heading hold for the unicycle goal (our addition; the paper's planner is open loop in yaw).

The planner plans in its own odom frame and the controllers track the plan relative to the stance
foot (estimation/reanchor.py), so a stance foot that turns on the floor (yaw slip) or a foot that
lands turned rotates the whole plan in the world, unseen: legged odometry assumes the stance foot
does not move. Measured on iCub at 0.35 m/s in position mode: 0.03 rad per stride, a 0.5 rad veer
over 5 m (a straight walk ends 1.5 m to the side and 10 % short).

The IMU sees the world heading. `HeadingFeedback` holds a world heading reference ``psi_ref`` (the
heading when walking started, advanced by the commanded yaw rate) and adds a yaw-rate correction
to the goal handed to the unicycle planner:

    wz = wz_goal - sat(k (psi - psi_ref), max_correction)

where the error ``psi - psi_ref`` (``psi`` the measured heading) is low-passed (time constant tau)
because the pelvis sways in yaw with every step; ``psi_ref`` advances at the commanded yaw rate
sample by sample from the time the plan starts turning, so a commanded turn is no error. ``psi_ref`` stays within ``max_error`` of ``psi`` (anti-windup: a robot that
cannot turn as fast as asked is not asked to catch up afterwards). A zero goal (stop) passes
unchanged and resets the reference: the next walk holds the heading it starts with.

The loop delay is the low-pass, the replan period and the next touch-down (the goal takes effect
at a merge point): about 1-1.5 s, so k stays well below pi / (2 delay) ~ 1 /s. A constant drift of
d rad/s leaves a heading error of d / k.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Tuple

import numpy as np

from .geometry import wrap_angle

__all__ = ["GoalSender", "HeadingConfig", "HeadingFeedback"]


@dataclass(frozen=True)
class HeadingConfig:
    enabled: bool                 #: False: goals pass unchanged (the paper's open-loop planner)
    gain: float                   #: k [1/s]: yaw-rate correction per rad of heading error
    max_correction: float         #: [rad/s] bound of the correction
    max_error: float              #: [rad] psi_ref stays within this of the measured heading
    filter_time_constant: float   #: tau [s] of the heading low-pass (0 = no filter)

    def __post_init__(self):
        if not isinstance(self.enabled, (bool, np.bool_)):
            raise ValueError("heading.enabled must be a bool")
        for name, lo in (("gain", 0.0), ("max_correction", 0.0), ("max_error", 0.0)):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > lo):
                raise ValueError(f"heading.{name} must be a finite number > {lo}, got {v!r}")
        tau = self.filter_time_constant
        if not (isinstance(tau, (int, float)) and math.isfinite(tau) and tau >= 0.0):
            raise ValueError(f"heading.filter_time_constant must be >= 0, got {tau!r}")



class HeadingFeedback:
    """``add_measurement(t, psi)`` on every IMU sample, ``goal(t, vx, vy, wz)`` at replan ticks."""

    def __init__(self, config: HeadingConfig) -> None:
        if not isinstance(config, HeadingConfig):
            raise ValueError("HeadingFeedback: config must be a HeadingConfig")
        self.config = config
        self.initialize()

    def initialize(self) -> None:
        self._t: Optional[float] = None       # time of the last measurement
        self._raw: Optional[float] = None     # last heading, unwrapped
        self._psi_ref: Optional[float] = None  # None: not walking
        self._rates: list = []                # [(t_from, wz)]: the commanded yaw rate that advances psi_ref
        self._err = 0.0                       # low-passed psi - psi_ref
        self.last_error = 0.0
        self.last_correction = 0.0

    @property
    def heading(self) -> Optional[float]:
        """Measured heading, unwrapped [rad] (None before the first measurement)."""
        return self._raw

    @property
    def reference(self) -> Optional[float]:
        return self._psi_ref

    @property
    def error(self) -> float:
        """Low-passed heading error psi - psi_ref [rad] (0 when not walking)."""
        return self._err

    def add_measurement(self, t: float, psi: float) -> None:
        """One heading measurement (world yaw [rad], any wrap) at time t (non-decreasing)."""
        if not (math.isfinite(t) and math.isfinite(psi)):
            raise ValueError("heading measurement must be finite")
        if self._t is None:
            self._t, self._raw = float(t), float(psi)
            return
        if t < self._t:
            raise ValueError(f"heading measurement went back in time ({t} < {self._t})")
        dt = t - self._t
        self._raw += float(wrap_angle(psi - self._raw))
        self._t = float(t)
        if self._psi_ref is None:
            return   # standing: nothing held, nothing filtered
        c = self.config
        # the reference turns at the commanded rate, sample by sample, and the ERROR is low-passed:
        # filtering the heading itself would lag a commanded turn by wz * tau and read as an error
        self._psi_ref += self._turned(t - dt, t)
        while len(self._rates) > 1 and self._rates[1][0] <= t:
            self._rates.pop(0)   # rates that ended before t are integrated already
        self._psi_ref = self._raw + float(np.clip(self._psi_ref - self._raw, -c.max_error, c.max_error))
        e = self._raw - self._psi_ref
        tau = c.filter_time_constant
        a = 1.0 if tau == 0.0 else 1.0 - math.exp(-dt / tau)
        self._err += a * (e - self._err)

    def set_rate(self, t_from: float, yaw_rate: float) -> None:
        """The reference turns at yaw_rate from t_from on: the time the plan starts turning with the
        commanded rate (GoalSender: the first lift-off after the goal's merge point). Advancing it
        from the command's arrival instead would read the plan's start-up lag (the initial double
        support, the step under way) as a heading error, and every commanded turn would overshoot."""
        if self._psi_ref is None:
            return
        t_from = max(float(t_from), self._rates[-1][0] if self._rates else -math.inf)
        self._rates = [r for r in self._rates if r[0] < t_from] + [(t_from, float(yaw_rate))]

    def _turned(self, t0: float, t1: float) -> float:
        """Integral of the scheduled yaw rate over [t0, t1]."""
        out = 0.0
        for k, (ta, wz) in enumerate(self._rates):
            tb = self._rates[k + 1][0] if k + 1 < len(self._rates) else math.inf
            lo, hi = max(t0, ta), min(t1, tb)
            if hi > lo:
                out += wz * (hi - lo)
        return out

    @staticmethod
    def is_walking_goal(forward: float, lateral: float, yaw_rate: float) -> bool:
        return abs(forward) > 1e-12 or abs(lateral) > 1e-12 or abs(yaw_rate) > 1e-12

    def goal(self, t: float, forward: float, lateral: float, yaw_rate: float) -> Tuple[float, float, float]:
        """The goal for the unicycle planner at time t: (forward, lateral, yaw_rate + correction).
        Call it with every measurement up to t added (the node waits for the sample stamped t)."""
        walking = self.is_walking_goal(forward, lateral, yaw_rate)
        if not walking or not self.config.enabled or self._raw is None:
            self._psi_ref = None
            self._err = 0.0
            self._rates = []
            self.last_error = self.last_correction = 0.0
            return forward, lateral, yaw_rate
        c = self.config
        if self._psi_ref is None:      # a walk starts: hold the heading it starts with
            self._psi_ref, self._err = self._raw, 0.0
            self._rates = [(float(t), 0.0)]
        corr = float(np.clip(-c.gain * self._err, -c.max_correction, c.max_correction))
        self.last_error, self.last_correction = self._err, corr
        return forward, lateral, yaw_rate + corr


class GoalSender:
    """Hands the user's goal, with the heading correction, to a WalkingPlanner at a replan tick
    (the planner node does exactly this; tests drive it without ROS).

    A changed correction alone is not sent in the initial double support of a start from
    standing: a goal merged there restarts that double support, and with a correction that
    changes at every replan tick the robot would never lift a foot."""

    def __init__(self, planner, heading: HeadingFeedback) -> None:
        self.planner, self.heading = planner, heading
        self.sent: Optional[Tuple[float, float, float]] = None       # last goal handed over
        self.sent_user: Optional[Tuple[float, float, float]] = None  # the user's goal it came from

    def update(self, t: float, user_goal: Tuple[float, float, float]) -> Tuple[float, float, float]:
        """user_goal = (forward, lateral, yaw_rate), already saturated; returns the goal in force."""
        user_goal = tuple(float(v) for v in user_goal)
        goal = self.heading.goal(t, *user_goal)
        if goal != self.sent and (user_goal != self.sent_user or not self.planner.is_starting(t)):
            user_changed = self.sent_user is None or user_goal[2] != self.sent_user[2]
            self.planner.set_goal(forward=goal[0], yaw_rate=goal[2], lateral=goal[1], t_apply=t)
            self.planner.advance(t)   # merge it now (the node advances to t right after anyway)
            self.sent, self.sent_user = goal, user_goal
            if user_changed:   # the plan starts turning at the first lift-off after the merge
                t_m = self.planner.merge_times[-1] if self.planner.merge_times else t
                lifts = [f.lift_off_time for f in self.planner.footsteps()
                         if f.lift_off_time is not None and f.lift_off_time >= t_m - 1e-9]
                self.heading.set_rate(min(lifts) if lifts else t, user_goal[2])
        return self.sent if self.sent is not None else user_goal
