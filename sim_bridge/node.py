"""sim_bridge node: MuJoCo iCub (sim_bridge.sim.IcubSim) on the ROS 2 graph.

Per control tick t_k = k * control_period:
  1. publish /clock = t_k, then the state measured at t_k: /joint_states, /ft/{l,r}_foot/wrench,
     /imu/data, /ground_truth/odom, /tf (every tf_every_ticks), /diagnostics;
  2. lockstep: wait (spinning) for /joint_command stamped t_k, up to lockstep_timeout_s of wall
     time; if it does not come, hold the last command, count a missed tick, warn.
     real-time: tick 0 waits as in lockstep (the wall clock starts when it is answered); then
     wait for it up to realtime_command_deadline_s of wall time after t_k; the physics
     steps before its arrival hold the previous command, the rest take it (a joint servo takes a
     command when it comes: the loop's delay is the controllers' measured latency, rounded up to
     the physics step); later than the deadline: held for the whole tick (a late command);
  3. apply the pushes (/sim/push) whose stamp is <= t_k, step physics to t_{k+1}; in real-time
     mode sleep until the wall clock reaches t_{k+1} (scaled by realtime_factor).
Fallen (base too low, or a link other than the soles touching the floor): state `fallen` and
fall_time_s on /diagnostics; the bridge keeps publishing so the orchestrator ends the run.
"""
from __future__ import annotations

import sys
import time

import numpy as np

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import String

from dcm_walking import validation
from dcm_walking.messages import tf
from dcm_walking.messages.common import (NS, Throttled, diag_cdr, exit_process, load_config, pub, run_main,
                                         stamp_to_ns, sub)
from dcm_walking.messages.joint_states import JointStateCdr
from dcm_walking.robot import icub
from dcm_walking.ros import Node, ok, spin_once
from dcm_walking.timing import StageTimers

from .bridge_io import StateEncoder, read_config
from .sim import IcubSim

__all__ = ['NODE_NAME', 'SimBridge', 'read_config', 'main']

NODE_NAME = 'sim_bridge'


