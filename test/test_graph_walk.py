"""The orchestrator, scripts/walk.py, as a subprocess running the whole node graph in lockstep:

(a) a node process killed mid-run (the planner, SIGKILL): walk.py exits 1 naming the node, the
    other nodes are stopped and the bag is finalized;
(b) SIGINT to walk.py (Ctrl-C): exit 130, SIGTERM: exit 143; the graph stopped, every node exits
    0, the bag finalized;
(c) a short run writes summary.json (status, fall, distance, speed, tracking errors, node exit
    codes, ...) and scripts/analyze.py turns the run into metrics.json + compute.json (+ plots);
(d) determinism: the same short walking run (4 s, 0.2 m/s, instantaneous / position, ideal
    sensors) made twice gives an identical metrics.json (wall-clock figures are in compute.json).
"""
import json
import os
import signal
import time

import pytest

from helpers_graph import (WalkRun, bag_is_complete, mcap_ros2_count, node_pid, rosbags_counts,
                           run_analyze, run_walk, wait_bag_messages)


pytestmark = [pytest.mark.graph]

SHORT = ['--controller', 'instantaneous', '--mode', 'position', '--sensors', 'ideal']
WALK_4S = SHORT + ['--speed', '0.2', '--duration', '4', '--start', '0.5', '--stop-before-end', '1.0']
NODES = ['recorder', 'planner', 'dcm_controller', 'wbc', 'sim_bridge']


def _started(w: WalkRun, timeout_s=120.0, ticks=100):
    """Wait until the graph runs (the bag holds `ticks` /joint_states: sim time >= ticks/100 s)."""
    ok = wait_bag_messages(w.bag, '/joint_states', ticks, timeout_s, proc=w.proc)
    w.remember_children()
    assert ok, 'the graph did not start: rc=%s\n%s' % (w.proc.poll(), w.proc.stderr.read()
                                                      if w.proc.poll() is not None else '')


def _assert_bag_finalized(bag):
    rep = bag_is_complete(bag)
    counts = rosbags_counts(bag)
    per_topic, total = mcap_ros2_count(bag)
    assert counts == per_topic == {t: n for t, n in rep.topics.items() if n}
    assert total == sum(counts.values()) == rep.messages_recovered
    return rep


def test_killed_node_makes_walk_exit_1_naming_it(tmp_path):
    w = WalkRun(tmp_path, 'killed', SHORT + ['--speed', '0.2', '--duration', '30'])
    try:
        _started(w)
        pid = node_pid(w.proc.pid, 'dcm_walking.nodes.planner')
        t_kill = time.monotonic()
        os.kill(pid, signal.SIGKILL)
        rc = w.wait(120)
        t_exit = time.monotonic() - t_kill
    finally:
        w.cleanup()
    assert rc == 1, (rc, w.stdout[-2000:], w.stderr[-3000:])
    assert 'node planner died with exit code -9' in w.stderr, w.stderr
    print('walk.py exited %.1f s after the SIGKILL' % t_exit)
    assert t_exit < 30
    s = w.summary()
    assert s['status'].startswith('failed: node planner died'), s['status']
    assert s['exit_codes']['planner'] == -signal.SIGKILL
    assert s['exit_codes']['recorder'] == 0, s['exit_codes']   # stopped with SIGINT: finalized
    assert all(c is not None for c in s['exit_codes'].values()), s['exit_codes']
    rep = _assert_bag_finalized(w.bag)
    assert rep.topics['/joint_states'] >= 100


