"""DCM model predictive controller, paper eq. (9)-(12), solved with OSQP.

Prediction model (9), ZMP piecewise constant over a knot of length T (= knot_dt):
    xi_{j+1} = F xi_j + G r_j,   F = e^{omega T} I_2,  G = (1 - e^{omega T}) I_2.
Cost (11a-c), with r_{-1} = r_bar (the ZMP commanded at the previous tick):
    J = sum_{j=0}^{N-1} [ (xi_j - xi_j^ref)' Q (xi_j - xi_j^ref)
                          + (r_j - r_{j-1})' R (r_j - r_{j-1}) ]
        + (xi_N - xi_N^ref)' Q_N (xi_N - xi_N^ref)
Constraints (10) and (12): A_cj r_j <= b_cj (support polygon planned at knot j), xi_0 = xi_bar
(the measured DCM), the dynamics (9) as equalities.

Softened ZMP constraints (beyond the paper): A_cj r_j - s_j <= b_cj with one slack s_j >= 0 per
knot, and  rho_2 s_j^2 + rho_1 s_j  added to J. The hard problem is always feasible in exact
arithmetic (xi is unconstrained), but when the measured DCM is a few cm off the plan its optimum
lets xi diverge as e^{omega t}: over a 2 s horizon xi_N reaches tens of metres, and OSQP then
reports "primal infeasible" or runs out of iterations (3-8 % of the walking ticks before this).
With the slack the optimum stays bounded; rho_1 (an exact L1 penalty) keeps s = 0 whenever the
polygon constraints can hold at a moderate cost, so nominal solutions equal the paper's.

Decision vector: w = [xi_0 .. xi_N, r_0 .. r_{N-1}, s_0 .. s_{N-1}] (5N + 2 entries); the
paper's w is its first 4N + 2 entries.
The QP is set up once with a fixed sparsity pattern. Each knot has `max_polygon_edges` rows of
ZMP constraints; rows not used by a polygon get an infinite upper bound (and a copy of a used
row's coefficients, so no row is structurally zero). Per tick only q, l, u and -- when the
planned polygons changed -- the constraint coefficients Ax are updated, and OSQP is warm-started.
If OSQP does not return `solved` within max_iter / time_limit, the tick falls back to the
instantaneous law (7) and `fallback_count` is incremented.

Exact shortcut (beyond the paper, as the whole-body IK does): without the ZMP constraints (10)
the QP is equality-constrained in (xi, r) with a constant KKT matrix [[P, A_eq'], [A_eq, 0]]
(P and the dynamics (9), (12) do not change), so its optimum is an affine map of the measured
DCM xi_bar, the references and r_{-1}, precomputed once. When that optimum satisfies every
A_cj r_j <= b_cj it is the optimum of (12) too (with s = 0: convex, and the KKT conditions hold
with zero multipliers on (10)), and OSQP is not called; OSQP solves only the ticks where a ZMP
constraint is active, warm-started from the last exact solution. The measurement-free part of
the map is applied in preload(), off the control path.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Optional, Sequence, Tuple

import numpy as np

from dcm_walking.control.dcm_instantaneous import (DcmInstantaneousConfig,
                                                    DcmInstantaneousController)
from dcm_walking.control.knots import pad_halfspaces
from dcm_walking.control.lipm import as_vec2, dcm_transition, lipm_omega
from dcm_walking.control.polygon import halfspaces


@dataclass(frozen=True)
class DcmMpcConfig:
    """Parameters of eq. (9)-(12) and of OSQP.

    Suggested: dt 0.01, com_height 0.53, gravity 9.81, horizon 2.0 (paper), knot_dt 0.01 (paper;
    0.02-0.05 is much cheaper), q (10, 10), r (0.1, 0.1) per 10 ms knot (scale r with knot_dt^-1
    to keep the same ZMP-rate penalty), q_terminal (100, 100), max_polygon_edges 8,
    max_iter 4000, check_termination 10, time_limit 0.005, eps_abs 1e-5, eps_rel 1e-5, polishing False,
    warm_starting True, accept_inaccurate False, slack_weight 1e3, slack_linear_weight 10.
    """
    dt: float                        #: control period [s] (the fallback's integration step)
    com_height: float                #: LIPM height z0 [m]
    gravity: float                   #: [m/s^2]
    horizon: float                   #: preview window [s]; N = horizon / knot_dt knots
    knot_dt: float                   #: knot spacing T of the prediction model (9) [s]
    q: Tuple[float, float]           #: Q diagonal, DCM tracking (11a) [1/m^2]
    r: Tuple[float, float]           #: R diagonal, ZMP rate (11b) [1/m^2]
    q_terminal: Tuple[float, float]  #: Q_N diagonal, terminal DCM (11c) [1/m^2]
    max_polygon_edges: int           #: ZMP constraint rows per knot (>= edges of any polygon)
    max_iter: int                    #: OSQP iteration limit
    check_termination: int           #: OSQP tests convergence every this many iterations
    time_limit: float                #: OSQP time limit [s]; 0 = none
    eps_abs: float                   #: OSQP absolute tolerance
    eps_rel: float                   #: OSQP relative tolerance
    polishing: bool                  #: OSQP solution polishing
    warm_starting: bool              #: OSQP warm start from the previous solution
    accept_inaccurate: bool          #: treat `solved inaccurate` as success
    slack_weight: float              #: rho_2, quadratic weight of the ZMP-constraint slack [1/m^2]
    slack_linear_weight: float       #: rho_1, linear (L1) weight of the slack [1/m]

    def __post_init__(self):
        validate_mpc(self)

    @property
    def omega(self) -> float:
        return lipm_omega(self.com_height, self.gravity)

    @property
    def n_knots(self) -> int:
        return int(round(self.horizon / self.knot_dt))


def validate_mpc(c: DcmMpcConfig) -> None:
    for name in ('dt', 'horizon', 'knot_dt', 'eps_abs', 'eps_rel', 'slack_weight'):
        v = getattr(c, name)
        if not (np.isfinite(v) and v > 0):
            raise ValueError('%s must be > 0, got %r' % (name, v))
    lipm_omega(c.com_height, c.gravity)
    n = c.horizon / c.knot_dt
    if abs(n - round(n)) > 1e-6 or round(n) < 1:
        raise ValueError('horizon (%g) must be a positive integer multiple of knot_dt (%g)'
                         % (c.horizon, c.knot_dt))
    for name in ('q', 'r', 'q_terminal'):
        v = as_vec2(name, getattr(c, name))
        if np.any(v <= 0):
            raise ValueError('%s must be > 0 on both axes (positive definite), got %s' % (name, v))
    if not (isinstance(c.max_polygon_edges, (int, np.integer)) and c.max_polygon_edges >= 3):
        raise ValueError('max_polygon_edges must be an int >= 3, got %r' % (c.max_polygon_edges,))
    if not (isinstance(c.max_iter, (int, np.integer)) and c.max_iter >= 1):
        raise ValueError('max_iter must be an int >= 1, got %r' % (c.max_iter,))
    if not (isinstance(c.check_termination, (int, np.integer)) and c.check_termination >= 1):
        raise ValueError('check_termination must be an int >= 1, got %r' % (c.check_termination,))
    if not (np.isfinite(c.slack_linear_weight) and c.slack_linear_weight >= 0):
        raise ValueError('slack_linear_weight must be >= 0, got %r' % (c.slack_linear_weight,))
    if not (np.isfinite(c.time_limit) and c.time_limit >= 0):
        raise ValueError('time_limit must be >= 0 (0 = none), got %r' % (c.time_limit,))
    for name in ('polishing', 'warm_starting', 'accept_inaccurate'):
        if not isinstance(getattr(c, name), (bool, np.bool_)):
            raise ValueError('%s must be a bool, got %r' % (name, getattr(c, name)))


def polygons_to_halfspaces(polygons: Sequence[Optional[np.ndarray]], max_edges: int):
    """Per-knot (A (N, E, 2), b (N, E)) from a list of N polygons (V, 2) CCW, E = max_edges.

    Unused rows have b = +inf. A knot whose polygon is None is unconstrained (all rows +inf).
    Raises ValueError if a polygon has more than max_edges edges.
    """
    N = len(polygons)
    A = np.zeros((N, max_edges, 2))
    b = np.full((N, max_edges), np.inf)
    A[:, :, 0] = 1.0
    for j, poly in enumerate(polygons):
        if poly is not None:
            try:
                A[j], b[j] = pad_halfspaces(*halfspaces(poly), max_edges)
            except ValueError as e:
                raise ValueError('knot %d: %s' % (j, e)) from None
    return A, b


#: OSQP status values of (primal / dual) infeasibility, accurate and inaccurate
INFEASIBLE_STATUS = (3, 4, 5, 6)
#: a slack above this [m] counts as an active softened constraint
SLACK_ACTIVE = 1e-4


@dataclass
class DcmMpcOutput:
    """One tick of the MPC (world frame, planar)."""
    r_zmp_ref: np.ndarray        #: first knot's ZMP r_0* (or the fallback's eq. (7) output) [m]
    xi_error: np.ndarray         #: xi_bar - xi_ref_0 [m]
    status: str                  #: OSQP status string of this tick's solve
    solved: bool                 #: the QP was accepted (no fallback)
    fallback_used: bool          #: this tick used eq. (7)
    fallback_count: int          #: ticks that used eq. (7) since construction
    infeasible_count: int        #: ticks OSQP called (primal or dual) infeasible since construction;
                                 #: all false: the softened problem is always feasible
    slack_max: float             #: largest ZMP-constraint slack of this solve [m] (0: hard (10) held)
    slack_count: int             #: solved ticks with a slack > 1e-4 m since construction
    equality_solves: int         #: ticks solved exactly without OSQP (no ZMP constraint active)
    iterations: int              #: OSQP iterations (0: solved by the equality KKT map)
    solve_time: float            #: solve time [s] (OSQP's own clock, or the KKT map's)
    matrix_updated: bool         #: the constraint coefficients changed (KKT refactorization)
    xi_pred: np.ndarray          #: predicted DCM, (N+1, 2)
    r_pred: np.ndarray           #: planned ZMP, (N, 2)


class DcmMpcController:
    """Eq. (12) as a sparse OSQP problem set up once.

    Per tick: set_input(xi, xi_ref_knots, xi_dot_ref, A_knots, b_knots); advance(); output().
    reset(r_prev) sets r_{-1} (e.g. the measured ZMP or the DCM) before the first tick.
    `fallback` configures the eq. (7) law used when OSQP fails; its integral is cleared on every
    successful solve so it starts fresh at each fallback episode.
    """

    def __init__(self, config: DcmMpcConfig, fallback: DcmInstantaneousConfig):
        validate_mpc(config)
        self.config = config
        self.omega = config.omega
        self.N = N = config.n_knots
        self.E = E = int(config.max_polygon_edges)
        self.F, self.G = dcm_transition(self.omega, config.knot_dt)
        self._Q = as_vec2('q', config.q)
        self._R = as_vec2('r', config.r)
        self._QN = as_vec2('q_terminal', config.q_terminal)
        self.fallback = DcmInstantaneousController(fallback)
        self.fallback_count = 0
        self.infeasible_count = 0
        self.slack_count = 0
        self.equality_solves = 0
        self.n_var = 5 * N + 2
        self.n_eq = 2 * (N + 1)
        self.n_con = self.n_eq + N * E + N
        self._ixi = 0                 # offset of xi_0 in w
        self._ir = 2 * (N + 1)        # offset of r_0 in w
        self._is = 4 * N + 2          # offset of s_0 in w
        self._build()
        self._build_equality_map()
        self._pending_warm_start = None
        self._W = np.vstack([np.tile(self._Q, (N, 1)), self._QN[None, :]])   # (11a), (11c) weights
        self._r_prev = None
        self._inp = None
        self._out = None
        self._preloaded = None

    # -- QP assembly ------------------------------------------------------------------------
    def hessian_dense(self) -> np.ndarray:
        """The full (symmetric) P of OSQP's 1/2 w'Pw, for tests."""
        return self._P_full.toarray()

    def _build(self) -> None:
        # imported here, not with the module: the dcm_controller process imports this module for
        # its config even with the instantaneous law, and osqp with scipy.sparse is 0.19 s of its
        # 0.52 s of imports, at the start-up, when six processes share two cores
        import osqp
        import scipy.sparse as sp
        N, E = self.N, self.E
        Q, R, QN = self._Q, self._R, self._QN
        ir = self._ir
        # P = 2 * Hessian of J (OSQP minimizes 1/2 w'Pw + q'w)
        rows, cols, vals = [], [], []
        for j in range(N + 1):
            W = QN if j == N else Q
            for a in range(2):
                rows.append(2 * j + a); cols.append(2 * j + a); vals.append(2.0 * W[a])
        for j in range(N):
            c = 2.0 if j < N - 1 else 1.0
            for a in range(2):
                i = ir + 2 * j + a
                rows.append(i); cols.append(i); vals.append(2.0 * c * R[a])
                if j < N - 1:
                    rows.append(i); cols.append(i + 2); vals.append(-2.0 * R[a])
        for j in range(N):
            rows.append(self._is + j); cols.append(self._is + j)
            vals.append(2.0 * self.config.slack_weight)
        Pu = sp.coo_matrix((vals, (rows, cols)), shape=(self.n_var, self.n_var)).tocsc()
        Pu.sort_indices()
        self._P_upper = Pu
        self._P_full = (Pu + sp.triu(Pu, 1).T).tocsc()
        # A: [xi_0 = xi_bar; xi_{j+1} - F xi_j - G r_j = 0; A_cj r_j <= b_cj]
        rows, cols, vals, tag = [], [], [], []
        for a in range(2):
            rows.append(a); cols.append(a); vals.append(1.0); tag.append(-1)
        for j in range(N):
            for a in range(2):
                row = 2 + 2 * j + a
                rows += [row, row, row]
                cols += [2 * (j + 1) + a, 2 * j + a, ir + 2 * j + a]
                vals += [1.0, -self.F, -self.G]
                tag += [-1, -1, -1]
        ineq_pos = []  # (row, col) of every inequality coefficient, in (knot, edge, axis) order
        for j in range(N):
            for e in range(E):
                row = self.n_eq + j * E + e
                for a in range(2):
                    rows.append(row); cols.append(ir + 2 * j + a)
                    vals.append(1.0 if a == 0 else 0.5)
                    tag.append(len(ineq_pos))
                    ineq_pos.append((row, ir + 2 * j + a))
                rows.append(row); cols.append(self._is + j); vals.append(-1.0); tag.append(-1)
        for j in range(N):           # s_j >= 0
            rows.append(self.n_eq + N * E + j); cols.append(self._is + j); vals.append(1.0)
            tag.append(-1)
        nnz = len(vals)
        ids = sp.coo_matrix((np.arange(1, nnz + 1, dtype=float), (rows, cols)),
                            shape=(self.n_con, self.n_var)).tocsc()
        ids.sort_indices()
        perm = ids.data.astype(int) - 1          # csc position -> coo entry
        vals = np.asarray(vals)
        tag = np.asarray(tag)
        A = sp.csc_matrix((vals[perm], ids.indices.copy(), ids.indptr.copy()),
                          shape=(self.n_con, self.n_var))
        # csc positions of the inequality coefficients, ordered as A_knots.reshape(-1)
        csc_tag = tag[perm]
        ineq_csc = np.where(csc_tag >= 0)[0]
        order = np.argsort(csc_tag[ineq_csc])
        self._Ax_idx = ineq_csc[order].astype(np.int64)
        self._A = A
        self._Ax_current = None
        self._q = np.zeros(self.n_var)
        self._q[self._is:] = self.config.slack_linear_weight
        self._l = np.concatenate([np.zeros(self.n_eq), np.full(N * E, -np.inf), np.zeros(N)])
        self._u = np.concatenate([np.zeros(self.n_eq), np.full(N * E, np.inf),
                                  np.full(N, np.inf)])
        c = self.config
        self._solver = osqp.OSQP()
        self._solver.setup(Pu, self._q, A, self._l, self._u, verbose=False,
                           polishing=bool(c.polishing), warm_starting=bool(c.warm_starting),
                           max_iter=int(c.max_iter), check_termination=int(c.check_termination),
                           eps_abs=float(c.eps_abs),
                           eps_rel=float(c.eps_rel),
                           time_limit=float(c.time_limit) if c.time_limit > 0 else 1e10)

    def _build_equality_map(self) -> None:
        """The optimum of (12) without (10) and the slack, as z = M_q q_head + M_xi xi_bar.

        z = [w_v; y_eq] solves [[P_v, A_eq'], [A_eq, 0]] z = [-q_v; b_eq], with w_v = (xi, r)
        (the first 4N + 2 entries of w), q_head = q[:2(N+1) + 2] (the only nonzero part of q_v:
        the references and r_{-1}) and b_eq = [xi_bar; 0]. y_eq are OSQP's multipliers of the
        equality rows (sign convention P w + q + A'y = 0)."""
        nv = self._is
        P_v = self._P_full[:nv, :nv].toarray()
        A_eq = self._A[:self.n_eq, :nv].toarray()
        K = np.block([[P_v, A_eq.T], [A_eq, np.zeros((self.n_eq, self.n_eq))]])
        K_inv = np.linalg.inv(K)
        self._M_q = np.ascontiguousarray(-K_inv[:, :self._ir + 2])
        self._M_xi = np.ascontiguousarray(K_inv[:, nv:nv + 2])

    def _equality_base(self) -> np.ndarray:
        """The measurement-free part M_q q_head of the equality map, from the q that _load() put
        into OSQP (the references and r_{-1})."""
        return self._M_q @ self._q[:self._ir + 2]

    def _equality_solution(self, z_base, xi, Ak, bk):
        """(w_v, y_eq) of the equality map at xi_bar if its ZMPs satisfy (10), else None."""
        z = z_base + self._M_xi @ xi
        nv = self._is
        r = z[self._ir:nv].reshape(self.N, 2)
        if not np.all(Ak[:, :, 0] * r[:, None, 0] + Ak[:, :, 1] * r[:, None, 1] <= bk):
            return None
        return z[:nv], z[nv:]

    def constraint_matrix_dense(self) -> np.ndarray:
        """Current A (n_con x n_var) as a dense array, for tests."""
        A = self._A.copy()
        if self._Ax_current is not None:
            A.data[self._Ax_idx] = self._Ax_current
        return A.toarray()

    # -- runtime ----------------------------------------------------------------------------
    def reset(self, r_prev: np.ndarray) -> None:
        """Set r_{-1} (previous ZMP) and clear the fallback's integral."""
        self._r_prev = as_vec2('r_prev', r_prev)
        self.fallback.reset()
        self._out = None
        self._preloaded = None

    @property
    def r_prev(self) -> Optional[np.ndarray]:
        return None if self._r_prev is None else self._r_prev.copy()

    def _checked_knots(self, xi_ref_knots, A_knots, b_knots):
        N, E = self.N, self.E
        xr = np.asarray(xi_ref_knots, dtype=float)
        if xr.shape != (N + 1, 2) or not np.isfinite(xr).all():
            raise ValueError('xi_ref_knots must be finite with shape (%d, 2), got %s'
                             % (N + 1, xr.shape))
        Ak = np.asarray(A_knots, dtype=float)
        bk = np.asarray(b_knots, dtype=float)
        if Ak.shape != (N, E, 2) or bk.shape != (N, E):
            raise ValueError('A_knots/b_knots must have shapes (%d, %d, 2)/(%d, %d), got %s/%s'
                             % (N, E, N, E, Ak.shape, bk.shape))
        if not np.isfinite(Ak).all() or np.any(np.isnan(bk)) or np.any(bk == -np.inf):
            raise ValueError('A_knots must be finite and b_knots finite or +inf')
        return xr, Ak, bk

    def set_input(self, xi: np.ndarray, xi_ref_knots: np.ndarray, xi_dot_ref: np.ndarray,
                  A_knots: np.ndarray, b_knots: np.ndarray) -> None:
        """xi: measured DCM (2); xi_ref_knots: planned DCM at the N+1 knots t, t+T, ..., t+NT
        ((N+1, 2)); xi_dot_ref: planned DCM velocity now (for the fallback law);
        A_knots (N, E, 2), b_knots (N, E): ZMP constraints per knot (see polygons_to_halfspaces).
        """
        xi = as_vec2('xi', xi)
        xr, Ak, bk = self._checked_knots(xi_ref_knots, A_knots, b_knots)
        self._inp = (xi, xr, as_vec2('xi_dot_ref', xi_dot_ref), Ak, bk)

    def preload(self, xi_ref_knots: np.ndarray, A_knots: np.ndarray, b_knots: np.ndarray) -> bool:
        """Load the next tick's QP data that needs no measurement into OSQP ahead of that tick,
        off the control path: the linear term of (11a)-(11c), with r_{-1} the ZMP of the tick
        just solved, and the ZMP constraints (10) (a changed A refactorizes the KKT system here).
        An advance() whose set_input has the same knots then only sets the initial condition
        (12); any other input is loaded in full there. Either way OSQP ends with the same data,
        so the solution is the same. Returns False (nothing loaded) before the first advance()."""
        if self._r_prev is None or self._out is None:
            return False
        xr, Ak, bk = self._checked_knots(xi_ref_knots, A_knots, b_knots)
        matrix_updated = self._load(xr, Ak, bk, None)
        self._preloaded = (xr.copy(), Ak.copy(), bk.copy(), self._r_prev.copy(), matrix_updated,
                           self._equality_base())
        return True

    def _load(self, xr, Ak, bk, xi) -> bool:
        """q of (11a)-(11c), the bounds of (10) and, with xi, of (12), and A into OSQP.
        Returns whether A changed."""
        N = self.N
        ir = self._ir
        # linear term of (11a), (11c), and the r_{-1} part of (11b)
        q = self._q                         # q[ir + 2:is] stays 0, q[is:] rho_1 (set up once)
        q[:ir] = (-2.0 * self._W * xr).reshape(-1)
        q[ir:ir + 2] = -2.0 * self._R * self._r_prev
        if xi is not None:
            self._l[0:2] = xi
            self._u[0:2] = xi
        self._u[self.n_eq:self.n_eq + N * self.E] = bk.reshape(-1)
        Ax = Ak.reshape(-1)
        matrix_updated = self._Ax_current is None or not np.array_equal(Ax, self._Ax_current)
        if matrix_updated:
            # A first: OSQP re-derives its data scaling from a new A and rescales the vectors it
            # holds; vectors given after it are scaled once, by the final scaling, so loading them
            # in one call or in two (preload, then (12) at the tick) gives the same bits
            self._Ax_current = Ax.copy()
            self._solver.update(Ax=self._Ax_current, Ax_idx=self._Ax_idx)
        self._solver.update(q=q, l=self._l, u=self._u)   # without xi: (12) as last tick's
        return matrix_updated

    def _is_preloaded(self, xr, Ak, bk) -> bool:
        p = self._preloaded
        return (p is not None and np.array_equal(p[3], self._r_prev) and np.array_equal(p[0], xr)
                and np.array_equal(p[1], Ak) and np.array_equal(p[2], bk))

    def advance(self) -> bool:
        if self._inp is None:
            raise RuntimeError('DcmMpcController.advance() before set_input()')
        xi, xr, xdr, Ak, bk = self._inp
        if self._r_prev is None:
            self._r_prev = xi.copy()
        N = self.N
        ir = self._ir
        preloaded = self._is_preloaded(xr, Ak, bk)
        if preloaded:
            # q, (10) and A are in OSQP and the equality map's base is computed: only (12) now
            matrix_updated, z_base = self._preloaded[4], self._preloaded[5]
            self._l[0:2] = xi
            self._u[0:2] = xi
        else:
            # OSQP gets every tick's data, preloaded or not: its state (and so the bits of the
            # next QP tick) does not depend on which ticks were looked ahead at
            matrix_updated = self._load(xr, Ak, bk, xi)
            z_base = self._equality_base()
        self._preloaded = None
        t0 = time.perf_counter()
        exact = self._equality_solution(z_base, xi, Ak, bk)
        slack_max = 0.0
        if exact is not None:
            w_v, y_eq = exact
            status, iters, solve_time, ok = 'solved', 0, time.perf_counter() - t0, True
            self.equality_solves += 1
            self._pending_warm_start = (w_v, y_eq)
        else:
            if preloaded:
                self._solver.update(l=self._l, u=self._u)
            self._warm_start_from_exact()
            res = self._solver.solve(raise_error=False)
            status, iters, solve_time = (str(res.info.status), int(res.info.iter),
                                         float(res.info.solve_time))
            ok = res.info.status_val == 1 or (self.config.accept_inaccurate
                                               and res.info.status_val == 2)
            if res.info.status_val in INFEASIBLE_STATUS:
                self.infeasible_count += 1
            ok = ok and res.x is not None and np.isfinite(res.x).all()
            if ok:
                w_v = res.x[:self._is]
                slack_max = max(0.0, float(np.max(res.x[self._is:])))
                if slack_max > SLACK_ACTIVE:
                    self.slack_count += 1
        if ok:
            r0 = w_v[ir:ir + 2].copy()
            xi_pred = w_v[:ir].reshape(N + 1, 2).copy()
            r_pred = w_v[ir:].reshape(N, 2).copy()
            fallback_used = False
            self.fallback.reset()
        else:
            self.fallback.set_input(xi, xr[0], xdr)
            self.fallback.advance()
            r0 = self.fallback.output().r_zmp_ref
            self.fallback_count += 1
            fallback_used = True
            xi_pred = np.full((N + 1, 2), np.nan)
            r_pred = np.full((N, 2), np.nan)
        self._r_prev = r0.copy()
        self._out = DcmMpcOutput(r_zmp_ref=r0, xi_error=xi - xr[0], status=status,
                                 solved=not fallback_used, fallback_used=fallback_used,
                                 fallback_count=self.fallback_count,
                                 infeasible_count=self.infeasible_count, slack_max=slack_max,
                                 slack_count=self.slack_count,
                                 equality_solves=self.equality_solves, iterations=iters,
                                 solve_time=solve_time,
                                 matrix_updated=matrix_updated, xi_pred=xi_pred, r_pred=r_pred)
        return True

    def _warm_start_from_exact(self) -> None:
        """Start OSQP from the last tick's exact solution (s = 0, (10) inactive; the slack
        bounds' multipliers are -rho_1), if that tick did not call OSQP."""
        if self._pending_warm_start is None:
            return
        w_v, y_eq = self._pending_warm_start
        self._pending_warm_start = None
        N, E = self.N, self.E
        x = np.concatenate([w_v, np.zeros(N)])
        y = np.concatenate([y_eq, np.zeros(N * E), np.full(N, -self.config.slack_linear_weight)])
        self._solver.warm_start(x=x, y=y)

    def output(self) -> DcmMpcOutput:
        if self._out is None:
            raise RuntimeError('DcmMpcController.output() before advance()')
        return self._out
