"""benchmark.py table1 / timing refuse bad arguments before starting any run; timing's tables."""
import os
import subprocess
import sys

import pytest

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..')


@pytest.mark.parametrize('cmd, args, msg', [
    ('table1', ['--grid', '0.3', '0.2'], '--grid must be positive and increasing'),
    ('table1', ['--speed-tolerance', '0'], '--speed-tolerance must be in (0, 1]'),
    ('table1', ['--speed-tolerance', '1.5'], '--speed-tolerance must be in (0, 1]'),
    ('table1', ['--distance', '-1'], '--distance and --resolution must be positive'),
    ('timing', ['--repeats', '0'], '--repeats must be in [1, 50]'),
    ('timing', ['--duration', '-1'], '--duration must be > 0'),
    ('timing', ['--speed', 'nan'], '--duration must be > 0 and --speed >= 0'),
    ('push', ['--params', '/nonexistent/overlay.yaml'], '--params: /nonexistent/overlay.yaml is not a file'),
    ('table1', ['--params', '/nonexistent/overlay.yaml'], '--params: /nonexistent/overlay.yaml is not a file'),
])
def test_bad_arguments_exit_2_before_any_run(tmp_path, cmd, args, msg):
    p = subprocess.run([sys.executable, os.path.join(ROOT, 'scripts', 'benchmark.py'), cmd,
                        '--out', str(tmp_path / 'out')] + args, capture_output=True, text=True, timeout=120)
    assert p.returncode == 2, (p.returncode, p.stderr)
    assert msg in p.stderr
    assert not (tmp_path / 'out').exists()


def test_timing_tables_give_medians_over_repeats_and_count_falls():
    import argparse
    sys.path.insert(0, ROOT)
    from dcm_walking.tools.benchmark_walk import timing_markdown

    def run(rt, rep, rtf, ik_median, fell=False, misses=0, delay=None, rms=0.04):
        return {'controller': 'instantaneous', 'mode': 'velocity', 'realtime': rt, 'repeat': rep, 'rtf': rtf,
                'fell': fell, 'sim_time_s': 20.0, 'graph_up_s': 4.0 + rep, 'stale_commands': misses,
                'deadline_misses': misses // 10, 'loop_delay_s': delay,
                'distance_m': 4.0, 'rms_dcm_m': rms,
                'compute_ms': {'wbc': {'ik': {'median': ik_median, 'p99': 2 * ik_median, 'max': 3 * ik_median},
                                       'cpu_per_tick': {'mean': 2.5}}}}
    rows = [run(False, 0, 0.8, 1.0), run(True, 0, 0.7, 9.0, misses=20, rms=0.035),
            run(False, 0, 0.9, 50.0, delay=0.0019, rms=0.035),
            run(False, 1, 0.6, 3.0), run(True, 1, 0.5, 9.0, fell=True, misses=40, rms=0.035),
            run(False, 1, 0.9, 50.0, delay=0.0021, rms=0.034),
            run(False, 2, 0.9, 2.0), run(True, 2, 0.6, 9.0, misses=200, rms=0.036),
            run(False, 2, 0.9, 50.0, delay=0.0020, rms=0.036)]
    md = timing_markdown(rows, argparse.Namespace(speed=0.3, duration=20.0, composed=False))
    assert 'medians over 3 repeats' in md
    assert '| instantaneous/velocity | wbc/ik | 2.000 | 4.000 | 6.000 | 20.0% |' in md
    line = [x for x in md.splitlines() if x.startswith('| instantaneous/velocity | 0.80')][0]
    cells = [c.strip() for c in line.split('|')[1:-1]]
    assert cells[2] == '5.0'                          # graph up: median of 4, 5, 6 s
    assert cells[5] == '0.60' and cells[8] == '1 of 3'
    assert cells[6] == cells[7] == '- / - / -'        # no control path (recorder, bridge) in these runs
    assert cells[9] == '2.0% (1.0-10.0%)'             # late commands of 2000 ticks: 20, 40, 200
    assert cells[10] == '0.2% (0.1-1.0%)'             # bridge overruns: 2, 4, 20
    # the lockstep runs at the real-time loop delay: not in the lockstep columns (the IK's 50 ms),
    # their own column, and the real-time RMS against both
    assert cells[13] == '2.00, 4.00, 0.0350' and cells[14] == '-12% / +0%'


@pytest.mark.parametrize('args', [['--n', '0'], ['--repeats', '0'], ['--period-ms', 'nan']])
def test_readers_refuses_bad_arguments(args):
    p = subprocess.run([sys.executable, os.path.join(ROOT, 'scripts', 'benchmark.py'), 'readers'] + args,
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 2, (p.returncode, p.stderr)
    assert 'must be' in p.stderr


def test_steal_time_is_read_from_proc_stat(tmp_path):
    """benchmark.py timing records the hypervisor's steal time over each walk (10 ms stalls on a
    busy host): the 8th value of /proc/stat's cpu line, in seconds."""
    import os
    from dcm_walking.tools.benchmark_walk import steal_s
    f = tmp_path / 'stat'
    f.write_text('cpu  304130 0 56435 560548 1419 0 626 371 0 0\ncpu0 1 2 3 4 5 6 7 8 0 0\n')
    assert steal_s(str(f)) == 371 / os.sysconf('SC_CLK_TCK')
    f.write_text('intr 1 2 3\n')
    assert steal_s(str(f)) is None
    assert steal_s(str(tmp_path / 'absent')) is None
    assert steal_s() is None or steal_s() >= 0.0
