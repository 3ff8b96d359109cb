#!/usr/bin/env python3
"""Per-tick compute time of the simplified-model control layer and of the state estimation.

Each controller runs in closed loop on the LIPM (eq. (3)) along a synthetic straight walk
(0.85 s steps, 0.2 s double support, restarted when it ends), so the MPC sees realistic
support-polygon changes and warm starts. Times are time.perf_counter() around
set_input + advance + output (MPC: including the per-knot reference/polygon assembly).
Reports median, p99 and max per stage, and the MPC solve time vs horizon.

    .venv/bin/python scripts/benchmark_control.py --ticks 2000
"""
from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..'))

from dcm_walking.control import presets  # noqa: E402
from dcm_walking.control.dcm_instantaneous import DcmInstantaneousController  # noqa: E402
from dcm_walking.control.dcm_mpc import DcmMpcController  # noqa: E402
from dcm_walking.control.lipm import lipm_step  # noqa: E402
from dcm_walking.control.knots import KnotSampler  # noqa: E402
from dcm_walking.control.pipeline import DcmControllerPipeline  # noqa: E402
from dcm_walking.control.synthetic import straight_walk  # noqa: E402
from dcm_walking.control.zmp_com import ZmpComController  # noqa: E402


def stats(name, t, extra=''):
    t = np.asarray(t) * 1e3
    print('%-40s median %8.3f ms   p99 %8.3f ms   max %8.3f ms%s'
          % (name, np.median(t), np.percentile(t, 99), t.max(), extra))
    return np.median(t), np.percentile(t, 99), t.max()


def walk():
    return straight_walk(n_steps=10, step_length=0.1, step_width=0.14, step_time=0.85,
                         ds_time=0.2, dt=presets.DT, com_height=presets.COM_HEIGHT,
                         gravity=presets.GRAVITY, t_start=1.0, t_end=1.0)


def bench_instantaneous(W, ticks):
    c = DcmInstantaneousController(presets.instantaneous())
    x, xi, times = W.com[0].copy(), W.xi[0].copy(), []
    M = len(W.t)
    for i in range(ticks):
        k = i % M
        if k == 0:
            x, xi = W.com[0].copy(), W.xi[0].copy()
        t0 = time.perf_counter()
        c.set_input(xi, W.xi[k], W.xi_dot[k])
        c.advance()
        r = c.output().r_zmp_ref
        times.append(time.perf_counter() - t0)
        x, _, xi = lipm_step(x, xi, r, c.omega, W.dt)
    return times


def knot_builder(cfg):
    """The pipeline's knot sampling (control/knots.py) for cfg, without a robot."""
    return KnotSampler(cfg.n_knots, cfg.max_polygon_edges, int(round(cfg.knot_dt / presets.DT)),
                       presets.pipeline(mpc=cfg).support_margin)


def bench_mpc(W, ticks, horizon, knot_dt, time_limit):
    cfg = presets.mpc(horizon=horizon, knot_dt=knot_dt, time_limit=time_limit)
    m = DcmMpcController(cfg, presets.instantaneous())
    p = knot_builder(cfg)
    ref = W.reference()
    M = len(W.t)
    total, solve, osqp_t, iters, refac = [], [], [], [], 0
    x, xi = W.com[0].copy(), W.xi[0].copy()
    m.reset(W.zmp[0])
    for i in range(ticks):
        k = i % M
        if k == 0:
            x, xi = W.com[0].copy(), W.xi[0].copy()
        t0 = time.perf_counter()
        xk, A, b = p.sample(ref, k)
        t1 = time.perf_counter()
        m.set_input(xi, xk, W.xi_dot[k], A, b)
        m.advance()
        o = m.output()
        t2 = time.perf_counter()
        total.append(t2 - t0)
        solve.append(t2 - t1)
        osqp_t.append(o.solve_time)
        iters.append(o.iterations)
        refac += o.matrix_updated
        x, _, xi = lipm_step(x, xi, o.r_zmp_ref, m.omega, W.dt)
    info = ('   (N=%d, iters median %d, solved without OSQP %.0f%%, Ax updates %.0f%%, fallbacks %d)'
            % (m.N, np.median(iters), 100.0 * m.equality_solves / ticks, 100.0 * refac / ticks,
               m.fallback_count))
    return total, solve, osqp_t, info


def bench_zmp_com(W, ticks):
    zc = ZmpComController(presets.zmp_com())
    zc.reset(W.com[0], walking=False)
    M = len(W.t)
    times = []
    rng = np.random.default_rng(0)
    for i in range(ticks):
        k = i % M
        noise = rng.normal(scale=1e-3, size=2)
        t0 = time.perf_counter()
        zc.set_phase(np.linalg.norm(W.xi_dot[k]) > 1e-3)
        zc.set_input(W.zmp[k], W.zmp[k] + noise, W.com[k], W.com_dot[k], W.com[k] + noise)
        zc.advance()
        zc.output()
        times.append(time.perf_counter() - t0)
    return times


