"""walk.py refuses non-finite or out-of-range command-line values with exit 2 and the reason,
before anything starts (a NaN speed used to run with status ok and do nothing)."""
import subprocess

import pytest

from helpers_graph import PY, WALK, graph_env


@pytest.mark.parametrize('args, reason', [
    (['--speed', 'nan'], "--speed: 'nan' is not finite"),
    (['--speed=-inf'], "--speed: '-inf' is not finite"),
    (['--speed', 'fast'], "--speed: 'fast' is not a number"),
    (['--speed', '5'], '--speed: 5 must be <= 2'),
    (['--yaw-rate', 'nan'], "--yaw-rate: 'nan' is not finite"),
    (['--duration', '0'], '--duration: 0 must be > 0'),
    (['--duration=-3'], '--duration: -3 must be > 0'),
    (['--start=-1'], '--start: -1 must be >= 0'),
    (['--wall-timeout', 'nan'], "--wall-timeout: 'nan' is not finite"),
    (['--rt-priority', '120'], "--rt-priority: '120' is not auto or an integer in 0-99"),
    (['--rt-priority', 'high'], "--rt-priority: 'high' is not auto or an integer in 0-99"),
    (['--cpu-dma-latency=-1'], "--cpu-dma-latency: '-1' is not auto, off or an integer number of microseconds"),
    (['--cpu-dma-latency', 'low'], "--cpu-dma-latency: 'low' is not auto, off or an integer"),
])
def test_bad_values_exit_2_with_the_reason(tmp_path, args, reason):
    p = subprocess.run([PY, WALK, '--out', str(tmp_path)] + args, env=graph_env(), capture_output=True,
                       text=True, timeout=60)
    assert p.returncode == 2, (p.returncode, p.stdout, p.stderr)
    assert reason in p.stderr, p.stderr
    assert list(tmp_path.iterdir()) == []        # nothing started, no run folder


def test_rt_priority_only_in_real_time_and_refused_where_not_allowed(monkeypatch, capsys):
    """--rt-priority: lockstep never asks for SCHED_FIFO; auto falls back to the normal scheduler
    with a note where this user may not; an explicit priority that is not allowed is an error
    (walk.py exits 2 with it) instead of a silent downgrade."""
    import sys
    from helpers_graph import ROOT
    sys.path.insert(0, ROOT)
    from dcm_walking.tools import supervisor, walk
    asked = []
    monkeypatch.setattr(supervisor, 'fifo_allowed', lambda p: asked.append(p) or False)
    assert walk.rt_priority('auto', realtime=False) == 0 and walk.rt_priority(70, False) == 0
    assert walk.rt_priority(0, realtime=True) == 0 and asked == []
    assert walk.rt_priority('auto', realtime=True) == 0 and asked == [50]
    assert 'normal scheduler' in capsys.readouterr().err
    with pytest.raises(ValueError, match='--rt-priority 70: SCHED_FIFO is not allowed'):
        walk.rt_priority(70, realtime=True)
    monkeypatch.setattr(supervisor, 'fifo_allowed', lambda p: True)
    assert walk.rt_priority('auto', True) == 50 and walk.rt_priority(70, True) == 70


