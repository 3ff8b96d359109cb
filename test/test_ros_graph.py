"""Two processes over the DDS backend: contract QoS, intact delivery, latched late joiners,
and ROS-2-looking discovery data (rt/ names, dds_ types, typehash and enclave USER_DATA)."""
import json
import os
import subprocess
import sys
import time

import pytest

from helpers_ros import TEST_DIR, subprocess_env
from helpers_ros.peer import messages

from dcm_walking import contract, ros

pytestmark = [pytest.mark.graph, pytest.mark.skipif(ros.BACKEND != 'dds', reason='DDS backend only')]

PEER = os.path.join(TEST_DIR, 'helpers_ros', 'peer.py')
TOPICS = ['/joint_states', '/walking/cmd_vel', '/ft/l_foot/wrench', '/walking/com_command', '/tf']
LATCHED = ['/walking/reference', '/robot_description', '/tf_static']


def _peer(mode, topics, env, *extra):
    return subprocess.Popen([sys.executable, PEER, mode, '--topics', ','.join(topics), *extra],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _received(proc, timeout=30):
    out, err = proc.communicate(timeout=timeout)
    assert proc.returncode == 0, err
    lines = [json.loads(x) for x in out.splitlines() if x.startswith('{')]
    by_topic = {}
    for r in lines:
        by_topic.setdefault(r['topic'], []).append(bytes.fromhex(r['hex']))
    return by_topic


def _assert_intact(by_topic, topics, seed, count):
    for t in topics:
        want = [ros.serialize(m) for m in messages(t, seed, count)]
        got = by_topic.get(t, [])
        assert len(got) == count, f'{t}: got {len(got)} of {count}'
        for w, g in zip(want, got):
            # Cyclone pads the payload to a multiple of 4 bytes
            assert g[:len(w)] == w and set(g[len(w):]) <= {0} and len(g) - len(w) < 4, t
            assert ros.deserialize(g, contract.topic(t).type) == ros.deserialize(w, contract.topic(t).type)


def test_pub_sub_two_processes():
    env = subprocess_env(ros.pick_domain_id())
    sub = _peer('sub', TOPICS, env, '--count', '4', '--timeout', '20')
    assert sub.stdout.readline().strip() == 'ready'
    pub = _peer('pub', TOPICS, env, '--count', '4', '--seed', '7')
    by_topic = _received(sub)
    assert pub.wait(20) == 0, pub.stderr.read()
    _assert_intact(by_topic, TOPICS, '7', 4)
    # non-trivial content really went through
    traj = ros.deserialize(by_topic['/walking/com_command'][0], 'trajectory_msgs/msg/MultiDOFJointTrajectory')
    assert len(traj.points) == 3 and len(traj.points[0].transforms) == 3


def test_transient_local_late_joiner():
    env = subprocess_env(ros.pick_domain_id())
    pub = _peer('pub', LATCHED, env, '--latched', '--count', '2', '--seed', '3', '--hold', '15')
    try:
        assert pub.stdout.readline().strip() == 'published'
        time.sleep(0.3)
        sub = _peer('sub', LATCHED, env, '--count', '1', '--timeout', '10')
        by_topic = _received(sub)
    finally:
        pub.kill()
        pub.wait()
    # depth 1 (contract): the late joiner gets exactly the last sample of each topic
    for t in LATCHED:
        assert len(by_topic.get(t, [])) == 1, t
        last = ros.serialize(messages(t, '3', 2)[-1])
        assert by_topic[t][0][:len(last)] == last


def test_discovery_looks_like_ros2(monkeypatch):
    from dcm_walking.ros import graph
    from dcm_walking.ros._types import type_hash
    did = ros.pick_domain_id()
    env = subprocess_env(did)
    topics = ['/joint_states', '/tf_static']
    pub = _peer('pub', topics, env, '--latched', '--count', '1', '--hold', '15')
    try:
        assert pub.stdout.readline().strip() == 'published'
        monkeypatch.setenv('ROS_DOMAIN_ID', str(did))
        ros.init([])
        try:
            end = time.time() + 10
            while True:
                g = graph.discover(0.3)
                pubs = {p['topic']: p for p in g['publications']}
                if all('rt' + t in pubs for t in topics) or time.time() > end:
                    break
        finally:
            ros.shutdown()
    finally:
        pub.kill()
        pub.wait()
    for t in topics:
        p = pubs['rt' + t]
        tn = contract.topic(t).type
        pkg, _, name = tn.split('/')
        assert p['type'] == f'{pkg}::msg::dds_::{name}_'
        assert p['user_data'] == f'typehash={type_hash(tn)};' and p['user_data'].startswith('typehash=RIHS01_')
    assert 'TransientLocal' in pubs['rt/tf_static']['durability']
    remote = {pubs['rt/joint_states']['participant']}
    parts = {p['key']: p for p in g['participants']}
    assert remote <= set(parts)
    assert all(parts[k]['user_data'] == 'enclave=/;' for k in remote)


def test_matched_count_retries_when_a_match_arrives_mid_call():
    """cyclonedds-python's get_matched_* raises IndexError when the match count grows between its
    two C calls; the backend retries instead of crashing the node at start-up."""
    from dcm_walking.ros._dds import _matched_count
    calls = []

    def flaky():
        calls.append(1)
        if len(calls) < 3:
            raise IndexError('invalid index')
        return [11, 12, 13]
    assert _matched_count(flaky) == 3
    assert len(calls) == 3


SHUTDOWN_PROBE = r'''
import os, sys, time
from dcm_walking import ros
from dcm_walking.ros.msg import JointState
threads = lambda: len(os.listdir('/proc/self/task'))
base = threads()
ros.init(args=[])
node = ros.Node('probe')                      # held to the end, like a node object in run_main
pub = node.create_publisher(JointState, '/probe', 10)
sub = node.create_subscription(JointState, '/probe', lambda m: None, 10)
for _ in range(5):
    pub.publish(JointState())
    ros.spin_once(node, timeout_sec=0.05)
alive = threads()
ros.shutdown()
time.sleep(0.2)
print(base, alive, threads())
'''


@pytest.mark.skipif(not sys.platform.startswith('linux'), reason='counts threads in /proc')
@pytest.mark.parametrize('config', ['ours', 'user_cyclonedds_uri'])
def test_shutdown_stops_the_dds_threads_while_nodes_still_exist(config):
    """shutdown() deletes the participant in Cyclone even though node objects still hold its
    readers and writers: Cyclone's receive and housekeeping threads are joined before the
    interpreter finalizes (a thread still receiving at exit can SIGSEGV the process, cyclonedds
    issue 1937). With a user's CYCLONEDDS_URI there is no Domain object of ours whose deletion
    would do it."""
    from dcm_walking.ros._dds import LOOPBACK_XML
    env = subprocess_env(ros.pick_domain_id())
    if config == 'user_cyclonedds_uri':
        env['CYCLONEDDS_URI'] = LOOPBACK_XML.format(max_index=40)
    p = subprocess.run([sys.executable, '-c', SHUTDOWN_PROBE], env=env, capture_output=True, text=True,
                       timeout=60)
    assert p.returncode == 0, p.stderr
    base, alive, after = (int(x) for x in p.stdout.split())
    assert alive > base, (base, alive)      # Cyclone runs its threads while the node lives
    assert after == base, (base, alive, after)


def test_pick_domain_id_never_hands_out_a_domain_another_process_holds(tmp_path, monkeypatch):
    """Concurrent runs must not share a DDS domain: ids are reserved with a lock file, held until
    the process exits."""
    monkeypatch.setenv('DCM_WALKING_DOMAIN_LOCK_DIR', str(tmp_path))
    holder = subprocess.Popen([sys.executable, '-c', 'import sys, time\nfrom dcm_walking import ros\n'
                               'ids = [ros.pick_domain_id() for _ in range(190)]\n'
                               'print(" ".join(map(str, ids)), flush=True)\ntime.sleep(60)'],
                              env=dict(subprocess_env(1), DCM_WALKING_DOMAIN_LOCK_DIR=str(tmp_path)),
                              stdout=subprocess.PIPE, text=True)
    try:
        held = set(map(int, holder.stdout.readline().split()))
        assert len(held) == 190 and held <= set(range(1, 201))
        from dcm_walking.ros import _common
        monkeypatch.setattr(_common, '_held_domains', {})
        mine = {ros.pick_domain_id() for _ in range(10)}
        assert mine == set(range(1, 201)) - held            # the 10 ids nobody holds
        with pytest.raises(RuntimeError, match='no free ROS domain id'):
            ros.pick_domain_id()
        for f in _common._held_domains.values():
            f.close()
    finally:
        holder.kill()
        holder.wait()
    monkeypatch.setattr(_common, '_held_domains', {})
    assert len({ros.pick_domain_id() for _ in range(5)}) == 5    # the holder's ids are free again
