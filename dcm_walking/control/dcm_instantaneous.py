"""Instantaneous DCM controller, paper eq. (7):

    r_zmp_ref = xi_ref - xidot_ref / omega + Kp (xi - xi_ref) + Ki * integral(xi - xi_ref) dt

with Kp > I_2 and Ki > 0_2 (diagonal). Applied to the DCM dynamics (2) it gives the closed loop
eq. (8): (xi - xi_ref)' = omega (I - Kp)(xi - xi_ref) - omega Ki integral(xi - xi_ref).
The unstable dynamics is not cancelled (no omega/(omega - k) gain as in Englsberger's law).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Tuple

import numpy as np

from dcm_walking.control.lipm import as_vec2, lipm_omega
from dcm_walking.control.polygon import halfspaces, project_into_polygon


@dataclass(frozen=True)
class DcmInstantaneousConfig:
    """Parameters of eq. (7). Suggested (paper presets): dt 0.01, com_height 0.53, gravity 9.81,
    kp (1.1, 1.1), ki (0.042, 0.042), integral_limit (0.1, 0.1), saturate_zmp False."""
    dt: float                            #: control period [s]
    com_height: float                    #: LIPM height z0 [m], omega = sqrt(g/z0)
    gravity: float                       #: [m/s^2]
    kp: Tuple[float, float]              #: Kp^xi diagonal (x, y); each > 1
    ki: Tuple[float, float]              #: Ki^xi diagonal (x, y); each > 0 [1/s]
    integral_limit: Tuple[float, float]  #: anti-windup clamp of |integral(xi - xi_ref)| [m s]
    saturate_zmp: bool                   #: project r_zmp_ref into the support polygon (paper: off)

    def __post_init__(self):
        validate_instantaneous(self)

    @property
    def omega(self) -> float:
        return lipm_omega(self.com_height, self.gravity)


def validate_instantaneous(c: DcmInstantaneousConfig) -> None:
    if not (np.isfinite(c.dt) and c.dt > 0):
        raise ValueError('dt must be > 0, got %r' % (c.dt,))
    lipm_omega(c.com_height, c.gravity)
    kp = as_vec2('kp', c.kp)
    if np.any(kp <= 1.0):
        raise ValueError('kp must be > 1 on both axes (eq. (7): Kp > I_2), got %s' % kp)
    ki = as_vec2('ki', c.ki)
    if np.any(ki <= 0.0):
        raise ValueError('ki must be > 0 on both axes (eq. (7): Ki > 0_2), got %s' % ki)
    lim = as_vec2('integral_limit', c.integral_limit)
    if np.any(lim <= 0.0):
        raise ValueError('integral_limit must be > 0 on both axes, got %s' % lim)
    if not isinstance(c.saturate_zmp, (bool, np.bool_)):
        raise ValueError('saturate_zmp must be a bool, got %r' % (c.saturate_zmp,))


@dataclass
class DcmControllerOutput:
    """Output of a DCM controller for one tick (world frame, planar)."""
    r_zmp_ref: np.ndarray       #: desired ZMP (eq. (7) or first knot of eq. (12)) [m]
    xi_error: np.ndarray        #: xi - xi_ref [m]
    integral: np.ndarray        #: integral(xi - xi_ref) dt [m s] (instantaneous law)
    saturated: bool             #: the ZMP was projected into the support polygon


class DcmInstantaneousController:
    """Eq. (7) with a clamped integral (anti-windup) and optional ZMP saturation.

    Per tick: set_input(xi, xi_ref, xidot_ref[, support_polygon]); advance(); output().
    The integral is updated with e_k dt before the output is computed (rectangle rule); when the
    output is saturated, that tick's increment is undone (conditional integration).
    """

    def __init__(self, config: DcmInstantaneousConfig):
        validate_instantaneous(config)
        self.config = config
        self.omega = config.omega
        self._kp = as_vec2('kp', config.kp)
        self._ki = as_vec2('ki', config.ki)
        self._lim = as_vec2('integral_limit', config.integral_limit)
        self._xi = self._xi_ref = self._xi_dot_ref = None
        self._polygon = None
        self.reset()

    def set_config(self, config: DcmInstantaneousConfig) -> None:
        """New gains (Kp, Ki, integral limit) at run time; the integral is kept (clamped to the
        new limit), so the ZMP reference does not jump by Ki * integral. dt, height and gravity
        must not change."""
        validate_instantaneous(config)
        if (config.dt, config.com_height, config.gravity) != (self.config.dt, self.config.com_height,
                                                             self.config.gravity):
            raise ValueError('dt, com_height and gravity cannot change at run time')
        self.config = config
        self._kp = as_vec2('kp', config.kp)
        self._ki = as_vec2('ki', config.ki)
        self._lim = as_vec2('integral_limit', config.integral_limit)
        self._integral = np.clip(self._integral, -self._lim, self._lim)

    def reset(self) -> None:
        """Zero the integral and forget the inputs and the last output."""
        self._integral = np.zeros(2)
        self._out = None

    @property
    def integral(self) -> np.ndarray:
        return self._integral.copy()

    def set_input(self, xi: np.ndarray, xi_ref: np.ndarray, xi_dot_ref: np.ndarray,
                  support_polygon: Optional[np.ndarray] = None) -> None:
        """Measured DCM xi, planned DCM xi_ref and its velocity xidot_ref (world, planar);
        support_polygon (V, 2) CCW is needed only if saturate_zmp."""
        self._xi = as_vec2('xi', xi)
        self._xi_ref = as_vec2('xi_ref', xi_ref)
        self._xi_dot_ref = as_vec2('xi_dot_ref', xi_dot_ref)
        self._polygon = None if support_polygon is None else np.asarray(support_polygon, float)

    def compute(self, xi, xi_ref, xi_dot_ref, integral) -> np.ndarray:
        """Eq. (7) for a given integral, without touching the state."""
        return (xi_ref - xi_dot_ref / self.omega + self._kp * (xi - xi_ref)
                + self._ki * integral)

    def advance(self) -> bool:
        if self._xi is None:
            raise RuntimeError('DcmInstantaneousController.advance() before set_input()')
        e = self._xi - self._xi_ref
        prev = self._integral
        integral = np.clip(prev + e * self.config.dt, -self._lim, self._lim)
        r = self.compute(self._xi, self._xi_ref, self._xi_dot_ref, integral)
        saturated = False
        if self.config.saturate_zmp:
            if self._polygon is None:
                raise ValueError('saturate_zmp is on but no support_polygon was given')
            halfspaces(self._polygon)  # validates
            rs = project_into_polygon(self._polygon, r)
            if np.linalg.norm(rs - r) > 1e-12:
                saturated = True
                r = rs
                integral = prev
        self._integral = integral
        self._out = DcmControllerOutput(r_zmp_ref=r, xi_error=e, integral=integral.copy(),
                                        saturated=saturated)
        return True

    def output(self) -> DcmControllerOutput:
        if self._out is None:
            raise RuntimeError('DcmInstantaneousController.output() before advance()')
        return self._out
