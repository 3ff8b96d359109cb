"""Kalman filter of the planar CoM on the LIPM, with the measured ZMP as its input (beyond the
paper).

The DCM xi = x + xdot / omega (Sec. II-C) needs the CoM velocity, which the kinematics give as
J_com(q) nu: joint velocities from 12-bit encoders differentiated at 100 Hz (0.15 rad/s steps),
low-passed at 10 Hz. That velocity is noisy (the measured DCM jitters by several cm tick to tick)
and the low-pass delays it. The LIPM of eq. (3), x_ddot = omega^2 (x - r), predicts the CoM
acceleration from the ZMP r that the F/T sensors measure, so a Kalman filter on [x, xdot] per
axis, with the kinematic CoM position and velocity as measurements, smooths the velocity
without the lag of a low-pass.

    prediction (exact discretization of eq. (3) over T, the ZMP measured at the previous tick held):
        [x; xdot]+ = Phi [x; xdot] + Gamma r,
        Phi = [[ch, sh / omega], [omega sh, ch]],  Gamma = [1 - ch; -omega sh],
        ch = cosh(omega T), sh = sinh(omega T)
    process noise: white CoM acceleration of std acc_noise (the LIPM's model error: angular
        momentum, CoM height changes, ZMP measurement noise), Q = acc^2 [[T^4/4, T^3/2], [T^3/2, T^2]]
    measurement: [x; xdot] with std pos_noise, vel_noise.

Both axes share the model and noise, so they share one 2 x 2 covariance.
Usage per tick: set_input(p_com_xy, v_com_xy, r_zmp_xy or None); advance(); output().
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np


@dataclass(frozen=True)
class LipmComFilterConfig:
    """Suggested: dt 0.01, omega sqrt(9.81 / 0.52), acc_noise 1.0, pos_noise 0.002,
    vel_noise 0.05."""
    dt: float            #: control period T [s]
    omega: float         #: LIPM natural frequency sqrt(g / z0) [1/s]
    acc_noise: float     #: std of the CoM acceleration the LIPM does not model [m/s^2]
    pos_noise: float     #: std of the kinematic CoM position [m]
    vel_noise: float     #: std of the kinematic CoM velocity [m/s]

    def __post_init__(self):
        for name in ('dt', 'omega', 'acc_noise', 'pos_noise', 'vel_noise'):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) \
                    or v <= 0:
                raise ValueError('LipmComFilterConfig.%s must be a finite number > 0, got %r'
                                 % (name, v))


class LipmComFilter:
    """Planar CoM [x, xdot] per axis, eq. (3) as the process model, the ZMP as input."""

    def __init__(self, config: LipmComFilterConfig):
        self.config = c = config
        ch, sh = math.cosh(c.omega * c.dt), math.sinh(c.omega * c.dt)
        self.Phi = np.array([[ch, sh / c.omega], [c.omega * sh, ch]])
        self.Gamma = np.array([1.0 - ch, -c.omega * sh])
        T = c.dt
        self.Q = c.acc_noise ** 2 * np.array([[T ** 4 / 4, T ** 3 / 2], [T ** 3 / 2, T ** 2]])
        self.R = np.diag([c.pos_noise ** 2, c.vel_noise ** 2])
        self.reset()

    def reset(self) -> None:
        self._x = None          #: (2 axes, [x, xdot])
        self._P = None
        self._r_prev = None     #: ZMP measured at the previous tick
        self._inp = None

    def set_input(self, p_com_xy, v_com_xy, r_zmp_xy: Optional[np.ndarray]) -> None:
        """Kinematic CoM position and velocity (2 each); the measured ZMP (2), or None when it is
        not valid (no contact): the prediction then assumes the ZMP under the CoM (no
        acceleration)."""
        self._inp = (np.asarray(p_com_xy, float)[:2], np.asarray(v_com_xy, float)[:2],
                     None if r_zmp_xy is None else np.asarray(r_zmp_xy, float)[:2])

    def advance(self) -> None:
        if self._inp is None:
            raise RuntimeError('LipmComFilter.advance() before set_input()')
        p, v, r = self._inp
        z = np.stack([p, v], axis=1)          # (axis, [x, xdot])
        if self._x is None:
            self._x, self._P = z.copy(), self.R.copy()
            self._r_prev = r
            return
        x = self._x
        # the ZMP over the last period: the one measured at its start, held (as the model's
        # discretization assumes); without a valid one, under the CoM (no acceleration)
        r_prev = x[:, 0] if self._r_prev is None else self._r_prev
        self._r_prev = r
        x = x @ self.Phi.T + np.outer(r_prev, self.Gamma)                 # prediction
        P = self.Phi @ self._P @ self.Phi.T + self.Q
        K = P @ np.linalg.inv(P + self.R)                                 # update
        self._x = x + (z - x) @ K.T
        self._P = (np.eye(2) - K) @ P

    def output(self):
        """(p_com_xy, v_com_xy) filtered (2 each)."""
        if self._x is None:
            raise RuntimeError('LipmComFilter.output() before advance()')
        return self._x[:, 0].copy(), self._x[:, 1].copy()
