"""dcm_controller node: estimation + DCM law (eq. 7 or MPC eq. 9-12) + ZMP-CoM (eq. 13).

Tick t_k (lockstep): needs /joint_states, /ft/l_foot/wrench, /ft/r_foot/wrench (and /imu/data,
/ground_truth/odom when configured) stamped t_k, and the planner's reference for t_k; publishes
/walking/com_command (x*, xdot*, desired ZMP, estimated base; for the wbc) and /walking/measured
(measured vs reference DCM / CoM / ZMP / feet, for analysis) stamped t_k, and /diagnostics.
All the algorithms live in dcm_walking.control.pipeline (ROS-free); the parameters and message
conversions in dcm_walking/nodes/dcm_controller_io.py; this is the thin wrapper.
"""
from __future__ import annotations

import dataclasses
import sys

import numpy as np
import pinocchio as pin
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Imu, JointState
from trajectory_msgs.msg import MultiDOFJointTrajectory

from dcm_walking import validation
from dcm_walking.control.config import pair_value
from dcm_walking.control.pipeline import DcmControllerPipeline
from dcm_walking.estimation.state_estimator import EstimatorInput
from dcm_walking.messages.common import (NS, Throttled, cdr_stamped_doubles, diag_cdr, load_config, pub, quat_xyzw, run_main,
                                         exit_process, stamp_to_ns, sub, FirstWaitPublisher)
from dcm_walking.messages.joint_states import JointStateReader
from dcm_walking.nodes.dcm_controller_io import (CMD_NAMES, MEAS_NAMES, command_rows,
                                                 dcm_reference, diag_pairs, measured_rows,
                                                 read_config)
from dcm_walking.messages.reference import PointEncoder, TickGate, take_reference
from dcm_walking.robot.icub import IcubModel
from dcm_walking.ros import Node, deferrer, spin
from dcm_walking.timing import StageTimers

NODE_NAME = 'dcm_controller'
#: parameters that the parameter services may change while the node runs (eq. (7) gains)
RUNTIME_PARAMETERS = ('instantaneous.kp', 'instantaneous.ki', 'instantaneous.integral_limit')
__all__ = ['NODE_NAME', 'DcmControllerNode', 'read_config', 'main']


