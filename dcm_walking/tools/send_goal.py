"""send_goal.py -- send a velocity goal or a goal pose into a running dcm_walking graph.

    send_goal.py --domain 42 --vx 0.2 --wz 0.1 [--at 12.5]
    send_goal.py --domain 42 --pose 1.5 0.5 1.57 --wait [--wait-timeout 120]
    send_goal.py --domain 42 --vx 0 --wait            # stop, return once standing

A velocity goal goes out as geometry_msgs/TwistStamped on /walking/cmd_vel, a goal pose (x, y in
metres and the final heading yaw in radians, in the odom frame) as geometry_msgs/PoseStamped on
/walking/goal_pose; the stamp is the sim time at which it applies (--at; default 0 = as soon as
possible, the planner's next replan tick). The planner's speed, yaw-rate and step limits apply;
a malformed or unreachable pose is refused (the planner's log says why; --wait then times out).

--wait follows /walking/state (transient-local: the current state arrives at once) until the
goal was accepted and the robot stands again: exit 0; on a fall: exit 1; after --wait-timeout
seconds of wall time, or when another goal replaced this one: exit 3; when the planner leaves
the graph first (the walk ended): exit 4. For a goal pose it prints the final pose error by the
robot's odometry (/walking/measured: mid feet and heading).

The graph is found by its ROS domain id, which walk.py prints when it starts (or ROS_DOMAIN_ID).
Exit codes: 0 sent (and, with --wait, standing), 1 no planner found or fallen, 2 bad arguments,
3 --wait timed out or the goal was replaced, 4 the planner left the graph during --wait.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time


def _finite(name):
    def parse(text):
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError('%s: %r is not a number' % (name, text)) from None
        if not math.isfinite(v):
            raise argparse.ArgumentTypeError('%s: %r is not finite' % (name, text))
        return v
    return parse


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog='send_goal.py', description=__doc__.split('\n\n')[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split('\n\n', 1)[1])
    ap.add_argument('--domain', type=int, default=None,
                    help='ROS domain id of the graph (default: $ROS_DOMAIN_ID)')
    ap.add_argument('--vx', type=_finite('--vx'), default=None, help='forward speed [m/s]')
    ap.add_argument('--vy', type=_finite('--vy'), default=None, help='lateral speed [m/s]')
    ap.add_argument('--wz', type=_finite('--wz'), default=None, help='yaw rate [rad/s]')
    ap.add_argument('--pose', type=_finite('--pose'), nargs=3, metavar=('X', 'Y', 'YAW'), default=None,
                    help='goal pose in the odom frame [m, m, rad] instead of a velocity goal')
    ap.add_argument('--at', type=_finite('--at'), default=0.0, metavar='SIM_TIME',
                    help='sim time [s] at which the goal applies (0 = as soon as possible)')
    ap.add_argument('--timeout', type=_finite('--timeout'), default=5.0,
                    help='seconds to wait for the planner to be found (default 5)')
    ap.add_argument('--wait', action='store_true',
                    help='return when the robot stands again (0), falls (1) or at --wait-timeout (3)')
    ap.add_argument('--wait-timeout', type=_finite('--wait-timeout'), default=120.0, metavar='S',
                    help='wall seconds --wait waits (default 120)')
    return ap


def _goal_matches(goal: dict, kind: str, values) -> bool:
    if not goal or goal.get('type') != kind:
        return False
    keys = ('x', 'y', 'yaw') if kind == 'pose' else ('vx', 'vy', 'wz')
    return all(abs(float(goal.get(k, math.nan)) - v) < 1e-5 for k, v in zip(keys, values))


class StateFollower:
    """/walking/state records and the robot's last mid-feet pose by its odometry."""

    def __init__(self, node):
        from dcm_walking.messages.common import sub
        from std_msgs.msg import String
        from trajectory_msgs.msg import MultiDOFJointTrajectory
        self.records = []
        self.mid = None
        self.state_sub = sub(node, String, '/walking/state', self._on_state)
        sub(node, MultiDOFJointTrajectory, '/walking/measured', self._on_measured)

    def _on_state(self, msg):
        try:
            self.records.append(json.loads(msg.data))
        except ValueError:
            pass

    def _on_measured(self, msg):
        if not msg.points:
            return
        idx = {n: i for i, n in enumerate(msg.joint_names)}
        if 'l_sole' not in idx or 'r_sole' not in idx:
            return
        tr = msg.points[0].transforms
        l, r = tr[idx['l_sole']], tr[idx['r_sole']]

        def yaw(q):
            return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))
        yl, yr = yaw(l.rotation), yaw(r.rotation)
        self.mid = (0.5 * (l.translation.x + r.translation.x), 0.5 * (l.translation.y + r.translation.y),
                    yl + 0.5 * math.atan2(math.sin(yr - yl), math.cos(yr - yl)))


