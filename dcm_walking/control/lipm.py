"""Linear inverted pendulum (paper Sec. II-C, eq. (1)-(3)) and the DCM helpers shared by the
controllers, the tests and the benchmark. All quantities are planar (x, y) in the world frame.
"""
from __future__ import annotations

import numpy as np


def lipm_omega(com_height: float, gravity: float) -> float:
    """omega = sqrt(g / z0), the inverse of the pendulum time constant (eq. (1))."""
    if not (com_height > 0 and np.isfinite(com_height)):
        raise ValueError('com_height must be > 0, got %r' % (com_height,))
    if not (gravity > 0 and np.isfinite(gravity)):
        raise ValueError('gravity must be > 0, got %r' % (gravity,))
    return float(np.sqrt(gravity / com_height))


def dcm_transition(omega: float, dt: float):
    """(F, G) of the DCM prediction model with a piecewise-constant ZMP, eq. (9):
    xi_{k+1} = F xi_k + G r_k with F = e^{omega dt}, G = 1 - e^{omega dt} (scalars, x and y alike).
    """
    F = float(np.exp(omega * dt))
    return F, 1.0 - F


def lipm_step(x: np.ndarray, xi: np.ndarray, r_zmp: np.ndarray, omega: float, dt: float):
    """Exact integration of the LIPM (3) over dt with the ZMP held constant (zero-order hold).

    xi(t) = r + e^{w t}(xi0 - r);  x(t) = r + e^{-w t}(x0 - r) + sinh(w t)(xi0 - r).
    Returns (x, xdot, xi) at t0 + dt.
    """
    x = np.asarray(x, float)
    xi = np.asarray(xi, float)
    r = np.asarray(r_zmp, float)
    ep, em = np.exp(omega * dt), np.exp(-omega * dt)
    xi_n = r + ep * (xi - r)
    x_n = r + em * (x - r) + 0.5 * (ep - em) * (xi - r)
    xdot_n = omega * (xi_n - x_n)
    return x_n, xdot_n, xi_n


def min_jerk(tau: float):
    """Minimum-jerk blend s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 on [0, 1] (clamped), with its
    first and second derivatives w.r.t. tau; s' and s'' vanish at both ends (C2 junctions)."""
    t = min(max(float(tau), 0.0), 1.0)
    s = t ** 3 * (10.0 - 15.0 * t + 6.0 * t * t)
    ds = 30.0 * t * t * (1.0 - t) ** 2
    dds = 60.0 * t * (1.0 - t) * (1.0 - 2.0 * t)
    return s, ds, dds


def as_vec2(name: str, value) -> np.ndarray:
    """A finite 2-vector from `value` (scalar broadcast to both axes); ValueError naming `name`."""
    v = np.asarray(value, dtype=float)
    if v.ndim == 0:
        v = np.full(2, float(v))
    if v.shape != (2,):
        raise ValueError('%s must be a scalar or a 2-vector, got shape %s' % (name, v.shape))
    if not np.isfinite(v).all():
        raise ValueError('%s must be finite, got %s' % (name, v))
    return v
