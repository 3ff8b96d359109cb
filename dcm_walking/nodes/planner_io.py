"""The planner node's parameters (params/dcm_walking.yaml, section `planner`) and its message
conversions (/walking/reference, /walking/footsteps); ROS-side, no rclpy node."""
from __future__ import annotations

import math

import numpy as np
from nav_msgs.msg import Path
from geometry_msgs.msg import PoseStamped

from dcm_walking import contract
from dcm_walking.messages.common import NS, Params, set_quat_xyzw, set_stamp
from dcm_walking.messages.reference import Reference
from dcm_walking.planning import PAPER_PRESET, PlannerConfig
from dcm_walking.planning.geometry import yaw_to_quat_xyzw
from dcm_walking.planning.heading import HeadingConfig
from dcm_walking.planning.planner_tick import PlannerTickConfig
from dcm_walking.planning.step_adjustment import StepAdjustmentConfig

REF_NAMES = contract.reference_joint_names('/walking/reference')


def _read_nested(P: Params, template: dict, prefix: str = '') -> dict:
    """Read every key of `template` (nested dict) as a typed parameter; values from the files."""
    out = {}
    for k, v in template.items():
        name = prefix + k
        if isinstance(v, dict):
            out[k] = _read_nested(P, v, name + '.')
        elif isinstance(v, bool):
            out[k] = P.bool(name)
        elif isinstance(v, int):
            out[k] = P.int(name)
        elif isinstance(v, float):
            out[k] = P.float(name)
        else:
            out[k] = P.str(name)
    return out


def read_config(P: Params) -> dict:
    c = dict(
        control_period=P.float('control_period'),
        lockstep=P.bool('lockstep'),
        replan_period=P.float('replan_period'),
        reference_period=P.float('reference_period'),
        reference_duration=P.float('reference_duration'),
        foot_width=P.float('posture.foot_width'),
        com_x_offset=P.float('posture.com_x_offset'),
        com_height=P.float('posture.com_height'),
        diag_every=P.int('diagnostics_every_ticks'),
        startup_wait_diagnostics_subscribers=P.int('startup_wait_diagnostics_subscribers'),
        startup_timeout_s=P.float('startup_timeout_s'),
        robot_name=P.str('robot_name'),
        prepare_duration=P.float('prepare_duration'),
        fall_tilt=P.float('fall_tilt'),
        state_every=P.int('state_every_ticks'),
        goal_pose_max_distance=P.float('goal_pose.max_distance'),
        goal_ramp=P.bool('goal_ramp.enabled'),
        goal_max_acceleration=P.floats('goal_ramp.max_acceleration'),
        goal_max_deceleration=P.floats('goal_ramp.max_deceleration'),
        goal_hold_in_start=P.bool('goal_ramp.hold_in_start'),
        planner=PlannerConfig.from_dict(_read_nested(P, PAPER_PRESET, 'plan.')),
        step_adjustment=StepAdjustmentConfig(
            enabled=P.bool('step_adjustment.enabled'), deadband=P.float('step_adjustment.deadband'),
            forward_deadband=P.float('step_adjustment.forward_deadband'),
            backward_deadband=P.float('step_adjustment.backward_deadband'),
            min_remaining_swing=P.float('step_adjustment.min_remaining_swing'),
            max_forward=P.float('step_adjustment.max_forward'), max_backward=P.float('step_adjustment.max_backward'),
            min_width=P.float('step_adjustment.min_width'), max_width=P.float('step_adjustment.max_width'),
            filter_time_constant=P.float('step_adjustment.filter_time_constant'),
            ankle_share=P.float('step_adjustment.ankle_share'),
            touchdown_force=P.float('step_adjustment.touchdown_force'),
            touchdown_margin=P.float('step_adjustment.touchdown_margin'),
            liftoff_force=P.float('step_adjustment.liftoff_force'),
            liftoff_time=P.float('step_adjustment.liftoff_time'),
            touchdown_at_measured=P.bool('step_adjustment.touchdown_at_measured'),
            hold_force=P.float('step_adjustment.hold_force'), max_hold=P.float('step_adjustment.max_hold'),
            hold_edge=P.float('step_adjustment.hold_edge'),
            max_time_cut=P.float('step_adjustment.max_time_cut'),
            time_cut_cost=P.float('step_adjustment.time_cut_cost')),
        heading=HeadingConfig(enabled=P.bool('heading.enabled'), gain=P.float('heading.gain'),
                              max_correction=P.float('heading.max_correction'),
                              max_error=P.float('heading.max_error'),
                              filter_time_constant=P.float('heading.filter_time_constant')))
    P.done()
    dt_ns = int(round(c['control_period'] * NS))
    rp_ns = int(round(c['replan_period'] * NS))
    if rp_ns <= 0 or rp_ns % dt_ns:
        raise ValueError('replan_period must be a positive multiple of control_period')
    ref_ns = int(round(c['reference_period'] * NS))
    if ref_ns <= 0 or ref_ns % dt_ns or rp_ns % ref_ns:
        raise ValueError('reference_period must be a positive multiple of control_period that divides '
                         'replan_period')
    if ref_ns != rp_ns and not c['step_adjustment'].enabled:
        raise ValueError('reference_period (%g) below replan_period (%g) is only useful with '
                         'step_adjustment.enabled' % (c['reference_period'], c['replan_period']))
    if c['reference_duration'] < c['replan_period']:
        raise ValueError('reference_duration must be >= replan_period')
    if abs(c['planner'].dcm.com_height - c['com_height']) > 1e-9:
        raise ValueError('plan.dcm.com_height (%g) differs from posture.com_height (%g)'
                         % (c['planner'].dcm.com_height, c['com_height']))
    if c['state_every'] < 1:
        raise ValueError('state_every_ticks must be >= 1')
    if not 0.0 < c['fall_tilt'] < 3.1416 or c['goal_pose_max_distance'] <= 0.0:
        raise ValueError('fall_tilt must be in (0, pi) and goal_pose.max_distance > 0')
    c['dt_ns'], c['replan_ns'] = dt_ns, rp_ns
    acc, dec = c['goal_max_acceleration'], c['goal_max_deceleration']
    for key, v in (('max_acceleration', acc), ('max_deceleration', dec)):
        if len(v) != 3 or not all(math.isfinite(a) and a > 0 for a in v):
            raise ValueError('goal_ramp.%s must be 3 finite values > 0 (forward, lateral, yaw '
                             'rate), got %s' % (key, v))
    c['tick'] = PlannerTickConfig(
        dt_ns=dt_ns, replan_ns=rp_ns, lockstep=c['lockstep'],
        n_ref=int(round(c['reference_duration'] * NS / dt_ns)) + 1,
        heading_enabled=c['heading'].enabled, fall_tilt=c['fall_tilt'],
        prepare_duration=c['prepare_duration'], goal_pose_max_distance=c['goal_pose_max_distance'],
        goal_ramp=c['goal_ramp'], goal_max_acceleration=tuple(acc), goal_max_deceleration=tuple(dec),
        goal_hold_in_start=c['goal_hold_in_start'], reference_ns=ref_ns, step_adjustment=c['step_adjustment'])
    return c


