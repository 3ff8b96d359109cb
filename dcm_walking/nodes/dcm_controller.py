"""dcm_controller node: estimation + DCM law (eq. 7 or MPC eq. 9-12) + ZMP-CoM (eq. 13).

Tick t_k (lockstep): needs /joint_states, /ft/l_foot/wrench, /ft/r_foot/wrench (and /imu/data,
/ground_truth/odom when configured) stamped t_k, and the planner's reference for t_k; publishes
/walking/com_command (x*, xdot*, desired ZMP, estimated base; for the wbc) and /walking/measured
(measured vs reference DCM / CoM / ZMP / feet, for analysis) stamped t_k, and /diagnostics.
All the algorithms live in dcm_walking.control.pipeline (ROS-free); this is the thin wrapper.
"""
from __future__ import annotations

import dataclasses
import sys

import numpy as np
import pinocchio as pin

from dcm_walking import contract, validation
from dcm_walking.control.dcm_instantaneous import DcmInstantaneousConfig
from dcm_walking.control.dcm_mpc import DcmMpcConfig
from dcm_walking.control.pipeline import DcmControllerPipeline, DcmReference, PipelineConfig
from dcm_walking.control.zmp_com import ZmpComConfig
from dcm_walking.estimation.legged_odometry import LeggedOdometryConfig
from dcm_walking.estimation.state_estimator import EstimatorInput, StateEstimatorConfig
from dcm_walking.estimation.zmp import ZmpEstimatorConfig, ZmpValidity
from dcm_walking.nodes.conversions import JointStateReader
from dcm_walking.nodes.common import (load_config, NS, Params, Throttled, diag_cdr, pub, wait_matched, quat_xyzw, run_main,
                                      stamp_to_ns, sub)
from dcm_walking.nodes.refs import PointEncoder, TickGate, read_reference
from dcm_walking.robot.icub import IcubModel
from dcm_walking.ros import Node, spin
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Imu, JointState
from trajectory_msgs.msg import MultiDOFJointTrajectory
from dcm_walking.timing import StageTimers

