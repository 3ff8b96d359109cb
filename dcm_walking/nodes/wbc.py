"""wbc node: whole-body QP IK (dcm_walking.wbc, eq. 14-19) driving /joint_command.

Tick t_k (lockstep): needs /joint_states(t_k), /walking/com_command(t_k) and the planner's
reference for t_k; publishes /joint_command stamped t_k: joint positions (mode position: the IK
integrates nu and evaluates the * quantities on its integrated state) or joint velocities (mode
velocity: * quantities from the measured joints and the estimated base sent by dcm_controller;
the QP's joint-state part is built on /joint_states, before the base arrives).

Before walking, "prepare robot": a min-jerk joint move from the measured posture to the walking
posture (standing_posture of posture.*) over prepare_duration; the IK starts at its end. The
tick (prepare, IK, command) is dcm_walking/wbc/wbc_tick.py, ROS-free; this file converts messages.
"""
from __future__ import annotations

import sys

import numpy as np

from dcm_walking import contract, validation
from dcm_walking.messages.common import (load_config, read_posture, NS, Params, StatusRate, Throttled, diag_cdr, pub,
                                         FirstWaitPublisher, exit_process, run_main, sub)
from dcm_walking.messages.cdr_write import JointStateEncoder
from dcm_walking.messages.joint_states import JointStateReader
from dcm_walking.messages.reference import CdrError, PointDecoder, TickGate, decode_reference_cdr, take_reference
from dcm_walking.robot.icub import IcubModel
from dcm_walking.ros import Node, spin
from diagnostic_msgs.msg import DiagnosticArray
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import MultiDOFJointTrajectory
from dcm_walking.timing import StageTimers
from dcm_walking.wbc import PrepareRobotConfig, WbcConfig
from dcm_walking.wbc.wbc_tick import WbcTick, WbcTickConfig

NODE_NAME = 'wbc'


def read_config(P: Params) -> dict:
    c = dict(control_period=P.float('control_period'), lockstep=P.bool('lockstep'),
             reference_period=P.float('reference_period'),
             reference_wait_timeout_s=P.float('reference_wait_timeout_s'),
             robot_name=P.str('robot_name'), prepare_duration=P.float('prepare_duration'),
             posture=read_posture(P), diag_every=P.int('diagnostics_every_ticks'),
             status_every=P.int('status_every_ticks'),
             startup_wait_subscribers=P.int('startup_wait_subscribers'),
             startup_timeout_s=P.float('startup_timeout_s'),
             startup_wait_diagnostics_subscribers=P.int('startup_wait_diagnostics_subscribers'),
             velocity_posture_gain=P.float('velocity_posture_gain'))
    joints = P.strs('controlled_joints')
    w = P.floats('postural_weights')
    rt_delay = P.float('realtime_command_delay_ticks')     # lockstep: no delay (the bridge waits)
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
        osqp_polishing=P.bool('osqp.polishing'),
        command_delay_ticks=0.0 if c['lockstep'] else rt_delay)
    P.done()
    cfg.validate()
    c['status'] = StatusRate(c['status_every'], c['diag_every'])    # ValueError on a bad value
    PrepareRobotConfig(c['prepare_duration']).validate()
    c['wbc'] = cfg
    c['dt_ns'] = int(round(c['control_period'] * NS))
    c['reference_ns'] = int(round(c['reference_period'] * NS))
    return c


