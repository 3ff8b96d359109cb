"""The DCM step adjustment through the live graph (issue 14, pushes): a backward push that topples
instantaneous/position without it is walked out with it (params/step_adjustment.yaml), and the
planner says it moved landings. Lockstep, realistic sensors, seed 0.

The push is benchmark.py push's cell "backward, start of single support": 80 N along world -x on
the pelvis for 0.2 s, 0.02 s after the first lift-off after 4 s in the 0.3 m/s walk (the right
foot; checked from the run's own bag). On 2026-12-24 this cell was walked out up to 60 N without
the step adjustment (`9818aa8`) and up to 100 N with it (`31679ed`; docs/results.md#pushes).
With the early touchdown of the push profile (touchdown_force) it still walks it out; with its
0.05 s reference ticks (2026-12-25) it walks it out with one step back, and with the step timing
added later that day too (its gait puts the first lift-off after 4 s at 4.19 s instead of 4.35 s).
The cell of before, predictive/velocity's lateral push at 60 N, sat on its boundary (60 N walked
on `31679ed`, 70 N fell) and fell with it after the MPC's exact solve (`0120c0e`).
"""
import json
import os

import numpy as np
import pytest

from helpers_graph import ROOT, run_walk

from dcm_walking.analysis.metrics import load_run

from dcm_walking.tools.benchmark_push import baseline_phases

pytestmark = [pytest.mark.graph]

T_PUSH = 4.21      #: [s] 0.02 s after the right lift-off at 4.19 s in this gait (4.35 s before the step timing of 2026-12-25)
SA_FILE = os.path.join(ROOT, 'params', 'step_adjustment.yaml')


def _push_walk(tmp_path, name, extra):
    scen = tmp_path / (name + '.yaml')
    scen.write_text(json.dumps({'name': name, 'duration': round(T_PUSH + 3.2, 2), 'events': [
        {'t': 1.0, 'cmd_vel': {'vx': 0.3}},
        {'t': T_PUSH, 'push': {'body': 'root_link', 'force': [-80.0, 0.0, 0.0], 'torque': [0.0, 0.0, 0.0],
                               'duration': 0.2}}]}))
    rc, w = run_walk(tmp_path, name, ['--controller', 'instantaneous', '--mode', 'position', '--seed', '0',
                                      '--scenario', str(scen)] + extra, timeout_s=300)
    assert rc == 0, (rc, w.stdout[-2000:], w.stderr[-3000:])
    return w


@pytest.mark.timeout(700)
def test_a_backward_push_that_topples_without_step_adjustment_is_walked_out_with_it(tmp_path):
    on = _push_walk(tmp_path, 'sa_on', ['--params', SA_FILE])
    s = on.summary()
    phases, foot = baseline_phases(str(tmp_path / 'sa_on'), 4.0)
    assert foot == 'right' and abs(phases['ss_start'] - T_PUSH) < 0.015, (foot, phases)   # the cell pushed
    why = json.dumps({k: s.get(k) for k in ('fell', 'fall_time_s', 'distance_m', 'steps_taken', 'step_adjustments')})
    assert s['status'] == 'ok' and s['fell'] is False, why
    assert s['step_adjustments'] >= 1, why
    assert s['steps_taken'] >= 10, why
    # ... and walks on: the pelvis (ground truth) ends ahead of where the push found it. The push
    # profile of 31679ed / 771f01f walked straight through (0.84 / 0.71 m in all); the one of
    # 2026-12-25 (0.05 s reference ticks, measured landing) stepped 12 cm back at 5.0-5.5 s and walked
    # on at 6 s: 0.20 m at the push, 0.32 m at 7.5 s; with its step timing (backward deadband, time
    # cut, late touchdown; the push 0.16 s earlier in its gait) 0.56 m at the push, 1.21 m at 7.4 s
    rd = load_run(str(tmp_path / 'sa_on' / 'bag'))
    x_push = float(np.interp(T_PUSH, rd.odom_t, rd.odom_p[:, 0]))
    assert rd.odom_p[-1, 0] - x_push > 0.08, (why, x_push, rd.odom_p[-1, 0])

    off = _push_walk(tmp_path, 'sa_off', [])
    s = off.summary()
    assert s['step_adjustments'] is None                       # off: the planner has no adjustment
    assert s['fell'] is True and s['fall_time_s'] > T_PUSH, json.dumps(
        {k: s.get(k) for k in ('fell', 'fall_time_s', 'distance_m')})
