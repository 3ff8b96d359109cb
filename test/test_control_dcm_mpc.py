"""DCM MPC, eq. (9)-(12): QP assembly checked against independent dense solutions, closed loop on
the LIPM, ZMP constraints, fallback to eq. (7)."""
import numpy as np
import pytest
from scipy.optimize import LinearConstraint, minimize

from dcm_walking.control import presets
from dcm_walking.control.dcm_instantaneous import DcmInstantaneousController
from dcm_walking.control.knots import KnotSampler
from dcm_walking.control.dcm_mpc import DcmMpcController, polygons_to_halfspaces
from dcm_walking.control.lipm import lipm_step
from dcm_walking.control.polygon import foot_rectangle, halfspaces, support_polygon
from dcm_walking.control.synthetic import straight_walk

TIGHT = dict(eps_abs=1e-10, eps_rel=1e-10, time_limit=0.0, max_iter=100000)


def condensed(m, xi0, r_prev, xi_ref):
    """Dense condensed cost 1/2 r'Hr + g'r of (11) with xi eliminated through (9), built
    without the controller's matrices: xi_j = F^j xi0 + sum_i F^(j-1-i) G r_i."""
    c = m.config
    N, F, G = m.N, np.exp(m.omega * c.knot_dt), 1 - np.exp(m.omega * c.knot_dt)
    Phi = np.zeros((2 * (N + 1), 2))
    Gam = np.zeros((2 * (N + 1), 2 * N))
    for j in range(N + 1):
        Phi[2 * j:2 * j + 2] = F ** j * np.eye(2)
        for i in range(j):
            Gam[2 * j:2 * j + 2, 2 * i:2 * i + 2] = F ** (j - 1 - i) * G * np.eye(2)
    Wx = np.diag(np.concatenate([np.tile(c.q, N), c.q_terminal]))
    D = np.eye(2 * N) - np.eye(2 * N, k=-2)
    d = np.zeros(2 * N)
    d[:2] = r_prev
    Wr = np.diag(np.tile(c.r, N))
    H = 2 * (Gam.T @ Wx @ Gam + D.T @ Wr @ D)
    g = 2 * (Gam.T @ Wx @ (Phi @ xi0 - xi_ref.reshape(-1)) - D.T @ Wr @ d)
    return H, g


def small_mpc(**kw):
    cfg = presets.mpc(**{**dict(horizon=0.3, knot_dt=0.03), **TIGHT, **kw})
    return DcmMpcController(cfg, presets.instantaneous())


def test_unconstrained_first_zmp_equals_dense_least_squares():
    m = small_mpc(q=(3.0, 7.0), r=(0.2, 0.05), q_terminal=(40.0, 20.0))
    rng = np.random.default_rng(1)
    N = m.N
    xi_ref = rng.normal(scale=0.05, size=(N + 1, 2))
    xi0, r_prev = np.array([0.01, -0.02]), np.array([0.003, 0.001])
    m.reset(r_prev)
    A, b = polygons_to_halfspaces([None] * N, m.E)   # no active constraint
    m.set_input(xi0, xi_ref, np.zeros(2), A, b)
    m.advance()
    o = m.output()
    H, g = condensed(m, xi0, r_prev, xi_ref)
    r = np.linalg.solve(H, -g)
    assert o.solved and not o.fallback_used
    assert o.iterations == 0 and o.equality_solves == 1      # the equality KKT map, no OSQP call
    np.testing.assert_allclose(o.r_zmp_ref, r[:2], atol=1e-8)
    np.testing.assert_allclose(o.r_pred.reshape(-1), r, atol=1e-8)
    # the predicted DCM follows the prediction model (9)
    F, G = m.F, m.G
    np.testing.assert_allclose(o.xi_pred[1:], F * o.xi_pred[:-1] + G * o.r_pred, atol=1e-9)
    np.testing.assert_allclose(o.xi_pred[0], xi0, atol=1e-10)