class DcmControllerNode:
    def __init__(self):
        self.node = n = Node(NODE_NAME)
        self.c = load_config(read_config, n)
        pc = self.c['pipeline']
        self.robot = IcubModel(self.c['robot_name'])
        self.pipe = DcmControllerPipeline(pc, self.robot)
        n.set_parameter_validator(self._on_parameters)
        self.com_height = pc.com_height
        self.use_imu = pc.estimator.needs_imu
        oc = pc.estimator.odometry
        # the joint-state part can run ahead unless the odometry itself waits for the IMU / truth
        self.use_gt = pc.estimator.needs_ground_truth
        self.prepare_ahead = not (oc.use_imu_roll_pitch or self.use_gt)
        required = ['js', 'wl', 'wr'] + (['imu'] if self.use_imu else []) + (['gt'] if self.use_gt else [])
        self.gate = TickGate(tuple(required), self.c['reference_ns'], self.c['lockstep'],
                             self.c['reference_wait_timeout_s'])
        self.throttle = Throttled(n.get_logger())
        self.timers = StageTimers()
        self.status = self.c['status']
        self.p_cmd = FirstWaitPublisher(n, pub(n, MultiDOFJointTrajectory, '/walking/com_command'),
                                        self.c['startup_wait_subscribers'], self.c['startup_timeout_s'],
                                        '/walking/com_command')
        self.cmd_encoder, self.meas_encoder = PointEncoder(CMD_NAMES), PointEncoder(MEAS_NAMES)
        self.p_meas = pub(n, MultiDOFJointTrajectory, '/walking/measured')
        self.p_diag = FirstWaitPublisher(n, pub(n, DiagnosticArray, '/diagnostics'),
                                         self.c['startup_wait_diagnostics_subscribers'],
                                         self.c['startup_timeout_s'], '/diagnostics')
        # the rest of a tick after /walking/com_command: at once, or in a composed process after
        # the wbc's tick (ros.deferrer), so that it stays off the control path
        self.defer = deferrer(n)
        # the tick's sensor inputs raw: read without rclpy's message objects (messages/common.py)
        sub(n, JointState, '/joint_states', self._on_js, raw=True)
        sub(n, WrenchStamped, '/ft/l_foot/wrench', lambda m: self._on_wrench('wl', '/ft/l_foot/wrench', m), raw=True)
        sub(n, WrenchStamped, '/ft/r_foot/wrench', lambda m: self._on_wrench('wr', '/ft/r_foot/wrench', m), raw=True)
        if self.use_imu:
            sub(n, Imu, '/imu/data', self._on_imu, raw=True)
        if self.use_gt:
            sub(n, Odometry, '/ground_truth/odom', self._on_gt)
        sub(n, MultiDOFJointTrajectory, '/walking/reference', self._on_ref, raw=True)
        self.js = JointStateReader(self.robot)
        self.started = False
        self._next_ns = None    # the next tick's stamp, for the look-ahead (pipeline.look_ahead)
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
            new = dataclasses.replace(old, **{k.split('.', 1)[1]: pair_value(k, v)
                                              for k, v in changes.items()})
            self.pipe.set_instantaneous_config(new)
        except ValueError as e:
            return str(e)
        return None

    # -- inputs -------------------------------------------------------------------------------
    def _on_js(self, raw):
        r = self.js.read_cdr(raw)
        if isinstance(r, str):
            self.throttle.warn(r + '; last valid estimate kept')
            return
        self.gate.put('js', *r)
        if self.started and self.prepare_ahead:
            # the joint-state part of the estimate while the bridge still sends the wrenches
            with self.timers.stage('kinematics_ahead'):
                s, sd = r[1]
                self.pipe.estimator.prepare(EstimatorInput(s=s, sdot=sd, wrench_left=None,
                                                           wrench_right=None))
        self._run()

    def _on_wrench(self, key, topic, raw):
        try:
            t_ns, v = cdr_stamped_doubles(raw, 6)       # force, torque
            reason = validation.finite(v, topic, 'wrench')
        except ValueError as e:
            reason = '%s: %s' % (topic, e)
        if reason is not None:
            self.throttle.warn(reason + '; last valid estimate kept')
            return
        self.gate.put(key, t_ns, np.array(v))
        self._run()

    def _on_imu(self, raw):
        try:
            t_ns, d = cdr_stamped_doubles(raw, 16)      # orientation, its covariance, angular velocity
        except ValueError as e:
            self.throttle.warn('/imu/data: %s' % e)
            return
        q = np.array(d[:4])
        reason = validation.finite(q, '/imu/data', 'orientation')
        if reason is not None:
            self.throttle.warn(reason)
            return
        R = pin.Quaternion(q[3], q[0], q[1], q[2]).normalized().matrix()
        self.gate.put('imu', t_ns, (R, np.array(d[13:16])))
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
            take_reference(data, ('dcm', 'com', 'zmp', 'l_sole', 'r_sole', 'contact'), self.gate,
                           self.throttle.warn, lambda ref: self.pipe.set_reference(dcm_reference(ref)))
        self._run()
        self._look_ahead()      # the new reference's knots for the next tick, off its control path

    # -- tick ---------------------------------------------------------------------------------
    def _run(self):
        for t_ns, inputs, ref in self.gate.ready():
            self._tick(t_ns, inputs, ref)

    def _tick(self, t_ns, inputs, ref):
        s, sd = inputs['js']
        if not self.started:
            self.pipe.reset_on_ground(s, 'left', (0.0, 0.0), 0.0)
            self.started = True
        gt, imu = inputs.get('gt'), inputs.get('imu')
        inp = EstimatorInput(s=s, sdot=sd, wrench_left=inputs['wl'], wrench_right=inputs['wr'],
                             R_world_imu=imu[0] if imu else None, gyro_imu=imu[1] if imu else None,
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
        self._publish_command(t_ns, out)
        self._next_ns = t_ns + self.c['dt_ns']
        self.defer(lambda: self._after_tick(t_ns, out, ref))

    def _after_tick(self, t_ns, out, ref):
        """The tick's outputs off the control path, and the next tick's look-ahead (not when a
        later tick already ran before this deferred part: its look-ahead would come too late)."""
        self.p_meas.publish(self.meas_encoder.encode(t_ns, measured_rows(out, ref, t_ns, self.com_height)))
        self._diag(t_ns, out)
        if self._next_ns == t_ns + self.c['dt_ns']:
            self._look_ahead()

    def _look_ahead(self):
        """The next tick's measurement-free work now, off its control path (pipeline.look_ahead).
        In lockstep only once that tick's reference is certain (the gate's scheduled one): looking
        ahead at a reference the tick then does not use costs OSQP an extra matrix update, whose
        rounding would make the numbers depend on when the planner's message came."""
        t = self._next_ns
        if t is None or (self.c['lockstep'] and not self.gate.reference_for(t)[1]):
            return
        sec = self.pipe.look_ahead(t / NS)
        if sec is not None:
            self.timers.add('mpc_look_ahead', sec)

    def _publish_command(self, t_ns, out):
        self.p_cmd.publish(self.cmd_encoder.encode(t_ns, *command_rows(out, self.com_height)))

    def _diag(self, t_ns, out):
        k = t_ns // self.c['dt_ns']
        state = 'stale_reference' if out.stale_reference else ('walking' if out.walking else 'standing')
        level = 1 if (out.stale_reference or out.mpc_fallback_used or not out.input_valid) else 0
        if not self.status.due(k, (level, state, out.estimate.zmp.validity.value, out.mpc_status,
                                   out.mpc_fallback_count, out.mpc_infeasible_count, out.mpc_slack_count,
                                   out.rejected_inputs, self.gate.reference_timeouts)):
            return
        pairs = diag_pairs(out, self.c, self.pipe.zmp_com.planned_speed, self.gate.reference_timeouts)
        if self.status.full(k):
            pairs += self.timers.key_values()
        self.p_diag.publish(diag_cdr(NODE_NAME, t_ns, state, level, pairs))


def main(args=None):
    exit_process(run_main(DcmControllerNode, lambda d: spin(d.node), args))


if __name__ == '__main__':
    main()
