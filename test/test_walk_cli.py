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
])
def test_bad_values_exit_2_with_the_reason(tmp_path, args, reason):
    p = subprocess.run([PY, WALK, '--out', str(tmp_path)] + args, env=graph_env(), capture_output=True,
                       text=True, timeout=60)
    assert p.returncode == 2, (p.returncode, p.stdout, p.stderr)
    assert reason in p.stderr, p.stderr
    assert list(tmp_path.iterdir()) == []        # nothing started, no run folder
