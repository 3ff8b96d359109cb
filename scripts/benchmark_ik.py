#!/usr/bin/env python3
"""Benchmark of the whole-body QP IK (dcm_walking.wbc, paper eq. (19)) on iCub.

Per-tick solve time (median, p99, max) and OSQP iterations over a synthetic straight walk
(0.15 m steps, 0.85 s), in position mode (IK integrates nu) and velocity mode (a perfect
actuator integrates the command, the IK reads it back), side by side with pin-pink solving the
same task set (CoM + feet as equality constraints, torso orientation + posture as costs,
configuration + velocity limits; qpsolvers -> OSQP, solved from scratch each tick) as a
yardstick. Not a test.

    .venv/bin/python scripts/benchmark_ik.py --ticks 2000
"""
from __future__ import annotations

import argparse
import logging
import os
import platform
import sys
import time

import numpy as np
import pinocchio as pin

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..'))

from dcm_walking.robot.icub import (ARM_JOINTS, LEG_JOINTS, TORSO_JOINTS, IcubModel,  # noqa: E402
                                    StandingPostureConfig, standing_posture)
from dcm_walking.wbc import (SyntheticWalkConfig, SyntheticWalkingReference, WbcConfig,  # noqa: E402
                             WholeBodyIK, rotation_angle)

DT = 0.01
SEED = (('l_hip_pitch', 0.5), ('r_hip_pitch', 0.5), ('l_knee', -1.0), ('r_knee', -1.0),
        ('l_ankle_pitch', -0.5), ('r_ankle_pitch', -0.5), ('l_shoulder_roll', 0.3),
        ('r_shoulder_roll', 0.3), ('l_elbow', 0.5), ('r_elbow', 0.5))


def make_cfg(mode: str, joints) -> WbcConfig:
    return WbcConfig(mode=mode, dt=DT, controlled_joints=tuple(joints), frame_l_sole='l_sole',
                     frame_r_sole='r_sole', frame_torso='chest', com_kp=(50.0,) * 3,
                     com_ki=(100.0,) * 3, foot_kp=(50.0,) * 3, foot_ki=(100.0,) * 3,
                     foot_k_rot=(50.0,) * 3, torso_k_rot=(10.0,) * 3, torso_weight=(100.0,) * 3,
             base_k_rot=(10.0,) * 3, base_weight=(0.0,) * 3,
                     postural_gain=5.0, postural_weights=(1.0,) * len(joints),
                     base_regularization=1e-6, joint_velocity_limit=10.0,
                     joint_limit_margin=0.01, integral_limit=0.02, relaxed_hard_weight=1e4,
                     residual_tolerance=1e-3, osqp_eps_abs=1e-5, osqp_eps_rel=1e-5,
                     osqp_max_iter=4000, osqp_polishing=False,
                     command_delay_ticks=0)


def stats(x):
    x = np.asarray(x) * 1e3
    return 'median %.3f ms  p99 %.3f ms  max %.3f ms' % (np.median(x), np.percentile(x, 99),
                                                          np.max(x))


def make_reference(ik, q0, ticks):
    K = ik.task_jacobians(q0)
    n_steps = max(2, int((ticks * DT - 1.0) / 0.85) - 1)
    return SyntheticWalkingReference(
        SyntheticWalkConfig(t_start=1.0, n_steps=n_steps, step_time=0.85, swing_time=0.6,
                            step_length=0.15, step_height=0.025, sway=0.03),
        K.p_world_com, K.T_world_lsole, K.T_world_rsole, K.R_world_torso)


def hard_errors(ik, q, r):
    K = ik.task_jacobians(q)
    return max(np.linalg.norm(K.p_world_com - r.p_world_com),
               np.linalg.norm(K.T_world_lsole.translation - r.T_world_lsole.translation),
               np.linalg.norm(K.T_world_rsole.translation - r.T_world_rsole.translation)), \
        rotation_angle(K.R_world_torso, r.R_world_torso)


def count_limit_violations(robot, q):
    return int(np.any(q[7:] < robot.lower - 1e-9) or np.any(q[7:] > robot.upper + 1e-9))


def bench_wbc(robot, q0, mode, ticks, joints):
    ik = WholeBodyIK(robot, make_cfg(mode, joints))
    ik.reset(q0)
    ref = make_reference(ik, q0, ticks)
    q = q0.copy()
    t_solve, t_tick, iters, statuses = [], [], [], []
    worst, worst_torso, n_out = 0.0, 0.0, 0
    for k in range(ticks):
        r = ref.sample(k * DT)
        if mode == 'position':
            q = ik.q
        n_out += count_limit_violations(robot, q)
        if k % 10 == 0:
            e, et = hard_errors(ik, q, r)
            worst, worst_torso = max(worst, e), max(worst_torso, et)
        t0 = time.perf_counter()
        ik.set_input(r, q if mode == 'velocity' else None)
        ik.advance()
        out = ik.output()
        t_tick.append(time.perf_counter() - t0)
        t_solve.append(out.solve_time)
        iters.append(out.qp_iterations)
        statuses.append(out.status)
        if mode == 'velocity':
            q = pin.integrate(robot.model, q, ik.kin.nu_to_v(q, out.nu) * DT)
    return dict(t_solve=t_solve, t_tick=t_tick, iters=np.array(iters), worst=worst,
                worst_torso=worst_torso, fallbacks=out.fallback_count, n_out=n_out,
                n_solved=statuses.count('solved'), n=ik.n)