NODE_NAME = 'dcm_controller'
#: parameters that the parameter services may change while the node runs (eq. (7) gains)
RUNTIME_PARAMETERS = ('instantaneous.kp', 'instantaneous.ki', 'instantaneous.integral_limit')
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
    c = dict(control_period=dt, lockstep=lockstep, replan_period=P.float('replan_period'),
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
    c['replan_ns'] = int(round(c['replan_period'] * NS))
    if c['replan_ns'] <= 0 or c['replan_ns'] % c['dt_ns']:
        raise ValueError('replan_period must be a positive multiple of control_period')
    return c


def _yaw(q_xyzw) -> np.ndarray:
    """Yaw of xyzw quaternion(s) (..., 4), vectorized."""
    q = np.asarray(q_xyzw, float)
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def dcm_reference(ref) -> DcmReference:
    """The planner's /walking/reference (decoded) as the control layer's DcmReference."""
    yl, yr = _yaw(ref.quat['l_sole']), _yaw(ref.quat['r_sole'])
    return DcmReference(
        t0=ref.t0_ns / NS, dt=ref.dt_ns / NS, xi=ref.pos['dcm'][:, :2].copy(),
        xi_dot=ref.lin['dcm'][:, :2].copy(), com=ref.pos['com'][:, :2].copy(),
        com_dot=ref.lin['com'][:, :2].copy(), left_contact=ref.pos['contact'][:, 0] > 0.5,
        right_contact=ref.pos['contact'][:, 1] > 0.5,
        left_foot=np.column_stack([ref.pos['l_sole'][:, :2], yl]),
        right_foot=np.column_stack([ref.pos['r_sole'][:, :2], yr]))


def _se3_parts(M: pin.SE3):
    return M.translation, pin.Quaternion(M.rotation).coeffs()


class DcmControllerNode:
    def __init__(self):
        self.node = n = Node(NODE_NAME)
        self.c = load_config(read_config, n)
        pc = self.c['pipeline']
        self.robot = IcubModel(self.c['robot_name'])
        self.pipe = DcmControllerPipeline(pc, self.robot)
        n.set_parameter_validator(self._on_parameters)
        self.com_height = pc.com_height
        self.use_imu = pc.estimator.odometry.use_imu_roll_pitch
        self.use_gt = pc.estimator.odometry.base_source == 'ground_truth'
        required = ['js', 'wl', 'wr'] + (['imu'] if self.use_imu else []) + (['gt'] if self.use_gt else [])
        self.gate = TickGate(tuple(required), self.c['replan_ns'], self.c['lockstep'],
                             self.c['reference_wait_timeout_s'])
        self.throttle = Throttled(n.get_logger())
        self.timers = StageTimers()
        self.p_cmd = pub(n, MultiDOFJointTrajectory, '/walking/com_command')
        self.cmd_encoder, self.meas_encoder = PointEncoder(CMD_NAMES), PointEncoder(MEAS_NAMES)
        self.p_meas = pub(n, MultiDOFJointTrajectory, '/walking/measured')
        self.p_diag = pub(n, DiagnosticArray, '/diagnostics')
        sub(n, JointState, '/joint_states', self._on_js)
        sub(n, WrenchStamped, '/ft/l_foot/wrench', lambda m: self._on_wrench('wl', '/ft/l_foot/wrench', m))
        sub(n, WrenchStamped, '/ft/r_foot/wrench', lambda m: self._on_wrench('wr', '/ft/r_foot/wrench', m))
        if self.use_imu:
            sub(n, Imu, '/imu/data', self._on_imu)
        if self.use_gt:
            sub(n, Odometry, '/ground_truth/odom', self._on_gt)
        sub(n, MultiDOFJointTrajectory, '/walking/reference', self._on_ref, raw=True)
        self.js = JointStateReader(self.robot)
        self.started = False
        self._matched = False
        self.ref = None
        self.out = None
        n.get_logger().info('dcm_controller ready: %s DCM law, base from %s'
                            % (pc.dcm_controller, pc.estimator.odometry.base_source))

    def _on_parameters(self, changes: dict):
        """A run-time change of the eq. (7) gains: checked as the file's values are (two values
        each, Kp > 1, Ki > 0) and applied at the next tick; None = accepted, else the reason."""
        fixed = sorted(set(changes) - set(RUNTIME_PARAMETERS))
        if fixed:
            return '%s: fixed for the life of the node (run-time: %s)' % (', '.join(fixed),
                                                                          ', '.join(RUNTIME_PARAMETERS))
        old = self.pipe.config.instantaneous
        try:
            new = dataclasses.replace(old, **{k.split('.', 1)[1]: _pair_value(k, v)
                                              for k, v in changes.items()})
            self.pipe.set_instantaneous_config(new)
        except ValueError as e:
            return str(e)
        return None

    # -- inputs -------------------------------------------------------------------------------
    def _on_js(self, msg):
        r = self.js.read(msg.name, msg.position, msg.velocity)
        if isinstance(r, str):
            self.throttle.warn(r + '; last valid estimate kept')
            return
        self.gate.put('js', stamp_to_ns(msg.header.stamp), r)
        self._run()

    def _on_wrench(self, key, topic, msg):
        w = msg.wrench
        v = [w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z]
        reason = validation.finite(v, topic, 'wrench')
        if reason is not None:
            self.throttle.warn(reason + '; last valid estimate kept')
            return
        self.gate.put(key, stamp_to_ns(msg.header.stamp), np.array(v))
        self._run()

    def _on_imu(self, msg):
        q = quat_xyzw(msg.orientation)
        reason = validation.finite(q, '/imu/data', 'orientation')
        if reason is not None:
            self.throttle.warn(reason)
            return
        R = pin.Quaternion(q[3], q[0], q[1], q[2]).normalized().matrix()
        self.gate.put('imu', stamp_to_ns(msg.header.stamp), R)
        self._run()

    def _on_gt(self, msg):
        p, q = msg.pose.pose.position, quat_xyzw(msg.pose.pose.orientation)
        tw = msg.twist.twist
        M = pin.SE3(pin.Quaternion(q[3], q[0], q[1], q[2]).normalized().matrix(), np.array([p.x, p.y, p.z]))
        v = np.array([tw.linear.x, tw.linear.y, tw.linear.z, tw.angular.x, tw.angular.y, tw.angular.z])
        self.gate.put('gt', stamp_to_ns(msg.header.stamp), (M, v))
        self._run()

    def _on_ref(self, data):
        with self.timers.stage('reference'):    # decode + checks + hand-over (a replan's cost)
            ref, reason = read_reference(data, ('dcm', 'com', 'zmp', 'l_sole', 'r_sole', 'contact'))
            if ref is not None:
                reason = self.pipe.set_reference(dcm_reference(ref))
                reason = reason and '/walking/reference: ' + reason
            if reason:
                self.throttle.warn(reason + '; reference dropped')
            else:
                self.gate.put_reference(ref)
        self._run()

    # -- tick ---------------------------------------------------------------------------------
    def _run(self):
        for t_ns, inputs, ref in self.gate.ready():
            self._tick(t_ns, inputs, ref)

    def _tick(self, t_ns, inputs, ref):
        s, sd = inputs['js']
        if not self.started:
            self.pipe.reset_on_ground(s, 'left', (0.0, 0.0), 0.0)
            self.started = True
        gt = inputs.get('gt')
        inp = EstimatorInput(s=s, sdot=sd, wrench_left=inputs['wl'], wrench_right=inputs['wr'],
                             R_world_imu=inputs.get('imu'),
                             T_world_base_gt=gt[0] if gt else None, v_base_gt=gt[1] if gt else None)
        self.pipe.set_input(t_ns / NS, inp)
        ok = self.pipe.advance()
        out = self.pipe.output() if ok else None
        if out is None:
            self.throttle.warn('dcm_controller: no valid sensor input yet (%s)'
                               % getattr(self.pipe, 'last_reason', ''), key='noinput')
            return
        self.out = out
        for stage, sec in out.timing.items():
            self.timers.add(stage, sec)
        if not out.input_valid:
            self.throttle.warn('dcm_controller: %s; last valid estimate kept' % out.reason, key='input')
        if out.stale_reference:
            self.throttle.warn('dcm_controller: stale_reference: no planner reference covers t=%.3f s;'
                               ' commanding the safe standing reference' % (t_ns / NS), key='stale')
        if out.mpc_fallback_used:
            self.throttle.warn('dcm_controller: MPC %s; instantaneous law used this tick (%d so far)'
                               % (out.mpc_status, out.mpc_fallback_count), key='mpc')
        self._publish(t_ns, out, ref)
        self._diag(t_ns, out)

    def _publish(self, t_ns, out, ref):
        if not self._matched:
            wait_matched(self.node, self.p_cmd, self.c['startup_wait_subscribers'],
                         self.c['startup_timeout_s'], '/walking/com_command')
            self._matched = True
        est = out.estimate
        h = self.com_height
        bp, bq = _se3_parts(est.base.T_world_base)
        # /walking/com_command: com (CoM*, CoM-dot*), zmp (ZMP*), base (estimate + twist)
        tfs = np.zeros((len(CMD_NAMES), 7))
        vel = np.zeros((len(CMD_NAMES), 6))
        tfs[:, 6] = 1.0
        tfs[0, :3] = (out.com_star[0], out.com_star[1], h)
        vel[0, :2] = out.com_dot_star[:2]
        tfs[1, :2] = out.r_zmp_ref[:2]
        tfs[2, :3], tfs[2, 3:] = bp, bq
        vel[2, :3], vel[2, 3:] = est.base.v_world_base, est.base.w_world_base
        self.p_cmd.publish(self.cmd_encoder.encode(t_ns, tfs, vel))
        # measured vs reference (analysis)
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
        meas = np.array([np.concatenate([np.asarray(vals[name][0], float), np.asarray(vals[name][1], float)])
                         for name in MEAS_NAMES])
        self.p_meas.publish(self.meas_encoder.encode(t_ns, meas))

    def _diag(self, t_ns, out):
        k = t_ns // self.c['dt_ns']
        state = 'stale_reference' if out.stale_reference else ('walking' if out.walking else 'standing')
        pairs = [('controller', self.c['pipeline'].dcm_controller),
                 ('base_source', self.c['pipeline'].estimator.odometry.base_source),
                 ('zmp_validity', out.estimate.zmp.validity.value),
                 ('gain_blend', '%.3f' % out.gain_blend),
                 ('k_zmp', '%.3f %.3f' % (out.k_zmp[0], out.k_zmp[1])),
                 ('planned_speed_mps', '%.3f' % self.pipe.zmp_com.planned_speed),
                 ('mpc_status', out.mpc_status), ('mpc_fallback_count', out.mpc_fallback_count),
                 ('mpc_infeasible_count', out.mpc_infeasible_count),
                 ('mpc_slack_count', out.mpc_slack_count),
                 ('mpc_slack_max_m', '%.5f' % out.mpc_slack_max),
                 ('rejected_inputs', out.rejected_inputs),
                 ('reference_timeouts', self.gate.reference_timeouts)]
        for stage in ('estimation', 'dcm_controller', 'zmp_com'):
            if stage in out.timing:
                pairs.append(('%s.last_ms' % stage, '%.4f' % (out.timing[stage] * 1e3)))
        if k % self.c['diag_every'] == 0:
            pairs += self.timers.key_values()
        level = 1 if (out.stale_reference or out.mpc_fallback_used or not out.input_valid) else 0
        self.p_diag.publish(diag_cdr(NODE_NAME, t_ns, state, level, pairs))


def main(args=None):
    sys.exit(run_main(DcmControllerNode, lambda d: spin(d.node), args))


if __name__ == '__main__':
    main()