def far_reference_solve(m):
    """One tick with the DCM reference far outside a foot (the ZMP constraints active): the
    output, the condensed cost (H, g) and the foot's half-spaces (Ap, bp)."""
    N = m.N
    poly = foot_rectangle(0.0, 0.0, 0.3, 0.0)
    xi_ref = np.tile([0.2, 0.1], (N + 1, 1))
    xi0, r_prev = np.array([0.01, 0.0]), np.zeros(2)
    m.reset(r_prev)
    A, b = polygons_to_halfspaces([poly] * N, m.E)
    m.set_input(xi0, xi_ref, np.zeros(2), A, b)
    m.advance()
    H, g = condensed(m, xi0, r_prev, xi_ref)
    return (m.output(), H, g) + halfspaces(poly)


def test_constrained_solution_matches_independent_solver():
    """Active ZMP constraints: compare with trust-constr on the condensed hard problem. A large
    L1 slack weight makes the softened constraints exact (exact penalty)."""
    m = small_mpc(horizon=0.2, knot_dt=0.04, r=(0.1, 0.1), slack_linear_weight=1e3)
    N = m.N
    o, H, g, Ap, bp = far_reference_solve(m)
    A_all, b_all = np.kron(np.eye(N), Ap), np.tile(bp, N)
    res = minimize(lambda r: 0.5 * r @ H @ r + g @ r, np.zeros(2 * N), jac=lambda r: H @ r + g,
                   hess=lambda r: H, constraints=[LinearConstraint(A_all, -np.inf, b_all)],
                   method='trust-constr', options=dict(gtol=1e-12, xtol=1e-14, maxiter=5000))
    assert res.success
    assert np.max(Ap @ o.r_zmp_ref - bp) < 1e-6
    assert np.max(Ap @ o.r_zmp_ref - bp) > -1e-6           # on the boundary
    np.testing.assert_allclose(o.r_pred.reshape(-1), res.x, atol=2e-6)


def test_softened_solution_matches_independent_solver():
    """With the shipped slack weights the constraints give way a little when the reference is far
    outside: compare with trust-constr on the condensed problem with one slack per knot."""
    m = small_mpc(horizon=0.2, knot_dt=0.04)
    c = m.config
    N = m.N
    o, H, g, Ap, bp = far_reference_solve(m)
    E = len(bp)
    # z = [r (2N), s (N)]: A r_j - s_j <= b, s >= 0, cost + rho2 s^2 + rho1 s
    Hz = np.zeros((3 * N, 3 * N))
    Hz[:2 * N, :2 * N] = H
    Hz[2 * N:, 2 * N:] = 2 * c.slack_weight * np.eye(N)
    gz = np.concatenate([g, np.full(N, c.slack_linear_weight)])
    A_all = np.hstack([np.kron(np.eye(N), Ap), -np.kron(np.eye(N), np.ones((E, 1)))])
    A_s = np.hstack([np.zeros((N, 2 * N)), np.eye(N)])
    res = minimize(lambda z: 0.5 * z @ Hz @ z + gz @ z, np.zeros(3 * N), jac=lambda z: Hz @ z + gz,
                   hess=lambda z: Hz, constraints=[LinearConstraint(A_all, -np.inf, np.tile(bp, N)),
                                                   LinearConstraint(A_s, 0.0, np.inf)],
                   method='trust-constr', options=dict(gtol=1e-12, xtol=1e-14, maxiter=5000))
    assert res.success
    s_ref = res.x[2 * N:]
    assert s_ref.max() > 1e-4                                 # the slack is active here
    np.testing.assert_allclose(o.r_pred.reshape(-1), res.x[:2 * N], atol=5e-6)
    assert abs(o.slack_max - s_ref.max()) < 5e-6
    assert o.slack_count == 1


