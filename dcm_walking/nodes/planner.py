"""planner node: unicycle footsteps + DCM / CoM / ZMP / feet references (dcm_walking.planning).

A thin wrapper: the tick logic (goal queue, replan schedule, heading hold, fall detection,
walking state; its timing rules) is dcm_walking/planning/planner_tick.py, the parameters and the
message conversions are dcm_walking/nodes/planner_io.py. This file turns messages into calls
and the tick object's outputs into messages.

Replans happen on replan ticks t = m * replan_period of sim time, from the /joint_states stamps;
each publishes /walking/reference stamped t (reference_duration of samples every control_period)
and /walking/footsteps. The consumers (dcm_controller, wbc) know the replan period from their
own parameters and, in lockstep mode, wait for the reference stamped t before they compute tick
t. A goal stamped t_apply takes effect at the first replan tick >= t_apply (zero stamp: the next
one). With the heading hold, /imu/data is read at every sample (deep reader history).
"""
from __future__ import annotations

import json
import sys

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, TwistStamped
from nav_msgs.msg import Path
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import String
from trajectory_msgs.msg import MultiDOFJointTrajectory

from dcm_walking.estimation.imu_heading import ImuHeading
from dcm_walking.messages.common import (NS, Throttled, cdr_stamped_doubles, diag_cdr,
                                         FirstWaitPublisher, exit_process, load_config, pub, run_main,
                                         stamp_to_ns, sub)
from dcm_walking.messages.reference import CdrError, decode_reference_cdr, encode_reference_cdr, keep_reference_cdr
from dcm_walking.nodes.planner_io import footsteps_message, read_config, reference_arrays
from dcm_walking.planning import WalkingPlanner
from dcm_walking.planning.heading import HeadingFeedback
from dcm_walking.planning.planner_tick import PlannerTick
from dcm_walking.planning.walking_planner import InitialState, SolePose
from dcm_walking.planning.geometry import quat_xyzw_to_yaw
from dcm_walking.robot.icub import IcubModel
from dcm_walking.ros import Node, spin
from dcm_walking.timing import StageTimers

NODE_NAME = 'planner'
__all__ = ['NODE_NAME', 'PlannerNode', 'read_config', 'main']


