"""recorder node: writes every topic of the contract (or a given list) to a rosbag2 MCAP bag.

Raw CDR as received (no re-serialization), the contract's offered QoS recorded per topic, the bag
finalized on SIGINT / SIGTERM / graph shutdown; a SIGKILL loses at most about flush_period_s of
messages (dcm_walking.bag writes a CRC'd chunk + fsync at least that often; `python -m
dcm_walking.bag recover BAG` rewrites a complete copy of a bag cut short).

Parameters: nodes/recorder_io.py (params/dcm_walking.yaml, section `recorder`).

Start-up: a volatile reliable message published before the recorder's reader has matched its
writer is lost. The bridge's start barrier counts the readers of /joint_states, so the recorder
subscribes /joint_states last: after every other reader has matched the writers that the contract
lists among startup_wait.nodes (a planner's /diagnostics of t = 0 was missing from one bag of
two on a loaded machine, before this).

/tf and /tf_static are not subscribed: tf2_msgs is not on the package index, so rclpy may have
no TFMessage. The recorder writes them itself, from the /joint_states and /ground_truth/odom of
the same stamp (dcm_walking/messages/tf.py), so every bag shows the robot walking in Foxglove
whether or not the live /tf exists. /walking/markers is made here too, from the recorded
/walking/measured and /walking/footsteps (dcm_walking/messages/markers.py): written into the bag and
published live.
"""
from __future__ import annotations

import os
import time

from dcm_walking import contract
from dcm_walking.bag import BagWriter
from dcm_walking.bag.cdr import make_cdr_normalizer
from visualization_msgs.msg import MarkerArray

from dcm_walking.messages import markers
from dcm_walking.messages.common import load_config, NS, deep_qos, pub, run_main
from dcm_walking.nodes.recorder_io import (GATE_TOPIC, MADE_HERE, NODE_NAME, TF_SOURCES,  # noqa: F401
                                          expected_writers, read_config)
from dcm_walking.messages.tf import TfFromStates, tf_message_cdr
from dcm_walking.robot.icub import IcubModel
from dcm_walking.ros import Node, get_message, spin, spin_once


class Recorder:
    def __init__(self):
        self.node = Node('recorder')
        bag_path, topics, flush, compression, depth, tf_period, robot_name, mk, wait = load_config(
            read_config, self.node)
        spec = contract.load()
        if os.path.exists(bag_path):
            raise ValueError('recorder: bag_path %s exists already; refusing to overwrite' % bag_path)
        self.writer = BagWriter(bag_path, flush_period_s=flush, compression=compression)
        self.counts = {}
        self.tf = self.markers = self.p_markers = None
        if '/tf' in topics:
            self.tf = TfFromStates(IcubModel(robot_name), int(round(tf_period * NS)))
        if markers.TOPIC in topics:
            self.markers = markers.MarkersFromTopics(mk)
            self.p_markers = pub(self.node, MarkerArray, markers.TOPIC)
        self._spec, self._depth, self._topics = spec, depth, topics
        self._subs = {}
        for t in topics:
            self.writer.add_topic(t, spec[t].type, spec[t].qos)
            if t not in MADE_HERE and t != GATE_TOPIC:
                self._subscribe(t)
        if '/tf_static' in topics:
            self.writer.write('/tf_static', tf_message_cdr(0, []), time.time_ns())
        # the gate topic itself is subscribed after the wait
        self._expected = {t: n for t, n in expected_writers(spec, topics, wait[0]).items() if t != GATE_TOPIC}
        self._wait_end = time.monotonic() + wait[1]
        self._gate_timer = None
        if GATE_TOPIC in topics and wait[1] > 0 and self._expected:
            self._gate_timer = self.node.create_timer(0.01, self._open_gate)
            self.node.get_logger().info('startup: waiting for the writers of %s (%s) before %s'
                                        % (', '.join(sorted(self._expected)), ', '.join(wait[0]), GATE_TOPIC))
        else:
            self._open_gate()

    def _subscribe(self, t):
        # the contract's reliability / durability (so the recorder matches every writer), but a
        # deep reader history: with the contract's depth (5 for /joint_states) a recorder that
        # falls behind for a few ticks on a loaded machine loses reliable samples
        spec = self._spec[t]
        self._subs[t] = self.node.create_subscription(
            get_message(spec.type), t, self._make_cb(t, spec.type), deep_qos(t, self._depth), raw=True)

    def _unmatched(self) -> dict:
        """{topic: (matched, expected)} of the readers that have not matched their writers yet."""
        out = {}
        for t, n in self._expected.items():
            got = self._subs[t].get_publisher_count()
            if got < n:
                out[t] = (got, n)
        return out

    def _open_gate(self):
        """Subscribe the gate topic once every other reader has matched its writers (or on timeout),
        so that the bridge's start barrier also means: the recorder loses nothing of tick 0."""
        if self._gate_timer is not None:
            missing = self._unmatched()
            if missing and time.monotonic() < self._wait_end:
                return
            self._gate_timer.cancel()
            self.node.destroy_timer(self._gate_timer)
            self._gate_timer = None
            if missing:
                self.node.get_logger().warn(
                    'startup: writers still unmatched after startup_wait.timeout_s (messages they '
                    'published before matching are not in the bag): %s'
                    % ', '.join('%s %d of %d' % (t, g, n) for t, (g, n) in sorted(missing.items())))
        if GATE_TOPIC in self._topics:
            self._subscribe(GATE_TOPIC)
        self.node.get_logger().info('recording %d topics to %s' % (len(self._topics), self.writer.path))

    def _tf_input(self, key, raw: bytes):
        data = self.tf.put(key, raw)
        if data is not None:
            self.writer.write('/tf', data, time.time_ns())
            self.counts['/tf'] = self.counts.get('/tf', 0) + 1

    def _markers_input(self, topic, raw: bytes):
        out = self.markers.put(topic, raw)
        if out is not None:
            self.writer.write(markers.TOPIC, out[1], time.time_ns())
            self.p_markers.publish(out[1])
            self.counts[markers.TOPIC] = self.counts.get(markers.TOPIC, 0) + 1

    def _make_cb(self, topic, type_name):
        write = self.writer.write
        # rmw_fastrtps may hand over 4 bytes per empty 8-byte sequence past the message's end
        # (e.g. JointState effort=[]); rosbags refuses those, so cut them (bag/cdr.py)
        normalize = make_cdr_normalizer(type_name)
        tf_key = TF_SOURCES.get(topic) if self.tf is not None else None
        to_markers = self.markers is not None and topic in markers.SOURCES

        def cb(data):
            data = normalize(bytes(data))
            write(topic, data, time.time_ns())
            if tf_key is not None:
                self._tf_input(tf_key, data)
            if to_markers:
                self._markers_input(topic, data)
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


def main(args=None):
    import sys
    sys.exit(run_main(Recorder, lambda r: r.run(), args))


if __name__ == '__main__':
    main()