def test_no_false_infeasibility_on_a_disturbed_walk():
    """Shipped horizon and knots, a synthetic walk with DCM kicks of 2 cm (impacts) and 1 cm
    noise: before the softened constraints OSQP called tick 148 'primal infeasible' though every
    knot's polygon is non-empty (scripts: the hard optimum lets xi diverge to tens of metres)."""
    W = straight_walk(n_steps=14, step_length=0.14, step_width=0.14, step_time=0.45, ds_time=0.09,
                      dt=presets.DT, com_height=0.52, gravity=presets.GRAVITY, t_start=1.0,
                      t_end=1.0)
    cfg = presets.mpc(time_limit=0.0)
    m = DcmMpcController(cfg, presets.instantaneous())
    p = knot_builder(cfg)
    ref = W.reference()
    rng = np.random.default_rng(0)
    x, xi = W.com[0].copy(), W.xi[0].copy()
    m.reset(W.zmp[0])
    for k in range(320):
        xk, A, b = p.sample(ref, k)
        m.set_input(xi + rng.normal(0, 0.01, 2), xk, W.xi_dot[k], A, b)
        m.advance()
        x, _, xi = lipm_step(x, xi, m.output().r_zmp_ref, m.omega, W.dt)
        if k % 50 == 0:
            xi = xi + rng.normal(0, 0.02, 2)
    o = m.output()
    assert o.infeasible_count == 0 and o.fallback_count == 0
    assert o.slack_count >= 1          # the kicks did push the DCM where (10) cannot hold


def test_preloaded_ticks_give_the_same_bits_as_full_ones():
    """preload() of the next tick's knots (the pipeline's look-ahead) leaves OSQP with the data a
    full load gives: a disturbed walk with ~1 in 4 ticks changing A gives identical outputs.
    Knots preloaded but not used (a replan) are loaded in full at the tick; that costs OSQP an
    extra matrix update (its rescaling rounds), so the solution is the same to the tolerance only
    (the node looks ahead only at the reference the tick will use, dcm_controller.py)."""
    W = walk()
    cfg = presets.mpc(time_limit=0.0)
    p = knot_builder(cfg)
    ref = W.reference()

    def run(preload, miss_every=0):
        m = DcmMpcController(cfg, presets.instantaneous())
        assert not m.preload(*p.sample(ref, 0))     # nothing to load before the first tick
        m.reset(W.zmp[0])
        rng = np.random.default_rng(3)
        x, xi = W.com[0].copy(), W.xi[0].copy()
        out, used, changed = [], 0, 0
        for k in range(400):
            xk, A, b = p.sample(ref, k)
            used += m._is_preloaded(np.asarray(xk), A, b)
            m.set_input(xi, xk, W.xi_dot[k], A, b)
            m.advance()
            o = m.output()
            assert o.solved
            out.append(np.concatenate([o.r_zmp_ref, o.xi_pred[-1], [o.iterations]]))
            changed += o.matrix_updated
            if preload:
                miss = miss_every and k % miss_every == 3    # knots the next tick will not get
                assert m.preload(*p.sample(ref, k + (2 if miss else 1)))
            x, _, xi = lipm_step(x, xi, o.r_zmp_ref, m.omega, W.dt)
            xi = xi + rng.normal(0, 0.003, 2)
        return np.array(out), used, changed

    full, used0, changed = run(False)
    pre, used, _ = run(True)
    assert used0 == 0 and used == 399 and 40 < changed < 300
    np.testing.assert_array_equal(pre, full)
    missed, used, _ = run(True, miss_every=7)
    assert 330 < used < 399
    assert np.abs(missed[:, :2] - full[:, :2]).max() < 5e-3    # [m] of ZMP: the tolerance, carried by the loop


class OsqpOnly(DcmMpcController):
    """The MPC without the equality KKT shortcut: OSQP solves every tick."""
    def _equality_solution(self, z_base, xi, Ak, bk):
        return None


