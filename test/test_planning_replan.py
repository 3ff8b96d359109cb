"""Online replanning: merge at the next DS start, C1 DCM / continuous ZMP across the merge,
step in progress unchanged, continuous walking with horizon coverage, stop, determinism."""
import math

import numpy as np
import pytest

from dcm_walking.planning import PAPER_PRESET, InitialState, PlannerConfig, SolePose, WalkingPlanner

CFG = PlannerConfig.from_dict(PAPER_PRESET)
W = CFG.dcm.omega
FIELDS = ("xi_ref", "xi_dot_ref", "p_world_com", "v_world_com", "p_world_zmp", "p_world_lsole",
          "yaw_world_lsole", "p_world_rsole", "yaw_world_rsole", "contact_left", "contact_right")


def new_planner():
    p = WalkingPlanner(CFG)
    p.initialize(InitialState(0.0, SolePose(0.0, 0.08, 0.0, 0.0), SolePose(0.0, -0.08, 0.0, 0.0), (0.0, 0.0)))
    return p


def tick(p, t_end, dt=0.01):
    for k in range(int(round(p.t_now / dt)), int(round(t_end / dt)) + 1):
        p.advance(k * dt)


def check_merge(p, old_steps, old_sample, t_apply):
    t_m = p.merge_times[-1]
    # merge point = next impact (DS start) at or after t_apply
    impacts = [f.impact_time for f in old_steps if f.lift_off_time is not None and f.impact_time >= t_apply]
    assert t_m == min(impacts)
    # everything before the merge is unchanged: footsteps (poses + timing) and references
    new_steps = p.footsteps()
    before_old = [f for f in old_steps if f.impact_time <= t_m]
    before_new = [f for f in new_steps if f.impact_time <= t_m]
    assert before_old == before_new
    # the step in progress at t_apply (if any) is among them
    in_progress = [f for f in old_steps if f.lift_off_time is not None and f.lift_off_time <= t_apply < f.impact_time]
    for f in in_progress:
        assert f in new_steps
    t = old_sample.t
    new_sample = p.sample_times(t)
    pre = t < t_m - 1e-9
    for name in FIELDS:
        assert np.array_equal(getattr(old_sample, name)[pre], getattr(new_sample, name)[pre]), name
    # C1 DCM at the merge, exactly at the boundary
    d = p.dcm_trajectory
    i = int(np.flatnonzero(np.isclose(d.t0, t_m, atol=1e-12, rtol=0))[0])
    left, right = d.evaluate_segment(i - 1, t_m), d.evaluate_segment(i, t_m)
    for key in ("xi", "xi_dot", "com", "com_dot"):
        assert np.max(np.abs(left[key] - right[key])) < 1e-9, key
    # ZMP continuity across the merge: jump between fine samples -> 0 with dt
    jumps = []
    for dt in (1e-3, 1e-5):
        s = p.sample(t_m - 5 * dt, 11, dt)
        jumps.append(np.max(np.linalg.norm(np.diff(s.p_world_zmp[:, :2], axis=0), axis=1)))
    assert jumps[0] < 2e-3 and jumps[1] < jumps[0] / 50
    # and the plan after the merge differs (the new goal is used)
    post = t > t_m + 1.5
    assert not np.allclose(old_sample.xi_ref[post], new_sample.xi_ref[post])
    return t_m


def test_replan_speed_then_yaw_rate():
    p = new_planner()
    p.set_goal(0.2, 0.0, 0.0, 0.5)
    tick(p, 3.0)
    t_grid = np.arange(0.0, 14.0, 0.005)
    old_steps, old_sample = p.footsteps(), p.sample_times(t_grid)
    g = p.set_goal(0.4, 0.0, 0.0, 3.0)  # applied now (t_apply == t_now)
    assert g.forward == pytest.approx(CFG.footsteps.max_forward_speed)  # saturated
    t_m1 = check_merge(p, old_steps, old_sample, 3.0)
    assert 3.0 <= t_m1 <= 3.0 + CFG.footsteps.max_step_duration
    tick(p, 6.0)
    old_steps, old_sample = p.footsteps(), p.sample_times(t_grid)
    p.set_goal(0.1, 0.3, 0.0, 6.0)
    t_m2 = check_merge(p, old_steps, old_sample, 6.0)
    tick(p, 9.0)
    # steps are now turning (yaw grows) and faster steps were longer than at 0.2 m/s
    steps = p.footsteps()
    assert steps[-1].yaw > 0.5
    after1 = [f for f in steps if t_m1 < f.impact_time < t_m2]
    before1 = [f for f in steps if 0.0 < f.impact_time <= t_m1 and f.lift_off_time is not None]
    assert np.max(np.diff([f.x for f in after1])) > np.max(np.diff([f.x for f in before1])) + 0.02


