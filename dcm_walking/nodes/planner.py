"""planner node: unicycle footsteps + DCM / CoM / ZMP / feet references (dcm_walking.planning).

Timing (deterministic in lockstep): the planner acts on replan ticks, t = m * replan_period of sim
time (taken from the stamps of /joint_states, which are reliable, so a tick is never missed).
At each replan tick it applies every goal whose apply time is <= t, extends the plan, and
publishes /walking/reference stamped t (reference_duration of samples every control_period) and
/walking/footsteps. The consumers (dcm_controller, wbc) know the replan period from their own
parameters and, in lockstep mode, wait for the reference stamped t before they compute tick t.
A goal stamped t_apply takes effect at the first replan tick >= t_apply (and then, as the
planning library defines it, at the next touch-down), so it never changes a reference that was
already published. Goals with a zero stamp apply at the next replan tick.

Heading hold (planning/heading.py, ``heading.enabled``): the planner also reads /imu/data (every
sample, deep reader history) and adds a yaw-rate correction to the goal. In lockstep a replan
tick t whose goal walks waits until the IMU sample stamped t is in (the bridge publishes it with
/joint_states t and holds the tick until the reference t is out), so the correction is the same
on every run. If that sample never comes (lost), nothing moves until the consumers' reference
wait times out (reference_wait_timeout_s) and the bridge's lockstep_timeout_s passes (a missed
tick); the replan then runs at the next /joint_states, with a warning.
"""
from __future__ import annotations

import json
import sys

import numpy as np

from dcm_walking import contract, validation
from dcm_walking.nodes.common import (load_config, NS, Params, Throttled, diag_cdr, pub, quat_xyzw, run_main,
                                      set_quat_xyzw, set_stamp, stamp_to_ns, sub)
from dcm_walking.nodes.refs import Reference, encode_reference_cdr
from dcm_walking.planning import PAPER_PRESET, PlannerConfig, WalkingPlanner
from dcm_walking.planning.geometry import yaw_to_quat_xyzw
from dcm_walking.planning.heading import GoalSender, HeadingConfig, HeadingFeedback
from dcm_walking.planning.footsteps import VelocityGoal
from dcm_walking.planning.walking_planner import InitialState, SolePose
from dcm_walking.planning.walking_state import Goal, WalkingStateTracker, check_goal_pose
from dcm_walking.ros import Node, spin
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, TwistStamped
from nav_msgs.msg import Path
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import String
from trajectory_msgs.msg import MultiDOFJointTrajectory
from dcm_walking.timing import StageTimers

NODE_NAME = 'planner'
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
        reference_duration=P.float('reference_duration'),
        foot_width=P.float('posture.foot_width'),
        com_x_offset=P.float('posture.com_x_offset'),
        com_height=P.float('posture.com_height'),
        diag_every=P.int('diagnostics_every_ticks'),
        robot_name=P.str('robot_name'),
        prepare_duration=P.float('prepare_duration'),
        fall_tilt=P.float('fall_tilt'),
        state_every=P.int('state_every_ticks'),
        goal_pose_max_distance=P.float('goal_pose.max_distance'),
        planner=PlannerConfig.from_dict(_read_nested(P, PAPER_PRESET, 'plan.')),
        heading=HeadingConfig(enabled=P.bool('heading.enabled'), gain=P.float('heading.gain'),
                              max_correction=P.float('heading.max_correction'),
                              max_error=P.float('heading.max_error'),
                              filter_time_constant=P.float('heading.filter_time_constant')))
    P.done()
    dt_ns = int(round(c['control_period'] * NS))
    rp_ns = int(round(c['replan_period'] * NS))
    if rp_ns <= 0 or rp_ns % dt_ns:
        raise ValueError('replan_period must be a positive multiple of control_period')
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
    return c