def test_equality_shortcut_equals_osqp_and_calls_it_only_when_a_zmp_constraint_is_active():
    """On a disturbed walk (3 mm DCM noise per tick) most ticks are solved by the KKT map
    without OSQP; every tick's ZMP and predicted DCM equal OSQP's solution of the whole QP at
    tight tolerances (1e-10), and the ticks OSQP solves have a ZMP constraint active (their unconstrained
    optimum leaves a support polygon)."""
    W = walk()
    cfg = presets.mpc(time_limit=0.0)
    p = knot_builder(cfg)
    ref = W.reference()
    fast = DcmMpcController(cfg, presets.instantaneous())
    slow = OsqpOnly(presets.mpc(**TIGHT), presets.instantaneous())
    for m in (fast, slow):
        m.reset(W.zmp[0])
    rng = np.random.default_rng(3)
    x, xi = W.com[0].copy(), W.xi[0].copy()
    osqp_ticks = 0
    for k in range(800):
        xk, A, b = p.sample(ref, k)
        outs = []
        for m in (fast, slow):
            m.set_input(xi, xk, W.xi_dot[k], A, b)
            m.advance()
            outs.append(m.output())
        o, s = outs
        assert o.solved and s.solved and s.iterations > 0
        if o.iterations == 0:
            np.testing.assert_allclose(o.r_zmp_ref, s.r_zmp_ref, atol=1e-7)
            np.testing.assert_allclose(o.xi_pred, s.xi_pred, atol=1e-7)
        else:
            osqp_ticks += 1
            r = o.r_pred
            assert np.any(A[:, :, 0] * r[:, None, 0] + A[:, :, 1] * r[:, None, 1] > b - 1e-4)
        slow._r_prev = o.r_zmp_ref.copy()        # the same r_{-1} for both next tick
        x, _, xi = lipm_step(x, xi, o.r_zmp_ref, fast.omega, W.dt)
        xi = xi + rng.normal(0, 0.003, 2)
    assert fast.equality_solves + osqp_ticks == 800 and slow.equality_solves == 0
    assert fast.equality_solves > 600 and osqp_ticks > 20


def walk():
    return straight_walk(n_steps=10, step_length=0.1, step_width=0.14, step_time=0.85,
                         ds_time=0.2, dt=presets.DT, com_height=presets.COM_HEIGHT,
                         gravity=presets.GRAVITY, t_start=1.0, t_end=1.0)


def knot_builder(cfg):
    """The pipeline's per-knot sampling of references and support polygons, without a robot."""
    return KnotSampler(cfg.n_knots, cfg.max_polygon_edges, int(round(cfg.knot_dt / presets.DT)),
                       presets.pipeline(mpc=cfg).support_margin)


def run_mpc(cfg, W, e0):
    m = DcmMpcController(cfg, presets.instantaneous())
    p = knot_builder(cfg)
    ref = W.reference()
    x = W.com[0].copy()
    xi = W.xi[0] + e0
    m.reset(W.zmp[0])
    errs, viol = [], []
    for k in range(len(W.t)):
        xk, A, b = p.sample(ref, k)
        m.set_input(xi, xk, W.xi_dot[k], A, b)
        m.advance()
        r = m.output().r_zmp_ref
        Aj, bj = halfspaces(support_polygon(W.pose_world_lsole[k], W.pose_world_rsole[k], W.left_contact[k],
                                            W.right_contact[k], 0.01))
        viol.append(np.max(Aj @ r - bj))
        errs.append(xi - W.xi[k])
        x, _, xi = lipm_step(x, xi, r, m.omega, W.dt)
    return m, np.array(errs), np.array(viol)


def test_closed_loop_paper_horizon_tracks_and_respects_support():
    """2 s horizon, 10 ms knots (paper), 10 s of walking, perfect measurements."""
    W = walk()
    m, errs, viol = run_mpc(presets.mpc(time_limit=0.0), W, np.zeros(2))
    assert W.t[-1] >= 10.0
    assert m.fallback_count == 0
    assert np.max(np.linalg.norm(errs, axis=1)) < 0.01
    assert np.max(viol) < 1e-4


def test_large_error_zmp_stays_in_support_where_eq7_would_leave_it():
    """6 cm forward DCM error while standing: eq. (7) with Kp = 2 asks for a ZMP 2 cm beyond
    the toes; the MPC (50 ms knots) saturates at the polygon and still recovers."""
    W = walk()
    e0 = np.array([0.06, 0.0])
    inst = DcmInstantaneousController(presets.instantaneous(kp=(2.0, 2.0)))
    inst.set_input(W.xi[0] + e0, W.xi[0], W.xi_dot[0])
    inst.advance()
    Aj, bj = halfspaces(support_polygon(W.pose_world_lsole[0], W.pose_world_rsole[0], True, True, 0.01))
    assert np.max(Aj @ inst.output().r_zmp_ref - bj) > 0.01
    cfg = presets.mpc(knot_dt=0.05, q=(10.0, 10.0), r=(0.02, 0.02), time_limit=0.0)
    m, errs, viol = run_mpc(cfg, W, e0)
    assert m.fallback_count == 0
    assert np.max(viol) < 1e-4
    assert np.max(viol[:20]) > -1e-4          # the constraint was active at the start
    assert np.max(np.linalg.norm(errs[300:], axis=1)) < 0.01


