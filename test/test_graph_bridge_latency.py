"""sim_bridge's sub-tick command timing on a real DDS graph (lockstep, ideal sensors): with
`command_latency_s` the command for t_k acts from the physics step that latency falls in, the
steps before hold the previous one (the same code path real time uses, with the arrival time in
place of the fixed latency). The bridge runs alone; this test answers every /joint_states(t_k)
with the standing posture, then from tick K on with both elbows moved.

- latency 0.009 s (ceil(4.5) = all 5 physics steps of the period held): the whole run is
  bitwise the run without latency whose move starts one tick later;
- latency 0.004 s (2 of 5 steps held): at K + 1 the elbows have moved less than without
  latency and more than with 0.009 s.
"""
import os

import numpy as np
import pytest

from helpers_graph import GRAPH_NODES, NodeProc, graph_env, ros_domain, set_stamp, spin_until, stamp_ns

from dcm_walking import ros

pytestmark = [pytest.mark.graph]

DT_NS = 10_000_000
K_MOVE = 5
K_END = 12
ELBOWS = ('l_elbow', 'r_elbow')


def run_bridge(tmp_dir, latency_s, k_move):
    """{k: joint positions} of one bridge run (the command moves the elbows from k_move on)."""
    from sensor_msgs.msg import JointState
    from dcm_walking.messages.common import pub, sub
    domain = ros.pick_domain_id()
    env = graph_env(domain)
    bridge = NodeProc('sim_bridge', GRAPH_NODES['sim_bridge'], env, os.path.join(tmp_dir, 'sim_bridge.log'),
                      overrides={'lockstep': True, 'sensors': 'ideal', 'startup_wait_subscribers': 1,
                                 'startup_wait_imu_subscribers': 0, 'startup_wait_diagnostics_subscribers': 0,
                                 'startup_wait_wrench_subscribers': 0, 'startup_wait_odom_subscribers': 0,
                                 'max_sim_time': K_END * DT_NS / 1e9,
                                 'lockstep_timeout_s': 5.0, 'command_latency_s': latency_s})
    js = {}
    try:
        with ros_domain(domain, 'bridge_latency_test') as r:
            node = r.Node('test_commander')
            p_cmd = pub(node, JointState, '/joint_command')
            first = {}

            def on_js(m):
                t = stamp_ns(m.header.stamp)
                k = t // DT_NS
                if k in js:
                    return
                js[k] = np.array(m.position)
                if not first:
                    first['names'], first['q'] = list(m.name), np.array(m.position)
                q = first['q'].copy()
                if k >= k_move:
                    for j in ELBOWS:
                        q[first['names'].index(j)] += 0.3
                c = JointState()
                set_stamp(c.header.stamp, t)
                c.name = first['names']
                c.position = [float(x) for x in q]
                p_cmd.publish(c)
            assert spin_until(node, lambda: p_cmd.get_subscription_count() >= 1, 60.0), bridge.log()[-2000:]
            sub(node, JointState, '/joint_states', on_js)
            assert spin_until(node, lambda: K_END in js, 120.0), bridge.log()[-3000:]
            node.destroy_node()
        assert bridge.interrupt(20) == 0, bridge.log()[-2000:]
    finally:
        bridge.close()
    return js, first['names']


def test_command_latency_holds_the_previous_command_for_the_steps_before_it(tmp_path):
    runs = {}
    for name, latency, k_move in (('none', 0.0, K_MOVE), ('next_tick', 0.0, K_MOVE + 1),
                                  ('4ms', 0.004, K_MOVE), ('9ms', 0.009, K_MOVE)):
        d = tmp_path / name
        d.mkdir()
        runs[name] = run_bridge(str(d), latency, k_move)
    names = runs['none'][1]
    js = {n: r[0] for n, r in runs.items()}
    for k in range(K_END + 1):       # all held for the whole period = the move one tick later
        np.testing.assert_array_equal(js['9ms'][k], js['next_tick'][k], err_msg='tick %d' % k)
    for k in range(K_MOVE + 1):      # before the move's first step: all the same
        np.testing.assert_array_equal(js['4ms'][k], js['none'][k], err_msg='tick %d' % k)
    i = names.index('l_elbow')
    moved = {n: js[n][K_MOVE + 1][i] - js['none'][K_MOVE][i] for n in ('none', '4ms', '9ms')}
    assert abs(moved['none']) > abs(moved['4ms']) > abs(moved['9ms']), moved
    assert abs(moved['none']) > 1e-3, moved
