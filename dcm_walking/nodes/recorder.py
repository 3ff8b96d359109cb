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
two on a loaded machine, before this). That is the reader's side only: a writer may not have
matched the reader yet, so the writers whose first message must be in the bag wait on their side
too (messages/common.py FirstWaitPublisher: /walking/com_command, /joint_command, /diagnostics).

/tf and /tf_static are not subscribed: tf2_msgs is not on the package index, so rclpy may have
no TFMessage. The recorder writes them itself, from the /joint_states and /ground_truth/odom of
the same stamp (dcm_walking/messages/tf.py), so every bag shows the robot walking in Foxglove
whether or not the live /tf exists. /walking/markers is made here too, from the recorded
/walking/measured and /walking/footsteps (dcm_walking/messages/markers.py): written into the bag and
published live.

Reading: the node is never spun. Every poll_period_s the recorder empties its readers in one batch
(ros.take_all) and writes the batch in order of arrival, each message with its middleware receive
time as the bag's log time (what rosbag2 records too). Through the executor, one callback per
message, the recorder cost as much CPU as a controller (docs/performance.md). So the node offers no
parameter services: its parameters are read-only for the life of the run anyway.
"""
from __future__ import annotations

import os
import time

from dcm_walking import contract
from dcm_walking.bag import BagWriter
from dcm_walking.bag.cdr import make_cdr_normalizer
from visualization_msgs.msg import MarkerArray

from dcm_walking.messages import markers
from dcm_walking.messages.common import load_config, NS, deep_qos, exit_process, pub, run_main
from dcm_walking.nodes.recorder_io import (GATE_TOPIC, MADE_HERE, NODE_NAME, TF_SOURCES,  # noqa: F401
                                          expected_writers, read_config)
from dcm_walking.messages.tf import TfFromStates, tf_message_cdr
from dcm_walking.robot.icub import IcubModel
from dcm_walking.ros import Node, get_message, ok, polled, take_all


class Recorder:
    def __init__(self):
        self.node = Node('recorder', start_parameter_services=False)
        (bag_path, topics, flush, compression, depth, self._poll_s, tf_period, robot_name, mk,
         wait) = load_config(read_config, self.node)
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
        self._subs, self._writers = {}, {}
        for t in topics:
            self.writer.add_topic(t, spec[t].type, spec[t].qos)
            if t not in MADE_HERE and t != GATE_TOPIC:
                self._subscribe(t)
        if '/tf_static' in topics:
            self.writer.write('/tf_static', tf_message_cdr(0, []), time.time_ns())
        # the gate topic itself is subscribed after the wait
        self._expected = {t: n for t, n in expected_writers(spec, topics, wait[0]).items() if t != GATE_TOPIC}
        self._wait_end = time.monotonic() + wait[1]
        self._gate_pending = False
        if GATE_TOPIC in topics and wait[1] > 0 and self._expected:
            self._gate_pending = True       # checked at every poll (run())
            self.node.get_logger().info('startup: waiting for the writers of %s (%s) before %s'
                                        % (', '.join(sorted(self._expected)), ', '.join(wait[0]), GATE_TOPIC))
        else:
            self._open_gate()

    def _subscribe(self, t):
        # the contract's reliability / durability (so the recorder matches every writer), but a
        # deep reader history: with the contract's depth (5 for /joint_states) a recorder that
        # falls behind for a few ticks on a loaded machine loses reliable samples
        spec = self._spec[t]
        self._writers[t] = self._make_writer(t, spec.type)
        self._subs[t] = self.node.create_subscription(   # taken by poll(), never by an executor
            get_message(spec.type), t, polled, deep_qos(t, self._depth), raw=True)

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
        if self._gate_pending:
            missing = self._unmatched()
            if missing and time.monotonic() < self._wait_end:
                return
            self._gate_pending = False
            if missing:
                self.node.get_logger().warn(
                    'startup: writers still unmatched after startup_wait.timeout_s (messages they '
                    'published before matching are not in the bag): %s'
                    % ', '.join('%s %d of %d' % (t, g, n) for t, (g, n) in sorted(missing.items())))
        if GATE_TOPIC in self._topics:
            self._subscribe(GATE_TOPIC)
        self.node.get_logger().info('recording %d topics to %s' % (len(self._topics), self.writer.path))

    def _tf_input(self, key, raw: bytes, t_log: int):
        data = self.tf.put(key, raw)
        if data is not None:
            self.writer.write('/tf', data, t_log)
            self.counts['/tf'] = self.counts.get('/tf', 0) + 1

    def _markers_input(self, topic, raw: bytes, t_log: int):
        out = self.markers.put(topic, raw)
        if out is not None:
            self.writer.write(markers.TOPIC, out[1], t_log)
            self.p_markers.publish(out[1])
            self.counts[markers.TOPIC] = self.counts.get(markers.TOPIC, 0) + 1

    def _make_writer(self, topic, type_name):
        """write(data, t_log): one received message into the bag (and into /tf, markers)."""
        write = self.writer.write
        # rmw_fastrtps may hand over 4 bytes per empty 8-byte sequence past the message's end
        # (e.g. JointState effort=[]); rosbags refuses those, so cut them (bag/cdr.py)
        normalize = make_cdr_normalizer(type_name)
        tf_key = TF_SOURCES.get(topic) if self.tf is not None else None
        to_markers = self.markers is not None and topic in markers.SOURCES

        def write_one(data, t_log: int):
            data = normalize(bytes(data))
            write(topic, data, t_log)
            if tf_key is not None:
                self._tf_input(tf_key, data, t_log)
            if to_markers:
                self._markers_input(topic, data, t_log)
            self.counts[topic] = self.counts.get(topic, 0) + 1
        return write_one

    def poll(self) -> int:
        """One batch: every message the readers hold, written in order of arrival (receive time;
        a topic's own order is kept on ties). Returns how many."""
        batch = []
        for t, s in self._subs.items():
            batch.extend((t_rx, t, data) for data, t_rx in take_all(s))
        batch.sort(key=lambda b: b[0])
        for t_rx, t, data in batch:
            self._writers[t](data, t_rx)
        return len(batch)

    def drain(self, max_s: float = 5.0, idle_polls: int = 3, gap_s: float = 0.02) -> None:
        """After a stop request: take what the middleware still holds (a recorder that fell
        behind on a loaded machine had hundreds of messages queued), until `idle_polls` empty
        polls `gap_s` apart in a row, or max_s."""
        t_end, idle = time.monotonic() + max_s, 0
        while idle < idle_polls and time.monotonic() < t_end:
            idle = 0 if self.poll() else idle + 1
            time.sleep(gap_s)

    def run(self):
        """Poll every poll_period_s until the stop request, then drain."""
        while ok():
            t0 = time.monotonic()
            if self._gate_pending:
                self._open_gate()
            self.poll()
            time.sleep(max(0.0, self._poll_s - (time.monotonic() - t0)))
        self.drain()

    def close(self):
        if not self.writer.closed:
            self.writer.close()
            self.node.get_logger().info('bag closed: %d messages' % sum(self.counts.values()))


def main(args=None):
    exit_process(run_main(Recorder, lambda r: r.run(), args))


if __name__ == '__main__':
    main()