class SimBridge:
    def __init__(self):
        self.node = n = Node('sim_bridge')
        c = load_config(read_config, n)
        self.dt_ns, self.lockstep, mode = c.dt_ns, c.lockstep, c.mode
        self.lockstep_timeout, self._cfg = c.lockstep_timeout, c
        self.startup_timeout, self.realtime_factor = c.startup_timeout, c.realtime_factor
        self.tf_every, self.max_sim_time = c.tf_every, c.max_sim_time
        self.velocity_ff = c.velocity_ff
        self.command_deadline, self.command_latency = c.command_deadline, c.command_latency
        self.latency_jitter = c.command_latency_jitter
        self._rng = np.random.default_rng([c.sim.sensors.seed, 2])   # the jitter's own stream
        self._latency = self.command_latency
        cfg, model_cfg, sensors = c.sim, c.sim.model, c.sim.sensors
        self.sim = IcubSim(cfg)
        self.robot = self.sim.robot
        self.mode = mode
        self.throttle = Throttled(n.get_logger())
        self.timers = StageTimers()
        self.status = c.status
        self.state_encoder = StateEncoder()
        # publishers (contract QoS)
        self.p_clock = pub(n, Clock, '/clock')
        self.p_js = pub(n, JointState, '/joint_states')
        self.p_ft = {'l': pub(n, WrenchStamped, '/ft/l_foot/wrench'),
                     'r': pub(n, WrenchStamped, '/ft/r_foot/wrench')}
        self.p_imu = pub(n, Imu, '/imu/data')
        self.p_odom = pub(n, Odometry, '/ground_truth/odom')
        # live /tf only where rclpy has tf2_msgs (the recorder writes /tf into bags either way)
        self.p_tf = self.p_tf_static = None
        if tf.tf2_msgs_available():
            from tf2_msgs.msg import TFMessage
            self.p_tf = pub(n, TFMessage, '/tf')
            self.p_tf_static = pub(n, TFMessage, '/tf_static')
            self.tf_encoder = tf.TfEncoder(self.robot.body_names())
        self.p_desc = pub(n, String, '/robot_description')
        self.p_diag = pub(n, DiagnosticArray, '/diagnostics')
        self.cmd_reader = JointStateCdr('/joint_command')
        sub(n, JointState, '/joint_command', self._on_command, raw=True)   # raw: JointStateCdr reads it
        sub(n, WrenchStamped, '/sim/push', self._on_push)
        self.k = 0
        self.cmd_stamp_ns = None     # stamp of the last accepted command
        self._js_wall = (None, 0.0)  # (stamp, perf_counter) of the last state published
        self.missed_ticks = 0
        self.deadline_misses = 0     # real-time mode: ticks whose step started after its deadline
        self.stale_commands = 0      # real-time mode: ticks whose command came after the deadline
        self._open = False           # tick k's physics is open (waiting for its command)
        self._tick_wall = None       # real-time mode: wall time of t_k
        self._done = 0               # physics steps of the open tick already taken
        self.rejected_commands = 0
        self.pushes = []             # pending (t_ns, seq, body, force, torque)
        self._push_seq = 0
        self.fall_time = None
        desc = String()
        desc.data = icub.urdf_text(model_cfg.robot_name)
        self.p_desc.publish(desc)
        if self.p_tf_static is not None:
            self.p_tf_static.publish(tf.tf_message_cdr(0, []))
        n.get_logger().info('sim_bridge ready: %s, %s mode, %s sensors, %s'
                            % (model_cfg.robot_name, mode, sensors.profile,
                               'lockstep' if self.lockstep else 'real-time'))

    # -- inputs -------------------------------------------------------------------------------
    def _on_command(self, raw):
        t_in = time.perf_counter()
        try:
            t_ns, names, position, velocity = self.cmd_reader.decode(raw)
        except ValueError as e:           # no stamp to answer: the tick waits for a readable one
            self.rejected_commands += 1
            self.throttle.warn('%s; command dropped' % e)
            return
        if self._js_wall[0] == t_ns:    # the control path as the robot waits for it: from the
            self.timers.add('control_path', t_in - self._js_wall[1])    # state of t_k to its command
        values = position if self.mode == 'position' else velocity
        field = 'position' if self.mode == 'position' else 'velocity'
        reason = validation.first(
            validation.length(values, len(names), '/joint_command', field),
            validation.finite(values, '/joint_command', field),
            validation.known_names(names, self.robot.joint_names, '/joint_command'))
        ff = None
        if reason is None and self.mode == 'position' and self.velocity_ff and len(velocity):
            ff = velocity
            reason = validation.first(
                validation.length(ff, len(names), '/joint_command', 'velocity'),
                validation.finite(ff, '/joint_command', 'velocity'))
        if reason is None:
            self._catch_up()
            reason = self.sim.set_command(names, values, ff)
            if reason is not None:
                reason = '/joint_command: ' + reason + '; last valid command held'
        if reason is not None:
            self.rejected_commands += 1
            self.throttle.warn(reason)
            # a rejected command still answers its tick in lockstep (the last valid one is held)
        self.cmd_stamp_ns = t_ns

    def _catch_up(self):
        """A command arriving while tick k's physics is open: take the physics steps due by the
        moment it acts (real time: its arrival, plus command_latency_s; lockstep: t_k plus
        command_latency_s) with the command held so far; the new one acts from there."""
        if not self._open:
            return
        at = self._latency
        if self._tick_wall is not None:
            at += (time.monotonic() - self._tick_wall) * self.realtime_factor
        due = self.sim.physics_steps_due(at, self.dt_ns / NS)
        if due > self._done:
            self._apply_pushes()
            with self.timers.stage('step'):
                self.sim.step_physics(due - self._done)
            self._done = due

    def _apply_pushes(self):
        """The pushes due at this tick (latest per body wins), before its first physics step."""
        t_ns = self.k * self.dt_ns
        while self.pushes and self.pushes[0][0] <= t_ns:
            _, _, body, f, tq = self.pushes.pop(0)
            self.sim.apply_wrench(body, f, tq)

    def _on_push(self, msg):
        f = [msg.wrench.force.x, msg.wrench.force.y, msg.wrench.force.z]
        tq = [msg.wrench.torque.x, msg.wrench.torque.y, msg.wrench.torque.z]
        reason = validation.finite(f + tq, '/sim/push', 'wrench')
        body = msg.header.frame_id
        if reason is None:
            try:
                self.sim.model.body(body)
            except KeyError:
                reason = '/sim/push: unknown body %r; push ignored' % body
        if reason is not None:
            self.throttle.warn(reason)
            return
        t_ns = stamp_to_ns(msg.header.stamp)
        if t_ns == 0:
            t_ns = (self.k + 1) * self.dt_ns
        self._push_seq += 1
        self.pushes.append((t_ns, self._push_seq, body, f, tq))
        self.pushes.sort()

    # -- outputs ------------------------------------------------------------------------------
    def _publish_state(self, t_ns: int):
        st = self.sim.state(contacts=False)
        clk, js, ft, imu, od = self.state_encoder.encode(st, t_ns)
        self._js_wall = (t_ns, time.perf_counter())     # the control path starts here
        self.p_clock.publish(clk)
        self.p_js.publish(js)
        for side in 'lr':
            self.p_ft[side].publish(ft[side])
        self.p_imu.publish(imu)
        self.p_odom.publish(od)
        if self.p_tf is not None and self.tf_every > 0 and self.k % self.tf_every == 0:
            self._publish_tf(t_ns, st.base_q)
        if st.fallen and self.fall_time is None:
            self.fall_time = st.fall_time
            self.node.get_logger().warn('robot fell at t=%.3f s (%s)' % (st.fall_time, st.fall_reason))
        return st

    def _publish_tf(self, t_ns, q):
        self.p_tf.publish(self.tf_encoder.encode(t_ns, *self.robot.body_poses(q)))

    def _publish_diag(self, t_ns, final: bool = False):
        """The status of tick t_ns when due (StatusRate), with the stage statistics on their
        ticks; `final`: the run's last tick, always published, with the statistics."""
        state = 'fallen' if self.fall_time is not None else 'running'
        k = t_ns // self.dt_ns
        if not (self.status.due(k, (state, self.missed_ticks, self.deadline_misses, self.stale_commands,
                                    self.rejected_commands)) or final):
            return
        full = final or self.status.full(k)
        pairs = [('sim_time_s', '%.3f' % (t_ns / NS)), ('missed_ticks', self.missed_ticks),
                 ('deadline_misses', self.deadline_misses), ('stale_commands', self.stale_commands),
                 ('rejected_commands', self.rejected_commands),
                 ('mode', self.mode), ('lockstep', str(self.lockstep).lower())]
        if self.fall_time is not None:
            pairs.append(('fall_time_s', '%.3f' % self.fall_time))
        st = self.timers.stats.get('step')
        if st is not None and st.count:
            pairs.append(('step.last_ms', '%.4f' % (st.last * 1e3)))
        if full:
            pairs += self.timers.key_values()
        self.p_diag.publish(diag_cdr('sim_bridge', t_ns, state, 2 if self.fall_time else 0, pairs))

    # -- main loop ----------------------------------------------------------------------------
    def _wait_for_graph(self):
        """Start barrier: the expected readers of every sensor topic whose sample of tick 0 a
        node needs (/joint_states; each foot's wrench and /ground_truth/odom, which the
        dcm_controller's tick waits for; /imu/data, for which a lockstep planner with the heading
        hold waits when a walk starts at t = 0) and of /diagnostics (the recorder: the bridge's
        status of tick 0 is in the bag)."""
        c = self._cfg
        wait = [(self.p_js, c.startup_subscribers, '/joint_states'),
                (self.p_ft['l'], c.startup_wrench_subscribers, '/ft/l_foot/wrench'),
                (self.p_ft['r'], c.startup_wrench_subscribers, '/ft/r_foot/wrench'),
                (self.p_imu, c.startup_imu_subscribers, '/imu/data'),
                (self.p_odom, c.startup_odom_subscribers, '/ground_truth/odom'),
                (self.p_diag, c.startup_diag_subscribers, '/diagnostics')]
        t_end = time.monotonic() + self.startup_timeout
        while time.monotonic() < t_end and ok():
            spin_once(self.node, timeout_sec=0.05)
            if all(p.get_subscription_count() >= want for p, want, _ in wait):
                return True
        if not ok():
            return False
        self.node.get_logger().warn('startup: after %.1f s, subscribers of %s' % (self.startup_timeout, ', '.join(
            '%s %d of %d' % (topic, p.get_subscription_count(), want) for p, want, topic in wait
            if p.get_subscription_count() < want)))
        return False

    def run(self):
        self._wait_for_graph()
        wall0 = time.monotonic()
        # the first tick at or after max_sim_time
        max_k = -(-int(round(self.max_sim_time * NS)) // self.dt_ns) if self.max_sim_time > 0 else None
        while ok():       # a stop request (SIGTERM, Ctrl-C) ends the loop between ticks
            t_ns = self.k * self.dt_ns
            last = max_k is not None and self.k >= max_k
            with self.timers.stage('publish'):
                self._publish_state(t_ns)
                if not last:
                    self._publish_diag(t_ns)
            if last:
                # the last tick's status goes out once its command is in (or after the lockstep
                # timeout): walk.py waits for it, so the bag holds the controllers' last tick. Then
                # stay alive (the orchestrator stops the graph); keep answering the graph, without
                # publishing the state of this last tick again (consumers would see it twice)
                deadline = time.monotonic() + self.lockstep_timeout
                while self.cmd_stamp_ns != t_ns and ok() and time.monotonic() < deadline:
                    spin_once(self.node, timeout_sec=min(0.1, max(deadline - time.monotonic(), 0.0)))
                self._publish_diag(t_ns, final=True)
                while ok():
                    spin_once(self.node, timeout_sec=0.1)
                return
            self._latency = self.command_latency + (
                self._rng.uniform(0.0, self.latency_jitter) if self.latency_jitter > 0 else 0.0)
            if self.lockstep or self.k == 0:
                # the first command also waits for the controllers' start-up (models, first plan);
                # in real time too: the wall clock starts once tick 0 is answered
                wait_s = self.lockstep_timeout if self.k > 0 else max(self.lockstep_timeout, self.startup_timeout)
                deadline = time.monotonic() + wait_s
                self._open = self._latency > 0
                while self.cmd_stamp_ns != t_ns:
                    if not ok():
                        return
                    left = deadline - time.monotonic()
                    if left <= 0:
                        self.missed_ticks += 1
                        self.throttle.warn('lockstep: no /joint_command stamped %.3f s within %.1f s;'
                                           ' last command held (missed tick)'
                                           % (t_ns / NS, wait_s), key='missed')
                        break
                    spin_once(self.node, timeout_sec=min(left, 0.5))
                if not self.lockstep:
                    wall0 = time.monotonic()
            else:
                # the physics of tick k is open until the command for t_k arrives or the deadline
                tick_wall = wall0 + self.k * self.dt_ns / NS / self.realtime_factor
                self._tick_wall, self._open = tick_wall, True
                deadline = tick_wall + self.command_deadline / self.realtime_factor
                spin_once(self.node, timeout_sec=0.0)
                while self.cmd_stamp_ns != t_ns and ok():
                    left = deadline - time.monotonic()
                    if left <= 0:
                        break
                    spin_once(self.node, timeout_sec=left)
                if self.cmd_stamp_ns != t_ns:
                    self.stale_commands += 1
            self._open = False
            if self._done == 0:
                self._apply_pushes()
            with self.timers.stage('step'):
                self.sim.step_control(self.dt_ns / NS, done=self._done)
            self._done = 0
            self.k += 1
            if not self.lockstep:
                target = wall0 + self.k * self.dt_ns / NS / self.realtime_factor
                if time.monotonic() > target:
                    self.deadline_misses += 1
                while ok():
                    left = target - time.monotonic()
                    if left <= 0:
                        break
                    spin_once(self.node, timeout_sec=left)

    def close(self):
        pass


def main(args=None):
    exit_process(run_main(SimBridge, lambda b: b.run(), args))


if __name__ == '__main__':
    main()
