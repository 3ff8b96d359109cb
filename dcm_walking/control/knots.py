"""The MPC's inputs on its knot grid: the planned DCM at t, t+T, ..., t+NT and the ZMP
constraints (10) of each knot's planned support polygon, sampled from a DcmReference."""
from __future__ import annotations

from typing import Dict, Optional

import numpy as np

from dcm_walking.control.polygon import halfspaces, support_polygon


def pad_halfspaces(A_poly: np.ndarray, b_poly: np.ndarray, max_edges: int):
    """One polygon's (A (E, 2), b (E)) padded to max_edges rows: unused rows copy the first row's
    coefficients (no structurally zero row in the QP) with b = +inf. Raises ValueError if the
    polygon has more than max_edges edges."""
    ne = len(b_poly)
    if ne > max_edges:
        raise ValueError('support polygon with %d edges > mpc.max_polygon_edges %d'
                         % (ne, max_edges))
    A = np.empty((max_edges, 2))
    A[:ne] = A_poly
    A[ne:] = A_poly[0]
    b = np.full(max_edges, np.inf)
    b[:ne] = b_poly
    return A, b


class KnotSampler:
    """sample(ref, k) -> (xi_ref_knots (N+1, 2), A (N, E, 2), b (N, E)).

    stride = knot_dt / dt reference samples per knot; the last sample is held past the end.
    Polygons are computed once per run of identical support (feet in contact and their poses)
    and cached."""

    CACHE_SIZE = 256

    def __init__(self, n_knots: int, max_edges: int, stride: int, support_margin: float):
        if n_knots < 1 or max_edges < 3 or stride < 1:
            raise ValueError('KnotSampler needs n_knots >= 1, max_edges >= 3, stride >= 1')
        self.N, self.E, self.stride = int(n_knots), int(max_edges), int(stride)
        self.support_margin = float(support_margin)
        self._cache: Dict[bytes, tuple] = {}

    def _halfspaces(self, key: np.ndarray, lc: bool, rc: bool, lp, rp):
        kb = key.tobytes()
        hs = self._cache.get(kb)
        if hs is None:
            poly = support_polygon(lp, rp, lc, rc, self.support_margin)
            hs = pad_halfspaces(*halfspaces(poly), self.E)
            if len(self._cache) > self.CACHE_SIZE:
                self._cache.clear()
            self._cache[kb] = hs
        return hs

    def sample(self, ref, k: int):
        N = self.N
        M = len(ref.xi)
        idx = np.minimum(k + self.stride * np.arange(N + 1), M - 1)
        xi_knots = np.asarray(ref.xi, float)[idx]
        ik = idx[:N]
        lc = np.asarray(ref.left_contact, bool)[ik]
        rc = np.asarray(ref.right_contact, bool)[ik]
        lp = np.asarray(ref.pose_world_lsole, float)[ik] * lc[:, None]
        rp = np.asarray(ref.pose_world_rsole, float)[ik] * rc[:, None]
        key = np.column_stack([lc, rc, lp, rp])
        change = np.ones(N, dtype=bool)
        change[1:] = np.any(key[1:] != key[:-1], axis=1)
        starts = np.flatnonzero(change)
        ends = np.append(starts[1:], N)
        A = np.empty((N, self.E, 2))
        b = np.empty((N, self.E))
        for s0, s1 in zip(starts, ends):
            A[s0:s1], b[s0:s1] = self._halfspaces(key[s0], lc[s0], rc[s0], lp[s0], rp[s0])
        return xi_knots, A, b

    def constant(self, xi_ref: np.ndarray, polygon: Optional[np.ndarray]):
        """The same DCM reference and polygon at every knot (the safe standing reference)."""
        xi_knots = np.tile(np.asarray(xi_ref, float), (self.N + 1, 1))
        Aj, bj = pad_halfspaces(*halfspaces(polygon), self.E)
        return xi_knots, np.tile(Aj, (self.N, 1, 1)), np.tile(bj, (self.N, 1))
