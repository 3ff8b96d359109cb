"""scripts/replay.py against a live subscriber: every message of the bag arrives, byte for byte,
in order, paced by the recorded times scaled by --rate; /clock too (best effort: in order, the
recorded stamps); Ctrl-C stops a --loop replay cleanly (exit 0, the count printed)."""
import os
import signal
import subprocess
import sys
import time

import pytest

from helpers_ros import subprocess_env

from dcm_walking import contract, ros
from dcm_walking.bag.writer import BagWriter

pytestmark = [pytest.mark.graph]

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
REPLAY = os.path.join(REPO, 'scripts', 'replay.py')
N, DT_NS = 40, 25_000_000      # 40 messages per topic, 25 ms apart: 0.975 s of bag

LISTEN = r'''
import sys, time
from dcm_walking import ros
n, timeout = int(sys.argv[1]), float(sys.argv[2])
ros.init(args=[])
node = ros.Node('replay_listener')
got = []
for t in ('/joint_states', '/clock'):
    node.create_subscription(ros.get_message({'/joint_states': 'sensor_msgs/msg/JointState',
                                                  '/clock': 'rosgraph_msgs/msg/Clock'}[t]), t,
                             lambda m, t=t: got.append((t, time.monotonic(), bytes(m).hex())),
                             ros.qos_from_contract(t), raw=True)
print('ready', flush=True)
end = time.monotonic() + timeout
while sum(1 for g in got if g[0] == '/joint_states') < n and time.monotonic() < end:
    ros.spin_once(node, timeout_sec=0.05)
for t, tr, h in got:
    print(t, '%.6f' % tr, h)
ros.shutdown()
'''


def _bag(path):
    JS, Clock = ros.get_message('sensor_msgs/msg/JointState'), ros.get_message('rosgraph_msgs/msg/Clock')
    w = BagWriter(path)
    w.add_topic('/joint_states', 'sensor_msgs/msg/JointState', contract.topic('/joint_states').qos)
    w.add_topic('/clock', 'rosgraph_msgs/msg/Clock', contract.topic('/clock').qos)
    js_data, t0 = [], 1_000_000_000
    for i in range(N):
        t = t0 + i * DT_NS
        m = JS()
        m.header.stamp.sec, m.header.stamp.nanosec = divmod(t, 1_000_000_000)
        m.name, m.position = ['a', 'b'], [0.001 * i, -0.002 * i]
        c = Clock()
        c.clock.sec, c.clock.nanosec = divmod(t, 1_000_000_000)
        data = ros.serialize(m)    # once: Fast CDR leaves padding bytes unset, so two calls differ
        w.write('/clock', ros.serialize(c), log_time_ns=t)
        w.write('/joint_states', data, log_time_ns=t)
        js_data.append(data.hex())
    w.close()
    return js_data


def _listener(env, timeout):
    p = subprocess.Popen([sys.executable, '-c', LISTEN, str(N), str(timeout)], env=env,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == 'ready', p.stderr.read()
    return p


def test_replay_republishes_every_message_with_its_timing(tmp_path):
    js_data = _bag(str(tmp_path / 'bag'))
    domain = ros.pick_domain_id()
    env = subprocess_env(domain)
    lis = _listener(env, 60)
    rate = 2.0
    r = subprocess.run([sys.executable, REPLAY, str(tmp_path / 'bag'), '--domain', str(domain), '--rate', str(rate),
                        '--start-delay', '5'],   # discovery takes seconds on a loaded machine
                       env=env, capture_output=True, text=True, timeout=120)
    out, err = lis.communicate(timeout=90)
    assert r.returncode == 0, r.stderr
    assert 'replayed %d messages' % (2 * N) in r.stdout
    rows = [line.split() for line in out.splitlines()]
    js = [(float(t), h) for topic, t, h in rows if topic == '/joint_states']
    clock = [h for topic, t, h in rows if topic == '/clock']
    assert [h for _, h in js] == js_data                     # all, in order, the recorded bytes
    assert len(clock) >= N - 3       # /clock is best effort, depth 1 (as ROS 2's): rare losses allowed
    stamps = [ros.deserialize(bytes.fromhex(h), 'rosgraph_msgs/msg/Clock').clock for h in clock]
    ns = [s.sec * 1_000_000_000 + s.nanosec for s in stamps]
    assert all(b > a for a, b in zip(ns, ns[1:]))            # in order, none twice
    assert all((t - 1_000_000_000) % DT_NS == 0 and 0 <= t - 1_000_000_000 < N * DT_NS for t in ns)
    span = js[-1][0] - js[0][0]
    expected = (N - 1) * DT_NS / 1e9 / rate                 # 0.49 s
    assert 0.8 * expected < span < 1.5 * expected, (span, expected)


def test_ctrl_c_stops_a_looping_replay_cleanly(tmp_path):
    _bag(str(tmp_path / 'bag'))
    env = subprocess_env(ros.pick_domain_id())
    p = subprocess.Popen([sys.executable, REPLAY, str(tmp_path / 'bag'), '--loop', '--start-delay', '0.2'],
                         env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    time.sleep(4.0)      # start-up, then more than one pass of the 0.975 s bag
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=30)
    assert p.returncode == 0, err
    n = int(out.split('replayed ')[1].split()[0])
    assert n > 2 * N, out