def bench_pink(robot, q0, ticks, ik_for_ref):
    import pink
    import qpsolvers
    from pink.tasks import ComTask, FrameTask, PostureTask
    model = robot.model
    data = model.createData()
    ref = make_reference(ik_for_ref, q0, ticks)
    # pink tasks have no velocity feed-forward: aim the hard tasks at the reference of the next
    # tick with gain 1 (dead-beat), which is what feed-forward + feedback achieve in ours.
    com = ComTask(cost=1.0, gain=1.0)
    lf = FrameTask('l_sole', position_cost=1.0, orientation_cost=1.0, gain=1.0)
    rf = FrameTask('r_sole', position_cost=1.0, orientation_cost=1.0, gain=1.0)
    torso = FrameTask('chest', position_cost=0.0, orientation_cost=10.0, gain=10.0 * DT)
    posture = PostureTask(cost=1.0, gain=5.0 * DT)
    posture.set_target(q0)
    conf = pink.Configuration(model, data, q0)
    q = q0.copy()
    times, worst, worst_torso, n_out = [], 0.0, 0.0, 0
    lo, hi = model.lowerPositionLimit[7:], model.upperPositionLimit[7:]
    for k in range(ticks):
        r = ref.sample(k * DT)
        r_next = ref.sample((k + 1) * DT)
        n_out += int(np.any(q[7:] < lo - 1e-9) or np.any(q[7:] > hi + 1e-9))
        if k % 10 == 0:
            e, et = hard_errors(ik_for_ref, q, r)
            worst, worst_torso = max(worst, e), max(worst_torso, et)
        t0 = time.perf_counter()
        conf.update(q)
        com.set_target(r_next.p_world_com)
        lf.set_target(r_next.T_world_lsole)
        rf.set_target(r_next.T_world_rsole)
        torso.set_target(pin.SE3(r_next.R_world_torso, np.zeros(3)))
        v = pink.solve_ik(conf, [torso, posture], DT, solver='osqp', constraints=[com, lf, rf],
                          damping=1e-6, safety_break=False, eps_abs=1e-5, eps_rel=1e-5,
                          max_iter=4000, polishing=False, verbose=False)
        q = pin.integrate(model, q, v * DT)
        times.append(time.perf_counter() - t0)
    return dict(t_tick=times, worst=worst, worst_torso=worst_torso, n_out=n_out,
                version=getattr(pink, '__version__', '?'), qpsolvers=qpsolvers.__version__,
                solvers=qpsolvers.available_solvers)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--ticks', type=int, default=10000,
                    help='control ticks per run (dt = 10 ms; default 10000)')
    ap.add_argument('--pink-ticks', type=int, default=None,
                    help='ticks for the pin-pink yardstick (default: --ticks; 0 skips it)')
    ap.add_argument('--joints', choices=('legs_torso_arms', 'all'), default='legs_torso_arms',
                    help='controlled joints of our IK (default: legs + torso + arms = 23)')
    args = ap.parse_args(argv)
    if args.ticks < 10:
        ap.error('--ticks must be >= 10')
    pink_ticks = args.ticks if args.pink_ticks is None else args.pink_ticks
    logging.disable(logging.WARNING)   # pink logs every out-of-limit tick; we count them

    robot = IcubModel()
    q0 = standing_posture(robot, StandingPostureConfig(com_height=0.50, foot_width=0.14,
                                                       com_x_offset=0.0, torso_pitch=0.1,
                                                       s_seed=SEED))
    joints = (LEG_JOINTS + TORSO_JOINTS + ARM_JOINTS if args.joints == 'legs_torso_arms'
              else list(robot.joint_names))
    import osqp
    print('python %s, pinocchio %s, osqp %s, %s; %d ticks of %.0f ms, synthetic walk '
          '(0.15 m steps, 0.85 s)' % (platform.python_version(), pin.__version__,
                                      osqp.__version__, platform.machine(), args.ticks, DT * 1e3))
    for mode in ('position', 'velocity'):
        r = bench_wbc(robot, q0, mode, args.ticks, joints)
        it = r['iters']
        print('dcm_walking.wbc %-8s n=%d: advance() %s' % (mode, r['n'], stats(r['t_solve'])))
        print('    set_input+advance+output: %s' % stats(r['t_tick']))
        print('    OSQP iterations median %d  p99 %d  max %d; solved %d/%d, fallbacks %d; '
              'worst hard-task error %.3f mm, torso %.3f deg; ticks outside joint limits %d'
              % (np.median(it), np.percentile(it, 99), it.max(), r['n_solved'], args.ticks,
                 r['fallbacks'], r['worst'] * 1e3, np.rad2deg(r['worst_torso']), r['n_out']))
    if pink_ticks > 0:
        ik_ref = WholeBodyIK(robot, make_cfg('position', joints))
        p = bench_pink(robot, q0, pink_ticks, ik_ref)
        print('pin-pink %s (qpsolvers %s -> osqp, all %d dofs, built + solved from scratch): '
              '%s over %d ticks' % (p['version'], p['qpsolvers'], robot.model.nv,
                                    stats(p['t_tick']), pink_ticks))
        print('    worst hard-task error %.3f mm, torso %.3f deg (dead-beat on next-tick '
              'targets); ticks with a joint outside its limits: %d'
              % (p['worst'] * 1e3, np.rad2deg(p['worst_torso']), p['n_out']))


if __name__ == '__main__':
    main()