def test_fifo_allowed_matches_what_the_kernel_grants(tmp_path):
    """supervisor.fifo_allowed tries SCHED_FIFO in a throwaway process: its answer is what a
    child gets (root here in CI: allowed; elsewhere whatever the limits say)."""
    import os
    import sys
    from helpers_graph import ROOT
    sys.path.insert(0, ROOT)
    from dcm_walking.tools import supervisor
    code = 'import os; os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(10)); print(os.sched_getscheduler(0))'
    p = subprocess.run([PY, '-c', code], capture_output=True, text=True)
    assert supervisor.fifo_allowed(10) == (p.returncode == 0)
    if p.returncode == 0:
        assert int(p.stdout) == os.SCHED_FIFO
        # Supervisor.start(rt_priority=...) sets it before exec, for every thread of the node
        probe = ('import os, threading; r = []; t = threading.Thread(target=lambda: r.append('
                 'os.sched_getscheduler(0))); t.start(); t.join(); print(os.sched_getscheduler(0), r[0], '
                 'os.sched_getparam(0).sched_priority)')
        sup = supervisor.Supervisor(env=dict(os.environ), log_dir=str(tmp_path))
        for prio, want in ((10, '%d %d 10' % (os.SCHED_FIFO, os.SCHED_FIFO)), (0, '0 0 0')):
            ch = sup.start('probe%d' % prio, [PY, '-c', probe], rt_priority=prio)
            assert ch.proc.wait(timeout=30) == 0
            ch.log_file.close()
            assert open(ch.log_path).read().strip() == want


def test_the_run_says_what_the_scenario_asks_and_when():
    """walk.py prints the scenario's timeline at the start: a short --duration walks only until
    duration - --stop-before-end, which the line shows (9 s: walking from 1 s, stop at 5 s)."""
    from dcm_walking.tools import scenario as sc
    assert (sc.describe(sc.straight(0.3, 0.0, 9.0, 1.0, 4.0))
            == 'scenario straight, 9.0 s: t=1.0 s 0.30 m/s; t=5.0 s stop')
    # no stop goal when the stop would come before the start: it walks to the end
    assert (sc.describe(sc.straight(0.2, -0.1, 3.0, 1.0, 4.0))
            == 'scenario straight, 3.0 s: t=1.0 s 0.20 m/s -0.10 rad/s')
    s = sc.parse({'name': 'mix', 'duration': 8.0,
                  'events': [{'t': 1.0, 'cmd_vel': {'vx': 0.1, 'vy': 0.05}},
                             {'t': 2.0, 'push': {'body': 'root_link', 'force': [0, 40, 0], 'duration': 0.2}}]})
    assert sc.describe(s) == 'scenario mix, 8.0 s: t=1.0 s 0.10 m/s +0.05 m/s lateral; 1 push from t=2.0 s'


def test_the_planner_runs_below_the_control_path_in_real_time():
    """With the control path on SCHED_FIFO P, the planner gets P - 10 (at least 1, and none when P
    is 1: never level with the loop it feeds); the recorder stays on the normal scheduler."""
    from dcm_walking.tools.supervisor import rt_priority_of
    assert [rt_priority_of(n, 50) for n in ('sim_bridge', 'dcm_controller', 'wbc', 'composed', 'controllers')] == [50] * 5
    assert rt_priority_of('planner', 50) == 40 and rt_priority_of('planner', 5) == 1
    assert rt_priority_of('planner', 1) == 0 and rt_priority_of('recorder', 50) == 0
    assert all(rt_priority_of(n, 0) == 0 for n in ('sim_bridge', 'planner', 'recorder'))


def test_composed_groups_name_their_processes_and_refuse_prefixes_of_held_nodes():
    from dcm_walking.tools.walk import build_parser, node_prefixes, process_names
    assert process_names(None) == ['recorder', 'planner', 'dcm_controller', 'wbc', 'sim_bridge']
    assert process_names('all') == ['recorder', 'composed']
    assert process_names('controllers') == ['recorder', 'planner', 'controllers', 'sim_bridge']
    assert build_parser().parse_args(['--composed']).composed == 'all'          # bare: as before
    assert build_parser().parse_args(['--composed', 'controllers']).composed == 'controllers'
    assert build_parser().parse_args([]).composed is None
    assert node_prefixes([('controllers', 'nice -n 5')], 'controllers') == {'controllers': ['nice', '-n', '5']}
    with pytest.raises(ValueError, match='with --composed controllers the processes are'):
        node_prefixes([('wbc', 'nice')], 'controllers')
    with pytest.raises(SystemExit):
        build_parser().parse_args(['--composed', 'bridge'])
