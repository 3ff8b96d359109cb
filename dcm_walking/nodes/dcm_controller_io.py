"""The dcm_controller node's parameters (params/dcm_walking.yaml, section `dcm_controller`) and
its message conversions: /walking/reference -> DcmReference, the pipeline's output ->
/walking/com_command and /walking/measured rows, /diagnostics pairs. ROS-side, no rclpy node."""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from dcm_walking import contract
from dcm_walking.control.config import pipeline_config
from dcm_walking.control.pipeline import DcmReference
from dcm_walking.estimation.zmp import ZmpValidity
from dcm_walking.messages.common import NS, Params, StatusRate
from dcm_walking.planning.geometry import quat_xyzw_to_yaw

CMD_NAMES = contract.reference_joint_names('/walking/com_command')
MEAS_NAMES = contract.reference_joint_names('/walking/measured')


def read_config(P: Params) -> dict:
    lockstep = P.bool('lockstep')
    pc = pipeline_config(P, lockstep)
    c = dict(control_period=pc.dt, lockstep=lockstep, reference_period=P.float('reference_period'),
             reference_wait_timeout_s=P.float('reference_wait_timeout_s'),
             robot_name=P.str('robot_name'), diag_every=P.int('diagnostics_every_ticks'),
             status_every=P.int('status_every_ticks'),
             startup_wait_subscribers=P.int('startup_wait_subscribers'),
             startup_timeout_s=P.float('startup_timeout_s'),
             startup_wait_diagnostics_subscribers=P.int('startup_wait_diagnostics_subscribers'),
             foot_width=P.float('posture.foot_width'))
    P.done()
    c['status'] = StatusRate(c['status_every'], c['diag_every'])    # ValueError on a bad value
    c['pipeline'] = pc
    c['dt_ns'] = int(round(pc.dt * NS))
    c['reference_ns'] = int(round(c['reference_period'] * NS))
    if c['reference_ns'] <= 0 or c['reference_ns'] % c['dt_ns']:
        raise ValueError('reference_period must be a positive multiple of control_period')
    return c


def dcm_reference(ref) -> DcmReference:
    """The planner's /walking/reference (decoded) as the control layer's DcmReference."""
    yl, yr = quat_xyzw_to_yaw(ref.quat['l_sole']), quat_xyzw_to_yaw(ref.quat['r_sole'])
    return DcmReference(
        t0=ref.t0_ns / NS, dt=ref.dt_ns / NS, xi=ref.pos['dcm'][:, :2].copy(),
        xi_dot=ref.lin['dcm'][:, :2].copy(), com=ref.pos['com'][:, :2].copy(),
        com_dot=ref.lin['com'][:, :2].copy(), left_contact=ref.pos['contact'][:, 0] > 0.5,
        right_contact=ref.pos['contact'][:, 1] > 0.5,
        pose_world_lsole=np.column_stack([ref.pos['l_sole'][:, :2], yl]),
        pose_world_rsole=np.column_stack([ref.pos['r_sole'][:, :2], yr]))


def _se3_parts(M: pin.SE3):
    return M.translation, pin.Quaternion(M.rotation).coeffs()


def command_rows(out, com_height: float):
    """/walking/com_command rows (CMD_NAMES order): transforms (n, 7) and velocities (n, 6):
    com (CoM*, CoM-dot*), zmp (ZMP*), base (estimate + twist)."""
    est = out.estimate
    bp, bq = _se3_parts(est.base.T_world_base)
    tfs = np.zeros((len(CMD_NAMES), 7))
    vel = np.zeros((len(CMD_NAMES), 6))
    tfs[:, 6] = 1.0
    tfs[0, :3] = (out.com_star[0], out.com_star[1], com_height)
    vel[0, :2] = out.com_dot_star[:2]
    tfs[1, :2] = out.r_zmp_ref[:2]
    tfs[2, :3], tfs[2, 3:] = bp, bq
    vel[2, :3], vel[2, 3:] = est.base.v_world_base, est.base.w_world_base
    return tfs, vel


def measured_rows(out, ref, t_ns: int, com_height: float) -> np.ndarray:
    """/walking/measured rows (MEAS_NAMES order, (n, 7)): measured vs reference at tick t_ns."""
    est = out.estimate
    h = com_height
    bp, bq = _se3_parts(est.base.T_world_base)
    k = ref.index(t_ns) if ref is not None else None
    nan3 = (float('nan'),) * 3

    def r(name, fallback=nan3):
        return ref.pos[name][k] if ref is not None and name in ref.pos else fallback

    def rq(name):
        return ref.quat[name][k] if ref is not None and name in ref.quat else (0.0, 0.0, 0.0, 1.0)
    z = est.zmp
    ident = (0.0, 0.0, 0.0, 1.0)
    vals = {
        'dcm': ((est.xi[0], est.xi[1], h), ident),
        'dcm_step': ((est.xi_step[0], est.xi_step[1], h), ident),    # (= dcm without the tilt DCM)
        'com': (est.p_world_com, ident),
        'zmp': ((z.p_world_zmp[0], z.p_world_zmp[1], 1.0 if z.validity == ZmpValidity.OK else 0.0), ident),
        'dcm_ref': ((out.xi_ref[0], out.xi_ref[1], h), ident),
        'com_ref': ((out.com_ref[0], out.com_ref[1], h), ident),
        'zmp_ref': (r('zmp'), ident),
        'zmp_des': ((out.r_zmp_ref[0], out.r_zmp_ref[1], 0.0), ident),
        'base': (bp, bq),
        'l_sole': _se3_parts(est.T_world_lsole),
        'r_sole': _se3_parts(est.T_world_rsole),
        'l_sole_ref': (r('l_sole'), rq('l_sole')),
        'r_sole_ref': (r('r_sole'), rq('r_sole')),
        'foot_forces': ((z.fz_left, z.fz_right, 0.0), ident),
    }
    return np.array([np.concatenate([np.asarray(vals[name][0], float), np.asarray(vals[name][1], float)])
                     for name in MEAS_NAMES])


def diag_pairs(out, config: dict, planned_speed: float, reference_timeouts: int) -> list:
    """This tick's /diagnostics key/values (without the stage statistics)."""
    pc = config['pipeline']
    pairs = [('controller', pc.dcm_controller),
             ('base_source', pc.estimator.odometry.base_source),
             ('zmp_validity', out.estimate.zmp.validity.value),
             ('gain_blend', '%.3f' % out.gain_blend),
             ('k_zmp', '%.3f %.3f' % (out.k_zmp[0], out.k_zmp[1])),
             ('planned_speed_mps', '%.3f' % planned_speed),
             ('mpc_status', out.mpc_status), ('mpc_fallback_count', out.mpc_fallback_count),
             ('mpc_infeasible_count', out.mpc_infeasible_count),
             ('mpc_slack_count', out.mpc_slack_count),
             ('mpc_equality_solves', out.mpc_equality_solves),
             ('mpc_slack_max_m', '%.5f' % out.mpc_slack_max),
             ('rejected_inputs', out.rejected_inputs),
             ('reference_timeouts', reference_timeouts)]
    for stage in ('estimation', 'dcm_controller', 'zmp_com'):
        if stage in out.timing:
            pairs.append(('%s.last_ms' % stage, '%.4f' % (out.timing[stage] * 1e3)))
    return pairs