class PlannerNode:
    def __init__(self):
        self.node = n = Node(NODE_NAME)
        self.c = c = load_config(read_config, n)
        planner = WalkingPlanner(c['planner'])
        w = c['foot_width']
        planner.initialize(InitialState(
            t0=0.0, T_world_lsole=SolePose(0.0, w / 2, 0.0, 0.0),
            T_world_rsole=SolePose(0.0, -w / 2, 0.0, 0.0), p_world_com=(c['com_x_offset'], 0.0)))
        self.throttle = Throttled(n.get_logger())
        self.timers = StageTimers()
        self.tick = PlannerTick(planner, HeadingFeedback(c['heading']),
                                ImuHeading(IcubModel(c['robot_name'])), c['tick'], self, self.timers)
        self.planner = planner
        self.p_ref = pub(n, MultiDOFJointTrajectory, '/walking/reference')
        self.p_steps = pub(n, Path, '/walking/footsteps')
        self.p_diag = FirstWaitPublisher(n, pub(n, DiagnosticArray, '/diagnostics'),
                                         c['startup_wait_diagnostics_subscribers'], c['startup_timeout_s'],
                                         '/diagnostics')
        self.p_state = pub(n, String, '/walking/state')
        # every IMU sample counts (low-pass): a history deeper than the ticks between two replans.
        # Made before the /joint_states reader, which the bridge's start barrier counts: a walk
        # from t = 0 waits for IMU sample 0, which must not go out before this reader matched.
        depth = 2 * (c['replan_ns'] // c['dt_ns']) + 10
        sub(n, Imu, '/imu/data', self._on_imu, raw=True, min_depth=depth)   # raw: only the stamp and
        sub(n, JointState, '/joint_states', self._on_tick, raw=True)       # orientation are read
        sub(n, TwistStamped, '/walking/cmd_vel', self._on_goal)
        sub(n, PoseStamped, '/walking/goal_pose', self._on_goal_pose)
        if c['step_adjustment'].enabled:    # the measured DCM (decoded as a reference: same type)
            sub(n, MultiDOFJointTrajectory, '/walking/measured', self._on_measured, raw=True, min_depth=depth)
        n.get_logger().info('planner ready: replan every %.2f s, reference %d samples'
                            % (c['replan_period'], c['tick'].n_ref))

    # -- messages -> calls ------------------------------------------------------------------
    def _on_goal(self, msg):
        t, v = msg.twist.linear, msg.twist.angular
        self._refused(self.tick.queue_velocity(stamp_to_ns(msg.header.stamp), t.x, t.y, v.z))

    def _on_goal_pose(self, msg):
        p, q = msg.pose.position, msg.pose.orientation
        self._refused(self.tick.queue_pose(stamp_to_ns(msg.header.stamp), (p.x, p.y, p.z),
                                           (q.x, q.y, q.z, q.w), msg.header.frame_id))

    def _refused(self, reason):
        if reason is not None:
            self.throttle.warn(reason)

    def _on_measured(self, data):
        try:
            m = decode_reference_cdr(data)
            xi = m.pos['dcm_step'][0][:2]     # the dcm row, tilt-corrected (tilt_dcm.py)
            forces = m.pos['foot_forces'][0][:2] if 'foot_forces' in m.pos else None
            soles = zmp = None
            sa = self.tick.sa
            if sa is not None and sa.needs_soles:   # (only then read)
                soles = {side: (m.pos[n][0][0], m.pos[n][0][1], float(quat_xyzw_to_yaw(m.quat[n][:1])[0]))
                         for side, n in (('left', 'l_sole'), ('right', 'r_sole'))}
            if sa is not None and sa.needs_zmp and m.pos['zmp'][0][2] > 0.5:   # (z: valid)
                zmp = m.pos['zmp'][0][:2]
        except (CdrError, KeyError, IndexError):
            self.throttle.warn('/walking/measured: not a measured-state message; ignored', key='measured')
            return
        self.tick.measured(m.t0_ns, xi, forces, soles, zmp)

    def _stamped(self, topic, raw, n):
        """(stamp, the first n doubles) of a raw message, or None with a warning (another
        encoding, short bytes); the values themselves are checked by the tick object."""
        try:
            return cdr_stamped_doubles(raw, n)
        except ValueError as e:
            self.throttle.warn('%s: %s; message skipped' % (topic, e), key=topic)
            return None

    def _on_imu(self, raw):
        r = self._stamped('/imu/data', raw, 4)           # (stamp, orientation x y z w)
        if r is not None:
            self.tick.imu(*r)

    def _on_tick(self, raw):
        r = self._stamped('/joint_states', raw, 0)       # the stamp only
        if r is None or not self.tick.tick(r[0]):
            return
        t_ns = r[0]
        k = t_ns // self.c['dt_ns']
        if k % self.c['diag_every'] == 0:
            self._publish_diag(t_ns, full=True)
        if k % self.c['state_every'] == 0:
            self.state(t_ns)

    # -- the tick object's outputs -> messages ------------------------------------------------
    def replan(self, t_ns, sample, footsteps):
        with self.timers.stage('encode'):
            ref = encode_reference_cdr(reference_arrays(sample, t_ns, self.c['dt_ns']))
            steps = footsteps_message(footsteps, t_ns)
        with self.timers.stage('publish'):
            self.p_ref.publish(ref)
            self.p_steps.publish(steps)

    def unchanged(self, t_ns):
        self.p_ref.publish(keep_reference_cdr(t_ns))

    def replanned(self, t_ns):
        self._publish_diag(t_ns, full=False)
        self.state(t_ns)

    def state(self, t_ns):
        rec = self.tick.state_record(t_ns)
        if rec is not None:
            msg = String()
            msg.data = json.dumps(rec, sort_keys=True)
            self.p_state.publish(msg)

    def warn(self, text, key):
        if key in (None, 'fallen'):
            self.node.get_logger().warn(text)
        else:
            self.throttle.warn(text, key=key)

    def _publish_diag(self, t_ns, full):
        pairs = self.tick.diag_pairs() + (self.timers.key_values() if full else [])
        self.p_diag.publish(diag_cdr(NODE_NAME, t_ns, self.tick.state(t_ns / NS), 0, pairs))


def main(args=None):
    exit_process(run_main(PlannerNode, lambda p: spin(p.node), args))


if __name__ == '__main__':
    main()
