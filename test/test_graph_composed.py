"""walk.py --composed: planner, dcm_controller, wbc and sim_bridge as four rclpy nodes in one
process on one executor (the recorder in its own), or (--composed controllers) dcm_controller and
wbc in one process. The same command gives the same metrics.json as the default graph of five
processes (lockstep), and a bad composed command line is refused.
"""
import json
import os
import subprocess

import pytest

from helpers_graph import PY, ROOT, graph_env, run_analyze, run_walk
from dcm_walking.nodes.composed import parse_groups

WALK_4S = ['--controller', 'instantaneous', '--mode', 'position', '--sensors', 'ideal', '--speed', '0.2',
           '--duration', '4', '--start', '0.5', '--stop-before-end', '1.0']


def test_parse_groups():
    g = parse_groups(['wbc', '--ros-args', '-p', 'a:=1', '--', 'sim_bridge', '--ros-args', '--params-file', 'f'])
    assert g == {'wbc': ['--ros-args', '-p', 'a:=1'], 'sim_bridge': ['--ros-args', '--params-file', 'f']}
    for bad, why in [([], 'no node'), (['recorder', '--ros-args', '--'], 'unknown node'),
                     (['wbc', '-p', 'a:=1'], 'needs its --ros-args'),
                     (['wbc', '--ros-args', '--', 'wbc', '--ros-args'], 'twice')]:
        with pytest.raises(ValueError, match=why):
            parse_groups(bad)


def test_composed_process_refuses_a_bad_command_line():
    p = subprocess.run([PY, '-m', 'dcm_walking.nodes.composed', 'recorder', '--ros-args', '--'],
                       env=graph_env(), capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert p.returncode == 2 and "unknown node 'recorder'" in p.stderr, p.stderr


def _metrics(w):
    p = run_analyze(w.run_dir, '--no-plots')
    assert p.returncode == 0, p.stdout + p.stderr
    with open(os.path.join(p.stdout.strip().splitlines()[-1], 'metrics.json')) as f:
        return json.load(f)


@pytest.mark.graph
@pytest.mark.parametrize('group,procs', [
    pytest.param('all', ['composed', 'recorder'], marks=pytest.mark.slow, id='all'),
    pytest.param('controllers', ['controllers', 'planner', 'recorder', 'sim_bridge'], id='controllers')])
def test_composed_walk_gives_the_metrics_of_five_processes(tmp_path, group, procs):
    rc1, sep = run_walk(tmp_path, 'separate', WALK_4S)
    rc2, comp = run_walk(tmp_path, 'composed', WALK_4S + ['--composed', group])
    assert rc1 == 0 and rc2 == 0, (sep.stderr[-2000:], comp.stderr[-2000:])
    s = comp.summary()
    assert s['exit_codes'] == {p: 0 for p in procs} and s['status'] == 'ok', s
    assert sorted(os.listdir(os.path.join(comp.run_dir, 'logs'))) == [p + '.log' for p in procs]
    a, b = _metrics(sep), _metrics(comp)
    diff = {k: (a.get(k), b.get(k)) for k in set(a) | set(b) if a.get(k) != b.get(k)}
    assert not diff, 'metrics differ between five processes and the composed graph: %s' % diff
    assert a['distance_m'] > 0.3 and a['fell'] is False
