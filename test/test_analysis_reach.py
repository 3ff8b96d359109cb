"""Kinematic reach of the shipped gait vs the paper preset (analysis/reach.py, gait_reach.py).

The default gait was designed with this check: at 0.3 m/s the IK alone, tracking the planner,
keeps every left-leg joint off its limits; the paper preset (0.51 m over mid-foot, 0.85 s / 0.2 m
steps) already drives the ankle pitch onto its stop at 0.25 m/s, which is where every
architecture fell with it in closed loop."""
import os
import subprocess
import sys

import pytest

from dcm_walking.analysis.reach import kinematic_walk
from dcm_walking.nodes.preflight import read_node_config
from dcm_walking.robot.icub import IcubModel

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..')
PARAMS = os.path.join(ROOT, 'params', 'dcm_walking.yaml')
PAPER_GAIT = os.path.join(ROOT, 'params', 'gaits', 'paper_preset.yaml')
ON_STOP = 0.0105   # the IK keeps joint_limit_margin = 0.01 rad


@pytest.fixture(scope='module')
def robot():
    return IcubModel()


def _walk(robot, speed, *overlays, duration=6.0):
    argv = ['t', '--ros-args', '--params-file', PARAMS]
    for f in overlays:
        argv += ['--params-file', f]
    cw = read_node_config('dcm_walking.nodes.wbc', argv)
    cp = read_node_config('dcm_walking.nodes.planner', argv)
    return kinematic_walk(robot, cw['wbc'], cw['posture'], cp['planner'], cp['foot_width'],
                          cp['com_x_offset'], speed, duration)


def test_default_gait_keeps_the_legs_off_their_limits_at_0_3(robot):
    r = _walk(robot, 0.3)
    assert r.relaxed_ticks == 0
    assert r.max_foot_error < 0.005 and r.max_com_error < 0.002
    assert r.com_distance > 0.3 * (6.0 - 1.0) * 0.8       # it did walk
    assert r.margins['l_ankle_pitch'][0] > 0.05, r.margins
    assert r.margins['l_knee'][1] > 0.1, r.margins           # not stretched
    for j in r.margins:
        assert r.min_margin(j) > ON_STOP, (j, r.margins[j])


def test_paper_preset_puts_the_ankle_on_its_stop(robot):
    r = _walk(robot, 0.25, PAPER_GAIT)
    assert r.margins['l_ankle_pitch'][0] < ON_STOP, r.margins
    assert r.worst_time['l_ankle_pitch'] > 1.0


def test_a_velocity_mode_variant_is_walked_kinematically(robot):
    """The reach is the IK integrating its own command (position mode) whatever the variant's mode:
    the velocity variants (their own step bounds: instantaneous/velocity's 0.18 m steps) too."""
    iv = os.path.join(ROOT, 'params', 'variants', 'instantaneous_velocity.yaml')
    r = _walk(robot, 0.6, iv, duration=3.0)
    assert r.relaxed_ticks == 0 and r.max_foot_error < 0.006
    assert r.com_distance > 0.6 * (3.0 - 1.0) * 0.5
    for j in r.margins:
        assert r.min_margin(j) > ON_STOP, (j, r.margins[j])


def test_gait_reach_cli(tmp_path):
    out = tmp_path / 'reach.json'
    p = subprocess.run([sys.executable, os.path.join(ROOT, 'scripts', 'gait_reach.py'), '--speeds', '0.2',
                        '--duration', '3', '--json', str(out)], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert '| 0.20 |' in p.stdout and out.exists()
    fast = subprocess.run([sys.executable, os.path.join(ROOT, 'scripts', 'gait_reach.py'), '--speeds', '0.9',
                           '--duration', '2'], capture_output=True, text=True, timeout=300)
    assert fast.returncode == 0 and 'above planner plan.footsteps.max_forward_speed' in fast.stderr
    bad = subprocess.run([sys.executable, os.path.join(ROOT, 'scripts', 'gait_reach.py'), '--params',
                          str(tmp_path / 'missing.yaml')], capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and 'missing.yaml' in bad.stderr
