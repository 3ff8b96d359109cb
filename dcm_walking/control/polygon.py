"""Planar support polygons: convex hull, half-space form, centroid, distance.

Used by the MPC's ZMP constraints (eq. (10): A_c r <= b_c), by the ZMP validity check of the
estimator and by the safe standing reference (DCM to the middle of the support polygon).
Every polygon here is a (V, 2) array of vertices in the world plane, counter-clockwise.
"""
from __future__ import annotations

import numpy as np

from dcm_walking.robot.icub import FOOT_X_MAX, FOOT_X_MIN, FOOT_Y_HALF


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Convex hull (counter-clockwise, no repeated first vertex) of (P, 2) points.

    Andrew's monotone chain on Python floats (fast for the few points of two feet);
    collinear points are dropped.
    """
    pts = sorted(set(map(tuple, np.asarray(points, dtype=float).reshape(-1, 2).tolist())))
    if len(pts) <= 2:
        return np.array(pts, dtype=float).reshape(-1, 2)

    def chain(seq):
        out = []
        for p in seq:
            while len(out) >= 2:
                o, a = out[-2], out[-1]
                if (a[0] - o[0]) * (p[1] - o[1]) - (a[1] - o[1]) * (p[0] - o[0]) > 1e-14:
                    break
                out.pop()
            out.append(p)
        return out

    lower, upper = chain(pts), chain(reversed(pts))
    return np.array(lower[:-1] + upper[:-1])


def halfspaces(polygon: np.ndarray):
    """(A, b) with unit-norm rows such that A p <= b  <=>  p inside the convex CCW polygon.

    Row i belongs to the edge from vertex i to vertex i+1 (outward normal).
    """
    v = np.asarray(polygon, dtype=float)
    if v.ndim != 2 or v.shape[1] != 2 or len(v) < 3:
        raise ValueError('polygon must be (V>=3, 2), got shape %s' % (v.shape,))
    e = np.empty_like(v)
    e[:-1] = v[1:] - v[:-1]
    e[-1] = v[0] - v[-1]
    n = np.empty_like(v)
    n[:, 0] = e[:, 1]
    n[:, 1] = -e[:, 0]
    norm = np.sqrt(n[:, 0] ** 2 + n[:, 1] ** 2)
    if norm.min() < 1e-12:
        raise ValueError('polygon has a degenerate (zero-length) edge')
    A = n / norm[:, None]
    b = A[:, 0] * v[:, 0] + A[:, 1] * v[:, 1]
    if (A @ v.mean(axis=0) - b).max() > 1e-12:
        raise ValueError('polygon is not convex counter-clockwise')
    return A, b


def signed_distance(polygon: np.ndarray, p: np.ndarray) -> float:
    """max_i (a_i p - b_i): negative inside (depth to the nearest edge line), positive outside.

    Outside, this is the distance to the farthest violated edge line, a lower bound of the
    Euclidean distance to the polygon (exact off the corner regions).
    """
    A, b = halfspaces(polygon)
    return float(np.max(A @ np.asarray(p, float)[:2] - b))


def centroid(polygon: np.ndarray) -> np.ndarray:
    """Area centroid of a convex CCW polygon (vertex mean for degenerate ones)."""
    v = np.asarray(polygon, dtype=float)
    if len(v) < 3:
        return v.mean(axis=0)
    x, y = v[:, 0], v[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    c = x * yn - xn * y
    a = c.sum() / 2.0
    if abs(a) < 1e-14:
        return v.mean(axis=0)
    return np.array([((x + xn) * c).sum(), ((y + yn) * c).sum()]) / (6.0 * a)


def foot_rectangle(x: float, y: float, yaw: float, margin: float) -> np.ndarray:
    """Corners (4x2, CCW) of the iCub foot rectangle of a sole frame at planar pose (x, y, yaw),
    shrunk by `margin` (negative enlarges). Same rectangle as robot.icub.sole_polygon."""
    local = np.array([[FOOT_X_MIN + margin, -FOOT_Y_HALF + margin],
                      [FOOT_X_MAX - margin, -FOOT_Y_HALF + margin],
                      [FOOT_X_MAX - margin, FOOT_Y_HALF - margin],
                      [FOOT_X_MIN + margin, FOOT_Y_HALF - margin]])
    if FOOT_X_MAX - FOOT_X_MIN - 2 * margin <= 0 or 2 * FOOT_Y_HALF - 2 * margin <= 0:
        raise ValueError('margin %.4f leaves an empty foot rectangle' % margin)
    c, s = np.cos(yaw), np.sin(yaw)
    R = np.array([[c, -s], [s, c]])
    return local @ R.T + np.array([x, y])


def support_polygon(left_pose, right_pose, left_contact: bool, right_contact: bool,
                    margin: float) -> np.ndarray:
    """Support polygon of the feet in contact: one foot rectangle (single support) or the convex
    hull of both (double support). Poses are planar (x, y, yaw) of the sole frames.
    Raises ValueError if no foot is in contact."""
    rects = []
    if left_contact:
        rects.append(foot_rectangle(*left_pose, margin))
    if right_contact:
        rects.append(foot_rectangle(*right_pose, margin))
    if not rects:
        raise ValueError('no foot in contact: the support polygon is empty')
    if len(rects) == 1:
        return rects[0]
    return convex_hull(np.vstack(rects))


def project_into_polygon(polygon: np.ndarray, p: np.ndarray) -> np.ndarray:
    """The point of the convex CCW polygon nearest to p (p itself if inside)."""
    v = np.asarray(polygon, dtype=float)
    p = np.asarray(p, dtype=float)[:2]
    A, b = halfspaces(v)
    if np.all(A @ p <= b):
        return p.copy()
    a = v
    e = np.roll(v, -1, axis=0) - v
    t = np.clip(np.einsum('ij,ij->i', p - a, e) / np.einsum('ij,ij->i', e, e), 0.0, 1.0)
    cand = a + t[:, None] * e
    return cand[np.argmin(np.linalg.norm(cand - p, axis=1))]