def robot_and_inputs():
    import pinocchio as pin
    from dcm_walking.estimation.state_estimator import EstimatorInput
    from dcm_walking.robot import icub
    robot = icub.IcubModel()
    seed = (('l_hip_pitch', 0.5), ('r_hip_pitch', 0.5), ('l_knee', -1.0), ('r_knee', -1.0),
            ('l_ankle_pitch', -0.5), ('r_ankle_pitch', -0.5))
    q0 = icub.standing_posture(robot, icub.StandingPostureConfig(
        com_height=0.53, foot_width=0.14, com_x_offset=0.0, torso_pitch=0.1, s_seed=seed))
    robot.forward(q0)
    g = presets.GRAVITY
    W = robot.mass * g

    def wrench(sensor, sole, fz):
        T_s = robot.T_world(sensor)
        fs = robot.model.frames[robot.frame_id(sensor)]
        c = T_s.act(fs.inertia.lever)
        gv = np.array([0, 0, -g * fs.inertia.mass])
        cop = robot.T_world(sole).translation
        f = np.array([0, 0, fz])
        f_leg = -(f + gv)
        tau_leg = -(np.cross(cop, f) + np.cross(c, gv))
        return np.concatenate([T_s.rotation.T @ f_leg,
                               T_s.rotation.T @ (tau_leg - np.cross(T_s.translation, f_leg))])

    wl = wrench(icub.L_FOOT_FT, icub.L_SOLE, 0.6 * W)
    wr = wrench(icub.R_FOOT_FT, icub.R_SOLE, 0.4 * W)
    rng = np.random.default_rng(1)
    amp = rng.uniform(0.0, 0.01, robot.nj)

    def inp(i):
        s = q0[7:] + amp * np.sin(0.05 * i)
        return EstimatorInput(s=s, sdot=amp * 0.05 * np.cos(0.05 * i) / presets.DT,
                              wrench_left=wl + rng.normal(scale=0.25, size=6),
                              wrench_right=wr + rng.normal(scale=0.25, size=6))
    return robot, q0, pin.XYZQUATToSE3(q0[:7]), inp


def bench_estimation(ticks):
    from dcm_walking.estimation.state_estimator import StateEstimator
    robot, q0, T_wb, inp = robot_and_inputs()
    est = StateEstimator(presets.estimator(), robot)
    est.reset_from_base(q0[7:], T_wb, 'left')
    inputs = [inp(i) for i in range(min(ticks, 1000))]
    times = []
    for i in range(ticks):
        x = inputs[i % len(inputs)]
        t0 = time.perf_counter()
        reason = est.update(x)
        est.output()
        times.append(time.perf_counter() - t0)
        assert reason == '', reason
    return times


def bench_pipeline(ticks, controller, knot_dt):
    robot, q0, T_wb, inp = robot_and_inputs()
    cfg = presets.pipeline(dcm_controller=controller, mpc=presets.mpc(knot_dt=knot_dt))
    p = DcmControllerPipeline(cfg, robot)
    p.reset_from_base(q0[7:], T_wb, 'left')
    W = walk()
    inputs = [inp(i) for i in range(min(ticks, 1000))]
    M = len(W.t)
    stages = {}
    for i in range(ticks):
        if i % M == 0:
            r = W.reference()
            r.t0 = i * presets.DT
            p.set_reference(r)
        p.set_input(i * presets.DT, inputs[i % len(inputs)])
        t0 = time.perf_counter()
        p.advance()
        o = p.output()
        dt = time.perf_counter() - t0
        stages.setdefault('tick (advance)', []).append(dt)
        for key, v in o.timing.items():
            stages.setdefault(key, []).append(v)
    return stages


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--ticks', type=int, default=10000, help='ticks per benchmark (10000)')
    ap.add_argument('--horizon-ticks', type=int, default=None,
                    help='ticks per point of the MPC horizon sweep (default: ticks / 5)')
    ap.add_argument('--time-limit', type=float, default=0.0,
                    help='OSQP time limit [s] for the benchmark (0 = none, so the solve time '
                         'is measured, not truncated)')
    ap.add_argument('--skip-robot', action='store_true',
                    help='skip the estimation and pipeline benchmarks (no iCub model)')
    a = ap.parse_args(argv)
    W = walk()
    n = a.ticks
    print('ticks per benchmark: %d, control dt %.3f s, python %s, %d cpus'
          % (n, presets.DT, sys.version.split()[0], os.cpu_count()))
    print('\n== per-tick compute ==')
    stats('instantaneous DCM (7)', bench_instantaneous(W, n))
    for knot in (0.01, 0.02, 0.05):
        total, solve, osqp_t, info = bench_mpc(W, n, 2.0, knot, a.time_limit)
        stats('MPC (12) 2 s, %2.0f ms knots: total' % (knot * 1e3), total, info)
        stats('   of which set_input+advance', solve)
        stats('   of which the solve (OSQP or KKT map)', osqp_t)
    stats('ZMP-CoM (13)', bench_zmp_com(W, n))
    if not a.skip_robot:
        stats('estimation (odometry+CoM/DCM+ZMP)', bench_estimation(n))
        for controller, knot in (('instantaneous', 0.01), ('predictive', 0.01),
                                 ('predictive', 0.05)):
            st = bench_pipeline(min(n, 3000), controller, knot)
            label = controller + ('' if controller == 'instantaneous'
                                  else ' %2.0f ms' % (knot * 1e3))
            for key, v in st.items():
                stats('pipeline %s: %s' % (label, key), v)
    print('\n== MPC solve time vs horizon (10 ms and 50 ms knots) ==')
    nh = a.horizon_ticks or max(n // 5, 200)
    for knot in (0.01, 0.05):
        for h in (0.5, 1.0, 2.0, 4.0):
            total, solve, osqp_t, info = bench_mpc(W, nh, h, knot, a.time_limit)
            stats('horizon %.1f s, %2.0f ms knots' % (h, knot * 1e3), total, info)
    return 0


if __name__ == '__main__':
    sys.exit(main())
