"""Unicycle footstep planner: constraints over random goals, start/stop, side rule, config validation."""
import copy
import math

import numpy as np
import pytest

from dcm_walking.planning import (PAPER_PRESET, InitialState, PlannerConfig, SolePose,
                                  WalkingPlanner)
from dcm_walking.planning.geometry import foot_corners, rectangles_intersect, wrap_angle

CFG = PlannerConfig.from_dict(PAPER_PRESET)
FS = CFG.footsteps


def new_planner(cfg=CFG, yaw0=0.0):
    p = WalkingPlanner(cfg)
    c, s = math.cos(yaw0), math.sin(yaw0)
    p.initialize(InitialState(0.0, SolePose(-0.08 * s, 0.08 * c, 0.0, yaw0),
                              SolePose(0.08 * s, -0.08 * c, 0.0, yaw0), (0.0, 0.0)))
    return p


def run(p, t_end, dt=0.1):
    for t in np.arange(p.t_now, t_end, dt):
        p.advance(float(t))


def check_footsteps(p):
    """Every footprint against its stance foot; returns the number of walking steps checked."""
    steps = p.footsteps()
    fp = p.footstep_planner
    last = {"left": steps[0] if steps[0].foot == "left" else steps[1],
            "right": steps[1] if steps[1].foot == "right" else steps[0]}
    prev_impact = 0.0
    n = 0
    for f in steps[2:]:
        stance = last["right" if f.foot == "left" else "left"]
        assert stance.impact_time <= f.lift_off_time
        v = fp.violations(f.foot, (stance.x, stance.y, stance.yaw), f.x, f.y, f.yaw, f.duration)
        assert not v, (f, v)
        swing = f.impact_time - f.lift_off_time
        assert swing == pytest.approx((1 - FS.double_support_ratio) * f.duration, abs=1e-9)
        ds = f.lift_off_time - prev_impact
        assert ds > 0
        if ds < FS.initial_double_support_duration - 1e-9:  # not a (re)start from standing
            assert f.impact_time - prev_impact == pytest.approx(f.duration, abs=1e-9)
        assert FS.min_step_duration - 1e-9 <= f.duration <= FS.max_step_duration + 1e-9
        # the other foot's previous footprint (in the air before) never overlaps either
        assert not rectangles_intersect(foot_corners(f.x, f.y, f.yaw, CFG.foot),
                                        foot_corners(stance.x, stance.y, stance.yaw, CFG.foot))
        last[f.foot] = f
        prev_impact = f.impact_time
        n += 1
    return n


def test_random_goals_respect_constraints():
    rng = np.random.default_rng(12345)
    n_checked = 0
    for k in range(200):
        v = rng.uniform(-FS.max_backward_speed, FS.max_forward_speed)
        w = rng.uniform(-FS.max_yaw_rate, FS.max_yaw_rate)
        vy = rng.uniform(-FS.max_lateral_speed, FS.max_lateral_speed) if k % 2 else 0.0
        p = new_planner(yaw0=rng.uniform(-3, 3))
        p.set_goal(v, w, vy, 0.2)
        run(p, 2.5, dt=0.5)
        p.stop(2.5)
        run(p, 7.0, dt=1.0)
        n_checked += check_footsteps(p)
        t_end = p.t_standing
        assert math.isfinite(t_end)
        a, b = p.state_at(0.0), p.state_at(t_end)
        assert np.allclose(a.xi_dot_ref, 0.0) and np.allclose(b.xi_dot_ref, 0.0, atol=1e-12)
        assert np.allclose(b.xi_ref[:2], 0.5 * (b.p_world_lsole[:2] + b.p_world_rsole[:2])
                           + 0.031 * np.array([math.cos(b.yaw_world_torso), math.sin(b.yaw_world_torso)]),
                           atol=1e-9)
        assert abs(wrap_angle(b.yaw_world_lsole - b.yaw_world_rsole)) < 1e-9
    assert n_checked > 200 * 3


def test_fast_goal_is_saturated_not_violated():
    p = new_planner()
    g = p.set_goal(1.0, 2.0, 0.5, 0.0)
    assert g.forward == FS.max_forward_speed and g.yaw_rate == FS.max_yaw_rate
    run(p, 6.0)
    assert check_footsteps(p) >= 5
    # the cadence increases: durations below nominal when the length limit is active
    p2 = new_planner()
    p2.set_goal(0.25, 0.0, 0.0, 0.0)
    run(p2, 5.0)
    d = [f.duration for f in p2.footsteps()[2:-1]]
    assert min(d) < FS.nominal_step_duration
    assert max(abs(f.x - g.x) for f, g in zip(p2.footsteps()[3:-1], p2.footsteps()[2:-2])) <= FS.max_step_length + 1e-9


def test_nominal_duration_and_length_when_slow():
    p = new_planner()
    p.set_goal(0.1, 0.0, 0.0, 0.0)
    run(p, 5.0)
    steps = p.footsteps()[2:]
    assert all(f.duration == pytest.approx(FS.nominal_step_duration) for f in steps)
    xs = [f.x for f in steps[:4]]
    assert np.allclose(np.diff(xs), 0.1 * FS.nominal_step_duration)


@pytest.mark.parametrize("goal,first", [((0.1, 0.2, 0.0), "left"), ((0.1, -0.2, 0.0), "right"),
                                        ((0.0, 0.0, -0.03), "right"), ((0.1, 0.0, 0.0), "left")])
