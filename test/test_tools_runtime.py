"""What walk.py and send_goal.py do around the graph: the stop order, and the Fast DDS profiles
(every process's participant, the tools' writers).

- Supervisor.stop: an entry of `order` that is a tuple is stopped together, the entries one after
  the other (the recorder last, after the others have exited);
- fast_acks_default: sets the tools' profile unless the user chose a profile file;
- the profile loads without a Fast DDS XML error, and a reliable writer then learns that its
  reader holds a message well before Fast DDS's default 3 s heartbeat (every walk's start
  waited for that heartbeat: 3 s);
- fast_discovery_default (ros.init): every process loads the graph's profile unless a profile
  file is set; both profiles announce the participant every 0.5 s, and a node started after its
  peer's first announcements matches it well before Fast DDS's default 3 s period;
- a node started from inside another checkout imports walk.py's (python -P).
"""
import os
import subprocess
import sys
import textwrap
import time
import xml.etree.ElementTree as ET

import pytest

from helpers_ros import subprocess_env

from dcm_walking import ros
from dcm_walking.ros._common import GRAPH_PROFILE, PROFILE_FILE_VARS, TOOLS_PROFILE
from dcm_walking.tools.supervisor import Supervisor

CHILD = textwrap.dedent('''
    import signal, sys, time
    def term(*_):
        with open(sys.argv[1], 'a') as f:
            f.write('%s term %.6f\\n' % (sys.argv[2], time.monotonic()))
        time.sleep(0.3)
        with open(sys.argv[1], 'a') as f:
            f.write('%s exit %.6f\\n' % (sys.argv[2], time.monotonic()))
        sys.exit(0)
    signal.signal(signal.SIGTERM, term)
    while True:
        time.sleep(0.01)
''')


def test_supervisor_stops_a_group_together_and_the_entries_in_order(tmp_path):
    log = str(tmp_path / 'events.txt')
    sup = Supervisor(env=dict(os.environ), log_dir=str(tmp_path / 'logs'))
    for n in ('bridge', 'a', 'b', 'c', 'recorder'):
        sup.start(n, [sys.executable, '-c', CHILD, log, n])
    import time
    time.sleep(1.0)                                      # every child has its handler
    codes = sup.stop(order=['bridge', ('a', 'b', 'c'), 'recorder'], timeout_s=3.0)
    assert codes == {n: 0 for n in ('bridge', 'a', 'b', 'c', 'recorder')}, codes
    ev = {}
    with open(log) as f:
        for line in f:
            n, what, t = line.split()
            ev[(n, what)] = float(t)
    group_terms = [ev[(n, 'term')] for n in 'abc']
    assert min(group_terms) >= ev[('bridge', 'exit')]            # after the bridge has exited
    assert max(group_terms) - min(group_terms) < 0.25            # together, not one by one (0.3 s each)
    assert ev[('recorder', 'term')] >= max(ev[(n, 'exit')] for n in 'abc')   # the recorder last


NS = {'f': 'http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles'}


def _period_s(elem):
    return int(elem.find('f:sec', NS).text) + int(elem.find('f:nanosec', NS).text) * 1e-9


@pytest.mark.parametrize('default, profile', [(ros.fast_acks_default, TOOLS_PROFILE),
                                              (ros.fast_discovery_default, GRAPH_PROFILE)])
def test_profile_defaults_keep_a_profile_file_already_set(default, profile):
    env = {}
    default(env)
    assert env == {PROFILE_FILE_VARS[0]: profile}
    for var in PROFILE_FILE_VARS:
        env = {var: '/home/me/my_profile.xml'}
        default(env)
        assert env == {var: '/home/me/my_profile.xml'}


def test_a_tool_keeps_its_profile_through_ros_init_and_replaces_an_inherited_graph_profile():
    env = {}
    ros.fast_acks_default(env)          # before init: the tools' profile holds the same participant
    ros.fast_discovery_default(env)     # what ros.init() does
    assert env == {PROFILE_FILE_VARS[0]: TOOLS_PROFILE}
    for var in PROFILE_FILE_VARS:       # started by a process that ran ros.init()
        env = {var: GRAPH_PROFILE}
        ros.fast_acks_default(env)
        assert env == {PROFILE_FILE_VARS[0]: TOOLS_PROFILE}


