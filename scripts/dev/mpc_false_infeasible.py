"""Reproduce the MPC's false 'primal infeasible' (README, Not done): a synthetic walk with the
shipped gait's timing and DCM kicks; every failing tick is checked by an LP (all knot polygons
non-empty) and re-solved by a fresh controller.  Extra OSQP settings as key=value arguments:
    python scripts/dev/mpc_false_infeasible.py eps_prim_inf=1e-7
"""
import os, sys, numpy as np, osqp
ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..')
sys.path.insert(0, ROOT); sys.path.insert(0, os.path.join(ROOT, 'scripts'))
from dcm_walking.control import presets
from dcm_walking.control.synthetic import straight_walk
from dcm_walking.control.dcm_mpc import DcmMpcController
from dcm_walking.control.lipm import lipm_step
from benchmark_control import knot_builder
extra = dict(a.split('=') for a in sys.argv[1:])
extra = {k: (int(v) if v.isdigit() else float(v)) for k, v in extra.items()}
orig = osqp.OSQP.setup
def setup(self, *a, **kw):
    kw.update(extra); return orig(self, *a, **kw)
osqp.OSQP.setup = setup
W = straight_walk(n_steps=14, step_length=0.14, step_width=0.14, step_time=0.45, ds_time=0.09, dt=presets.DT,
                  com_height=0.52, gravity=presets.GRAVITY, t_start=1.0, t_end=1.0)
cfg = presets.mpc(horizon=2.0, knot_dt=0.01, time_limit=0.0)
m = DcmMpcController(cfg, presets.instantaneous()); p = knot_builder(cfg, m); ref = W.reference()
rng = np.random.default_rng(0)
x, xi = W.com[0].copy(), W.xi[0].copy(); m.reset(W.zmp[0]); stat = {}
M = len(W.t)
for k in range(M - 1):
    xk, A, b = p.knot_constraints(ref, k)
    m.set_input(xi + rng.normal(0, 0.01, 2), xk, W.xi_dot[k], A, b); m.advance(); o = m.output()
    stat[o.status] = stat.get(o.status, 0) + 1
    x, _, xi = lipm_step(x, xi, o.r_zmp_ref, m.omega, W.dt)
    if k % 50 == 0: xi = xi + rng.normal(0, 0.02, 2)      # impacts
print(extra, 'ticks', M - 1, 'fallbacks', m.fallback_count, stat)
# feasibility check of a failing tick
from scipy.optimize import linprog
x, xi = W.com[0].copy(), W.xi[0].copy(); m2 = DcmMpcController(cfg, presets.instantaneous()); p2 = knot_builder(cfg, m2); m2.reset(W.zmp[0])
rng = np.random.default_rng(0)
for k in range(M - 1):
    xk, A, b = p2.knot_constraints(ref, k)
    before = m2.fallback_count
    r_prev = m2.r_prev if m2.r_prev is not None else W.zmp[0]
    xin = xi + rng.normal(0, 0.01, 2)
    m2.set_input(xin, xk, W.xi_dot[k], A, b); m2.advance(); o = m2.output()
    if m2.fallback_count > before:
        bad = []
        for j in range(A.shape[0]):
            fin = np.isfinite(b[j])
            res = linprog(np.zeros(2), A_ub=A[j][fin], b_ub=b[j][fin], bounds=[(None, None)] * 2)
            if res.status != 0: bad.append(j)
        m3 = DcmMpcController(cfg, presets.instantaneous()); m3.reset(r_prev)
        m3.set_input(xin, xk, W.xi_dot[k], A, b); m3.advance()
        print('tick', k, 'empty knots', len(bad), 'xi err', np.round(xin - xk[0], 3),
              'fresh solver, same input:', m3.output().status)
    x, _, xi = lipm_step(x, xi, o.r_zmp_ref, m2.omega, W.dt)
    if k % 50 == 0: xi = xi + rng.normal(0, 0.02, 2)