def test_first_step_side_auto(goal, first):
    p = new_planner()
    p.set_goal(*goal, 0.0)
    assert p.footsteps()[2].foot == first


def test_first_step_side_configured():
    d = copy.deepcopy(PAPER_PRESET)
    d["footsteps"]["first_step_side"] = "right"
    p = new_planner(PlannerConfig.from_dict(d))
    p.set_goal(0.1, 0.2, 0.0, 0.0)
    assert p.footsteps()[2].foot == "right"


def test_lateral_goal_gives_side_steps():
    p = new_planner()
    p.set_goal(0.0, 0.0, 0.04, 0.0)
    run(p, 5.0)
    steps = p.footsteps()
    ys = [f.y for f in steps[2:8]]
    assert steps[2].foot == "left"
    widths = np.abs(np.diff([0.08 if steps[2].foot == "right" else -0.08] + ys))
    assert np.all(widths[1:] >= FS.min_step_width - 1e-9) and np.all(widths <= FS.max_step_width + 1e-9)
    assert ys[-1] > 0.1  # moved left
    assert all(abs(f.yaw) < 1e-12 for f in steps)  # heading kept
    check_footsteps(p)


def test_turn_in_place():
    p = new_planner()
    p.set_goal(0.0, 0.3, 0.0, 0.0)
    run(p, 8.0)
    check_footsteps(p)
    assert p.footsteps()[-1].yaw > 1.0


def test_goal_pose_mode():
    p = new_planner()
    p.set_goal_pose(0.6, 0.3, 0.5, 0.0)
    run(p, 40.0, dt=0.5)
    assert math.isfinite(p.t_standing)
    check_footsteps(p)
    s = p.state_at(p.t_standing + 1.0)
    mid = 0.5 * (s.p_world_lsole[:2] + s.p_world_rsole[:2])
    assert np.linalg.norm(mid - [0.6, 0.3]) < 0.05
    assert abs(wrap_angle(s.yaw_world_torso - 0.5)) < 0.05


def test_config_missing_field_named():
    d = copy.deepcopy(PAPER_PRESET)
    del d["footsteps"]["max_step_length"]
    with pytest.raises(ValueError, match="max_step_length"):
        PlannerConfig.from_dict(d)
    d = copy.deepcopy(PAPER_PRESET)
    d["dcm"]["extra"] = 1
    with pytest.raises(ValueError, match="extra"):
        PlannerConfig.from_dict(d)


@pytest.mark.parametrize("section,field,value", [
    ("footsteps", "min_step_duration", 0.9), ("footsteps", "double_support_ratio", 1.0),
    ("footsteps", "min_step_width", 0.05), ("footsteps", "first_step_side", "up"),
    ("dcm", "com_height", -0.5), ("dcm", "zmp_offset_x", 0.5), ("swing", "interpolation", "linear"),
    ("swing", "apex_time_ratio", 0.0), ("footsteps", "max_step_length", float("nan")),
])
def test_config_bad_value_named(section, field, value):
    d = copy.deepcopy(PAPER_PRESET)
    d[section][field] = value
    with pytest.raises(ValueError, match=field):
        PlannerConfig.from_dict(d)


def test_initial_state_validation():
    p = WalkingPlanner(CFG)
    with pytest.raises(ValueError, match="z"):
        p.initialize(InitialState(0.0, SolePose(0, 0.08, 0.0, 0), SolePose(0, -0.08, 0.05, 0), (0, 0)))
    with pytest.raises(ValueError, match="p_world_com"):
        InitialState(0.0, SolePose(0, 0.08, 0.0, 0), SolePose(0, -0.08, 0.0, 0), (0, 0, 0, 0))


def test_rectangles_intersect_matches_corner_and_edge_tests_on_random_pairs():
    """The separating-axis test against a direct one for convex quadrilaterals: they overlap iff
    a corner of one lies inside the other or two edges cross."""
    def inside(p, q):                          # p inside the counter-clockwise convex polygon q
        return all((q[(i + 1) % 4][0] - q[i][0]) * (p[1] - q[i][1])
                   - (q[(i + 1) % 4][1] - q[i][1]) * (p[0] - q[i][0]) >= 0 for i in range(4))

    def cross(p1, p2, p3, p4):                 # segments p1p2 and p3p4 cross
        def o(a, b, c):
            return np.sign((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))
        return o(p1, p2, p3) != o(p1, p2, p4) and o(p3, p4, p1) != o(p3, p4, p2)

    rng = np.random.default_rng(7)
    n = 3000
    x, y, yaw = rng.uniform(-0.25, 0.25, n), rng.uniform(-0.15, 0.15, n), rng.uniform(-1.5, 1.5, n)
    a = foot_corners(x, y, yaw, CFG.foot)
    b = foot_corners(0.02, -0.01, 0.3, CFG.foot)
    got = rectangles_intersect(a, b)
    for k in range(n):
        A, B = a[k].tolist(), b.tolist()
        direct = (any(inside(p, B) for p in A) or any(inside(p, A) for p in B)
                  or any(cross(A[i], A[(i + 1) % 4], B[j], B[(j + 1) % 4]) for i in range(4) for j in range(4)))
        assert got[k] == direct, (k, x[k], y[k], yaw[k])
    assert 0.2 < got.mean() < 0.8                # both outcomes are well represented
