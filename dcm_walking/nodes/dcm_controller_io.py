"""The dcm_controller node's parameters (params/dcm_walking.yaml, section `dcm_controller`) and
its message conversions: /walking/reference -> DcmReference, the pipeline's output ->
/walking/com_command and /walking/measured rows, /diagnostics pairs. ROS-side, no rclpy node."""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from dcm_walking import contract
from dcm_walking.control.dcm_instantaneous import DcmInstantaneousConfig
from dcm_walking.control.dcm_mpc import DcmMpcConfig
from dcm_walking.control.pipeline import DcmReference, PipelineConfig
from dcm_walking.control.zmp_com import ZmpComConfig
from dcm_walking.estimation.legged_odometry import LeggedOdometryConfig
from dcm_walking.estimation.state_estimator import StateEstimatorConfig
from dcm_walking.estimation.zmp import ZmpEstimatorConfig, ZmpValidity
from dcm_walking.nodes.common import NS, Params
from dcm_walking.planning.geometry import quat_xyzw_to_yaw

CMD_NAMES = contract.reference_joint_names('/walking/com_command')
MEAS_NAMES = contract.reference_joint_names('/walking/measured')


def _pair_value(name, v):
    if len(v) != 2:
        raise ValueError('%s must have 2 values (x, y), got %d' % (name, len(v)))
    return tuple(float(x) for x in v)


def _pair(P, name):
    return _pair_value(name, P.floats(name))


def read_config(P: Params) -> dict:
    dt = P.float('control_period')
    h = P.float('com_height')
    g = P.float('gravity')
    common = dict(dt=dt, com_height=h, gravity=g)
    lockstep = P.bool('lockstep')
    mpc_time_limit = P.float('mpc.time_limit')
    c = dict(control_period=dt, lockstep=lockstep, reference_period=P.float('reference_period'),
             reference_wait_timeout_s=P.float('reference_wait_timeout_s'),
             robot_name=P.str('robot_name'), diag_every=P.int('diagnostics_every_ticks'),
             startup_wait_subscribers=P.int('startup_wait_subscribers'),
             startup_timeout_s=P.float('startup_timeout_s'),
             foot_width=P.float('posture.foot_width'))
    inst = DcmInstantaneousConfig(kp=_pair(P, 'instantaneous.kp'), ki=_pair(P, 'instantaneous.ki'),
                                  integral_limit=_pair(P, 'instantaneous.integral_limit'),
                                  saturate_zmp=P.bool('instantaneous.saturate_zmp'), **common)
    mpc = DcmMpcConfig(horizon=P.float('mpc.horizon'), knot_dt=P.float('mpc.knot_dt'),
                       q=_pair(P, 'mpc.q'), r=_pair(P, 'mpc.r'), q_terminal=_pair(P, 'mpc.q_terminal'),
                       max_polygon_edges=P.int('mpc.max_polygon_edges'), max_iter=P.int('mpc.max_iter'),
                       # lockstep runs must not depend on the wall clock: only max_iter limits OSQP
                       time_limit=0.0 if lockstep else mpc_time_limit,
                       eps_abs=P.float('mpc.eps_abs'),
                       eps_rel=P.float('mpc.eps_rel'), polishing=P.bool('mpc.polishing'),
                       warm_starting=P.bool('mpc.warm_starting'),
                       accept_inaccurate=P.bool('mpc.accept_inaccurate'),
                       slack_weight=P.float('mpc.slack_weight'),
                       slack_linear_weight=P.float('mpc.slack_linear_weight'), **common)
    zc = ZmpComConfig(walking_k_zmp=_pair(P, 'zmp_com.walking_k_zmp'),
                      walking_k_com=_pair(P, 'zmp_com.walking_k_com'),
                      standing_k_zmp=_pair(P, 'zmp_com.standing_k_zmp'),
                      standing_k_com=_pair(P, 'zmp_com.standing_k_com'),
                      gain_transition_duration=P.float('zmp_com.gain_transition_duration'),
                      slow_walking_k_zmp=_pair(P, 'zmp_com.slow_walking_k_zmp'),
                      k_zmp_speed_range=_pair(P, 'zmp_com.k_zmp_speed_range'),
                      k_zmp_speed_window=P.float('zmp_com.k_zmp_speed_window'),
                      k_zmp_rate_limits=_pair(P, 'zmp_com.k_zmp_rate_limits'), **common)
    est = StateEstimatorConfig(
        odometry=LeggedOdometryConfig(
            base_source=P.choice('estimation.base_source', ('legged_odometry', 'ground_truth')),
            stance_source=P.choice('estimation.stance_source', ('force', 'schedule')),
            stance_switch_hysteresis=P.float('estimation.stance_switch_hysteresis'),
            use_imu_roll_pitch=P.bool('estimation.use_imu_roll_pitch'),
            flat_ground_reprojection=P.bool('estimation.flat_ground_reprojection')),
        zmp=ZmpEstimatorConfig(gravity=g,
                               contact_force_threshold=P.float('estimation.contact_force_threshold'),
                               support_margin=P.float('estimation.zmp_support_margin'),
                               frozen_ticks=P.int('estimation.frozen_ticks'),
                               compensate_foot_mass=P.bool('estimation.compensate_foot_mass')),
        filter_joint_velocities=P.bool('estimation.filter_joint_velocities'),
        joint_velocity_cutoff_hz=P.float('estimation.joint_velocity_cutoff_hz'), **common)
    pc = PipelineConfig(dcm_controller=P.choice('controller', ('instantaneous', 'predictive')),
                        instantaneous=inst, mpc=mpc, zmp_com=zc, estimator=est,
                        com_reference_source=P.choice('com_reference_source',
                                                      ('planner', 'stable_dcm_model')),
                        support_margin=P.float('support_margin'),
                        reference_timeout=P.float('reference_timeout'),
                        walking_dcm_velocity_threshold=P.float('walking_dcm_velocity_threshold'),
                        feedback_frame=P.choice('feedback_frame', ('odometry', 'plan_stance_foot')),
                        **common)
    P.done()
    c['pipeline'] = pc
    c['dt_ns'] = int(round(dt * NS))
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
        left_foot=np.column_stack([ref.pos['l_sole'][:, :2], yl]),
        right_foot=np.column_stack([ref.pos['r_sole'][:, :2], yr]))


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
        'com': (est.p_world_com, ident),
        'zmp': ((z.p_world_zmp[0], z.p_world_zmp[1], 1.0 if z.validity == ZmpValidity.OK else 0.0), ident),
        'dcm_ref': ((out.xi_ref[0], out.xi_ref[1], h), ident),
        'com_ref': ((out.com_ref[0], out.com_ref[1], h), ident),
        'zmp_ref': (r('zmp'), ident),
        'zmp_des': ((out.r_zmp_ref[0], out.r_zmp_ref[1], 0.0), ident),
        'base': (bp, bq),
        'l_sole': _se3_parts(est.T_world_l_sole),
        'r_sole': _se3_parts(est.T_world_r_sole),
        'l_sole_ref': (r('l_sole'), rq('l_sole')),
        'r_sole_ref': (r('r_sole'), rq('r_sole')),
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
             ('mpc_slack_max_m', '%.5f' % out.mpc_slack_max),
             ('rejected_inputs', out.rejected_inputs),
             ('reference_timeouts', reference_timeouts)]
    for stage in ('estimation', 'dcm_controller', 'zmp_com'):
        if stage in out.timing:
            pairs.append(('%s.last_ms' % stage, '%.4f' % (out.timing[stage] * 1e3)))
    return pairs
