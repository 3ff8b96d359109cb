"""Prepare robot: min-jerk joint-space move from the current posture to the walking posture.

walking-controllers does this before walking starts (joint-space interpolation over a few
seconds, sent as position references). Min-jerk profile: tau = t / T,
    s(t) = s0 + (s1 - s0) (10 tau^3 - 15 tau^4 + 6 tau^5),
zero velocity and acceleration at both ends.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np


@dataclass(frozen=True)
class PrepareRobotConfig:
    duration: float          #: time of the move [s] (walking-controllers: a few seconds)

    def validate(self) -> None:
        if not isinstance(self.duration, (int, float)) or isinstance(self.duration, bool) \
                or not math.isfinite(self.duration) or self.duration <= 0:
            raise ValueError('PrepareRobotConfig.duration: must be a finite number > 0, got %r'
                             % (self.duration,))


@dataclass(frozen=True)
class PrepareRobotOutput:
    s: np.ndarray            #: joint positions
    sdot: np.ndarray         #: joint velocities
    sddot: np.ndarray        #: joint accelerations
    t: float                 #: time since start [s]
    done: bool               #: t >= duration (the goal is held from then on)


class MinJerkJointInterpolator:
    """set_input(s_start, s_goal) once; then advance(dt) every tick and read output()."""

    def __init__(self, cfg: PrepareRobotConfig):
        cfg.validate()
        self.cfg = cfg
        self._s0: Optional[np.ndarray] = None
        self._s1: Optional[np.ndarray] = None
        self._t = 0.0

    def set_input(self, s_start: np.ndarray, s_goal: np.ndarray) -> Optional[str]:
        """Start a new move (time restarts at 0). Returns a reason if rejected."""
        a = np.asarray(s_start, dtype=float)
        b = np.asarray(s_goal, dtype=float)
        if a.ndim != 1 or a.shape != b.shape:
            return 's_start %s and s_goal %s must be vectors of equal size' % (a.shape, b.shape)
        if not (np.isfinite(a).all() and np.isfinite(b).all()):
            return 's_start / s_goal must be finite'
        self._s0, self._s1, self._t = a.copy(), b.copy(), 0.0
        return None

    def advance(self, dt: float) -> None:
        if self._s0 is None:
            raise RuntimeError('MinJerkJointInterpolator.set_input() must be called first')
        if not (math.isfinite(dt) and dt >= 0):
            raise ValueError('dt must be finite and >= 0, got %r' % (dt,))
        self._t += dt

    def sample(self, t: float) -> PrepareRobotOutput:
        if self._s0 is None:
            raise RuntimeError('MinJerkJointInterpolator.set_input() must be called first')
        T = self.cfg.duration
        tau = min(max(t / T, 0.0), 1.0)
        d = self._s1 - self._s0
        p = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
        dp = (30 * tau**2 - 60 * tau**3 + 30 * tau**4) / T
        ddp = (60 * tau - 180 * tau**2 + 120 * tau**3) / T**2
        if tau >= 1.0:
            dp = ddp = 0.0
        return PrepareRobotOutput(s=self._s0 + p * d, sdot=dp * d, sddot=ddp * d, t=t,
                                  done=t >= T)

    def output(self) -> PrepareRobotOutput:
        return self.sample(self._t)
