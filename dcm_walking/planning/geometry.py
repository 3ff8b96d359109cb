"""Planar geometry helpers: angle wrapping, foot rectangles, rectangle intersection (SAT)."""
from __future__ import annotations

import numpy as np

from .config import FootGeometryConfig

__all__ = ["wrap_angle", "rot2", "foot_corners", "rectangles_intersect", "point_in_foot", "yaw_to_quat_xyzw"]


def wrap_angle(a):
    """Wrap to [-pi, pi)."""
    return (np.asarray(a) + np.pi) % (2.0 * np.pi) - np.pi


def rot2(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s], [s, c]])


def foot_corners(x, y, yaw, foot: FootGeometryConfig, margin: float = 0.0) -> np.ndarray:
    """Corners (..., 4, 2) in the world of the sole rectangle(s) at pose(s) (x, y, yaw)."""
    x, y, yaw = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float), np.asarray(yaw, float))
    hx0, hx1 = -foot.foot_back - margin, foot.foot_front + margin
    hy = foot.foot_width / 2 + margin
    local = np.array([[hx0, -hy], [hx1, -hy], [hx1, hy], [hx0, hy]])
    c, s = np.cos(yaw)[..., None], np.sin(yaw)[..., None]
    wx = x[..., None] + c * local[:, 0] - s * local[:, 1]
    wy = y[..., None] + s * local[:, 0] + c * local[:, 1]
    return np.stack([wx, wy], axis=-1)


def rectangles_intersect(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Separating-axis test for convex quadrilaterals a, b of shape (..., 4, 2) (broadcast).

    Returns a bool array (...,): True where the (closed) rectangles overlap. The four candidate
    axes (the normals of two edges of each) are projected on at once.
    """
    a, b = np.broadcast_arrays(np.asarray(a, float), np.asarray(b, float))
    e = np.concatenate([a[..., 1:3, :] - a[..., 0:2, :], b[..., 1:3, :] - b[..., 0:2, :]], axis=-2)
    axes = np.stack([-e[..., 1], e[..., 0]], axis=-1)                  # (..., 4 axes, 2)
    pa = axes @ np.swapaxes(a, -1, -2)                                 # (..., 4 axes, 4 corners)
    pb = axes @ np.swapaxes(b, -1, -2)
    sep = (pa.max(-1) < pb.min(-1)) | (pb.max(-1) < pa.min(-1))
    return ~sep.any(-1)


def point_in_foot(px, py, x, y, yaw, foot: FootGeometryConfig, tol: float = 1e-9) -> np.ndarray:
    """True where point (px, py) is inside the sole rectangle at (x, y, yaw)."""
    dx, dy = np.asarray(px) - x, np.asarray(py) - y
    c, s = np.cos(yaw), np.sin(yaw)
    lx, ly = c * dx + s * dy, -s * dx + c * dy
    return ((lx >= -foot.foot_back - tol) & (lx <= foot.foot_front + tol)
            & (np.abs(ly) <= foot.foot_width / 2 + tol))


def quat_xyzw_to_yaw(q_xyzw) -> np.ndarray:
    """Yaw (z-y-x convention) of unit quaternion(s) (..., 4), order x, y, z, w; vectorized."""
    q = np.asarray(q_xyzw, float)
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def yaw_to_quat_xyzw(yaw) -> np.ndarray:
    """Quaternion(s) (..., 4), order x, y, z, w (ROS / scipy), of a rotation about world z."""
    h = 0.5 * np.asarray(yaw, float)
    z = np.zeros_like(h)
    return np.stack([z, z, np.sin(h), np.cos(h)], axis=-1)