def reference_arrays(sample, t0_ns: int, dt_ns: int) -> Reference:
    """/walking/reference from a PlanSample (layout: msgs_spec/contract.yaml), for encode_reference_cdr."""
    s = sample
    n = len(s.t)
    z3, z4 = np.zeros((n, 3)), np.tile([0.0, 0.0, 0.0, 1.0], (n, 1))

    def yaw_rate(w):
        return np.column_stack((np.zeros((n, 2)), np.broadcast_to(np.asarray(w, float), (n,))))
    contact = np.zeros((n, 3))
    contact[:, 0], contact[:, 1] = np.asarray(s.contact_left, float), np.asarray(s.contact_right, float)
    rows = {  # name: (position, quaternion, linear velocity, angular velocity, linear acceleration)
        'dcm': (s.xi_ref, z4, s.xi_dot_ref, z3, z3),
        'com': (s.p_world_com, z4, s.v_world_com, z3, s.a_world_com),
        'zmp': (s.p_world_zmp, z4, z3, z3, z3),
        'l_sole': (s.p_world_lsole, yaw_to_quat_xyzw(s.yaw_world_lsole), s.v_world_lsole,
                   yaw_rate(s.yaw_rate_world_lsole), z3),
        'r_sole': (s.p_world_rsole, yaw_to_quat_xyzw(s.yaw_world_rsole), s.v_world_rsole,
                   yaw_rate(s.yaw_rate_world_rsole), z3),
        'torso': (z3, s.quat_world_torso, z3, yaw_rate(s.yaw_rate_world_torso), z3),
        'contact': (contact, z4, z3, z3, z3),
    }
    parts = {k: [np.asarray(a, float).reshape(n, -1) for a in rows[k]] for k in REF_NAMES}
    return Reference(t0_ns=t0_ns, dt_ns=dt_ns, names=list(REF_NAMES),
                     pos={k: p[0] for k, p in parts.items()}, quat={k: p[1] for k, p in parts.items()},
                     lin={k: p[2] for k, p in parts.items()}, ang={k: p[3] for k, p in parts.items()},
                     acc={k: p[4] for k, p in parts.items()})


def footsteps_message(steps, t_ns: int) -> Path:
    path = Path()
    set_stamp(path.header.stamp, t_ns)
    path.header.frame_id = 'odom'
    poses = []
    for f in steps:
        ps = PoseStamped()
        set_stamp(ps.header.stamp, int(round(f.impact_time * NS)))
        ps.header.frame_id = 'l_sole' if f.foot == 'left' else 'r_sole'
        ps.pose.position.x, ps.pose.position.y, ps.pose.position.z = float(f.x), float(f.y), float(f.z)
        set_quat_xyzw(ps.pose.orientation, yaw_to_quat_xyzw(float(f.yaw)))
        poses.append(ps)
    path.poses = poses
    return path