def test_goal_in_future_is_deterministic():
    a, b = new_planner(), new_planner()
    a.set_goal(0.2, 0.0, 0.0, 0.3)
    b.set_goal(0.2, 0.0, 0.0, 0.3)
    tick(a, 1.0)
    a.set_goal(0.1, 0.2, 0.0, 4.0)  # arrives early
    tick(a, 8.0)
    tick(b, 4.0 - 0.01)
    b.set_goal(0.1, 0.2, 0.0, 4.0)  # arrives just in time
    tick(b, 8.0)
    assert a.merge_times == b.merge_times
    assert a.footsteps() == b.footsteps()
    sa, sb = a.sample(0.0, 1200, 0.01), b.sample(0.0, 1200, 0.01)
    for name in FIELDS:
        assert np.array_equal(getattr(sa, name), getattr(sb, name))


def test_continuous_walking_covers_horizon_and_never_stops():
    p = new_planner()
    p.set_goal(0.2, 0.1, 0.0, 0.2)
    dt = 0.01
    for k in range(20, 2001):
        t = k * dt
        p.advance(t)
        assert p.t_walk_cover >= t + CFG.horizon
    assert len(p.merge_times) > 5
    s = p.sample(0.0, 2000, dt)
    both = s.contact_left & s.contact_right
    # longest double support after the first lift-off: a walking DS, not a stop
    first_lift = np.flatnonzero(~both)[0]
    runs, cur = [], 0
    for v in both[first_lift:]:
        cur = cur + 1 if v else 0
        runs.append(cur)
    ds_max = CFG.footsteps.double_support_ratio * CFG.footsteps.max_step_duration
    assert max(runs) * dt <= ds_max + 2 * dt
    assert np.linalg.norm(s.xi_ref[-1, :2]) > 1.5  # walked (on an arc)
    # C1 at every boundary of the whole spliced trajectory (many merges)
    d = p.dcm_trajectory
    for i in range(1, len(d.t0)):
        l, r = d.evaluate_segment(i - 1, d.t0[i]), d.evaluate_segment(i, d.t0[i])
        assert np.max(np.abs(l["xi"] - r["xi"])) < 1e-9 and np.max(np.abs(l["xi_dot"] - r["xi_dot"])) < 1e-9


def test_stop_then_restart():
    p = new_planner()
    p.set_goal(0.15, 0.0, 0.0, 0.0)
    tick(p, 3.0, dt=0.05)
    p.stop(3.0)
    t_stand = p.t_standing
    assert math.isfinite(t_stand) and t_stand < 3.0 + 2 * CFG.footsteps.max_step_duration + 1.0
    tick(p, t_stand + 1.0, dt=0.05)
    s = p.state_at(t_stand + 0.5)
    assert np.allclose(s.xi_dot_ref, 0.0, atol=1e-12) and s.contact_left and s.contact_right
    n_before = len(p.footsteps())
    p.set_goal(0.15, 0.0, 0.0, p.t_now)
    assert p.merge_times[-1] == pytest.approx(p.t_now)
    tick(p, p.t_now + 3.0, dt=0.05)
    assert len(p.footsteps()) > n_before + 2
    s = p.sample(t_stand, 600, 0.005)
    assert np.max(np.linalg.norm(np.diff(s.p_world_zmp[:, :2], axis=0), axis=1)) < 5e-3


def test_repeated_same_goal_does_not_replan():
    p = new_planner()
    p.set_goal(0.2, 0.0, 0.0, 0.0)
    tick(p, 0.5)
    n = len(p.merge_times)
    for k in range(5):
        p.set_goal(0.2, 0.0, 0.0, p.t_now)
    assert len(p.merge_times) == n


def test_time_backwards_rejected():
    p = new_planner()
    p.advance(1.0)
    with pytest.raises(ValueError, match="backwards"):
        p.advance(0.5)


def test_forget_before_keeps_future_identical():
    p = new_planner()
    p.set_goal(0.2, 0.1, 0.0, 0.0)
    tick(p, 6.0, dt=0.05)
    t = np.arange(6.0, 12.0, 0.01)
    before = p.sample_times(t)
    p.forget_before(6.0)
    after = p.sample_times(t)
    for name in FIELDS:
        assert np.array_equal(getattr(before, name), getattr(after, name)), name
    assert len(p.footsteps()) < 20
    tick(p, 12.0, dt=0.05)
    check = p.sample(6.0, 600, 0.01)
    assert np.max(np.linalg.norm(np.diff(check.p_world_zmp[:, :2], axis=0), axis=1)) < 0.02


