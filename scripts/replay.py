#!/usr/bin/env python3
"""replay.py -- republish a recorded bag on the graph with its original timing (like ros2 bag play).

    replay.py BAG [--rate R] [--topics T ...] [--domain ID] [--loop]

Messages are republished raw (the recorded CDR bytes) on their topics with the QoS of the
contract, paced by their recorded times (scaled by --rate); /clock is republished too (when it
was recorded), so nodes with use_sim_time follow the bag's sim time. A bag cut short is played up
to where it ends. The graph is chosen by --domain (or ROS_DOMAIN_ID).
"""
import argparse
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..'))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog='replay.py', description=__doc__.split('\n\n')[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split('\n\n', 1)[1])
    ap.add_argument('bag', help='bag folder (or RUN folder holding bag/)')
    ap.add_argument('--rate', type=float, default=1.0, help='playback speed factor (default 1)')
    ap.add_argument('--topics', nargs='+', default=None, help='only these topics')
    ap.add_argument('--domain', type=int, default=None, help='ROS domain id (default: $ROS_DOMAIN_ID)')
    ap.add_argument('--start-delay', type=float, default=0.5,
                    help='seconds to wait for subscribers to match before playing (default 0.5)')
    ap.add_argument('--loop', action='store_true', help='play again and again')
    a = ap.parse_args(argv)
    if not a.rate > 0:
        ap.error('--rate must be > 0')
    bag = a.bag
    if os.path.isdir(os.path.join(bag, 'bag')):
        bag = os.path.join(bag, 'bag')
    if a.domain is not None:
        os.environ['ROS_DOMAIN_ID'] = str(a.domain)
    from dcm_walking import contract, ros
    from dcm_walking.bag import inspect, read_messages
    ros.local_discovery_default(os.environ)   # as walk.py: the graph on this host
    rep = inspect(bag)
    if rep.truncated:
        print('warning: %s is truncated; playing the %d messages it holds' % (bag, rep.messages_recovered),
              file=sys.stderr)
    spec = contract.load()
    topics = sorted(rep.topics) if a.topics is None else a.topics
    unknown = [t for t in topics if t not in rep.topics]
    if unknown:
        print('error: topics not in the bag: %s' % ', '.join(unknown), file=sys.stderr)
        return 2
    ros.install_stop_signals()    # Ctrl-C / SIGTERM: stop between two messages
    ros.init(args=['replay'])
    node = ros.Node('replay')
    pubs = {}
    for t in topics:
        typ = rep.types[t]
        qos = ros.qos_from_contract(t) if t in spec else ros.qos_profile('default')
        pubs[t] = node.create_publisher(ros.get_message(typ), t, qos)
    time.sleep(a.start_delay)
    n = 0
    try:
        while ros.ok():
            t_first = wall0 = None
            for topic, typ, t_ns, data in read_messages(bag, topics=topics):
                if t_first is None:   # the clock starts at the first message, not before the
                    t_first, wall0 = t_ns, time.monotonic()   # bag is opened (no start burst)
                target = wall0 + (t_ns - t_first) / 1e9 / a.rate
                d = target - time.monotonic()
                if d > 0:
                    time.sleep(d)
                if not ros.ok():
                    break
                pubs[topic].publish(data)   # rclpy publishes serialized bytes as they are
                n += 1
            if not a.loop:
                break
    except KeyboardInterrupt:
        pass
    print('replayed %d messages from %s' % (n, bag))
    ros.shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
