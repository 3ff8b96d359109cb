#!/usr/bin/env python3
"""Latency of the ROS 2 graph layer between two processes (rclpy on Fast DDS).

A client process publishes a message on /bench/ping; an echo process (started by this script)
receives it and publishes it back on /bench/pong. Reported, per message kind:
  one-way  : echo's receive time - the send time written in header.stamp (same host clock)
  round trip: client's receive time - send time
as median / p99 / max in ms. Both ends deserialize and re-serialize (as a node would) unless
--raw (then the echo forwards the CDR bytes as they are).

Message kinds: `joint_state` (iCub size: 33 joints, position/velocity/effort) and `reference`
(a 3 s reference trajectory: MultiDOFJointTrajectory, 300 points x 7 entries, ~330 KB).

Example:  python scripts/benchmark_graph.py --n-small 2000 --n-large 50
"""
from __future__ import annotations

import argparse
import json
import os
import struct
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

QOS_NAME = 'sensor_reliable'



def _msgs():
    """The message classes used here (rosidl, imported directly)."""
    import types
    from geometry_msgs.msg import Transform, Twist
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String
    from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint
    return types.SimpleNamespace(JointState=JointState, MultiDOFJointTrajectory=MultiDOFJointTrajectory,
                                 MultiDOFJointTrajectoryPoint=MultiDOFJointTrajectoryPoint,
                                 Transform=Transform, Twist=Twist, String=String)

def make_msg(kind):
    M = _msgs()
    if kind == 'joint_state':
        m = M.JointState()
        m.name = [f'icub_joint_{i:02d}' for i in range(33)]
        m.position = [0.01 * i for i in range(33)]
        m.velocity = [0.02 * i for i in range(33)]
        m.effort = [0.03 * i for i in range(33)]
        m.header.frame_id = 'root_link'
        return m
    m = M.MultiDOFJointTrajectory()
    m.header.frame_id = 'odom'
    m.joint_names = ['dcm', 'com', 'zmp', 'l_sole', 'r_sole', 'torso', 'contact']
    for k in range(300):
        p = M.MultiDOFJointTrajectoryPoint()
        for j in range(7):
            tr = M.Transform()
            tr.translation.x, tr.translation.y, tr.translation.z = 0.001 * k, 0.1 * j, 0.53
            p.transforms.append(tr)
            tw = M.Twist()
            tw.linear.x = 0.1
            p.velocities.append(tw)
            p.accelerations.append(M.Twist())
        p.time_from_start.sec, p.time_from_start.nanosec = divmod(k * 10_000_000, 1_000_000_000)
        m.points.append(p)
    return m


def stamp_now(m):
    t = time.time_ns()
    m.header.stamp.sec, m.header.stamp.nanosec = divmod(t, 1_000_000_000)
    return t


def stamp_ns(m):
    return m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec


