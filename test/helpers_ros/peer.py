"""A small DDS graph peer for the tests (run as a separate process).

pub: publish `count` random messages (seeded) per topic of the contract, after every topic has a
     matched subscriber (unless --latched: publish once, print 'published', hold --hold seconds).
sub: subscribe (contract QoS), print one JSON line per message {topic, hex}, exit after `count`
     per topic or --timeout.
"""
import argparse
import json
import os
import random
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:0] = [os.path.dirname(os.path.dirname(HERE)), os.path.dirname(HERE)]

from dcm_walking import contract  # noqa: E402
from dcm_walking import ros  # noqa: E402
from dcm_walking.ros import _msggen  # noqa: E402
from helpers_ros.msgfill import build  # noqa: E402


def messages(topic, seed, count):
    rng = random.Random(f'{seed}:{topic}')
    t = contract.topic(topic).type
    return [build(t, rng, seq_len=3)[0] for _ in range(count)]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('mode', choices=['pub', 'sub'])
    ap.add_argument('--topics', required=True)
    ap.add_argument('--count', type=int, default=3)
    ap.add_argument('--seed', default='0')
    ap.add_argument('--timeout', type=float, default=15.0)
    ap.add_argument('--latched', action='store_true')
    ap.add_argument('--hold', type=float, default=10.0)
    a = ap.parse_args()
    topics = a.topics.split(',')
    ros.init([])
    node = ros.Node('peer_' + a.mode)
    if a.mode == 'pub':
        pubs = {t: node.create_publisher(_msggen.get_message(contract.topic(t).type), t,
                                         ros.qos_from_contract(t)) for t in topics}
        if a.latched:
            for t, p in pubs.items():
                for m in messages(t, a.seed, a.count):
                    p.publish(m)
            print('published', flush=True)
            time.sleep(a.hold)
        else:
            end = time.time() + a.timeout
            while any(p.get_subscription_count() == 0 for p in pubs.values()):
                if time.time() > end:
                    print('no subscriber', file=sys.stderr)
                    return 1
                time.sleep(0.01)
            time.sleep(0.2)  # let the readers finish matching the writers too
            for t, p in pubs.items():
                for m in messages(t, a.seed, a.count):
                    p.publish(m)
            for p in pubs.values():
                p.wait_for_acknowledgments(5.0)
    else:
        got = {t: 0 for t in topics}

        def cb_for(t):
            def cb(data):
                got[t] += 1
                print(json.dumps({'topic': t, 'hex': bytes(data).hex()}), flush=True)
            return cb
        for t in topics:
            node.create_subscription(_msggen.get_message(contract.topic(t).type), t, cb_for(t),
                                     ros.qos_from_contract(t), raw=True)
        print('ready', flush=True)
        ex = ros.SingleThreadedExecutor()
        ex.add_node(node)
        ex.spin_until(lambda: all(v >= a.count for v in got.values()), a.timeout)
    node.destroy_node()
    ros.shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