class WbcNode:
    def __init__(self):
        self.node = n = Node(NODE_NAME)
        self.c = c = load_config(read_config, n)
        self.robot = IcubModel(c['robot_name'])
        self.tick = WbcTick(self.robot, c['wbc'], c['posture'],
                            WbcTickConfig(c['control_period'], c['prepare_duration'],
                                          c['velocity_posture_gain']))
        self.mode, self.ctrl = c['wbc'].mode, list(c['wbc'].controlled_joints)
        self.js = JointStateReader(self.robot)
        self.throttle = Throttled(n.get_logger())
        self.timers = StageTimers()
        self.status = c['status']
        self.gate = TickGate(('js', 'cmd'), c['reference_ns'], c['lockstep'], c['reference_wait_timeout_s'])
        self.p_cmd = FirstWaitPublisher(n, pub(n, JointState, '/joint_command'), c['startup_wait_subscribers'],
                                        c['startup_timeout_s'], '/joint_command')
        self.cmd_encoder = JointStateEncoder(self.ctrl)    # CDR without rclpy's message object
        self.p_diag = FirstWaitPublisher(n, pub(n, DiagnosticArray, '/diagnostics'),
                                         c['startup_wait_diagnostics_subscribers'], c['startup_timeout_s'],
                                         '/diagnostics')
        sub(n, JointState, '/joint_states', self._on_js, raw=True)      # raw: read without rclpy's
        sub(n, MultiDOFJointTrajectory, '/walking/com_command', self._on_cmd, raw=True)   # objects
        self.cmd_decoder = PointDecoder(contract.reference_joint_names('/walking/com_command'))
        sub(n, MultiDOFJointTrajectory, '/walking/reference', self._on_ref, raw=True)
        self._next_ns = None    # the next tick's stamp, for the look-ahead
        n.get_logger().info('wbc ready: %s mode, %d controlled joints' % (self.mode, len(self.ctrl)))

    # -- messages -> calls ------------------------------------------------------------------
    def _on_js(self, raw):
        r = self.js.read_cdr(raw)
        if isinstance(r, str):
            self.throttle.warn(r)
            return
        self.gate.put('js', *r)
        if self.mode == 'velocity' and self.tick.phase == 'walking':
            # the IK's part that needs only the joints, while dcm_controller estimates the base
            with self.timers.stage('kinematics_ahead'):
                self.tick.prepare_measured(r[1][0])
        self._run()

    def _on_cmd(self, raw):
        try:
            r = self.cmd_decoder.decode(raw) or decode_reference_cdr(raw)
        except CdrError as e:
            self.throttle.warn('/walking/com_command: %s; dropped' % e)
            return
        if r.n != 1:
            self.throttle.warn('/walking/com_command: expected 1 point, got %d; dropped' % r.n)
            return
        if not all(k in r.pos for k in ('com', 'base')):
            self.throttle.warn('/walking/com_command: joint_names must hold com and base; dropped')
            return
        v = np.concatenate([r.pos['com'][0], r.lin['com'][0], r.pos['base'][0], r.quat['base'][0]])
        reason = validation.finite(v, '/walking/com_command', 'com/base')
        if reason is not None:
            self.throttle.warn(reason)
            return
        self.gate.put('cmd', r.t0_ns, (v[:3], v[3:6], v[6:9], v[9:13]))
        self._run()

    def _on_ref(self, data):
        with self.timers.stage('reference'):    # decode + checks + hand-over (a replan's cost)
            take_reference(data, ('l_sole', 'r_sole', 'torso'), self.gate, self.throttle.warn)
        self._run()
        self._look_ahead()      # the next tick's feet / torso references may have changed

    def _run(self):
        for t_ns, inputs, ref in self.gate.ready():
            o = self.tick.advance(t_ns, *inputs['js'], *inputs['cmd'], ref, self.timers)
            for key, text in o.warnings:
                self.throttle.warn(text, key=key)
            self._publish(t_ns, o.command, o.feed_forward)
            self._diag(t_ns)
            self._next_ns = t_ns + self.c['dt_ns']
            self._look_ahead()

    def _look_ahead(self):
        """The next tick's IK work that needs neither its CoM command nor its measured state,
        now, off its control path (WbcTick.look_ahead; the numbers are the same either way)."""
        if self._next_ns is None or self.tick.phase != 'walking':
            return                              # nothing to look ahead at before walking
        with self.timers.stage('look_ahead'):    # a refused reference: the tick says so
            self.tick.look_ahead(self._next_ns, self.gate.reference_for(self._next_ns)[0])

    def _publish(self, t_ns, cmd, ff=None):
        if cmd is None:
            return
        if self.mode == 'position':     # velocity: the feed-forward of the joint PD (or none)
            self.p_cmd.publish(self.cmd_encoder.encode(t_ns, cmd, ff))
        else:
            self.p_cmd.publish(self.cmd_encoder.encode(t_ns, None, cmd))

    def _diag(self, t_ns):
        k = t_ns // self.c['dt_ns']
        o = self.tick.out
        if not self.status.due(k, (self.tick.phase, self.gate.reference_timeouts) if o is None else
                               (self.tick.phase, self.gate.reference_timeouts, o.status, o.fallback_count,
                                o.rejected_count, o.failed_tasks)):
            return
        pairs = [('phase', self.tick.phase), ('mode', self.mode)]
        st = self.timers.stats.get('ik')
        if st is not None and st.count:
            pairs.append(('ik.last_ms', '%.4f' % (st.last * 1e3)))
        level = 0
        if o is not None:
            pairs += [('qp_status', o.status), ('qp_iterations', o.qp_iterations),
                      ('fallback_count', o.fallback_count), ('rejected_count', o.rejected_count),
                      ('qp_equality_solves', self.tick.ik.equality_solves),
                      ('look_ahead_hits', self.tick.ik.look_ahead_hits),
                      ('measured_hits', self.tick.ik.measured_hits),
                      ('failed_tasks', ','.join(o.failed_tasks))]
            pairs += [('residual.%s' % k2, '%.3g' % v) for k2, v in o.task_residuals.items()]
            level = 1 if o.status != 'solved' else 0
        pairs.append(('reference_timeouts', self.gate.reference_timeouts))
        if self.status.full(k):
            pairs += self.timers.key_values()
        self.p_diag.publish(diag_cdr(NODE_NAME, t_ns, self.tick.phase, level, pairs))


def main(args=None):
    exit_process(run_main(WbcNode, lambda w: spin(w.node), args))


if __name__ == '__main__':
    main()
