"""Two hosts: sim_bridge in one network namespace, every other node (and walk.py) in another,
joined by a veth pair; discovery and data over that link (UDPv4 only: no shared memory, no
loopback between the two), as when the controllers run on one machine and the robot on another.

(a) a lockstep walk across the two namespaces gives the same metrics.json as on one host;
(b) a real-time walk at 0.2 m/s across the two namespaces does not fall. Paced at half the wall
    clock (--realtime-factor 0.5): this 2-core machine cannot run the graph at full real time
    even on one host (docs/performance.md); what the test checks is the link's latency inside a
    paced loop.

Needs root and iproute2 (CI runs as root); skipped otherwise, with the reason.
"""
import json
import os
import shutil
import subprocess

import pytest

from helpers_graph import PY, ROOT, WALK, graph_env, run_analyze

pytestmark = [pytest.mark.graph, pytest.mark.slow]

WALK_4S = ['--controller', 'instantaneous', '--mode', 'position', '--sensors', 'ideal', '--speed', '0.2',
           '--duration', '4', '--start', '0.5', '--stop-before-end', '1.0']


def _ip(*args):
    return subprocess.run(['ip'] + list(args), capture_output=True, text=True)


@pytest.fixture(scope='module')
def hosts():
    """Two namespaces (controllers, robot) with 10.77.x.1/.2 on a veth pair; yields their names and
    a function returning the bytes received on the controllers' side of the link."""
    if os.geteuid() != 0 or shutil.which('ip') is None:
        pytest.skip('needs root and iproute2 (ip netns)')
    tag = '%d' % (os.getpid() % 100000)
    ctl, robot, va, vb = 'dwctl%s' % tag, 'dwrob%s' % tag, 'dwc%s' % tag, 'dwr%s' % tag
    net = '10.77.%d' % (os.getpid() % 250 + 1)
    steps = [('netns', 'add', ctl), ('netns', 'add', robot),
             ('link', 'add', va, 'type', 'veth', 'peer', 'name', vb),
             ('link', 'set', va, 'netns', ctl), ('link', 'set', vb, 'netns', robot),
             ('-n', ctl, 'addr', 'add', net + '.1/24', 'dev', va),
             ('-n', robot, 'addr', 'add', net + '.2/24', 'dev', vb),
             ('-n', ctl, 'link', 'set', va, 'up'), ('-n', robot, 'link', 'set', vb, 'up'),
             ('-n', ctl, 'link', 'set', 'lo', 'up'), ('-n', robot, 'link', 'set', 'lo', 'up')]
    try:
        for s in steps:
            r = _ip(*s)
            if r.returncode != 0:
                pytest.skip('ip %s failed: %s' % (' '.join(s), r.stderr.strip()))

        def rx_bytes():
            r = subprocess.run(['ip', 'netns', 'exec', ctl, 'cat', '/sys/class/net/%s/statistics/rx_bytes' % va],
                               capture_output=True, text=True, check=True)
            return int(r.stdout)
        yield ctl, robot, rx_bytes
    finally:
        _ip('netns', 'del', ctl)
        _ip('netns', 'del', robot)


def _env():
    env = graph_env()
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'SUBNET'     # discovery over the link (multicast)
    env['FASTDDS_BUILTIN_TRANSPORTS'] = 'UDPv4'         # no shared memory between the namespaces
    return env


def _walk(tmp_path, name, args, ns=None, robot_ns=None, timeout_s=300):
    argv = [PY, WALK, '--out', str(tmp_path), '--name', name, '--quiet'] + list(args)
    if robot_ns:
        argv += ['--node-prefix', 'sim_bridge', 'ip netns exec %s' % robot_ns]
    if ns:
        argv = ['ip', 'netns', 'exec', ns] + argv
    p = subprocess.run(argv, env=_env(), capture_output=True, text=True, timeout=timeout_s, cwd=ROOT)
    assert p.returncode == 0, (name, p.stdout[-2000:], p.stderr[-3000:])
    with open(os.path.join(str(tmp_path), name, 'summary.json')) as f:
        return json.load(f)


def _metrics(run_dir):
    p = run_analyze(run_dir, '--no-plots')
    assert p.returncode == 0, p.stdout + p.stderr
    with open(os.path.join(p.stdout.strip().splitlines()[-1], 'metrics.json')) as f:
        return f.read()


def test_lockstep_walk_across_two_hosts_gives_the_one_host_metrics(tmp_path, hosts):
    ctl, robot, rx_bytes = hosts
    one = _walk(tmp_path, 'one_host', WALK_4S)
    rx0 = rx_bytes()
    two = _walk(tmp_path, 'two_hosts', WALK_4S, ns=ctl, robot_ns=robot)
    rx = rx_bytes() - rx0
    # 400 ticks of /joint_states, wrenches, IMU, odometry (~3 kB a tick) came over the link
    assert rx > 1_000_000, 'only %d bytes over the veth link' % rx
    assert two['status'] == 'ok' and two['fell'] is False and two['missed_ticks'] == 0, two
    with open(os.path.join(str(tmp_path), 'two_hosts', 'command.json')) as f:
        assert json.load(f)['node_prefixes'] == {'sim_bridge': ['ip', 'netns', 'exec', robot]}
    a, b = _metrics(one['bag'].rsplit('/bag', 1)[0]), _metrics(two['bag'].rsplit('/bag', 1)[0])
    da, db = json.loads(a), json.loads(b)
    diff = {k: (da.get(k), db.get(k)) for k in set(da) | set(db) if da.get(k) != db.get(k)}
    assert not diff, 'metrics differ between one host and two: %s' % diff
    assert da['distance_m'] > 0.3


def test_realtime_walk_across_two_hosts_does_not_fall(tmp_path, hosts):
    """Real time (paced at --realtime-factor 0.3: this 2-core machine does not keep up with 1.0,
    docs/performance.md) with sim_bridge across the veth link: no fall, and the distance and
    DCM RMS within 10 % / 50 % of the same command in lockstep on one host (measured
    2026-12-16: 0.897 against 0.889 m, DCM RMS 0.0208 against 0.0176 m)."""
    ctl, robot, _ = hosts
    args = ['--controller', 'instantaneous', '--mode', 'position', '--speed', '0.2', '--duration', '10']
    ls = _walk(tmp_path, 'one_host_ls', args)
    s = _walk(tmp_path, 'two_hosts_rt', args + ['--realtime', '--realtime-factor', '0.3'],
              ns=ctl, robot_ns=robot)
    print('real time across two namespaces: rtf %.2f, deadline misses %s, distance %.3f m (lockstep '
          '%.3f), DCM RMS %.4f m (lockstep %.4f)' % (s['rtf'], s['deadline_misses'], s['distance_m'],
                                                    ls['distance_m'], s['rms_dcm_m'], ls['rms_dcm_m']))
    assert s['status'] == 'ok' and s['fell'] is False, s
    assert abs(s['distance_m'] - ls['distance_m']) < 0.1 * ls['distance_m']
    assert s['rms_dcm_m'] < 1.5 * ls['rms_dcm_m']
