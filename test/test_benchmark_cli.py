"""benchmark.py table1 refuses bad arguments before starting any trial."""
import os
import subprocess
import sys

import pytest

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..')


@pytest.mark.parametrize('args, msg', [
    (['--grid', '0.3', '0.2'], '--grid must be positive and increasing'),
    (['--speed-tolerance', '0'], '--speed-tolerance must be in (0, 1]'),
    (['--speed-tolerance', '1.5'], '--speed-tolerance must be in (0, 1]'),
    (['--distance', '-1'], '--distance and --resolution must be positive'),
])
def test_table1_bad_arguments_exit_2(tmp_path, args, msg):
    p = subprocess.run([sys.executable, os.path.join(ROOT, 'scripts', 'benchmark.py'), 'table1',
                        '--out', str(tmp_path / 'out')] + args, capture_output=True, text=True, timeout=120)
    assert p.returncode == 2, (p.returncode, p.stderr)
    assert msg in p.stderr
    assert not (tmp_path / 'out').exists()