@pytest.mark.parametrize('sig, code', [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_stop_signal_to_walk_exits_128_plus_signal_with_a_finalized_bag(tmp_path, sig, code):
    w = WalkRun(tmp_path, 'interrupted', SHORT + ['--speed', '0.2', '--duration', '30'])
    try:
        _started(w)
        w.proc.send_signal(sig)
        rc = w.wait(120)
    finally:
        w.cleanup()
    assert rc == code, (rc, w.stdout[-2000:], w.stderr[-3000:])
    s = w.summary()
    assert s['status'] == 'interrupted'
    assert s['exit_codes'] == {n: 0 for n in NODES}, s['exit_codes']
    assert s['truncated'] is False
    rep = _assert_bag_finalized(w.bag)
    assert rep.topics['/joint_states'] >= 100
    assert w.stdout.strip().splitlines()[-1] == w.run_dir


@pytest.fixture(scope='module')
def walk_runs(tmp_path_factory):
    """The same 4 s walking run twice: the first with the nodes forked from walk.py (the
    default), the second with `--launch exec` (each node its own interpreter), started as a
    shell script's background job is (SIGINT ignored, inherited by the exec'd nodes unless they
    re-arm it). The determinism test below compares the two: forked and exec'd nodes compute
    the same numbers."""
    out = tmp_path_factory.mktemp('walks')
    runs = []
    for name, bg, launch in (('first', False, []), ('second', True, ['--launch', 'exec'])):
        rc, w = run_walk(out, name, WALK_4S + launch, timeout_s=300, ignore_sigint=bg)
        assert rc == 0, (rc, w.stdout[-2000:], w.stderr[-3000:])
        runs.append(w)
    return runs


SUMMARY_FIELDS = {'status', 'controller', 'mode', 'scenario', 'duration_s', 'wall_time_s', 'exit_codes',
                  'bag', 'truncated', 'sim_time_s', 'fell', 'fall_time_s', 'distance_m', 'mean_speed_mps',
                  'steps_taken', 'rms_dcm_m', 'rms_com_m', 'rms_zmp_m', 'max_foot_position_error_m',
                  'missed_ticks', 'rejected_commands', 'compute_ms', 'rtf'}


@pytest.fixture(scope='module')
def analyses(walk_runs):
    """scripts/analyze.py on both runs: the first with its plots (the default), the second
    metrics only; {run name: (CompletedProcess, analysis folder)}."""
    out = {}
    for w, extra in zip(walk_runs, ([], ['--no-plots'])):
        p = run_analyze(w.run_dir, *extra)
        out[w.name] = (p, os.path.join(w.run_dir, 'analysis'))
    return out


def test_summary_and_analyze(walk_runs, analyses):
    w = walk_runs[0]
    s = w.summary()
    assert SUMMARY_FIELDS <= set(s), SUMMARY_FIELDS - set(s)
    assert s['status'] == 'ok' and s['exit_codes'] == {n: 0 for n in NODES}
    assert (s['controller'], s['mode'], s['sensors']) == ('instantaneous', 'position', 'ideal')
    assert s['fell'] is False and s['fall_time_s'] is None
    assert s['truncated'] is False and s['missed_ticks'] == 0
    assert abs(s['sim_time_s'] - 4.0) < 1e-9
    assert 0.1 < s['distance_m'] < 0.8, s['distance_m']      # 2.5 s of a 0.2 m/s goal
    assert s['mean_speed_mps'] > 0.05
    for k in ('rms_dcm_m', 'rms_com_m', 'rms_zmp_m'):
        assert s[k] is not None and 0 <= s[k] < 0.2, (k, s[k])
    assert {'sim_bridge', 'wbc', 'dcm_controller', 'planner'} <= set(s['compute_ms'])
    rep = _assert_bag_finalized(w.bag)
    # the run ends on its last tick, complete: state and every controller output of t = 4.0 s
    for topic in ('/joint_states', '/ground_truth/odom', '/walking/measured', '/walking/com_command',
                  '/joint_command'):
        assert rep.topics[topic] == 401, (topic, rep.topics[topic])
    # /tf and /tf_static written by the recorder from the states (tf2_msgs is not on the index)
    assert rep.topics['/tf'] == 201 and rep.topics['/tf_static'] == 1, rep.topics
    from rosbags.rosbag2 import Reader
    from helpers_graph import typestore
    with Reader(w.bag) as r:
        conns = [c for c in r.connections if c.topic in ('/tf', '/ground_truth/odom')]
        last = {}
        for c, _t, raw in r.messages(connections=conns):
            last[c.topic] = typestore().deserialize_cdr(raw, c.msgtype)
    tf = {x.child_frame_id: x for x in last['/tf'].transforms}
    assert {'root_link', 'l_sole', 'r_sole', 'chest'} <= set(tf), sorted(tf)
    odom = last['/ground_truth/odom']
    assert (tf['root_link'].header.stamp.sec, tf['root_link'].header.stamp.nanosec) == (4, 0)
    assert abs(tf['root_link'].transform.translation.x - odom.pose.pose.position.x) < 1e-12
    assert tf['l_sole'].transform.translation.z < 0.01      # standing on the floor
    # analyze.py: metrics.json (the same numbers as the summary), compute.json, plots
    p, out = analyses[w.name]
    assert p.returncode == 0, p.stdout + p.stderr
    assert p.stdout.strip().splitlines()[-1] == out
    with open(os.path.join(out, 'metrics.json')) as f:
        m = json.load(f)
    with open(os.path.join(out, 'compute.json')) as f:
        c = json.load(f)
    for k in ('fell', 'distance_m', 'mean_speed_mps', 'rms_dcm_m', 'rms_com_m', 'rms_zmp_m',
              'steps_taken', 'missed_ticks', 'sim_time_s'):
        assert m[k] == s[k], (k, m[k], s[k])
    assert 'compute_ms' not in m and not any(k.startswith('wall') for k in m)
    assert c == s['compute_ms']
    for png in ('dcm.png', 'com.png', 'zmp.png', 'left_foot.png', 'topdown.png'):
        assert os.path.getsize(os.path.join(out, png)) > 1000, png


def test_two_identical_lockstep_runs_give_identical_metrics(walk_runs, analyses):
    texts = []
    for w in walk_runs:
        p, out = analyses[w.name]
        assert p.returncode == 0, p.stdout + p.stderr
        with open(os.path.join(out, 'metrics.json')) as f:
            texts.append(f.read())
    a, b = (json.loads(t) for t in texts)
    # exactly: the planner's heading hold once took in whatever IMU samples had arrived when a
    # replan ran, and about one run in five differed in the last digits (planner_tick._take_headings)
    diff = {k: (a.get(k), b.get(k)) for k in set(a) | set(b) if a.get(k) != b.get(k)}
    assert not diff, 'metrics.json differs between two identical lockstep runs: %s' % diff
    assert a['distance_m'] > 0.1 and a['fell'] is False     # a real walk, not an empty bag
    # the background-job run stopped its nodes as cleanly (SIGINT, not SIGKILL after 1.5 s)
    s2 = walk_runs[1].summary()
    assert s2['exit_codes'] == {n: 0 for n in NODES} and s2['truncated'] is False, s2['exit_codes']


def test_every_nodes_status_of_tick_0_is_in_both_bags(walk_runs):
    """Each node's first /diagnostics status (tick 0) waits until the recorder's reader has matched
    its writer (FirstWaitPublisher; the bridge in its start barrier): a reader that matched a
    writer does not mean the writer matched the reader (one bag of a .ci/run lacked the planner's)."""
    from dcm_walking.bag.reader import open_reader
    for w in walk_runs:
        first = {}
        with open_reader(w.bag) as r:
            for _topic, _type, _t, m in r.messages(['/diagnostics']):
                for st in m.status:
                    t = m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
                    first[st.name] = min(t, first.get(st.name, t))
        assert first == {n: 0 for n in ('sim_bridge', 'planner', 'dcm_controller', 'wbc')}, (w.name, first)


def test_markers_in_the_walk_bag_match_the_measured_paths_and_decode_in_foxglove(walk_runs):
    """/walking/markers, written by the recorder every 0.5 s of sim time: its measured DCM path
    is the /walking/measured DCM on the 20 ms grid, its footprints are the /walking/footsteps of
    the plan; and Foxglove's own readers (test/js) decode it from the same bag."""
    import glob
    import shutil
    import subprocess
    from pathlib import Path
    import numpy as np
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore
    from dcm_walking import contract
    w = walk_runs[0]
    measured, arrays, steps = {}, [], None
    names = contract.reference_joint_names('/walking/measured')
    with AnyReader([Path(w.bag)], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as r:
        for c, _, raw in r.messages(connections=[c for c in r.connections if c.topic in (
                '/walking/markers', '/walking/measured', '/walking/footsteps')]):
            m = r.deserialize(raw, c.msgtype)
            if c.topic == '/walking/measured':
                t = m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
                v = m.points[0].transforms[names.index('dcm')].translation
                measured[t] = (v.x, v.y)
            elif c.topic == '/walking/footsteps':
                steps = m
            else:
                arrays.append(m)
    assert 7 <= len(arrays) <= 9, len(arrays)          # 4 s of sim time, one per 0.5 s
    last = {(mk.ns, mk.id): mk for mk in arrays[-1].markers}
    assert set(last) == {('footsteps', 0), ('footsteps', 1), ('dcm', 0), ('dcm', 1), ('zmp', 0),
                         ('zmp', 1), ('com', 0), ('com', 1)}
    t_last = arrays[-1].markers[0].header.stamp.sec * 10**9 + arrays[-1].markers[0].header.stamp.nanosec
    grid = [t for t in sorted(measured) if t % 20_000_000 == 0 and t <= t_last][-len(last[('dcm', 1)].points):]
    got = np.array([[p.x, p.y] for p in last[('dcm', 1)].points])
    np.testing.assert_allclose(got, [measured[t] for t in grid], atol=1e-12)
    n_left = sum(1 for p in steps.poses if p.header.frame_id == 'l_sole')
    assert len(last[('footsteps', 0)].points) == 8 * n_left   # 4 segments of 2 points each
    # Foxglove's decoding path
    js_dir = os.path.join(os.path.dirname(__file__), 'js')
    if shutil.which('node') is None or not os.path.isdir(os.path.join(js_dir, 'node_modules', '@mcap')):
        pytest.skip('node or test/js/node_modules missing: Foxglove decoder part not run')
    mcap = glob.glob(os.path.join(w.bag, '*.mcap'))[0]
    p = subprocess.run(['node', 'read_bag.mjs', mcap], cwd=js_dir, capture_output=True, text=True,
                       timeout=120)
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)['topics']['/walking/markers']
    assert d['type'] == 'visualization_msgs/msg/MarkerArray' and d['count'] == len(arrays)
    first = d['first']['markers']
    assert [(x['ns'], x['id'], x['type']) for x in first] == [
        (mk.ns, mk.id, mk.type) for mk in arrays[0].markers]
    assert first[2]['header']['frame_id'] == 'odom'