def main(argv=None) -> int:
    ap = build_parser()
    a = ap.parse_args(argv)
    if a.pose is not None and any(v is not None for v in (a.vx, a.vy, a.wz)):
        ap.error('give either --pose or a velocity (--vx/--vy/--wz), not both')
    if a.at < 0:
        ap.error('--at must be >= 0')
    if a.timeout <= 0 or a.wait_timeout <= 0:
        ap.error('--timeout and --wait-timeout must be > 0')
    if a.domain is None and 'ROS_DOMAIN_ID' not in os.environ:
        ap.error('give --domain (walk.py prints it) or set ROS_DOMAIN_ID')
    if a.domain is not None:
        os.environ['ROS_DOMAIN_ID'] = str(a.domain)
    if a.pose is not None:
        kind, values, topic = 'pose', tuple(a.pose), '/walking/goal_pose'
    else:
        kind, values, topic = 'velocity', tuple(v or 0.0 for v in (a.vx, a.vy, a.wz)), '/walking/cmd_vel'
    from dcm_walking import ros
    ros.local_discovery_default(os.environ)   # as walk.py: the graph on this host
    ros.fast_acks_default(os.environ)         # the acknowledgement in ~20 ms, not at a 3 s heartbeat
    from dcm_walking.messages.common import pub
    from dcm_walking.tools.monitor import goal_message, goal_pose_message
    from geometry_msgs.msg import PoseStamped, TwistStamped
    ros.init(args=['send_goal'])
    try:
        node = ros.Node('send_goal')
        follower = StateFollower(node) if a.wait else None
        p = pub(node, PoseStamped if kind == 'pose' else TwistStamped, topic)
        t_end = time.monotonic() + a.timeout
        # the planner's reader must be matched (a volatile goal reaches only matched readers; the
        # recorder's may match first)
        while not _planner_matched(node, p, topic) and time.monotonic() < t_end and ros.ok():
            ros.spin_once(node, timeout_sec=0.05)
        if not _planner_matched(node, p, topic):
            print('error: the planner does not read %s on domain %s within %.1f s (is walk.py running?)'
                  % (topic, os.environ['ROS_DOMAIN_ID'], a.timeout), file=sys.stderr)
            return 1
        before = None
        if follower is not None:     # the current state (transient-local) before the goal goes out
            while not follower.records and time.monotonic() < t_end + a.timeout and ros.ok():
                ros.spin_once(node, timeout_sec=0.05)
            before = follower.records[-1] if follower.records else None
        p.publish(goal_pose_message(a.at, *values) if kind == 'pose' else goal_message(a.at, *values))
        ros.wait_acked(p, 5.0)
        print('sent %s goal %s at t=%.3f to %d subscriber(s) on domain %s'
              % (kind, ' '.join('%s=%.3f' % kv for kv in zip(('x', 'y', 'yaw') if kind == 'pose'
                                                            else ('vx', 'vy', 'wz'), values)),
                 a.at, p.get_subscription_count(), os.environ['ROS_DOMAIN_ID']), flush=True)
        if follower is None:
            return 0
        return _wait(node, follower, before, kind, values, a.wait_timeout)
    finally:
        ros.shutdown()


def _planner_matched(node, publisher, topic) -> bool:
    """The planner's reader of `topic` is discovered and every discovered reader is matched."""
    infos = node.get_subscriptions_info_by_topic(topic)
    return (any(i.node_name == 'planner' for i in infos)
            and publisher.get_subscription_count() >= len(infos))


def _wait(node, follower, before, kind, values, timeout_s) -> int:
    from dcm_walking import ros
    t0_acc = (before or {}).get('goal', {}) or {}
    t0_acc = t0_acc.get('accepted_s', -1.0)
    accepted = None
    seen = len(follower.records) - (1 if before is not None else 0)
    t_end = time.monotonic() + timeout_s
    planner_seen = False
    while time.monotonic() < t_end and ros.ok():
        ros.spin_once(node, timeout_sec=0.1)
        writers = follower.state_sub.get_publisher_count()
        planner_seen = planner_seen or writers > 0
        if planner_seen and writers == 0 and seen >= len(follower.records):
            print('error: the planner left the graph (the walk ended) before the goal was reached '
                  '(last state: %s)' % (follower.records[-1].get('state') if follower.records else 'none received'),
                  file=sys.stderr)
            return 4
        while seen < len(follower.records):
            rec = follower.records[seen]
            seen += 1
            goal = rec.get('goal') or {}
            if rec.get('state') == 'fallen':
                print('fallen at t=%.3f s' % rec.get('fallen_at_s', rec.get('stamp_s', math.nan)))
                return 1
            if accepted is None:
                # a goal accepted after the one in force when ours went out (or, with no state
                # seen before, ours by its values)
                if (goal.get('accepted_s', -1.0) > t0_acc if before is not None
                        else _goal_matches(goal, kind, values)):
                    accepted = goal
                    print('goal accepted at t=%.3f s' % goal.get('accepted_s', math.nan), flush=True)
                else:
                    continue
            elif goal != accepted:
                print('error: another goal replaced this one at t=%.3f s' % goal.get('accepted_s', math.nan),
                      file=sys.stderr)
                return 3
            if rec.get('state') == 'standing':
                print('standing at t=%.3f s' % rec.get('stamp_s', math.nan))
                if kind == 'pose':
                    _print_pose_error(node, follower, values)
                return 0
    print('error: --wait timed out after %.0f s (state: %s)'
          % (timeout_s, (follower.records[-1].get('state') if follower.records else 'none received')),
          file=sys.stderr)
    return 3


def _print_pose_error(node, follower, goal):
    from dcm_walking import ros
    t_end = time.monotonic() + 5.0
    while follower.mid is None and time.monotonic() < t_end:
        ros.spin_once(node, timeout_sec=0.05)
    if follower.mid is None:
        print('final pose error: no /walking/measured received')
        return
    x, y, yaw = follower.mid
    dyaw = math.atan2(math.sin(yaw - goal[2]), math.cos(yaw - goal[2]))
    print('final pose error (odometry, mid feet): %.3f m, %.4f rad (at x=%.3f y=%.3f yaw=%.3f)'
          % (math.hypot(x - goal[0], y - goal[1]), abs(dyaw), x, y, yaw))


if __name__ == '__main__':
    sys.exit(main())
