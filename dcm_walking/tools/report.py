"""Shared by the graph benchmarks (benchmark_walk.py, benchmark_push.py): the commit they ran
on, progress lines, and the JSON / Markdown results they leave in their output folder."""
from __future__ import annotations

import json
import os
import subprocess
import time

REPO = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..'))


def commit() -> str:
    """The short commit of the checkout the benchmark runs from ('unknown' outside git)."""
    try:
        return subprocess.check_output(['git', '-C', REPO, 'rev-parse', '--short', 'HEAD'],
                                       text=True, stderr=subprocess.DEVNULL).strip()
    except Exception:  # noqa: BLE001
        return 'unknown'


def log(msg: str) -> None:
    print('[%s] %s' % (time.strftime('%H:%M:%S'), msg), flush=True)


def save_json(out: str, name: str, results: dict) -> None:
    """Rewritten after every trial: an interrupted benchmark keeps what it measured."""
    with open(os.path.join(out, name), 'w') as f:
        json.dump(results, f, indent=1)


def finish(out: str, name: str, md: str) -> int:
    """Write OUT/NAME.md, print it and the path of OUT/NAME.json."""
    with open(os.path.join(out, name + '.md'), 'w') as f:
        f.write(md)
    print(md)
    print(os.path.join(out, name + '.json'))
    return 0


def run_walk(args: list, out: str, name: str):
    """scripts/walk.py ARGS --out OUT --name NAME --quiet as a subprocess: (exit code, its
    summary.json (empty if none), the last stderr line or None when it exited 0)."""
    import sys
    cmd = [sys.executable, os.path.join(REPO, 'scripts', 'walk.py')] + list(args) + \
        ['--out', out, '--name', name, '--quiet']
    p = subprocess.run(cmd, capture_output=True, text=True)
    try:
        with open(os.path.join(out, name, 'summary.json')) as f:
            s = json.load(f)
    except OSError:
        s = {}
    err = None if p.returncode == 0 else ((p.stderr.strip().splitlines() or [''])[-1])
    return p.returncode, s, err
