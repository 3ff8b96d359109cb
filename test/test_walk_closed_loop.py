"""Closed loop through the real multi-process node graph (issue 7): iCub walks in all four
architectures of the paper, and turns.

Each run is `scripts/walk.py` as a subprocess (sim_bridge, planner, dcm_controller, wbc and
recorder as separate rclpy processes), lockstep, with the default `realistic` sensor
profile (F/T noise and bias, 12-bit encoders with finite-difference velocities, IMU noise;
seeded, so deterministic). The bag of every run is analysed with the same code as
`scripts/analyze.py`.

Bounds, from measurements (docs/results.md "Closed-loop tests"):
- distance >= 0.8 m with 6 s of 0.2 m/s goal (the plan's first 0.6 s is double support);
- DCM RMS error < 3 cm, the issue's bound. Measured on these walks: 2.26 / 2.65 / 2.21 /
  2.88 cm (instantaneous/position, instantaneous/velocity, predictive/position,
  predictive/velocity; lockstep, so the same on every run of a commit). The worst is 4 % under
  the bound. At 0.2 m/s the plan is below zmp_com.k_zmp_speed_range, so eq. (13) runs with
  slow_walking_k_zmp 1.0. The fast K_zmp 1.5 gives 3.0-4.0 cm here: a 10-50 Hz ripple. The runs
  that fell within 10 s had 6-12 cm. A late fall is caught by the `fell` check.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
WALK = os.path.join(REPO, 'scripts', 'walk.py')

pytestmark = [pytest.mark.graph]

DCM_RMS_BOUND = 0.030  # [m] (see the module docstring)


def _walk(tmp_path, name, *args, timeout=600):
    cmd = [sys.executable, WALK, '--out', str(tmp_path), '--name', name, '--quiet'] + list(args)
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, cwd=REPO)
    assert p.returncode == 0, 'walk.py failed (%d):\n%s\n%s' % (p.returncode, p.stdout[-3000:], p.stderr[-3000:])
    with open(os.path.join(str(tmp_path), name, 'summary.json')) as f:
        return json.load(f)


@pytest.mark.parametrize('controller,mode', [('instantaneous', 'position'), ('instantaneous', 'velocity'),
                                             ('predictive', 'position'), ('predictive', 'velocity')])
def test_walks_straight_at_0_2(tmp_path, controller, mode):
    s = _walk(tmp_path, 'walk', '--controller', controller, '--mode', mode, '--speed', '0.2',
              '--start', '0.5', '--duration', '7.0', '--stop-before-end', '0.5')
    assert s['status'] == 'ok'
    assert s['fell'] is False, 'fell at %s s' % s.get('fall_time_s')
    assert s['distance_m'] >= 0.8, s['distance_m']
    assert s['truncated'] is False
    assert s['rms_dcm_m'] < DCM_RMS_BOUND, s['rms_dcm_m']
    assert s['missed_ticks'] == 0


def test_turns_in_place(tmp_path):
    scen = tmp_path / 'turn.yaml'
    scen.write_text('name: turn_test\nduration: 8.0\nevents:\n'
                    '  - {t: 0.5, cmd_vel: {vx: 0.0, wz: 0.2}}\n'
                    '  - {t: 6.5, cmd_vel: {vx: 0.0, wz: 0.0}}\n')
    s = _walk(tmp_path, 'turn', '--scenario', str(scen))
    assert s['fell'] is False, 'fell at %s s' % s.get('fall_time_s')
    # commanded yaw = 0.2 rad/s over the 6 s goal, realised by the planner's footsteps
    commanded = 0.2 * 6.0
    assert abs(s['yaw_turned_rad'] - commanded) <= 0.15 * commanded, s['yaw_turned_rad']
