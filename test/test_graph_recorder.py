"""The recorder NODE as a process in a live two-process graph (a paced publisher peer -> recorder):
every published message is in the bag and reads back with rosbags and with mcap_ros2; SIGINT
finalizes the bag (footer, summary, metadata); after a SIGKILL N s into a recording,
dcm_walking.bag.recover gives back at least N - 1 s of CRC-checked messages.

(test_bag_crash.py covers the BagWriter library in a plain process; this file goes through the
node: DDS subscriptions with the contract QoS, raw CDR, its parameters and signal handling.)"""
import os
import signal
import time

import pytest

from helpers_graph import (GRAPH_NODES, NodeProc, PubPeer, bag_is_complete, graph_env,
                           mcap_ros2_count, message_index, read_bag, rosbags_counts, typestore)

from dcm_walking import ros

pytestmark = [pytest.mark.graph]

TOPICS = ['/joint_states', '/walking/cmd_vel', '/diagnostics']


def _recorder(tmp_path, env, topics, name='bag', wait_nodes=None):
    """A recorder of `topics`; without `wait_nodes` it records at once (no graph nodes here),
    with them it waits for their writers before it subscribes /joint_states (startup_wait)."""
    bag = str(tmp_path / name)
    ov = {'bag_path': bag, 'topics': '[%s]' % ','.join(topics), 'startup_wait.timeout_s': 0.0}
    if wait_nodes is not None:
        ov.update({'startup_wait.nodes': '[%s]' % ','.join(wait_nodes), 'startup_wait.timeout_s': 60.0})
    rec = NodeProc('recorder', GRAPH_NODES['recorder'], env, str(tmp_path / 'logs' / 'recorder.log'),
                   overrides=ov)
    if wait_nodes is None:
        assert rec.wait_log('recording %d topics' % len(topics), 30), rec.log()
    return rec, bag


def _teardown(rec, peer):
    if peer is not None:
        peer.stop()
    rec.close()


def test_expected_writers_from_the_contract():
    from dcm_walking import contract
    from dcm_walking.nodes.recorder_io import expected_writers
    spec = contract.load()
    got = expected_writers(spec, ['/diagnostics', '/joint_states', '/tf', '/walking/cmd_vel',
                                  '/walking/markers'], ['sim_bridge', 'planner', 'dcm_controller', 'wbc'])
    # /tf and /walking/markers are made by the recorder; /walking/cmd_vel comes from users
    assert got == {'/diagnostics': 4, '/joint_states': 1}, got
    assert expected_writers(spec, ['/diagnostics'], ['sim_bridge']) == {'/diagnostics': 1}


def test_recorder_subscribes_joint_states_only_after_the_other_writers_matched(tmp_path):
    """The bridge's start barrier counts /joint_states readers: a recorder that subscribes it
    before its /diagnostics reader matched a node's writer lost that node's tick-0 diagnostics."""
    count = 50
    topics = ['/joint_states', '/diagnostics']
    env = graph_env(ros.pick_domain_id())
    rec, bag = _recorder(tmp_path, env, topics, wait_nodes=['sim_bridge'])
    peer = None
    try:
        assert rec.wait_log('startup: waiting for the writers of /diagnostics', 30), rec.log()
        time.sleep(1.0)
        assert 'recording' not in rec.log(), rec.log()     # no /diagnostics writer yet: it waits
        # the peer publishes once both topics have a reader: /joint_states has one only after the
        # recorder matched the peer's /diagnostics writer
        peer = PubPeer(env, topics, count, 100.0)
        peer.wait_started()
        assert rec.wait_log('recording 2 topics', 30), rec.log()
        assert peer.wait_done(60) == count
        time.sleep(0.5)
        rc = rec.interrupt(15)
    finally:
        _teardown(rec, peer)
    assert rc == 0, rec.log()
    for t in topics:
        assert _indices(bag, t) == list(range(count)), t


def _indices(bag, topic):
    ts = typestore()
    return [message_index(t, typ, d, ts) for t, typ, _, d in read_bag(bag, topic)]


