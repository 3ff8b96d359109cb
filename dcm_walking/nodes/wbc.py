"""wbc node: whole-body QP IK (dcm_walking.wbc, eq. 14-19) driving /joint_command.

Tick t_k (lockstep): needs /joint_states(t_k), /walking/com_command(t_k) and the planner's
reference for t_k; publishes /joint_command stamped t_k: joint positions (mode position: the IK
integrates nu and evaluates the * quantities on its integrated state) or joint velocities (mode
velocity: * quantities from the measured joints and the estimated base sent by dcm_controller).

Before walking, "prepare robot": a min-jerk joint move from the measured posture to the walking
posture (standing_posture of posture.*) over prepare_duration; the IK starts at its end.
"""
from __future__ import annotations

import sys

import numpy as np
import pinocchio as pin

from dcm_walking import validation
from dcm_walking.nodes.common import (load_config, read_posture, NS, Params, Throttled, diag_cdr, pub, wait_matched, quat_xyzw, run_main,
                                      stamp_to_ns, sub)
from dcm_walking.nodes.refs import TickGate, read_reference
from dcm_walking.robot import icub
from dcm_walking.robot.icub import IcubModel, R_world_torso_upright, standing_posture
from dcm_walking.ros import Node, spin
from diagnostic_msgs.msg import DiagnosticArray
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import MultiDOFJointTrajectory
from dcm_walking.timing import StageTimers
from dcm_walking.wbc import (MinJerkJointInterpolator, PrepareRobotConfig, WbcConfig, WbcReferences,
                             WholeBodyIK)

NODE_NAME = 'wbc'


def read_config(P: Params) -> dict:
    c = dict(control_period=P.float('control_period'), lockstep=P.bool('lockstep'),
             replan_period=P.float('replan_period'),
             reference_wait_timeout_s=P.float('reference_wait_timeout_s'),
             robot_name=P.str('robot_name'), prepare_duration=P.float('prepare_duration'),
             posture=read_posture(P), diag_every=P.int('diagnostics_every_ticks'),
             startup_wait_subscribers=P.int('startup_wait_subscribers'),
             startup_timeout_s=P.float('startup_timeout_s'),
             velocity_posture_gain=P.float('velocity_posture_gain'))
    joints = P.strs('controlled_joints')
    w = P.floats('postural_weights')
    cfg = WbcConfig(
        mode=P.choice('mode', ('position', 'velocity')), dt=c['control_period'],
        controlled_joints=tuple(joints), frame_l_sole=P.str('frame_l_sole'),
        frame_r_sole=P.str('frame_r_sole'), frame_torso=P.str('frame_torso'),
        com_kp=tuple(P.floats('com_kp')), com_ki=tuple(P.floats('com_ki')),
        foot_kp=tuple(P.floats('foot_kp')), foot_ki=tuple(P.floats('foot_ki')),
        foot_k_rot=tuple(P.floats('foot_k_rot')), torso_k_rot=tuple(P.floats('torso_k_rot')),
        torso_weight=tuple(P.floats('torso_weight')), base_k_rot=tuple(P.floats('base_k_rot')),
        base_weight=tuple(P.floats('base_weight')), postural_gain=P.float('postural_gain'),
        postural_weights=tuple(w), base_regularization=P.float('base_regularization'),
        joint_velocity_limit=P.float('joint_velocity_limit'),
        joint_limit_margin=P.float('joint_limit_margin'), integral_limit=P.float('integral_limit'),
        relaxed_hard_weight=P.float('relaxed_hard_weight'),
        residual_tolerance=P.float('residual_tolerance'), osqp_eps_abs=P.float('osqp.eps_abs'),
        osqp_eps_rel=P.float('osqp.eps_rel'), osqp_max_iter=P.int('osqp.max_iter'),
        osqp_polishing=P.bool('osqp.polishing'))
    P.done()
    cfg.validate()
    PrepareRobotConfig(c['prepare_duration']).validate()
    c['wbc'] = cfg
    c['dt_ns'] = int(round(c['control_period'] * NS))
    c['replan_ns'] = int(round(c['replan_period'] * NS))
    return c


def _se3(p, q_xyzw) -> pin.SE3:
    q = pin.Quaternion(float(q_xyzw[3]), float(q_xyzw[0]), float(q_xyzw[1]), float(q_xyzw[2]))
    q.normalize()
    return pin.SE3(q.matrix(), np.asarray(p, float))


def _yaw(q_xyzw) -> float:
    x, y, z, w = (float(v) for v in q_xyzw)
    return float(np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))


def _rz(a: float) -> np.ndarray:
    return pin.utils.rpyToMatrix(0.0, 0.0, a)