def reference_arrays(sample, t0_ns: int, dt_ns: int) -> Reference:
    """/walking/reference from a PlanSample (layout fixed in msgs_spec/contract.yaml), as arrays
    for refs.encode_reference_cdr."""
    s = sample
    n = len(s.t)
    z3, z4 = np.zeros((n, 3)), np.tile([0.0, 0.0, 0.0, 1.0], (n, 1))

    def yaw_rate(w):
        out = np.zeros((n, 3))
        out[:, 2] = w
        return out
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


class PlannerNode:
    def __init__(self):
        self.node = n = Node(NODE_NAME)
        self.c = load_config(read_config, n)
        self.planner = WalkingPlanner(self.c['planner'])
        w = self.c['foot_width']
        self.planner.initialize(InitialState(
            t0=0.0, T_world_lsole=SolePose(0.0, w / 2, 0.0, 0.0),
            T_world_rsole=SolePose(0.0, -w / 2, 0.0, 0.0),
            p_world_com=(self.c['com_x_offset'], 0.0)))
        self.throttle = Throttled(n.get_logger())
        self.timers = StageTimers()
        self.p_ref = pub(n, MultiDOFJointTrajectory, '/walking/reference')
        self.p_steps = pub(n, Path, '/walking/footsteps')
        self.p_diag = pub(n, DiagnosticArray, '/diagnostics')
        self.p_state = pub(n, String, '/walking/state')
        self.goals = []           # (t_apply_ns, seq, kind, a, b, c) not yet handed to the library:
        #                           kind 'velocity' (vx, vy, wz) or 'pose' (x, y, yaw)
        self._seq = 0
        self.last_tick_ns = -1
        self.next_replan_ns = 0
        self.n_ref = int(round(self.c['reference_duration'] * NS / self.c['dt_ns'])) + 1
        self.goal = (0.0, 0.0, 0.0)        # the user's velocity goal (after saturation)
        self.pose_goal = None              # (x, y, yaw) while a goal pose is active
        self.tracker = WalkingStateTracker(self.c['prepare_duration'])
        self.tracker.set_goal(Goal('velocity', self.goal, 0.0))
        self.heading = HeadingFeedback(self.c['heading'])
        self.sender = GoalSender(self.planner, self.heading)
        self.imu_ns = -1                   # stamp of the last /imu/data sample taken in
        self.deferred = []                 # replan ticks waiting for their IMU sample (lockstep)
        from dcm_walking.estimation.imu_heading import ImuHeading
        from dcm_walking.robot.icub import IcubModel
        self.imu_heading = ImuHeading(IcubModel(self.c['robot_name']))   # heading hold, fall (tilt)
        # every sample counts (low-pass): a reader history deeper than the ticks between two
        # replans, so none is dropped while a replan is being computed. Created before the
        # /joint_states reader, which the bridge's start barrier counts: a walk that starts
        # at t = 0 waits for IMU sample 0, which must not go out before this reader matched.
        sub(n, Imu, '/imu/data', self._on_imu, min_depth=2 * (self.c['replan_ns'] // self.c['dt_ns']) + 10)
        sub(n, JointState, '/joint_states', self._on_tick)
        sub(n, TwistStamped, '/walking/cmd_vel', self._on_goal)
        sub(n, PoseStamped, '/walking/goal_pose', self._on_goal_pose)
        n.get_logger().info('planner ready: replan every %.2f s, reference %d samples'
                            % (self.c['replan_period'], self.n_ref))

    def _on_goal(self, msg):
        v = (msg.twist.linear.x, msg.twist.linear.y, msg.twist.angular.z)
        reason = validation.finite(v, '/walking/cmd_vel', 'twist')
        if reason is not None:
            self.throttle.warn(reason + '; previous goal kept')
            return
        self._queue(msg, ('velocity',) + v)

    def _on_goal_pose(self, msg):
        """/walking/goal_pose: walk the unicycle (mid feet) to the pose, then stand; refused with
        the reason (and the current goal kept) when malformed or unreachable."""
        p, q = msg.pose.position, msg.pose.orientation
        here = self.planner.state_at(max(self.last_tick_ns, 0) / NS)
        mid = 0.5 * (np.asarray(here.p_world_lsole)[:2] + np.asarray(here.p_world_rsole)[:2])
        goal, reason = check_goal_pose(p.x, p.y, p.z, (q.x, q.y, q.z, q.w), msg.header.frame_id, 'odom',
                                       mid, self.c['goal_pose_max_distance'])
        if reason is not None:
            self.throttle.warn('/walking/goal_pose refused: %s; current goal kept' % reason)
            return
        self._queue(msg, ('pose',) + goal)

    def _queue(self, msg, goal):
        t_ns = stamp_to_ns(msg.header.stamp)
        if t_ns == 0:
            t_ns = max(self.last_tick_ns, 0)
        self._seq += 1
        self.goals.append((t_ns, self._seq) + goal)
        self.goals.sort()

    def _on_imu(self, msg):
        t_ns = stamp_to_ns(msg.header.stamp)
        if t_ns <= self.imu_ns:
            return
        self.imu_ns = t_ns
        try:
            q = quat_xyzw(msg.orientation)
            if self.c['heading'].enabled:
                self.heading.add_measurement(t_ns / NS, self.imu_heading.heading(q))
            if self.tracker.fallen_at is None and self.imu_heading.tilt(q) > self.c['fall_tilt']:
                self.tracker.set_fallen(t_ns / NS)
                self.node.get_logger().warn('fallen: the pelvis is tilted more than %.2f rad (t=%.3f s)'
                                            % (self.c['fall_tilt'], t_ns / NS))
                self._publish_state(t_ns)
        except ValueError as e:
            self.throttle.warn('/imu/data: %s; sample skipped (heading held)' % e)
        if self.c['heading'].enabled:
            self._run_deferred(self.imu_ns)

    def _on_tick(self, msg):
        t_ns = stamp_to_ns(msg.header.stamp)
        if t_ns <= self.last_tick_ns:
            return
        self.last_tick_ns = t_ns
        k = t_ns // self.c['dt_ns']
        while self.next_replan_ns <= t_ns:
            tr = self.next_replan_ns
            self.next_replan_ns += self.c['replan_ns']
            if tr < t_ns and not self.c['lockstep']:
                continue  # real-time mode: a missed replan tick is simply skipped
            self.deferred.append(tr)
        if self.c['heading'].enabled and self.c['lockstep']:
            # a replan that walks waits for its IMU sample; a later tick means that sample was lost
            late = [tr for tr in self.deferred if self.imu_ns < tr < t_ns]
            if late:
                self.throttle.warn('/imu/data: no sample stamped %.3f s by the next /joint_states; '
                                   'replanning with the heading measured so far' % (late[-1] / NS))
            self._run_deferred(max([self.imu_ns] + late))
        else:
            self._run_deferred(None)
        if k % self.c['diag_every'] == 0:
            self._publish_diag(t_ns, full=True)
        if k % self.c['state_every'] == 0:
            self._publish_state(t_ns)

    def _run_deferred(self, upto_ns):
        """Replan the deferred ticks in order: those stamped <= upto_ns (None: all), and those whose
        goal is zero (standing or stopping: the heading is not used, no need to wait for it; so a
        run whose walk starts after t = 0 never waits for IMU sample 0)."""
        while self.deferred and (upto_ns is None or self.deferred[0] <= upto_ns
                                 or not HeadingFeedback.is_walking_goal(*self._goal_at(self.deferred[0]))):
            self._replan(self.deferred.pop(0))

    def _goal_at(self, t_ns: int):
        """The user's goal in force at replan tick t_ns (before saturation)."""
        due = [g for g in self.goals if g[0] <= t_ns]
        if due and due[-1][2] == 'pose':
            return (1.0, 0.0, 0.0)     # walking to a pose: a walking goal
        return due[-1][3:] if due else (self.goal if self.pose_goal is None else (1.0, 0.0, 0.0))

    def _replan(self, t_ns: int):
        t = t_ns / NS
        with self.timers.stage('replan'):
            while self.goals and self.goals[0][0] <= t_ns:
                _, _, kind, a, b, c = self.goals.pop(0)
                if kind == 'pose':
                    # the library's goal-pose mode (its speed, yaw-rate and step limits apply); a
                    # later velocity goal cancels it, a later pose replaces it
                    self.pose_goal = (a, b, c)
                    self.planner.set_goal_pose(a, b, c, t)
                    self.sender.sent = self.sender.sent_user = None
                    self.tracker.set_goal(Goal('pose', self.pose_goal, t))
                    continue
                vx, vy, wz = a, b, c
                g, _ = self.planner.footstep_planner.saturate(VelocityGoal(forward=vx, yaw_rate=wz, lateral=vy))
                applied = (g.forward, g.lateral, g.yaw_rate)
                if any(abs(x - y) > 1e-12 for x, y in zip(applied, (vx, vy, wz))):
                    self.node.get_logger().warn(
                        '/walking/cmd_vel: goal (vx=%.3f, vy=%.3f, wz=%.3f) outside the limits; '
                        'saturated to (%.3f, %.3f, %.3f)' % ((vx, vy, wz) + tuple(applied)))
                self.goal, self.pose_goal = applied, None
                self.tracker.set_goal(Goal('velocity', applied, t))
            if self.pose_goal is None:
                self.sender.update(t, self.goal)   # + the heading correction (planning/heading.py)
            self.planner.advance(t)            # also extends the plan to cover t + horizon
        with self.timers.stage('sample'):
            sample = self.planner.sample(t, self.n_ref, self.c['dt_ns'] / NS)
            ref = encode_reference_cdr(reference_arrays(sample, t_ns, self.c['dt_ns']))
            steps = footsteps_message(self.planner.footsteps_after(t), t_ns)
        with self.timers.stage('publish'):
            self.p_ref.publish(ref)
            self.p_steps.publish(steps)
        self.planner.forget_before(t - 5.0)
        self._publish_diag(t_ns, full=False)
        self._publish_state(t_ns)

    def _plan_state(self, t):
        """(standing, moving goal) of the plan at t: standing once the plan stands for good
        (t >= its t_standing); a pose goal moves until the plan reaches it, a velocity goal while
        it is not zero."""
        standing = t >= self.planner.t_standing - 1e-9
        if self.pose_goal is not None:
            moving = not np.isfinite(self.planner.t_standing)   # not reached yet
        else:
            moving = abs(self.goal[0]) + abs(self.goal[1]) + abs(self.goal[2]) > 0
        return standing, moving

    def _state(self, t):
        return self.tracker.state(t, *self._plan_state(t))

    def _publish_state(self, t_ns):
        rec = self.tracker.update(t_ns / NS, *self._plan_state(t_ns / NS))
        if rec is not None:
            msg = String()
            msg.data = json.dumps(rec, sort_keys=True)
            self.p_state.publish(msg)

    def _publish_diag(self, t_ns, full):
        pairs = [('goal_vx', '%.3f' % self.goal[0]), ('goal_vy', '%.3f' % self.goal[1]),
                 ('goal_wz', '%.3f' % self.goal[2])]
        if self.c['heading'].enabled:
            h = self.heading
            pairs += [('heading_rad', '%.4f' % h.heading if h.heading is not None else 'none'),
                      ('heading_error_rad', '%.4f' % h.last_error),
                      ('heading_correction_radps', '%.4f' % h.last_correction)]
        st = self.timers.stats.get('replan')
        if st is not None and st.count:
            pairs.append(('replan.last_ms', '%.4f' % (st.samples()[-1] * 1e3)))
        if full:
            pairs += self.timers.key_values()
        self.p_diag.publish(diag_cdr(NODE_NAME, t_ns, self._state(t_ns / NS), 0, pairs))


def main(args=None):
    sys.exit(run_main(PlannerNode, lambda p: spin(p.node), args))


if __name__ == '__main__':
    main()
