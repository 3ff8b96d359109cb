"""The walk as ROS 2 sees it: a plain rclpy process (no dcm_walking import) in the run's domain
lists the five nodes and the contract's topics with their types and QoS, receives /joint_states
and /rosout, sets an eq. (7) gain through dcm_controller's parameter service (accepted), sets a
NaN gain (refused with a reason, old value kept), and the walk goes on to the end;
scripts/send_goal.py reaches the planner."""
import json
import math
import os
import subprocess

import pytest

from helpers_graph import PY, WALK, graph_env

from dcm_walking import contract
from dcm_walking.messages.tf import tf2_msgs_available
from dcm_walking.robot.icub import IcubModel

pytestmark = [pytest.mark.graph]

PEER = r'''
import json, math, sys, time
import rclpy
from rclpy.parameter import Parameter
from rcl_interfaces.srv import GetParameters, SetParameters
from rcl_interfaces.msg import Log
from sensor_msgs.msg import JointState

want_nodes = set(sys.argv[1].split(','))
rclpy.init()
node = rclpy.create_node('ros2_peer')
out = {}
t_end = time.monotonic() + 60
while time.monotonic() < t_end:
    rclpy.spin_once(node, timeout_sec=0.1)
    names = {n for n, ns in node.get_node_names_and_namespaces()}
    if want_nodes <= names:
        break
out['nodes'] = sorted(names)
time.sleep(1.0)
rclpy.spin_once(node, timeout_sec=0.1)
out['topics'] = {t: types for t, types in node.get_topic_names_and_types()}
q = {}
for t in ('/joint_states', '/walking/reference', '/clock'):
    q[t] = [dict(node=i.node_name, reliability=i.qos_profile.reliability.name,
                 durability=i.qos_profile.durability.name, depth=i.qos_profile.depth)
            for i in node.get_publishers_info_by_topic(t)]
out['qos'] = q
js, logs = [], []
node.create_subscription(JointState, '/joint_states', js.append, 10)
node.create_subscription(Log, '/rosout', logs.append, 100)
t_end = time.monotonic() + 30
while not js and time.monotonic() < t_end:
    rclpy.spin_once(node, timeout_sec=0.1)
out['joint_states'] = len(js)
out['joint_names'] = list(js[0].name) if js else []

def call(srv_type, name, req):
    cli = node.create_client(srv_type, name)
    assert cli.wait_for_service(timeout_sec=20), name
    fut = cli.call_async(req)
    rclpy.spin_until_future_complete(node, fut, timeout_sec=20)
    return fut.result()

def set_kp(values):
    req = SetParameters.Request()
    req.parameters = [Parameter('instantaneous.kp', Parameter.Type.DOUBLE_ARRAY, values).to_parameter_msg()]
    r = call(SetParameters, '/dcm_controller/set_parameters', req).results[0]
    return dict(successful=r.successful, reason=r.reason)

def get_kp():
    req = GetParameters.Request()
    req.names = ['instantaneous.kp']
    return list(call(GetParameters, '/dcm_controller/get_parameters', req).values[0].double_array_value)

out['kp_before'] = get_kp()
out['set_good'] = set_kp([1.25, 1.25])
out['kp_after_good'] = get_kp()
out['set_nan'] = set_kp([float('nan'), 1.2])
out['set_low'] = set_kp([0.5, 1.2])          # eq. (7) needs Kp > 1
out['kp_after_bad'] = get_kp()
n0 = len(js)
t_end = time.monotonic() + 20
while len(js) < n0 + 20 and time.monotonic() < t_end:
    rclpy.spin_once(node, timeout_sec=0.1)
out['joint_states_after'] = len(js) - n0
out['rosout_nodes'] = sorted({m.name for m in logs})
out['rosout_refusals'] = [m.msg for m in logs if 'refused' in m.msg]
print('RESULT ' + json.dumps(out), flush=True)
node.destroy_node()
rclpy.shutdown()
'''

SEND_GOAL = os.path.join(os.path.dirname(WALK), 'send_goal.py')
NODES = ('planner', 'dcm_controller', 'wbc', 'sim_bridge', 'recorder')


def test_plain_rclpy_client_sees_the_graph_and_tunes_a_gain(tmp_path):
    env = graph_env()
    # 60 s of sim time: the peer's checks and the goal take 5-12 s of wall time, and the lockstep
    # graph runs at 2-3x real time here since 2026-12-23 (a goal sent as late reached a 40 s run
    # after its end once, test_graph_goal_pose)
    walk = subprocess.Popen([PY, WALK, '--speed', '0.2', '--duration', '60', '--quiet',
                             '--out', str(tmp_path), '--name', 'run'],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        first = walk.stdout.readline()
        assert 'domain id' in first, first
        domain = int(first.split('domain id')[1].split()[0])
        peer_env = {k: v for k, v in env.items() if k != 'PYTHONPATH'}   # a plain rclpy client
        peer_env['ROS_DOMAIN_ID'] = str(domain)
        peer = subprocess.run([PY, '-c', PEER, ','.join(NODES)], env=peer_env, capture_output=True,
                              text=True, timeout=240)
        send = subprocess.run([PY, SEND_GOAL, '--domain', str(domain), '--vx', '0.25'], env=env,
                              capture_output=True, text=True, timeout=60)
        rest, _ = walk.communicate(timeout=400)
    finally:
        if walk.poll() is None:
            walk.kill()
    assert peer.returncode == 0, peer.stderr[-3000:]
    line = [x for x in peer.stdout.splitlines() if x.startswith('RESULT ')]
    assert line, peer.stdout[-2000:] + peer.stderr[-2000:]
    r = json.loads(line[0][len('RESULT '):])
    assert set(NODES) <= set(r['nodes'])
    for name, spec in contract.load().items():
        if name in ('/tf', '/tf_static') and not tf2_msgs_available():
            continue
        assert name in r['topics'], name
        assert spec.type in r['topics'][name], (name, r['topics'][name])
    for t, infos in r['qos'].items():
        want = contract.topic(t).qos
        assert infos, t
        for i in infos:
            assert i['reliability'].lower() == want.reliability, (t, i)
            assert i['durability'].lower() == want.durability, (t, i)
    assert r['joint_states'] >= 1
    names = r['joint_names']
    assert len(set(names)) == len(names) and {'l_knee', 'r_ankle_roll', 'torso_pitch'} <= set(names)
    assert set(names) <= set(IcubModel().joint_names)
    assert r['set_good'] == {'successful': True, 'reason': ''}
    assert r['kp_after_good'] == [1.25, 1.25]
    assert not r['set_nan']['successful'] and 'non-finite' in r['set_nan']['reason']
    assert not r['set_low']['successful'] and 'kp must be > 1' in r['set_low']['reason']
    assert r['kp_after_bad'] == [1.25, 1.25] and not any(math.isnan(x) for x in r['kp_after_bad'])
    assert r['joint_states_after'] >= 20         # the walk goes on
    assert 'dcm_controller' in r['rosout_nodes']      # nodes log to /rosout
    assert any('kp must be > 1' in m for m in r['rosout_refusals'])
    assert send.returncode == 0 and 'sent velocity goal vx=0.250' in send.stdout, send.stdout + send.stderr
    assert walk.returncode == 0, first + rest
    summary = json.load(open(os.path.join(tmp_path, 'run', 'summary.json')))
    assert summary['status'] == 'ok' and summary['fell'] is False, summary