def test_coarse_knots_prediction_model():
    cfg = presets.mpc(knot_dt=0.05, time_limit=0.0)
    m = DcmMpcController(cfg, presets.instantaneous())
    assert m.N == 40 and np.isclose(m.F, np.exp(m.omega * 0.05))
    W = walk()
    p = knot_builder(cfg)
    xk, A, b = p.sample(W.reference(), 150)
    np.testing.assert_allclose(xk, W.xi[np.minimum(150 + 5 * np.arange(41), len(W.t) - 1)])
    m.reset(W.zmp[150])
    m.set_input(W.xi[150], xk, W.xi_dot[150], A, b)
    m.advance()
    o = m.output()
    np.testing.assert_allclose(o.xi_pred[1:], m.F * o.xi_pred[:-1] + m.G * o.r_pred, atol=1e-5)


def test_fallback_to_instantaneous_law_counts():
    cfg = presets.mpc(horizon=0.5, max_iter=1, polishing=False, time_limit=0.0)  # iteration limit only (no wall clock)
    m = DcmMpcController(cfg, presets.instantaneous())
    inst = DcmInstantaneousController(presets.instantaneous())
    A, b = polygons_to_halfspaces([foot_rectangle(0, 0, 0, 0.0)] * m.N, m.E)
    xi, xr, xdr = np.array([0.05, 0.02]), np.tile([0.03, 0.0], (m.N + 1, 1)), np.array([0.1, 0])
    m.reset(np.zeros(2))
    for i in range(3):
        m.set_input(xi, xr, xdr, A, b)
        m.advance()
        o = m.output()
        assert o.fallback_used and not o.solved and o.fallback_count == i + 1
        assert 'max' in o.status or 'iter' in o.status
    for i in range(3):   # the fallback's integral runs through the fallback episode
        inst.set_input(xi, xr[0], xdr)
        inst.advance()
    np.testing.assert_allclose(o.r_zmp_ref, inst.output().r_zmp_ref, atol=1e-15)


def test_fixed_sparsity_and_inplace_updates():
    m = small_mpc()
    solver = m._solver
    N, E = m.N, m.E
    polys = [foot_rectangle(0.01 * j, 0.0, 0.1 * j, 0.0) for j in range(N)]
    for shift in range(3):
        A, b = polygons_to_halfspaces(polys[shift:] + polys[:shift], E)
        m.set_input(np.zeros(2), np.zeros((N + 1, 2)), np.zeros(2), A, b)
        m.advance()
        assert m.output().matrix_updated
        Ad = m.constraint_matrix_dense()
        ineq = Ad[m.n_eq:m.n_eq + N * E]
        np.testing.assert_allclose(ineq[:, m._ir:m._is].reshape(N, E, N, 2)[
            np.arange(N), :, np.arange(N)], A)
        # each knot's rows carry -s_j, and s >= 0 closes the matrix
        np.testing.assert_array_equal(ineq[:, m._is:], -np.kron(np.eye(N), np.ones((E, 1))))
        np.testing.assert_array_equal(Ad[m.n_eq + N * E:, m._is:], np.eye(N))
    m.set_input(np.ones(2) * 0.01, np.zeros((N + 1, 2)), np.zeros(2), A, b)
    m.advance()
    assert not m.output().matrix_updated            # same polygons: only q, l, u change
    assert m._solver is solver
    with pytest.raises(ValueError, match='max_polygon_edges'):
        polygons_to_halfspaces([np.array([[np.cos(a), np.sin(a)] for a in
                                          np.linspace(0, 2 * np.pi, 10)[:-1]])], 8)


def test_config_validation():
    with pytest.raises(ValueError, match='horizon'):
        presets.mpc(horizon=0.33, knot_dt=0.1)
    with pytest.raises(ValueError, match='q_terminal'):
        presets.mpc(q_terminal=(0.0, 1.0))
    with pytest.raises(ValueError, match='max_polygon_edges'):
        presets.mpc(max_polygon_edges=2)
