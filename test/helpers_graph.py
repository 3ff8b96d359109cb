"""Shared helpers of the graph-level tests (test_contract.py, test_graph_*.py); not a test module.

- node processes: `NodeProc` starts one dcm_walking node (`python -m MODULE --ros-args ...`) on a
  given ROS domain, with its log in a file, and stops it by its own pid;
- the test process as a graph participant: `ros_domain(domain)` (init / shutdown, environment
  restored), `spin_until`;
- bags: `bag_is_complete` / `read_bag` / `rosbags_counts` / `mcap_ros2_count`;
- walk.py runs: `run_walk` (a subprocess, outputs under a tmp folder), `children_of` (the node
  processes walk.py started, from /proc), `wait_bag_messages`.

Run as a script it is a paced publisher peer (see `pub_main`):
    python helpers_graph.py pub --topics /joint_states,/walking/cmd_vel --count 300 --rate 200
"""
from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
for _p in (ROOT, HERE):
    if _p not in sys.path:
        sys.path.insert(0, _p)

PARAMS = os.path.join(ROOT, 'params', 'dcm_walking.yaml')
VARIANTS_DIR = os.path.join(ROOT, 'params', 'variants')
WALK = os.path.join(ROOT, 'scripts', 'walk.py')
ANALYZE = os.path.join(ROOT, 'scripts', 'analyze.py')
PY = sys.executable
NS = 1_000_000_000

#: node name -> module, as the orchestrator starts them
GRAPH_NODES = {'recorder': 'dcm_walking.nodes.recorder', 'planner': 'dcm_walking.nodes.planner',
               'dcm_controller': 'dcm_walking.nodes.dcm_controller', 'wbc': 'dcm_walking.nodes.wbc',
               'sim_bridge': 'sim_bridge.node'}


# ------------------------------------------------------------------------------ environment
def graph_env(domain_id: int | None = None) -> dict:
    """Environment of a node / peer / walk.py process: rclpy, discovery on this host only,
    repo and test dir importable."""
    env = dict(os.environ)
    if domain_id is not None:
        env['ROS_DOMAIN_ID'] = str(domain_id)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env['PYTHONPATH'] = os.pathsep.join([ROOT, HERE] + ([env['PYTHONPATH']] if env.get('PYTHONPATH') else []))
    env['PYTHONUNBUFFERED'] = '1'
    return env


