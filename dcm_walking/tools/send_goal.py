"""send_goal.py -- publish a velocity goal into a running dcm_walking graph.

    send_goal.py --domain 42 --vx 0.2 --wz 0.1 [--at 12.5]

The goal goes out as geometry_msgs/TwistStamped on /walking/cmd_vel; its stamp is the sim time
at which it applies (--at; default 0 = as soon as possible, i.e. the planner's next replan tick).
The graph is found by its ROS domain id, which walk.py prints when it starts (or ROS_DOMAIN_ID).
Goals outside the planner's limits are saturated by the planner (with a warning in its log).
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog='send_goal.py', description=__doc__.split('\n\n')[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split('\n\n', 1)[1])
    ap.add_argument('--domain', type=int, default=None,
                    help='ROS domain id of the graph (default: $ROS_DOMAIN_ID)')
    ap.add_argument('--vx', type=float, default=0.0, help='forward speed [m/s]')
    ap.add_argument('--vy', type=float, default=0.0, help='lateral speed [m/s]')
    ap.add_argument('--wz', type=float, default=0.0, help='yaw rate [rad/s]')
    ap.add_argument('--at', type=float, default=0.0, metavar='SIM_TIME',
                    help='sim time [s] at which the goal applies (0 = as soon as possible)')
    ap.add_argument('--timeout', type=float, default=5.0, help='seconds to wait for the planner')
    a = ap.parse_args(argv)
    for name in ('vx', 'vy', 'wz', 'at'):
        if not math.isfinite(getattr(a, name)):
            ap.error('--%s must be a finite number' % name)
    if a.at < 0:
        ap.error('--at must be >= 0')
    if a.domain is None and 'ROS_DOMAIN_ID' not in os.environ:
        ap.error('give --domain (walk.py prints it) or set ROS_DOMAIN_ID')
    if a.domain is not None:
        os.environ['ROS_DOMAIN_ID'] = str(a.domain)
    from dcm_walking import ros
    ros.local_discovery_default(os.environ)   # as walk.py: the graph on this host
    from dcm_walking.nodes.common import pub
    from geometry_msgs.msg import TwistStamped
    from dcm_walking.tools.monitor import goal_message
    ros.init(args=['send_goal'])
    node = ros.Node('send_goal')
    p = pub(node, TwistStamped, '/walking/cmd_vel')
    t_end = time.monotonic() + a.timeout
    while p.get_subscription_count() < 1 and time.monotonic() < t_end:
        ros.spin_once(node, timeout_sec=0.05)
    if p.get_subscription_count() < 1:
        print('error: no subscriber of /walking/cmd_vel on domain %s within %.1f s (is walk.py running?)'
              % (os.environ['ROS_DOMAIN_ID'], a.timeout), file=sys.stderr)
        ros.shutdown()
        return 1
    p.publish(goal_message(a.at, a.vx, a.vy, a.wz))
    ros.wait_acked(p, 2.0)
    print('sent goal vx=%.3f vy=%.3f wz=%.3f at t=%.3f to %d subscriber(s) on domain %s'
          % (a.vx, a.vy, a.wz, a.at, p.get_subscription_count(), os.environ['ROS_DOMAIN_ID']))
    ros.shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
