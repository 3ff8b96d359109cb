"""Goal-pose mode of the planning library and the goal / state helpers (no ROS):
the unicycle reaches each pose of an L-shaped route and of targets behind / beside it within
the tolerance, without orbiting, at no more than the cruise speed; malformed or unreachable
poses are refused with the reason; the walking state machine reports changes only."""
import math

import numpy as np
import pytest
import yaml

from dcm_walking.planning import PlannerConfig, WalkingPlanner
from dcm_walking.planning.walking_planner import InitialState, SolePose
from dcm_walking.planning.walking_state import Goal, WalkingStateTracker, check_goal_pose
from helpers_graph import ROOT


def _planner():
    with open(ROOT + '/params/dcm_walking.yaml') as f:
        d = yaml.safe_load(f)['planner']['ros__parameters']['plan']
    p = WalkingPlanner(PlannerConfig.from_dict(d))
    p.initialize(InitialState(t0=0.0, T_world_lsole=SolePose(0, 0.07, 0, 0), T_world_rsole=SolePose(0, -0.07, 0, 0),
                              p_world_com=(0, 0)))
    return p


def _run(p, goals, t_end):
    """Advance on the replan grid, applying (t, pose) goals; (t, mid x, mid y, yaw) samples."""
    out = []
    for t in np.arange(0.0, t_end + 1e-9, 0.5):
        for tg, g in goals:
            if abs(t - tg) < 1e-9:
                p.set_goal_pose(*g, t)
        p.advance(float(t))
        s = p.state_at(float(t))
        mid = 0.5 * (s.p_world_lsole[:2] + s.p_world_rsole[:2])
        out.append((float(t), mid[0], mid[1], 0.5 * (s.yaw_world_lsole + s.yaw_world_rsole)))
    return out


def _err(sample, goal):
    _, x, y, yaw = sample
    return math.hypot(x - goal[0], y - goal[1]), abs(math.atan2(math.sin(yaw - goal[2]), math.cos(yaw - goal[2])))


def test_l_route_reaches_both_corners_and_stands():
    p = _planner()
    tol = p.config.goal_pose_tolerance
    a, b = (1.5, 0.0, 0.0), (1.5, 1.0, math.pi / 2)
    s = _run(p, [(1.0, a), (16.0, b)], 40.0)
    at = {t: x for x in s for t in [x[0]]}
    d, h = _err(at[15.5], a)
    assert d <= tol + 1e-9 and h <= 0.02
    d, h = _err(at[40.0], b)
    assert d <= tol + 1e-9 and h <= 0.02
    assert math.isfinite(p.t_standing) and p.t_standing < 35.0
    # no orbit: between the corners the path stays within 0.1 m of the segment x = 1.5
    assert max(abs(x[1] - 1.5) for x in s if 16.0 <= x[0] <= 40.0) < 0.1
    # cruise speed: no 0.5 s window faster than goal_pose_speed (+ step quantization)
    v = [math.hypot(s[i + 1][1] - s[i][1], s[i + 1][2] - s[i][2]) / 0.5 for i in range(len(s) - 1)]
    assert max(v) < p.config.goal_pose_speed * 1.3


@pytest.mark.parametrize('goal', [(-0.3, 0.0, 0.0), (0.0, 1.0, 0.0), (-1.5, -0.5, math.pi)])
def test_targets_behind_and_beside(goal):
    p = _planner()
    s = _run(p, [(0.5, goal)], 45.0)
    d, h = _err(s[-1], goal)
    assert d <= p.config.goal_pose_tolerance + 1e-9 and h <= 0.02, (s[-1], goal)


def test_check_goal_pose():
    ok, why = check_goal_pose(1.0, 2.0, 0.0, (0, 0, math.sin(0.5), math.cos(0.5)), 'odom', 'odom', (0, 0), 20.0)
    assert why is None and ok == pytest.approx((1.0, 2.0, 1.0))
    cases = [((math.nan, 0, 0, (0, 0, 0, 1), 'odom'), 'non-finite'),
             ((1, 0, 0, (0, 0, 0, 2), 'odom'), 'not a unit quaternion'),
             ((1, 0, 0, (0, 0, 0, 1), 'map'), "frame 'map'"),
             ((1, 0, 0, (math.sin(0.2), 0, 0, math.cos(0.2)), 'odom'), 'not a floor pose'),
             ((30, 0, 0, (0, 0, 0, 1), 'odom'), 'unreachable: 30.00 m away')]
    for (x, y, z, q, frame), why in cases:
        res, reason = check_goal_pose(x, y, z, q, frame, 'odom', (0, 0), 20.0)
        assert res is None and why in reason, (reason, why)


def test_state_tracker_reports_changes_only():
    tr = WalkingStateTracker(prepare_duration=0.5)
    tr.set_goal(Goal('velocity', (0.0, 0.0, 0.0), 0.0))
    r = tr.update(0.0, True, False)
    assert r['state'] == 'preparing' and r['goal'] == {'type': 'velocity', 'vx': 0.0, 'vy': 0.0, 'wz': 0.0,
                                                        'accepted_s': 0.0}
    assert tr.update(0.1, True, False) is None
    assert tr.update(0.5, True, False)['state'] == 'standing'
    tr.set_goal(Goal('pose', (1.5, 0.5, 1.57), 2.0))
    r = tr.update(2.0, True, True)      # accepted while still standing: walking already
    assert r['state'] == 'walking' and r['goal']['type'] == 'pose' and r['goal']['accepted_s'] == 2.0
    assert tr.update(9.0, False, False)['state'] == 'stopping'
    tr.set_fallen(9.5)
    r = tr.update(9.6, True, False)
    assert r['state'] == 'fallen' and r['fallen_at_s'] == 9.5
    tr.set_fallen(12.0)                   # latched at the first fall
    assert tr.update(13.0, True, False) is None