def test_tools_profile_is_a_default_writer_profile_with_a_short_heartbeat():
    writers = ET.parse(TOOLS_PROFILE).getroot().findall('f:profiles/f:data_writer', NS)
    assert len(writers) == 1 and writers[0].get('is_default_profile') == 'true'
    period = _period_s(writers[0].find('f:times/f:heartbeatPeriod', NS))
    assert 0 < period <= 0.05, period


def test_graph_and_tools_profiles_announce_the_participant_every_half_second():
    periods = []
    for path in (GRAPH_PROFILE, TOOLS_PROFILE):
        parts = ET.parse(path).getroot().findall('f:profiles/f:participant', NS)
        assert len(parts) == 1 and parts[0].get('is_default_profile') == 'true', path
        cfg = parts[0].find('f:rtps/f:builtin/f:discovery_config', NS)
        assert [c.tag.split('}')[1] for c in cfg] == ['leaseAnnouncement'], path   # nothing else
        periods.append(_period_s(cfg.find('f:leaseAnnouncement', NS)))
    assert periods == [0.5, 0.5]
    assert not ET.parse(GRAPH_PROFILE).getroot().findall('f:profiles/f:data_writer', NS)


SUB = textwrap.dedent('''
    import time
    from dcm_walking import ros
    from dcm_walking.messages.common import sub
    from geometry_msgs.msg import TwistStamped
    ros.init(args=[])
    n = ros.Node('ack_reader')
    sub(n, TwistStamped, '/walking/cmd_vel', lambda m: None)
    print('UP', flush=True)
    t = time.monotonic()
    while time.monotonic() - t < 30 and ros.ok():
        ros.spin_once(n, timeout_sec=0.05)
''')
#: a writer process up to its match with SUB's reader (t: its wait, from the node's creation);
#: PRE runs before ros.init()
WRITER = textwrap.dedent('''
    import os, time
    from dcm_walking import ros
    from dcm_walking.messages.common import pub
    from geometry_msgs.msg import TwistStamped
    PRE
    ros.init(args=[])
    n = ros.Node('test_writer')
    p = pub(n, TwistStamped, '/walking/cmd_vel')
    t = time.monotonic()
    while p.get_subscription_count() < 1 and time.monotonic() - t < 20:
        ros.spin_once(n, timeout_sec=0.01)
''')
LATE_WRITER = WRITER.replace('PRE', 'pass') + "print('MATCHED %.3f' % (time.monotonic() - t))\n"
PUB = WRITER.replace('PRE', 'ros.fast_acks_default(os.environ)') + textwrap.dedent('''
    time.sleep(0.3)
    out = []
    for _ in range(3):
        t = time.monotonic()
        p.publish(TwistStamped())
        out.append((ros.wait_acked(p, 5.0), time.monotonic() - t))
    print('ACKS', ' '.join('%s:%.3f' % o for o in out))
''')


def _env_without_profile() -> dict:
    """A peer's environment on a fresh domain, with no profile file set (as a user's shell)."""
    env = subprocess_env(ros.pick_domain_id())
    for var in PROFILE_FILE_VARS:
        env.pop(var, None)
    return env


def test_a_node_started_after_its_peers_first_announcements_matches_it_within_a_period():
    """The reader is up for 1 s (its initial announcements are over) before the writer starts.
    With Fast DDS's 3 s period the writer then matched it after 0.05-2.3 s here, depending on
    the phase of the reader's next announcement; with the graph's profile (ros.init) within
    0.5 s. Three trials, each must match within 1.5 s."""
    env = _env_without_profile()
    out = []
    for _ in range(3):
        reader = subprocess.Popen([sys.executable, '-u', '-c', SUB], env=env, stdout=subprocess.PIPE,
                                  stderr=subprocess.DEVNULL, text=True)
        try:
            assert reader.stdout.readline().strip() == 'UP'
            time.sleep(1.0)
            r = subprocess.run([sys.executable, '-c', LATE_WRITER], env=env, capture_output=True, text=True,
                               timeout=60)
        finally:
            reader.terminate()
            reader.wait(10)
        assert r.returncode == 0 and 'MATCHED' in r.stdout, r.stderr
        assert 'XMLPARSER' not in r.stderr and 'Error' not in r.stderr, r.stderr
        out.append(float(r.stdout.split('MATCHED')[1]))
    assert max(out) < 1.5, out


