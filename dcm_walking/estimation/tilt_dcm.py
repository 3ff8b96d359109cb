"""The DCM the step adjustment sees: the estimated DCM, corrected for the stance sole's tilt that
the legged odometry cannot see (our addition; docs/design.md 'The step adjustment's DCM: the
stance sole's tilt').

The legged odometry (legged_odometry.py) holds the stance sole flat on the floor. When a push
turns the robot onto one edge of that sole, the whole robot rotates about the edge while every
joint angle stays the same: the estimate sees none of it (measured: true pelvis roll +6.8 deg,
estimate +2.0, after a 60 N lateral push; the estimated DCM error stayed under 1 cm, so the step
adjustment did not move the landing and the robot fell). The IMU sees the tilt. Used in the
odometry itself it also changes the balance loop, which is tuned on the flat estimate (with it
18 of the 24 walked push cells fell, docs/results.md#pushes). So the tilt is used here only, for
the landing: the robot as estimated, turned about the stance sole's origin by the part of the
IMU's tilt beyond the odometry's that exceeds a dead zone,

    D = exp(w'),  w = log(R_tilt R_flat^T),  w' = w (|w| - dead_zone)+ / |w|,
    dc = (D - I) (p_world_com - p_world_stance)          (planar part),
    xi_step = xi + dc + dc_dot / omega,

R_flat the odometry's base orientation, R_tilt the same yaw with the IMU's roll and pitch, dc_dot
a first-order low-pass (rate_time_constant) of dc's finite difference. Turning about the sole's
origin rather than the edge the sole rests on changes dc by (I - D) e, e the origin-to-edge
offset (<= 4.5 cm): under 0.1 mm horizontally for 10 deg. At a contact switch dc jumps (new
stance sole, re-flattened base): its rate is held over that tick instead of differentiated.
The turn is about the odometry's stance sole, so it holds only while that sole carries the robot:
below min_stance_share of the total normal force (double support, a bounce, a stance that
chatters between the feet at a landing) there is no correction (measured: a landing whose stance
switched on 4 ticks of 5 gave 10-36 cm of correction from the swing foot's tilt in the air).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin


@dataclass(frozen=True)
class TiltDcmConfig:
    """Suggested: enabled False (True with the step adjustment), dead_zone 0.0175 (1 deg),
    rate_time_constant 0.1, min_stance_share 0.5."""
    enabled: bool               #: correct the step adjustment's DCM for the unseen tilt
    dead_zone: float            #: [rad] tilt disagreement left uncorrected (walking noise: p99 ~2 deg pitch)
    rate_time_constant: float   #: [s] low-pass of the correction's rate (0: the raw difference)
    min_stance_share: float     #: share of the total normal force on the stance sole for a correction
    dt: float                   #: [s] control period
    omega: float                #: [1/s] LIPM frequency of the DCM

    def __post_init__(self):
        if not isinstance(self.enabled, (bool, np.bool_)):
            raise ValueError('step_dcm_tilt.enabled must be a bool, got %r' % (self.enabled,))
        for name in ('dead_zone', 'rate_time_constant'):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                raise ValueError('step_dcm_tilt.%s must be finite and >= 0, got %r' % (name, v))
        if not (np.isfinite(self.min_stance_share) and 0.5 <= self.min_stance_share <= 1.0):
            raise ValueError('step_dcm_tilt.min_stance_share must be in [0.5, 1], got %r'
                             % (self.min_stance_share,))
        if self.dead_zone >= np.pi / 2:
            raise ValueError('step_dcm_tilt.dead_zone must be below pi/2 rad, got %r' % (self.dead_zone,))
        for name in ('dt', 'omega'):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ValueError('step_dcm_tilt.%s must be finite and > 0, got %r' % (name, v))


def tilt_only(R_world_base_imu: np.ndarray, R_world_base_flat: np.ndarray) -> np.ndarray:
    """The IMU's roll and pitch with the odometry's yaw (rpy as the odometry composes them)."""
    rpy_i = pin.rpy.matrixToRpy(np.asarray(R_world_base_imu, float))
    yaw = pin.rpy.matrixToRpy(np.asarray(R_world_base_flat, float))[2]
    return pin.utils.rpyToMatrix(float(rpy_i[0]), float(rpy_i[1]), float(yaw))


def unseen_rotation(R_world_base_imu, R_world_base_flat, dead_zone: float) -> np.ndarray:
    """D: the rotation that takes the flat estimate's base onto the IMU's tilt, less the dead
    zone (about the same axis)."""
    R_f = np.asarray(R_world_base_flat, float)
    w = pin.log3(tilt_only(R_world_base_imu, R_f) @ R_f.T)
    a = float(np.linalg.norm(w))
    if a <= dead_zone:
        return np.eye(3)
    return pin.exp3(w * ((a - dead_zone) / a))


class TiltDcm:
    """Per tick: set_input(R_world_base_imu, R_world_base_flat, p_world_com, p_world_stance,
    stance_switches, xi, stance_share); advance(); output() -> xi_step (2,). Disabled, or the
    stance sole carrying less than min_stance_share of the normal force: xi_step = xi."""

    def __init__(self, config: TiltDcmConfig):
        self.config = config
        self.reset()

    def reset(self) -> None:
        self._inp = None
        self._last = None      # (stance_switches, dc) of the last tick
        self._rate = np.zeros(2)
        self._out = None
        self.correction = np.zeros(2)   #: xi_step - xi of the last tick [m]

    def set_input(self, R_world_base_imu, R_world_base_flat, p_world_com, p_world_stance,
                  stance_switches: int, xi, stance_share: float = 1.0) -> None:
        """stance_share: the stance sole's normal force over both soles' (1 in single support)."""
        self._inp = (R_world_base_imu, R_world_base_flat, np.asarray(p_world_com, float),
                     np.asarray(p_world_stance, float), int(stance_switches),
                     np.asarray(xi, float), float(stance_share))

    def advance(self) -> bool:
        if self._inp is None:
            raise RuntimeError('TiltDcm.advance() before set_input()')
        R_imu, R_flat, p_com, p_stance, switches, xi, share = self._inp
        c = self.config
        if not c.enabled or not share >= c.min_stance_share:    # (a NaN share: no correction)
            self._last, self._rate = None, np.zeros(2)
            self.correction = np.zeros(2)
            self._out = xi.copy()
            return True
        D = unseen_rotation(R_imu, R_flat, c.dead_zone)
        dc = ((D - np.eye(3)) @ (p_com - p_stance))[:2]
        if self._last is not None and self._last[0] == switches:
            raw = (dc - self._last[1]) / c.dt
            a = c.dt / (c.rate_time_constant + c.dt)
            self._rate = self._rate + a * (raw - self._rate)
        # first tick / a contact switch: dc jumped with the new stance sole; the rate is held
        self._last = (switches, dc)
        self.correction = dc + self._rate / c.omega
        self._out = xi + self.correction
        return True

    def output(self) -> np.ndarray:
        if self._out is None:
            raise RuntimeError('TiltDcm.output() before advance()')
        return self._out.copy()
