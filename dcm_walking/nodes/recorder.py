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
  history_depth (int)     reader history per topic
  tf_period_s (float)     /tf written into the bag every this much sim time (from the states)
  robot_name (str)        URDF of the /tf links

/tf and /tf_static are not subscribed: tf2_msgs is not on the package index, so rclpy may have
no TFMessage. The recorder writes them itself, from the /joint_states and /ground_truth/odom of
the same stamp (dcm_walking/nodes/tf.py), so every bag shows the robot walking in Foxglove
whether or not the live /tf exists.
"""
from __future__ import annotations

import os
import struct
import time

from dcm_walking import contract
from dcm_walking.bag import BagWriter
from dcm_walking.bag.cdr import make_cdr_normalizer
import numpy as np
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState

from dcm_walking.nodes.common import load_config, NS, Params, deep_qos, run_main
from dcm_walking.nodes.tf import TfEncoder, q_from_state, tf_message_cdr
from dcm_walking.robot.icub import IcubModel
from dcm_walking.ros import Node, deserialize_message, get_message, spin, spin_once


NODE_NAME = 'recorder'
TF_TOPICS = ('/tf', '/tf_static')
_STAMP = struct.Struct('<iI')
TF_SOURCES = {'/joint_states': 'js', '/ground_truth/odom': 'odom'}   # /tf is made from these


def read_config(P: Params):
    bag_path = P.str('bag_path')
    topics = P.strs('topics')
    flush = P.float('flush_period_s')
    compression = P.choice('compression', ('zstd', 'none'))
    depth = P.int('history_depth')
    tf_period = P.float('tf_period_s')
    robot_name = P.str('robot_name')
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
    if not tf_period > 0:
        raise ValueError('tf_period_s must be > 0, got %r' % tf_period)
    return bag_path, topics, flush, compression, depth, tf_period, robot_name


class Recorder:
    def __init__(self):
        self.node = Node('recorder')
        bag_path, topics, flush, compression, depth, tf_period, robot_name = load_config(read_config, self.node)
        spec = contract.load()
        if os.path.exists(bag_path):
            raise ValueError('recorder: bag_path %s exists already; refusing to overwrite' % bag_path)
        self.writer = BagWriter(bag_path, flush_period_s=flush, compression=compression)
        self.counts = {}
        self._subs = []
        self.tf = None
        if '/tf' in topics:
            missing = [t for t in TF_SOURCES if t not in topics]
            if missing:
                raise ValueError('recording /tf needs %s recorded too (the recorder makes /tf from '
                                 'them)' % ', '.join(missing))
            self.tf = TfFromStates(IcubModel(robot_name), int(round(tf_period * NS)))
        for t in topics:
            self.writer.add_topic(t, spec[t].type, spec[t].qos)
            if t in TF_TOPICS:
                continue
            # the contract's reliability / durability (so the recorder matches every writer), but a
            # deep reader history: with the contract's depth (5 for /joint_states) a recorder that
            # falls behind for a few ticks on a loaded machine loses reliable samples
            self._subs.append(self.node.create_subscription(
                get_message(spec[t].type), t, self._make_cb(t, spec[t].type), deep_qos(t, depth), raw=True))
        if '/tf_static' in topics:
            self.writer.write('/tf_static', tf_message_cdr(0, []), time.time_ns())
        self.node.get_logger().info('recording %d topics to %s' % (len(topics), bag_path))

    def _tf_input(self, key, raw: bytes):
        data = self.tf.put(key, raw)
        if data is not None:
            self.writer.write('/tf', data, time.time_ns())
            self.counts['/tf'] = self.counts.get('/tf', 0) + 1

    def _make_cb(self, topic, type_name):
        write = self.writer.write
        # rmw_fastrtps may hand over 4 bytes per empty 8-byte sequence past the message's end
        # (e.g. JointState effort=[]); rosbags refuses those, so cut them (bag/cdr.py)
        normalize = make_cdr_normalizer(type_name)
        tf_key = TF_SOURCES.get(topic) if self.tf is not None else None

        def cb(data):
            data = normalize(bytes(data))
            write(topic, data, time.time_ns())
            if tf_key is not None:
                self._tf_input(tf_key, data)
            self.counts[topic] = self.counts.get(topic, 0) + 1
        return cb

    def drain(self, max_s: float = 5.0, idle_slices: int = 3) -> None:
        """After a stop request: take what the middleware still holds (a recorder that fell
        behind on a loaded machine had hundreds of messages queued), until `idle_slices` empty
        50 ms waits in a row or max_s."""
        t_end, idle = time.monotonic() + max_s, 0
        while idle < idle_slices and time.monotonic() < t_end:
            n0 = sum(self.counts.values())
            spin_once(self.node, timeout_sec=0.05)
            idle = idle + 1 if sum(self.counts.values()) == n0 else 0

    def run(self):
        spin(self.node)       # until the stop request
        self.drain()

    def close(self):
        if not self.writer.closed:
            self.writer.close()
            self.node.get_logger().info('bag closed: %d messages' % sum(self.counts.values()))


class TfFromStates:
    """/tf bytes from a /joint_states and a /ground_truth/odom of the same stamp, at most every
    period_ns of sim time (stamps on the period grid, so runs are reproducible)."""

    def __init__(self, robot: IcubModel, period_ns: int):
        self.robot, self.period_ns = robot, period_ns
        self.encoder = TfEncoder(robot.body_names())
        self.pending = {}     # stamp -> {'js': msg, 'odom': msg}
        self.next_ns = 0

    def put(self, key, raw: bytes):
        """raw: the CDR of a /joint_states ('js') or /ground_truth/odom ('odom'); only those on
        the period grid are deserialized."""
        sec, nsec = _STAMP.unpack_from(raw, 4)     # header.stamp, the first field of both
        t = sec * NS + nsec
        if t < self.next_ns:
            return None
        got = self.pending.setdefault(t, {})
        got[key] = deserialize_message(raw, JointState if key == 'js' else Odometry)
        if len(got) < 2:
            return None
        for old in [k for k in self.pending if k <= t]:
            del self.pending[old]
        self.next_ns = (t // self.period_ns + 1) * self.period_ns
        js, od = got['js'], got['odom']
        p, q = od.pose.pose.position, od.pose.pose.orientation
        names, pos = list(js.name), list(js.position)
        if len(pos) != len(names) or not np.all(np.isfinite(pos)):
            return None
        try:
            qv = q_from_state(self.robot, names, pos, (p.x, p.y, p.z), (q.x, q.y, q.z, q.w))
        except ValueError:     # unknown joint name: the bridge's own warning says which
            return None
        return self.encoder.encode(t, *self.robot.body_poses(qv))


def main(args=None):
    import sys
    sys.exit(run_main(Recorder, lambda r: r.run(), args))


if __name__ == '__main__':
    main()