def stats(xs):
    xs = sorted(xs)
    if not xs:
        return {'n': 0}
    return {'n': len(xs), 'median_ms': xs[len(xs) // 2] / 1e6,
            'p99_ms': xs[min(len(xs) - 1, int(0.99 * len(xs)))] / 1e6, 'max_ms': xs[-1] / 1e6}


def run_echo(args):
    from dcm_walking import ros
    M = _msgs()
    ros.init([])
    node = ros.Node('bench_echo')
    q = ros.qos_profile(QOS_NAME, depth=10)
    one_way = {}
    pubs = {k: node.create_publisher(getattr(M, t), f'/bench/pong_{k}', q)
            for k, t in (('joint_state', 'JointState'), ('reference', 'MultiDOFJointTrajectory'))}
    done = []

    def cb_for(kind, cls):
        pub = pubs[kind]

        def cb(m):
            t = time.time_ns()
            if args.raw:
                sec, nsec = struct.unpack_from('<iI', m, 4)  # header.stamp: first field after the CDR header
                one_way.setdefault(kind, []).append(t - (sec * 1_000_000_000 + nsec))
                pub.publish(m)
            else:
                one_way.setdefault(kind, []).append(t - stamp_ns(m))
                pub.publish(m)
        return cb
    for k, t in (('joint_state', 'JointState'), ('reference', 'MultiDOFJointTrajectory')):
        cls = getattr(M, t)
        node.create_subscription(cls, f'/bench/ping_{k}', cb_for(k, cls), q, raw=args.raw)
    node.create_subscription(M.String, '/bench/stop', lambda m: done.append(1), 'default')
    ex = ros.SingleThreadedExecutor()
    ex.add_node(node)
    print('ready', flush=True)
    ex.spin_until(lambda: done, 600)
    print(json.dumps({k: v for k, v in one_way.items()}), flush=True)
    ros.shutdown()


def run_client(args):
    from dcm_walking import ros
    M = _msgs()
    env = dict(os.environ)
    env.setdefault('ROS_DOMAIN_ID', str(ros.pick_domain_id()))
    os.environ['ROS_DOMAIN_ID'] = env['ROS_DOMAIN_ID']
    echo = subprocess.Popen([sys.executable, os.path.abspath(__file__), '--echo'] +
                            (['--raw'] if args.raw else []), env=env, stdout=subprocess.PIPE, text=True)
    try:
        assert echo.stdout.readline().strip() == 'ready'
        ros.init([])
        node = ros.Node('bench_client')
        q = ros.qos_profile(QOS_NAME, depth=10)
        ex = ros.SingleThreadedExecutor()
        ex.add_node(node)
        results = {}
        stop = node.create_publisher(M.String, '/bench/stop', 'default')
        for kind, cls_name, n in (('joint_state', 'JointState', args.n_small),
                                  ('reference', 'MultiDOFJointTrajectory', args.n_large)):
            cls = getattr(M, cls_name)
            pub = node.create_publisher(cls, f'/bench/ping_{kind}', q)
            got = []
            node.create_subscription(cls, f'/bench/pong_{kind}', lambda m: got.append(time.time_ns()), q)
            end = time.time() + 10
            while pub.get_subscription_count() == 0 and time.time() < end:
                ex.spin_once(0.01)
            time.sleep(0.3)
            m = make_msg(kind)
            size = len(ros.serialize(m))
            rtts, ser = [], []
            for i in range(n + args.warmup):
                t0 = stamp_now(m)
                pub.publish(m)
                t1 = time.time_ns()
                before = len(got)
                ok = ex.spin_until(lambda: len(got) > before, 5.0)
                if not ok:
                    raise RuntimeError(f'{kind}: no echo within 5 s')
                if i >= args.warmup:
                    rtts.append(got[-1] - t0)
                    ser.append(t1 - t0)
            results[kind] = {'bytes': size, 'round_trip': stats(rtts), 'publish_call': stats(ser)}
        time.sleep(0.1)
        stop.publish(M.String(data='stop'))
        line = echo.stdout.readline()
        one_way = json.loads(line) if line.strip() else {}
        for kind, r in results.items():
            r['one_way'] = stats(one_way.get(kind, [])[args.warmup:])
        ros.shutdown()
    finally:
        try:
            echo.wait(10)
        except subprocess.TimeoutExpired:
            echo.kill()
    return results


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--n-small', type=int, default=2000, help='round trips with the JointState (default 2000)')
    ap.add_argument('--n-large', type=int, default=50, help='round trips with the 3 s reference (default 50)')
    ap.add_argument('--warmup', type=int, default=5, help='round trips not counted (default 5)')
    ap.add_argument('--raw', action='store_true', help='echo forwards CDR bytes (no (de)serialization in the echo)')
    ap.add_argument('--json', action='store_true', help='print the results as JSON')
    ap.add_argument('--echo', action='store_true', help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.echo:
        run_echo(args)
        return 0
    res = run_client(args)
    if args.json:
        print(json.dumps({'middleware': 'rclpy (rmw_fastrtps_cpp)', 'raw_echo': args.raw, **res}, indent=1))
        return 0
    print(f'middleware: rclpy (rmw_fastrtps_cpp)   echo: {"raw bytes" if args.raw else "deserialize + publish"}'
          f'   ROS_DOMAIN_ID={os.environ.get("ROS_DOMAIN_ID")}')
    for kind, r in res.items():
        print(f'{kind} ({r["bytes"]} bytes):')
        for k in ('one_way', 'round_trip', 'publish_call'):
            s = r[k]
            if s.get('n'):
                print(f'  {k:12s} median {s["median_ms"]:8.3f} ms   p99 {s["p99_ms"]:8.3f} ms   '
                      f'max {s["max_ms"]:8.3f} ms   (n={s["n"]})')
    return 0


if __name__ == '__main__':
    sys.exit(main())