def test_tools_profile_loads_and_acknowledgements_come_before_the_default_heartbeat():
    env = _env_without_profile()
    reader = subprocess.Popen([sys.executable, '-c', SUB], env=env, stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL)
    try:
        r = subprocess.run([sys.executable, '-c', PUB], env=env, capture_output=True, text=True, timeout=60)
    finally:
        reader.terminate()
        reader.wait(10)
    assert r.returncode == 0, r.stderr
    assert 'XMLPARSER' not in r.stderr and 'Error' not in r.stderr, r.stderr
    acks = [a.split(':') for a in r.stdout.split('ACKS')[1].split()]
    assert all(ok == 'True' for ok, _ in acks), r.stdout
    # Fast DDS's default heartbeat (3 s) gave 2.5-3.0 s here; the profile's 20 ms gives ~0.02 s
    assert min(float(t) for _, t in acks) < 1.0, r.stdout


def test_nodes_import_walk_pys_checkout_not_one_in_the_current_directory(tmp_path):
    """python -m puts the current directory first on sys.path: a node started from inside
    another checkout would run that checkout's code. The node argv has -P, so the package on
    PYTHONPATH (walk.py's checkout) is the one imported."""
    from dcm_walking.tools.supervisor import python_node_argv
    shadow = tmp_path / 'dcm_walking'
    shadow.mkdir()
    (shadow / '__init__.py').write_text('raise SystemExit(3)\n')
    argv = python_node_argv('dcm_walking.paths', [], {})
    assert argv[:4] == [sys.executable, '-P', '-m', 'dcm_walking.paths']
    repo = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env = dict(os.environ, PYTHONPATH=repo)
    assert subprocess.run(argv, cwd=tmp_path, env=env).returncode == 0
    assert subprocess.run([a for a in argv if a != '-P'], cwd=tmp_path, env=env).returncode == 3


FORKED_MODULE = textwrap.dedent('''
    import os, signal, sys, time
    def main():
        print('argv %s FK_VAR %s' % (sys.argv, os.environ.get('FK_VAR')))
        what = sys.argv[1]
        if what == 'raise':
            raise RuntimeError('a bug in the node')
        if what == 'exit_text':
            sys.exit('a message for the log')
        if what == 'wait':
            signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
            while True:
                time.sleep(0.01)
        return int(what)
''')


def test_forked_children_run_the_module_main_with_their_env_argv_log_and_name(tmp_path, monkeypatch):
    """Supervisor(launch='fork'): a `python -P -m MODULE ARGS` child is forked (no new
    interpreter), gets the supervisor's env and `[MODULE] + ARGS` as argv, writes to its log,
    carries the node's name (PR_SET_NAME), exits with main()'s code (1 and the traceback on an
    exception) and stops on SIGTERM like an exec'd one. Other commands are still exec'd."""
    (tmp_path / 'fkmod.py').write_text(FORKED_MODULE)
    monkeypatch.syspath_prepend(str(tmp_path))
    sup = Supervisor(env=dict(os.environ, FK_VAR='x'), log_dir=str(tmp_path / 'logs'), launch='fork')
    mod = [sys.executable, '-P', '-m', 'fkmod']
    ok, bad, waiter = (sup.start('ok', mod + ['3']), sup.start('bad', mod + ['raise']),
                       sup.start('waiter', mod + ['wait']))
    text = sup.start('text', mod + ['exit_text'])
    execd = sup.start('execd', [sys.executable, '-c', 'import sys; sys.exit(4)'])
    assert ok.proc.wait(30) == 3 and bad.proc.wait(30) == 1 and execd.proc.wait(30) == 4
    assert text.proc.wait(30) == 1
    assert type(execd.proc) is subprocess.Popen and type(ok.proc) is not subprocess.Popen
    with open(ok.log_path) as f:
        assert f.read() == "argv ['fkmod', '3'] FK_VAR x\n"
    with open(bad.log_path) as f:
        log = f.read()
    assert 'RuntimeError: a bug in the node' in log and 'Traceback' in log, log
    with open(text.log_path) as f:
        assert f.read().endswith('a message for the log\n')
    with open('/proc/%d/comm' % waiter.proc.pid) as f:
        assert f.read().strip() == 'waiter'
    assert os.getsid(waiter.proc.pid) == waiter.proc.pid          # its own session
    time.sleep(0.3)                                               # its SIGTERM handler is in place
    codes = sup.stop(timeout_s=5.0)
    assert codes == {'ok': 3, 'bad': 1, 'waiter': 0, 'text': 1, 'execd': 4}, codes