def test_goal_during_initial_double_support_merges_immediately():
    p = new_planner()
    p.set_goal(0.2, 0.0, 0.0, 0.0)
    first_lift = p.footsteps()[2].lift_off_time
    tick(p, 0.3)
    assert p.t_now < first_lift
    old = p.sample(0.0, 100, 0.01)
    p.set_goal(0.0, 0.25, 0.0, p.t_now)  # no step under way yet: merged now
    assert p.merge_times[-1] == pytest.approx(p.t_now)
    assert p.footsteps()[2].foot == "left" and p.footsteps()[2].lift_off_time > first_lift
    new = p.sample(0.0, 100, 0.01)
    pre = old.t < p.t_now - 1e-9
    assert np.array_equal(old.xi_ref[pre], new.xi_ref[pre])
    s = p.sample(p.t_now - 0.01, 201, 1e-4)
    assert np.max(np.linalg.norm(np.diff(s.p_world_zmp[:, :2], axis=0), axis=1)) < 1e-4
    # a stop during the initial DS aborts the start: no step at all
    q = new_planner()
    q.set_goal(0.2, 0.0, 0.0, 0.0)
    tick(q, 0.3)
    q.stop(q.t_now)
    assert len(q.footsteps()) == 2 and math.isfinite(q.t_standing)


@pytest.mark.parametrize('t_forget', [-5.0, 0.0, 0.5])
def test_forget_before_the_first_step_changes_nothing(t_forget):
    """Regression: forget_before(t) with t before (or at) the first impact used to duplicate the
    initial footprints, so the sampled swing foot jumped back to its initial stance."""
    p = new_planner()
    p.set_goal(0.2, 0.0, 0.0, 0.0)
    tick(p, 2.0, dt=0.5)
    t = np.arange(2.0, 6.0, 0.01)
    before = p.sample_times(t)
    n_steps = len(p.footsteps())
    p.forget_before(t_forget)
    after = p.sample_times(t)
    assert len(p.footsteps()) <= n_steps
    for name in FIELDS:
        assert np.array_equal(getattr(before, name), getattr(after, name)), name


def test_is_starting_covers_the_initial_double_support_only():
    """is_starting(t): true from a start's merge point to its first lift-off, false while
    stepping, while stopping and standing (the heading hold must not re-merge there)."""
    p = new_planner()
    assert not p.is_starting(0.0)
    p.set_goal(0.2, 0.0, 0.0, 1.0)
    tick(p, 1.0)
    first_lift = min(f.lift_off_time for f in p.footsteps() if f.lift_off_time is not None)
    assert first_lift > 1.0
    assert p.is_starting(1.0) and p.is_starting(first_lift - 0.01)
    assert not p.is_starting(first_lift) and not p.is_starting(first_lift + 1.0)
    # a new goal inside the window restarts it from there (the merge point is t itself)
    p.set_goal(0.25, 0.0, 0.0, 1.2)
    tick(p, 1.2)
    assert p.merge_times[-1] == pytest.approx(1.2)
    lift2 = min(f.lift_off_time for f in p.footsteps() if f.lift_off_time is not None)
    assert lift2 == pytest.approx(first_lift + 0.2)
    assert p.is_starting(1.19) and p.is_starting(lift2 - 0.01) and not p.is_starting(lift2)


def test_horizon_extension_never_restarts_a_start_from_standing():
    """With steps so short that the first plan's cover (t + horizon + the closing step's double
    support) runs out inside the 0.6 s initial double support, extending the horizon must merge
    at the first impact, not restart the start: before the fix every extension restarted it
    (0.21 s steps at 0.7 m/s: the first lift-off moved from 0.6 s to 6 s, the CoM went 0.1 m)."""
    import dataclasses
    import os
    from dcm_walking.nodes.preflight import read_node_config
    root = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..')
    cp = read_node_config('dcm_walking.nodes.planner', [
        'test', '--ros-args', '--params-file', os.path.join(root, 'params', 'dcm_walking.yaml')])
    shipped = cp['planner']
    fs = dataclasses.replace(shipped.footsteps, min_step_duration=0.21, max_forward_speed=0.76)
    cfg = dataclasses.replace(shipped, footsteps=fs)
    w = cp['foot_width'] / 2
    p = WalkingPlanner(cfg)
    p.initialize(InitialState(0.0, SolePose(0.0, w, 0.0, 0.0), SolePose(0.0, -w, 0.0, 0.0), (0.0, 0.0)))
    p.set_goal(0.7, 0.0, 0.0, 0.0)
    first_lift = p.footsteps()[2].lift_off_time
    assert first_lift == pytest.approx(fs.initial_double_support_duration)
    tick(p, 4.0)
    assert p.footsteps()[2].lift_off_time == first_lift        # the start was kept
    assert all(t >= first_lift for t in p.merge_times[1:])      # extensions merge at impacts
    assert p.t_walk_cover >= 4.0 + cfg.horizon
    s = p.sample(4.0, 1, 0.01)
    assert s.p_world_com[0, 0] > 0.7 * (4.0 - first_lift) * 0.8  # walking at about 0.7 m/s
