"""recorder node: writes every topic of the contract (or a given list) to a rosbag2 MCAP bag.

Raw CDR as received (no re-serialization), the contract's offered QoS recorded per topic, the bag
finalized on SIGINT / SIGTERM / graph shutdown; a SIGKILL loses at most about flush_period_s of
messages (dcm_walking.bag writes a CRC'd chunk + fsync at least that often; `python -m
dcm_walking.bag recover BAG` rewrites a complete copy of a bag cut short).

Parameters (params/dcm_walking.yaml, section `recorder`):
  bag_path (str)          output bag folder; must not exist yet
  topics (str[])          topics to record; ['*'] = every topic of msgs_spec/contract.yaml
  flush_period_s (float)  longest time a message waits in memory before it is on disk
  compression (str)       zstd | none (per chunk, readable by Foxglove)
"""
from __future__ import annotations

import os
import time

from dcm_walking import contract
from dcm_walking.bag import BagWriter
from dcm_walking.nodes.common import Params, deep_qos, run_main
from dcm_walking.ros import Node, get_message, spin


NODE_NAME = 'recorder'


def read_config(P: Params):
    bag_path = P.str('bag_path')
    topics = P.strs('topics')
    flush = P.float('flush_period_s')
    compression = P.choice('compression', ('zstd', 'none'))
    depth = P.int('history_depth')
    P.done()
    spec = contract.load()
    if topics == ['*']:
        topics = sorted(spec)
    unknown = [t for t in topics if t not in spec]
    if unknown:
        raise ValueError('topics not in msgs_spec/contract.yaml: %s' % ', '.join(unknown))
    if not bag_path:
        raise ValueError('parameter bag_path is empty')
    if not flush > 0:
        raise ValueError('flush_period_s must be > 0')
    if depth < 1:
        raise ValueError('history_depth must be >= 1, got %d' % depth)
    return bag_path, topics, flush, compression, depth


class Recorder:
    def __init__(self):
        self.node = Node('recorder')
        bag_path, topics, flush, compression, depth = read_config(Params(self.node))
        spec = contract.load()
        if os.path.exists(bag_path):
            raise ValueError('recorder: bag_path %s exists already; refusing to overwrite' % bag_path)
        self.writer = BagWriter(bag_path, flush_period_s=flush, compression=compression)
        self.counts = {}
        self._subs = []
        for t in topics:
            self.writer.add_topic(t, spec[t].type, spec[t].qos)
            # the contract's reliability / durability (so the recorder matches every writer), but a
            # deep reader history: with the contract's depth (5 for /joint_states) a recorder that
            # falls behind for a few ticks on a loaded machine loses reliable samples
            self._subs.append(self.node.create_subscription(
                get_message(spec[t].type), t, self._make_cb(t), deep_qos(t, depth), raw=True))
        self.node.get_logger().info('recording %d topics to %s' % (len(topics), bag_path))

    def _make_cb(self, topic):
        write = self.writer.write

        def cb(data):
            write(topic, bytes(data), time.time_ns())
            self.counts[topic] = self.counts.get(topic, 0) + 1
        return cb

    def close(self):
        if not self.writer.closed:
            self.writer.close()
            self.node.get_logger().info('bag closed: %d messages' % sum(self.counts.values()))


def main(args=None):
    import sys
    sys.exit(run_main(Recorder, lambda r: spin(r.node), args))


if __name__ == '__main__':
    main()