@contextlib.contextmanager
def ros_domain(domain_id: int, name: str = 'graph_test'):
    """The test process joins ROS domain `domain_id` (discovery on this host) for the block."""
    from dcm_walking import ros
    saved = {k: os.environ.get(k) for k in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE')}
    os.environ['ROS_DOMAIN_ID'] = str(domain_id)
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    ros.init([name])
    try:
        yield ros
    finally:
        try:
            ros.shutdown()
        finally:
            for k, v in saved.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v


def spin_until(node, predicate, timeout_s: float, slice_s: float = 0.05) -> bool:
    from dcm_walking import ros
    end = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > end:
            return False
        ros.spin_once(node, timeout_sec=slice_s)
    return True


def set_stamp(stamp, t_ns: int):
    stamp.sec, stamp.nanosec = int(t_ns // NS), int(t_ns % NS)


def stamp_ns(stamp) -> int:
    return int(stamp.sec) * NS + int(stamp.nanosec)


# ------------------------------------------------------------------------------ node processes
def node_argv(module: str, params_files, overrides: dict) -> list:
    import importlib
    from dcm_walking.tools.supervisor import python_node_argv
    return python_node_argv(module, list(params_files), overrides,
                            target=importlib.import_module(module).NODE_NAME)


class NodeProc:
    """One node process (its own session), log in `log_path`; stopped by its pid only."""

    def __init__(self, name: str, module: str, env: dict, log_path: str, params_files=(PARAMS,),
                 overrides: dict | None = None):
        self.name = name
        self.log_path = log_path
        self.argv = node_argv(module, params_files, overrides or {})
        os.makedirs(os.path.dirname(log_path), exist_ok=True)
        self._log = open(log_path, 'wb')
        self.proc = subprocess.Popen(self.argv, env=env, stdout=self._log, stderr=subprocess.STDOUT,
                                     stdin=subprocess.DEVNULL, start_new_session=True, cwd=ROOT)

    @property
    def pid(self) -> int:
        return self.proc.pid

    def log(self) -> str:
        try:
            with open(self.log_path, 'rb') as f:
                return f.read().decode('utf-8', 'replace')
        except OSError:
            return ''

    def wait_log(self, text: str, timeout_s: float) -> bool:
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            if text in self.log():
                return True
            if self.proc.poll() is not None:
                return text in self.log()
            time.sleep(0.05)
        return False

    def alive(self) -> bool:
        return self.proc.poll() is None

    def signal(self, sig) -> None:
        if self.proc.poll() is None:
            self.proc.send_signal(sig)

    def interrupt(self, timeout_s: float = 15.0) -> int:
        """SIGINT (as the orchestrator stops a node), wait for the exit; its return code."""
        self.signal(signal.SIGINT)
        try:
            return self.proc.wait(timeout_s)
        finally:
            self.close()

    def kill(self) -> int:
        self.signal(signal.SIGKILL)
        rc = self.proc.wait(15)
        self.close()
        return rc

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(15)
        if not self._log.closed:
            self._log.close()


# ------------------------------------------------------------------------------ bags
def typestore():
    from rosbags.typesys import Stores, get_typestore
    return get_typestore(Stores.ROS2_JAZZY)


def read_bag(path, topics=None) -> list:
    """[(topic, type, log_time_ns, cdr)] of the intact messages, file order."""
    from dcm_walking.bag import read_messages
    return list(read_messages(path, topics))


def mcap_file(bag_dir) -> str:
    from dcm_walking.bag import mcap_files
    files = mcap_files(bag_dir)
    assert len(files) == 1, files
    return files[0]


def rosbags_counts(bag_dir) -> dict:
    """{topic: count} read with rosbags' rosbag2 Reader (metadata + every message deserialized)."""
    from rosbags.rosbag2 import Reader
    ts = typestore()
    counts = {}
    with Reader(bag_dir) as r:
        total = r.message_count
        for c, _t, raw in r.messages():
            ts.deserialize_cdr(raw, c.msgtype)
            counts[c.topic] = counts.get(c.topic, 0) + 1
    assert sum(counts.values()) == total, (counts, total)
    return counts


def mcap_ros2_count(bag_dir) -> tuple:
    """(decoded message count per topic, MCAP summary statistics message_count) with mcap_ros2,
    CRCs validated; the summary must be present (finalized file)."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    counts = {}
    with open(mcap_file(bag_dir), 'rb') as f:
        rd = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
        summary = rd.get_summary()
        for _schema, channel, _message, _decoded in rd.iter_decoded_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
    assert summary is not None and summary.statistics is not None, 'no MCAP summary: not finalized'
    return counts, summary.statistics.message_count


def bag_is_complete(bag_dir) -> 'object':
    """Assert the bag was finalized (footer, metadata, every chunk CRC ok); its inspect report."""
    from dcm_walking.bag import inspect
    assert os.path.isfile(os.path.join(bag_dir, 'metadata.yaml')), 'no metadata.yaml in %s' % bag_dir
    rep = inspect(bag_dir)
    assert not rep.truncated, 'bag %s not finalized: %s' % (bag_dir, rep)
    assert rep.bad_chunks == 0, rep
    assert rep.metadata_state != 'recording', rep.metadata_state
    return rep


def wait_bag_messages(bag_dir, topic: str, n: int, timeout_s: float, proc=None) -> bool:
    """Poll a bag being recorded (chunks are flushed every flush_period_s) until it holds at
    least n messages of `topic`."""
    from dcm_walking.bag import inspect
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if proc is not None and proc.poll() is not None:
            return False
        try:
            if inspect(bag_dir).topics.get(topic, 0) >= n:
                return True
        except (FileNotFoundError, OSError, ValueError):
            pass
        time.sleep(0.25)
    return False


# ------------------------------------------------------------------------------ walk.py
def children_of(pid: int) -> dict:
    """{child pid: cmdline} of the direct children of `pid` (from /proc)."""
    out = {}
    for d in os.listdir('/proc'):
        if not d.isdigit():
            continue
        try:
            with open('/proc/%s/stat' % d) as f:
                stat = f.read()
            ppid = int(stat.rsplit(')', 1)[1].split()[1])
            if ppid != pid:
                continue
            with open('/proc/%s/cmdline' % d, 'rb') as f:
                out[int(d)] = f.read().replace(b'\0', b' ').decode('utf-8', 'replace')
        except (OSError, IndexError, ValueError):
            continue
    return out


def node_pid(walk_pid: int, module: str, timeout_s: float = 30.0) -> int:
    """The pid of walk.py's child that runs `module`: exec'd, `-m MODULE` in its command line;
    forked (walk.py --launch fork, the default), its process name is the node's (PR_SET_NAME)."""
    name = {m: n for n, m in GRAPH_NODES.items()}[module]
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        for pid, cmd in children_of(walk_pid).items():
            try:
                with open('/proc/%d/comm' % pid) as f:
                    comm = f.read().strip()
            except OSError:
                comm = ''
            if (' -m %s ' % module) in cmd or comm == name[:15]:
                return pid
        time.sleep(0.1)
    raise AssertionError('no child process running %s under walk.py (pid %d)' % (module, walk_pid))


class WalkRun:
    """scripts/walk.py as a subprocess; outputs in out_dir/name."""

    def __init__(self, out_dir, name, args, env=None, ignore_sigint=False):
        """ignore_sigint: start walk.py with SIGINT ignored, as a shell script's background job
        (`walk.py ... &`) is."""
        self.out_dir, self.name = str(out_dir), name
        self.run_dir = os.path.join(self.out_dir, name)
        self.argv = [PY, WALK, '--out', self.out_dir, '--name', name, '--quiet'] + list(args)
        pre = (lambda: signal.signal(signal.SIGINT, signal.SIG_IGN)) if ignore_sigint else None
        self.proc = subprocess.Popen(self.argv, env=env or graph_env(), stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, stdin=subprocess.DEVNULL, text=True,
                                     cwd=ROOT, preexec_fn=pre)
        self._children = {}
        self.stdout = self.stderr = None

    @property
    def bag(self) -> str:
        return os.path.join(self.run_dir, 'bag')

    def remember_children(self):
        self._children.update(children_of(self.proc.pid))
        return self._children

    def wait(self, timeout_s: float) -> int:
        try:
            self.stdout, self.stderr = self.proc.communicate(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            self.cleanup()
            raise AssertionError('walk.py did not end within %.0f s' % timeout_s)
        return self.proc.returncode

    def summary(self) -> dict:
        with open(os.path.join(self.run_dir, 'summary.json')) as f:
            return json.load(f)

    def cleanup(self):
        """Stop walk.py (SIGINT, then SIGKILL) and any node process it left behind (by pid)."""
        if self.proc.poll() is None:
            self.remember_children()
            self.proc.send_signal(signal.SIGINT)
            try:
                self.stdout, self.stderr = self.proc.communicate(timeout=20)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.stdout, self.stderr = self.proc.communicate(timeout=20)
        for pid, cmd in self._children.items():
            try:
                with open('/proc/%d/cmdline' % pid, 'rb') as f:
                    still = f.read().replace(b'\0', b' ').decode('utf-8', 'replace') == cmd
            except OSError:
                still = False
            if still:
                try:
                    os.kill(pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass


def run_walk(out_dir, name, args, timeout_s: float = 240.0, ignore_sigint=False):
    """Run walk.py to its end; (returncode, WalkRun)."""
    w = WalkRun(out_dir, name, args, ignore_sigint=ignore_sigint)
    try:
        rc = w.wait(timeout_s)
    finally:
        w.cleanup()
    return rc, w


def run_analyze(run_dir, *extra, timeout_s: float = 120.0) -> subprocess.CompletedProcess:
    return subprocess.run([PY, ANALYZE, run_dir, *extra], env=graph_env(), capture_output=True,
                          text=True, timeout=timeout_s, cwd=ROOT)


# ------------------------------------------------------------------------------ publisher peer
def _counted_message(topic: str, k: int):
    """Message number k on a contract topic; k is recoverable from it (see `message_index`)."""
    from dcm_walking import contract
    from dcm_walking.ros import get_message
    t = contract.topic(topic).type
    m = get_message(t)()
    if t == 'sensor_msgs/msg/JointState':
        set_stamp(m.header.stamp, k * 10_000_000)
        m.name = ['l_knee', 'r_knee']
        m.position = [float(k), -float(k)]
        m.velocity = [0.5, 0.25]
        m.effort = [1.0, 2.0]
    elif t == 'geometry_msgs/msg/TwistStamped':
        set_stamp(m.header.stamp, k * 10_000_000)
        m.header.frame_id = 'base_unicycle'
        m.twist.linear.x = float(k)
    elif t == 'diagnostic_msgs/msg/DiagnosticArray':
        from dcm_walking.messages.common import diag_msg
        m = diag_msg('peer', k * 10_000_000, 'running', 0, [('k', k)])
    else:
        raise ValueError('no counted message for %s' % t)
    return m


def message_index(topic: str, typ: str, cdr: bytes, ts=None) -> int:
    ts = ts or typestore()
    m = ts.deserialize_cdr(cdr, typ)
    if typ == 'sensor_msgs/msg/JointState':
        return int(m.position[0])
    if typ == 'geometry_msgs/msg/TwistStamped':
        return int(m.twist.linear.x)
    if typ == 'diagnostic_msgs/msg/DiagnosticArray':
        return int({kv.key: kv.value for kv in m.status[0].values}['k'])
    raise ValueError(typ)


def pub_main(argv=None) -> int:
    """Paced publisher: waits until every topic has a matched subscriber, prints
    'started <time_ns>', publishes message k = 0, 1, ... on each topic every 1/rate s (count
    messages, or until SIGINT/SIGTERM if count is 0), waits for the acknowledgments, prints
    'done <n per topic> acked' (or 'done <n> stopped' after a signal)."""
    import argparse
    from dcm_walking import contract, ros
    ap = argparse.ArgumentParser()
    ap.add_argument('mode', choices=['pub'])
    ap.add_argument('--topics', required=True)
    ap.add_argument('--count', type=int, default=100)
    ap.add_argument('--rate', type=float, default=100.0)
    ap.add_argument('--timeout', type=float, default=30.0)
    a = ap.parse_args(argv)
    topics = a.topics.split(',')
    stop = []
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    signal.signal(signal.SIGINT, lambda *_: stop.append(1))
    ros.init(['peer_pub'])
    node = ros.Node('peer_pub')
    pubs = {t: node.create_publisher(ros.get_message(contract.topic(t).type), t,
                                     ros.qos_from_contract(t)) for t in topics}
    end = time.monotonic() + a.timeout
    while any(p.get_subscription_count() == 0 for p in pubs.values()):
        if time.monotonic() > end or stop:
            print('no subscriber', file=sys.stderr, flush=True)
            return 1
        time.sleep(0.01)
    for t in topics:            # warm up (imports) so that the first messages are not late
        _counted_message(t, 0)
    time.sleep(0.3)             # let the readers match the writers too
    print('started %d' % time.time_ns(), flush=True)
    k = 0
    period = 1.0 / a.rate
    t_next = time.monotonic()
    while not stop and (a.count == 0 or k < a.count):
        for t, p in pubs.items():
            p.publish(_counted_message(t, k))
        k += 1
        # paced, never a catch-up burst: a burst longer than the contract's keep-last depth may
        # legitimately lose samples in any reader
        t_next = max(t_next + period, time.monotonic())
        d = t_next - time.monotonic()
        if d > 0:
            time.sleep(d)
    if stop:   # stopped by a signal (count 0): the reader may be gone, do not wait for acks
        print('done %d stopped' % k, flush=True)
        ok = True
    else:
        ok = all(ros.wait_acked(p, 10.0) for p in pubs.values())
        print('done %d %s' % (k, 'acked' if ok else 'NOT-ACKED'), flush=True)
    node.destroy_node()
    ros.shutdown()
    return 0 if ok else 3


class PubPeer:
    """The publisher peer as a subprocess."""

    def __init__(self, env, topics, count: int, rate: float):
        self.proc = subprocess.Popen([PY, os.path.abspath(__file__), 'pub', '--topics', ','.join(topics),
                                      '--count', str(count), '--rate', str(rate)],
                                     env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                     start_new_session=True, cwd=ROOT)

    def wait_started(self, timeout_s: float = 30.0) -> int:
        line = self.proc.stdout.readline()
        assert line.startswith('started'), (line, self.proc.stderr.read() if self.proc.poll() is not None else '')
        return int(line.split()[1])

    def wait_done(self, timeout_s: float = 60.0) -> int:
        out, err = self.proc.communicate(timeout=timeout_s)
        assert self.proc.returncode == 0, (out, err)
        done = [x for x in out.splitlines() if x.startswith('done')]
        assert done and done[0].endswith('acked') and 'NOT' not in done[0], (out, err)
        return int(done[0].split()[1])

    def stop(self):
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                return self.proc.communicate(timeout=20)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                return self.proc.communicate(timeout=20)
        return None


if __name__ == '__main__':
    sys.exit(pub_main())