class WbcNode:
    def __init__(self):
        self.node = n = Node(NODE_NAME)
        self.c = load_config(read_config, n)
        self.robot = IcubModel(self.c['robot_name'])
        self.ik = WholeBodyIK(self.robot, self.c['wbc'])   # raises naming an unknown joint/frame
        self.mode = self.c['wbc'].mode
        self.q_walk = standing_posture(self.robot, self.c['posture'])
        self.s_walk = self.q_walk[7:].copy()
        # planner torso references are world rotations (yaw, pitch) of the upright chest
        self.R_torso_upright = R_world_torso_upright(self.robot, self.c['wbc'].frame_torso)
        # root_link orientation of the walking posture (facing +x); rotated by the heading yaw
        self.R_base_walk = pin.XYZQUATToSE3(self.q_walk[:7]).rotation
        self.ctrl = list(self.c['wbc'].controlled_joints)
        self.ctrl_idx = self.robot.joint_indices(self.ctrl)
        self.prepare = MinJerkJointInterpolator(PrepareRobotConfig(self.c['prepare_duration']))
        self.phase = 'waiting'          # waiting -> preparing -> walking
        self.throttle = Throttled(n.get_logger())
        self.timers = StageTimers()
        self.gate = TickGate(('js', 'cmd'), self.c['replan_ns'], self.c['lockstep'],
                             self.c['reference_wait_timeout_s'])
        self.p_cmd = pub(n, JointState, '/joint_command')
        self.p_diag = pub(n, DiagnosticArray, '/diagnostics')
        sub(n, JointState, '/joint_states', self._on_js)
        sub(n, MultiDOFJointTrajectory, '/walking/com_command', self._on_cmd)
        sub(n, MultiDOFJointTrajectory, '/walking/reference', self._on_ref, raw=True)
        self._matched = False
        self.last_cmd = None            # last valid (positions or velocities) for ctrl joints
        self.out = None
        self._js_order = None
        n.get_logger().info('wbc ready: %s mode, %d controlled joints' % (self.mode, len(self.ctrl)))

    # -- inputs -------------------------------------------------------------------------------
    def _on_js(self, msg):
        t = stamp_to_ns(msg.header.stamp)
        n = len(msg.name)
        reason = validation.first(
            validation.length(msg.position, n, '/joint_states', 'position'),
            validation.length(msg.velocity, n, '/joint_states', 'velocity'),
            validation.finite(msg.position, '/joint_states', 'position'),
            validation.finite(msg.velocity, '/joint_states', 'velocity'))
        if reason is None:
            names = list(msg.name)
            if names != self._js_order:
                reason = validation.known_names(names, self.robot.joint_names, '/joint_states')
                if reason is None and len(names) != self.robot.nj:
                    reason = ('/joint_states: %d joints, the model has %d; message dropped'
                              % (len(names), self.robot.nj))
                if reason is None:
                    self._js_order = names
                    self._js_idx = self.robot.joint_indices(names)
        if reason is not None:
            self.throttle.warn(reason)
            return
        s = np.empty(self.robot.nj)
        s[self._js_idx] = msg.position
        sd = np.empty(self.robot.nj)
        sd[self._js_idx] = msg.velocity
        self.gate.put('js', t, (s, sd))
        self._run()

    def _on_cmd(self, msg):
        t = stamp_to_ns(msg.header.stamp)
        if len(msg.points) != 1:
            self.throttle.warn('/walking/com_command: expected 1 point, got %d; dropped' % len(msg.points))
            return
        pt = msg.points[0]
        idx = {nm: i for i, nm in enumerate(msg.joint_names)}
        if not all(k in idx for k in ('com', 'base')):
            self.throttle.warn('/walking/com_command: joint_names must hold com and base; dropped')
            return
        tc, vc = pt.transforms[idx['com']], pt.velocities[idx['com']]
        tb, vb = pt.transforms[idx['base']], pt.velocities[idx['base']]
        vals = [tc.translation.x, tc.translation.y, tc.translation.z, vc.linear.x, vc.linear.y,
                vc.linear.z, tb.translation.x, tb.translation.y, tb.translation.z,
                tb.rotation.x, tb.rotation.y, tb.rotation.z, tb.rotation.w]
        reason = validation.finite(vals, '/walking/com_command', 'com/base')
        if reason is not None:
            self.throttle.warn(reason)
            return
        self.gate.put('cmd', t, (np.array(vals[:3]), np.array(vals[3:6]), np.array(vals[6:9]),
                                 np.array(vals[9:13])))
        self._run()

    def _on_ref(self, data):
        with self.timers.stage('reference'):    # decode + checks + hand-over (a replan's cost)
            ref, reason = read_reference(data, ('l_sole', 'r_sole', 'torso'))
            if reason:
                self.throttle.warn(reason + '; reference dropped')
            else:
                self.gate.put_reference(ref)
        self._run()

    # -- tick ---------------------------------------------------------------------------------
    def _run(self):
        for t_ns, inputs, ref in self.gate.ready():
            self._tick(t_ns, inputs, ref)

    def _q_measured(self, s, base_p, base_q):
        R = _se3(base_p, base_q).rotation
        return self.robot.make_q(base_p, R, s)

    def _tick(self, t_ns, inputs, ref):
        s, sd = inputs['js']
        com_p, com_v, base_p, base_q = inputs['cmd']
        if self.phase == 'waiting':
            self.prepare.set_input(s, self.s_walk)
            self.phase = 'preparing'
            self.t_prepare0 = t_ns
        if self.phase == 'preparing':
            with self.timers.stage('prepare'):
                if t_ns > self.t_prepare0:
                    self.prepare.advance(self.c['control_period'])
                o = self.prepare.output()
            ff = None
            if self.mode == 'position':
                cmd, ff = o.s[self.ctrl_idx], o.sdot[self.ctrl_idx]
            else:
                cmd = (o.sdot + self.c['velocity_posture_gain'] * (o.s - s))[self.ctrl_idx]
            self._publish(t_ns, cmd, ff)
            if o.done and ref is not None:
                q0 = self._q_measured(s, base_p, base_q)
                q0[7:] = o.s if self.mode == 'position' else s
                self.ik.reset(q0)
                self.phase = 'walking'
            self._diag(t_ns)
            return
        if ref is None:
            self.throttle.warn('wbc: no reference yet; last command held', key='noref')
            self._publish(t_ns, self.last_cmd)
            self._diag(t_ns)
            return
        k = ref.index(t_ns)
        refs = WbcReferences(
            p_world_com=com_p, v_world_com=com_v,
            T_world_lsole=_se3(ref.pos['l_sole'][k], ref.quat['l_sole'][k]),
            v_world_lsole=np.concatenate([ref.lin['l_sole'][k], ref.ang['l_sole'][k]]),
            T_world_rsole=_se3(ref.pos['r_sole'][k], ref.quat['r_sole'][k]),
            v_world_rsole=np.concatenate([ref.lin['r_sole'][k], ref.ang['r_sole'][k]]),
            R_world_torso=_se3((0, 0, 0), ref.quat['torso'][k]).rotation @ self.R_torso_upright,
            R_world_base=_rz(_yaw(ref.quat['torso'][k])) @ self.R_base_walk)
        with self.timers.stage('ik'):
            q_meas = self._q_measured(s, base_p, base_q)
            reason = self.ik.set_input(refs, q_meas)
            self.ik.advance()
            out = self.ik.output()
        self.out = out
        if reason:
            self.throttle.warn('wbc: input rejected (%s); last command held' % reason)
        elif out.status == 'relaxed':
            self.throttle.warn('wbc: %s' % out.reason, key='relaxed')
        ff = None
        if self.mode == 'position':
            cmd, ff = out.s_command[self.ctrl_idx], out.sdot_command[self.ctrl_idx]
        else:
            cmd = out.sdot_command[self.ctrl_idx]
        if not np.all(np.isfinite(cmd)) or (ff is not None and not np.all(np.isfinite(ff))):
            self.throttle.warn('wbc: non-finite command; last command held', key='nan')
            cmd, ff = self.last_cmd, None
        self._publish(t_ns, cmd, ff)
        self._diag(t_ns)

    def _publish(self, t_ns, cmd, ff=None):
        if cmd is None:
            return
        if not self._matched:
            wait_matched(self.node, self.p_cmd, self.c['startup_wait_subscribers'],
                         self.c['startup_timeout_s'], '/joint_command')
            self._matched = True
        self.last_cmd = np.asarray(cmd, float)
        m = JointState()
        m.header.stamp.sec, m.header.stamp.nanosec = int(t_ns // NS), int(t_ns % NS)
        m.name = self.ctrl
        if self.mode == 'position':
            m.position = self.last_cmd.tolist()
            if ff is not None:
                m.velocity = np.asarray(ff, float).tolist()   # feed-forward of the joint PD
        else:
            m.velocity = self.last_cmd.tolist()
        self.p_cmd.publish(m)

    def _diag(self, t_ns):
        k = t_ns // self.c['dt_ns']
        pairs = [('phase', self.phase), ('mode', self.mode)]
        st = self.timers.stats.get('ik')
        if st is not None and st.count:
            pairs.append(('ik.last_ms', '%.4f' % (st.samples()[-1] * 1e3)))
        o = self.out
        level = 0
        if o is not None:
            pairs += [('qp_status', o.status), ('qp_iterations', o.qp_iterations),
                      ('fallback_count', o.fallback_count), ('rejected_count', o.rejected_count),
                      ('failed_tasks', ','.join(o.failed_tasks))]
            pairs += [('residual.%s' % k2, '%.3g' % v) for k2, v in o.task_residuals.items()]
            level = 1 if o.status != 'solved' else 0
        pairs.append(('reference_timeouts', self.gate.reference_timeouts))
        if k % self.c['diag_every'] == 0:
            pairs += self.timers.key_values()
        self.p_diag.publish(diag_cdr(NODE_NAME, t_ns, self.phase, level, pairs))


def main(args=None):
    sys.exit(run_main(WbcNode, lambda w: spin(w.node), args))


if __name__ == '__main__':
    main()