def test_recorder_records_every_message_and_finalizes_on_sigint(tmp_path):
    count, rate = 300, 200.0
    env = graph_env(ros.pick_domain_id())
    rec, bag = _recorder(tmp_path, env, TOPICS)
    peer = None
    try:
        peer = PubPeer(env, TOPICS, count, rate)
        peer.wait_started()
        assert peer.wait_done(60) == count
        time.sleep(0.5)                      # acked = in the recorder's reader; let it take them
        assert rec.alive(), rec.log()
        rc = rec.interrupt(15)
    finally:
        _teardown(rec, peer)
    assert rc == 0, rec.log()
    assert 'bag closed: %d messages' % (count * len(TOPICS)) in rec.log(), rec.log()
    # finalized: footer + summary + metadata.yaml, every chunk CRC checked
    rep = bag_is_complete(bag)
    assert rep.topics == {t: count for t in TOPICS}, rep
    # rosbags (metadata + deserialization) and mcap_ros2 (CRCs + decoding) agree with the peer
    assert rosbags_counts(bag) == {t: count for t in TOPICS}
    per_topic, summary_count = mcap_ros2_count(bag)
    assert per_topic == {t: count for t in TOPICS} and summary_count == count * len(TOPICS)
    # every message, once, in publication order
    for t in TOPICS:
        assert _indices(bag, t) == list(range(count)), t
    # the contract's offered QoS is recorded per topic
    from rosbags.interfaces import QosReliability
    from rosbags.rosbag2 import Reader
    with Reader(bag) as r:
        qos = {c.topic: c.ext.offered_qos_profiles[0] for c in r.connections}
        assert r.message_count == count * len(TOPICS)
    assert all(q.reliability == QosReliability.RELIABLE for q in qos.values())
    assert {t: q.depth for t, q in qos.items()} == {'/joint_states': 5, '/walking/cmd_vel': 10,
                                                    '/diagnostics': 10}


def test_recorder_sigkill_then_recover(tmp_path):
    from dcm_walking.bag import inspect, recover
    N, rate = 4.0, 100.0
    topic = '/joint_states'
    env = graph_env(ros.pick_domain_id())
    rec, bag = _recorder(tmp_path, env, [topic])
    peer = None
    try:
        peer = PubPeer(env, [topic], 0, rate)          # publishes until stopped
        t_start = peer.wait_started()
        time.sleep(max(0.0, N - (time.time_ns() - t_start) * 1e-9))
        t_kill = time.time_ns()
        rc = rec.kill()
    finally:
        if peer is not None:
            peer.stop()
        rec.close()
    assert rc == -signal.SIGKILL
    assert os.path.isfile(os.path.join(bag, 'metadata.yaml'))
    rep = inspect(bag)
    assert rep.truncated, 'a SIGKILLed recorder cannot have finalized its bag'
    assert rep.bad_chunks == 0, rep
    out = recover(bag)
    assert out.messages_recovered == rep.messages_recovered > 0
    rec_bag = out.out_path
    fixed = bag_is_complete(rec_bag)                  # the copy is finalized, chunk CRCs ok
    n = fixed.topics[topic]
    span = fixed.duration_s
    lost_tail = (t_kill - fixed.last_time_ns) * 1e-9
    print('recovered %d messages over %.2f s; %.2f s lost before the SIGKILL' % (n, span, lost_tail))
    assert span >= N - 1.0, fixed
    assert lost_tail <= 1.5, fixed
    # an intact prefix of the stream: 0, 1, 2, ... (none lost before the cut, none duplicated)
    assert _indices(rec_bag, topic) == list(range(n))
    assert n >= (N - 1.0) * rate * 0.9
    # readable by both third-party readers, CRCs validated
    assert rosbags_counts(rec_bag) == {topic: n}
    per_topic, summary_count = mcap_ros2_count(rec_bag)
    assert per_topic == {topic: n} and summary_count == n
