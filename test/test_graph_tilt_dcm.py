"""The step adjustment's tilt DCM through the live graph (issue 14, pushes; estimation/tilt_dcm.py):
a push cell that falls with the push profile's step adjustment when its DCM is the flat-sole
estimate is walked out when that DCM sees the stance sole's tilt (the profile as shipped).
Lockstep, realistic sensors.

The cell is benchmark.py push's "backward, mid single support" of predictive/position: 80 N along
world -x on the pelvis for 0.2 s at 4.48 s in the 0.3 m/s walk. On 2026-12-24 (`fb86e52`,
`benchmark.py push --step-adjustment on --at-forces 60 80 80`) it fell without the tilt DCM and
walked with it on seeds 0 and 1, one of the two cells that did so on both (docs/results.md#pushes).
Both runs keep that profile's 0.1 s reference ticks and reference landing at an early touchdown
(PROFILE_9162A1B): with the 0.05 s ticks and the measured landing of the shipped profile (2026-12-25)
this cell walks on seed 0 and falls on seed 1 with the tilt DCM, so it no longer isolates it. The
step timing added to the shipped profile later on 2026-12-25 (backward_deadband, max_time_cut,
hold_force) is set back to that profile's too.
"""
import json
import os

import pytest

from helpers_graph import ROOT, run_walk

pytestmark = [pytest.mark.graph, pytest.mark.slow]

T_PUSH = 4.48
SA_FILE = os.path.join(ROOT, 'params', 'step_adjustment.yaml')
PROFILE_9162A1B = """/**:
  ros__parameters:
    reference_period: 0.1
planner:
  ros__parameters:
    step_adjustment:
      touchdown_at_measured: false
      backward_deadband: 0.0
      max_time_cut: 0.0
      hold_force: 0.0
"""
TILT_OFF = """dcm_controller:
  ros__parameters:
    estimation:
      step_dcm_tilt:
        enabled: false
"""


def _push_walk(tmp_path, name, seed, extra):
    profile = tmp_path / 'profile_9162a1b.yaml'
    profile.write_text(PROFILE_9162A1B)
    extra = [str(profile)] + extra
    scen = tmp_path / (name + '.yaml')
    scen.write_text(json.dumps({'name': name, 'duration': round(T_PUSH + 3.2, 2), 'events': [
        {'t': 1.0, 'cmd_vel': {'vx': 0.3}},
        {'t': T_PUSH, 'push': {'body': 'root_link', 'force': [-80.0, 0.0, 0.0], 'torque': [0.0, 0.0, 0.0],
                               'duration': 0.2}}]}))
    rc, w = run_walk(tmp_path, name, ['--controller', 'predictive', '--mode', 'position', '--seed', str(seed),
                                      '--scenario', str(scen), '--params', SA_FILE] + extra, timeout_s=400)
    assert rc == 0, (rc, w.stdout[-2000:], w.stderr[-3000:])
    s = w.summary()
    return s, json.dumps({k: s.get(k) for k in ('fell', 'fall_time_s', 'distance_m', 'steps_taken',
                                                'step_adjustments')})


@pytest.mark.timeout(900)
@pytest.mark.parametrize('seed', [0, 1])
def test_a_push_that_topples_the_flat_step_dcm_is_walked_out_with_the_tilt_dcm(tmp_path, seed):
    s, why = _push_walk(tmp_path, 'tilt_on', seed, [])
    assert s['status'] == 'ok' and s['fell'] is False, why
    assert s['step_adjustments'] >= 1, why
    assert s['distance_m'] > 0.7 and s['steps_taken'] >= 12, why   # fb86e52: 0.83 / 0.98 m, 14 steps
    off = tmp_path / 'overlay_tilt_off.yaml'
    off.write_text(TILT_OFF)
    s, why = _push_walk(tmp_path, 'tilt_off', seed, [str(off)])
    assert s['fell'] is True and s['fall_time_s'] > T_PUSH, why    # fb86e52: at 5.85 / 5.78 s
