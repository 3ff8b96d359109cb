"""The planner node's tick logic without ROS (planning/planner_tick.py): replans on the replan
grid, goals applied at the first replan tick at or after their stamp, saturation warned,
lockstep replans that walk wait for their IMU sample, a tilted IMU latches 'fallen'."""
import numpy as np
import yaml

from dcm_walking.planning import PlannerConfig, WalkingPlanner
from dcm_walking.planning.heading import HeadingConfig, HeadingFeedback
from dcm_walking.planning.planner_tick import PlannerTick, PlannerTickConfig
from dcm_walking.planning.walking_planner import InitialState, SolePose
from dcm_walking.timing import StageTimers
from helpers_graph import ROOT

MS = 1_000_000


class Sink:
    def __init__(self):
        self.replans, self.states, self.warnings = [], [], []

    def replan(self, t_ns, sample, footsteps):
        self.replans.append((t_ns, sample, footsteps))

    def replanned(self, t_ns):
        pass

    def unchanged(self, t_ns):
        self.unchanged_at = getattr(self, 'unchanged_at', []) + [t_ns]

    def state(self, t_ns):
        self.states.append(t_ns)

    def warn(self, text, key):
        self.warnings.append((key, text))


class FlatImu:
    """heading 0; tilt as set (stands in for estimation.imu_heading.ImuHeading)."""
    tilt_rad = 0.0

    def heading(self, q):
        return 0.0

    def tilt(self, q):
        return self.tilt_rad


def make(heading=True, lockstep=True, **tick_kw):
    with open(ROOT + '/params/dcm_walking.yaml') as f:
        d = yaml.safe_load(f)['planner']['ros__parameters']
    p = WalkingPlanner(PlannerConfig.from_dict(d['plan']))
    p.initialize(InitialState(t0=0.0, T_world_lsole=SolePose(0, 0.07, 0, 0),
                              T_world_rsole=SolePose(0, -0.07, 0, 0), p_world_com=(0, 0)))
    h = d['heading']
    hf = HeadingFeedback(HeadingConfig(enabled=heading, gain=h['gain'], max_correction=h['max_correction'],
                                       max_error=h['max_error'], filter_time_constant=h['filter_time_constant']))
    cfg = PlannerTickConfig(dt_ns=10 * MS, replan_ns=500 * MS, lockstep=lockstep, n_ref=261,
                            heading_enabled=heading, fall_tilt=0.6, prepare_duration=0.5,
                            goal_pose_max_distance=20.0, **tick_kw)
    sink, imu = Sink(), FlatImu()
    return PlannerTick(p, hf, imu, cfg, sink, StageTimers()), sink, imu


def test_replans_on_the_grid_and_goals_apply_at_the_first_replan_tick_after_their_stamp():
    tick, sink, _ = make(heading=False)
    assert tick.queue_velocity(720 * MS, 0.2, 0.0, 0.0) is None
    for k in range(0, 151):
        tick.tick(10 * MS * k)
    assert [r[0] for r in sink.replans] == [0, 500 * MS, 1000 * MS, 1500 * MS]
    assert tick.goal == (0.2, 0.0, 0.0) and not tick.goals
    # the reference of the replan at 1.0 s (the first after the 0.72 s stamp) starts walking,
    # the one at 0.5 s does not
    moved = [float(np.ptp(r[1].xi_ref[:, 0])) for r in sink.replans]
    assert moved[1] < 1e-9 < moved[2]
    assert len(sink.replans[0][1].t) == 261
    assert not tick.tick(500 * MS)                       # an old stamp is ignored


def test_bad_and_saturated_goals():
    tick, sink, _ = make(heading=False)
    assert 'non-finite' in tick.queue_velocity(0, float('nan'), 0.0, 0.0)
    assert 'refused' in tick.queue_pose(0, (1e3, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0), 'odom')
    assert tick.queue_velocity(0, 5.0, 0.0, 0.0) is None
    tick.tick(0)
    assert tick.goal[0] < 1.0 and any('saturated' in w for _, w in sink.warnings)


def test_lockstep_replan_that_walks_waits_for_its_imu_sample():
    tick, sink, _ = make(heading=True)
    tick.queue_velocity(0, 0.2, 0.0, 0.0)
    tick.tick(0)
    assert sink.replans == []                            # waits for IMU sample 0
    tick.imu(0, (0.0, 0.0, 0.0, 1.0))
    assert [r[0] for r in sink.replans] == [0]
    for k in range(1, 51):                               # IMU sample 0.5 s lost
        tick.tick(10 * MS * k)
        if k < 50:
            tick.imu(10 * MS * k, (0.0, 0.0, 0.0, 1.0))
    assert [r[0] for r in sink.replans] == [0]
    tick.tick(510 * MS)
    assert [r[0] for r in sink.replans] == [0, 500 * MS]
    assert [k for k, _ in sink.warnings] == ['imu_lost']


def test_tilted_imu_latches_fallen():
    tick, sink, imu = make(heading=False)
    tick.tick(0)
    assert tick.state(0.0) == 'preparing'
    imu.tilt_rad = 0.7
    tick.imu(2000 * MS, (0.0, 0.0, 0.0, 1.0))
    assert tick.state(2.0) == 'fallen' and sink.states == [2000 * MS]
    imu.tilt_rad = 0.0
    tick.imu(2010 * MS, (0.0, 0.0, 0.0, 1.0))
    assert tick.state(2.01) == 'fallen'


def test_goal_ramp_bounds_the_change_of_the_goal_per_replan():
    """goal_ramp: 0 -> 0.6 m/s forward at 0.4 m/s^2 reaches 0.2, 0.4, 0.6 at the next replans;
    a stop from there comes down as fast (or at the deceleration bound); yaw rate at its own
    limit. Off: the goal is a step."""
    tick, sink, _ = make(heading=False, goal_ramp=True, goal_max_acceleration=(0.4, 0.1, 0.5))
    tick.queue_velocity(0, 0.6, 0.0, 0.3)
    sent = []
    for k in range(0, 201):
        tick.tick(10 * MS * k)
        if k % 50 == 0:
            sent.append(tick.sender.sent)
    assert [round(g[0], 9) for g in sent[:5]] == [0.2, 0.4, 0.6, 0.6, 0.6]
    assert [round(g[2], 9) for g in sent[:3]] == [0.25, 0.3, 0.3]
    tick.queue_velocity(2010 * MS, 0.0, 0.0, 0.0)
    for k in range(201, 351):
        tick.tick(10 * MS * k)
    assert round(tick.ramped[0], 9) == 0.0 and tick.goal == (0.0, 0.0, 0.0)
    # a slower deceleration bound: 0.6 -> 0 at 0.2 m/s^2 is 0.1 per replan; a reversal from
    # 0.2 to -0.1 stops at zero for one replan, then accelerates
    slow, _, _ = make(heading=False, goal_ramp=True, goal_max_acceleration=(0.4, 0.1, 0.5),
                      goal_max_deceleration=(0.2, 0.1, 0.5))
    slow.queue_velocity(0, 0.6, 0.0, 0.0)
    for k in range(0, 151):
        slow.tick(10 * MS * k)
    assert round(slow.ramped[0], 9) == 0.6
    slow.queue_velocity(1510 * MS, -0.1, 0.0, 0.0)
    seen = []
    for k in range(151, 601):
        slow.tick(10 * MS * k)
        if k % 50 == 0:
            seen.append(round(slow.sender.sent[0], 9))
    assert seen == [0.5, 0.4, 0.3, 0.2, 0.1, 0.0, -0.1, -0.1, -0.1], seen
    step, _, _ = make(heading=False)
    step.queue_velocity(0, 0.6, 0.0, 0.0)
    step.tick(0)
    assert step.sender.sent[0] == 0.6


def test_step_adjustment_ticks_wait_for_the_measured_dcm_and_move_the_landing():
    from dcm_walking.planning.step_adjustment import StepAdjustmentConfig
    sa = StepAdjustmentConfig(True, deadband=0.02, min_remaining_swing=0.1, max_forward=0.3,
                              max_backward=0.2, min_width=0.12, max_width=0.3)
    tick, sink, _ = make(heading=False, reference_ns=100 * MS, step_adjustment=sa)
    tick.queue_velocity(0, 0.3, 0.0, 0.0)
    pushed_at = None
    for k in range(0, 301):
        t = 10 * MS * k
        n_before = len(sink.replans) + len(getattr(sink, 'unchanged_at', []))
        tick.tick(t)
        ref_tick = k % 10 == 0
        f = tick.planner.swing_at(t / 1e9)
        waits = ref_tick and f is not None and f.impact_time - t / 1e9 >= sa.min_remaining_swing
        # every reference tick after t = 0 waits for the measured state of the tick before (in a
        # swing or not: the touchdowns read its forces); other ticks run nothing
        assert tick.deferred == ([t] if ref_tick and k > 0 else []), k
        xi = tick.planner.state_at(t / 1e9).xi_ref[:2]
        if pushed_at is None and waits and t >= 2000 * MS and t % (500 * MS):
            xi = xi + np.array([0.0, 0.03 if f.foot == 'left' else -0.03])   # pushed outward
            pushed_at, landing = t, (f.foot, f.impact_time, f.x, f.y)
        tick.measured(t - 10 * MS, xi)
        n_after = len(sink.replans) + len(getattr(sink, 'unchanged_at', []))
        assert n_after - n_before == (1 if ref_tick else 0), k
    # one reference per 0.1 s: replans on the 0.5 s grid, the adjusted one, else 'unchanged'
    assert len(sink.replans) + len(sink.unchanged_at) == 31
    assert pushed_at in [r[0] for r in sink.replans] and pushed_at % (500 * MS)
    assert tick.adjustments == 1
    foot, t_imp, x0, y0 = landing
    g = next(g for g in tick.planner.footsteps() if g.foot == foot and abs(g.impact_time - t_imp) < 1e-9)
    assert abs(g.y) > abs(y0) + 0.02 and g.retargets      # landed further out


def _first_lift_off(tick):
    return min(f.lift_off_time for f in tick.planner.footsteps_after(0.0) if f.lift_off_time is not None)


def test_goal_ramp_holds_its_acceleration_in_the_initial_double_support_of_a_start():
    """goal_hold_in_start: 0 -> 0.6 m/s at 0.4 m/s^2 starts with 0.2, holds it at the replan
    inside the start's initial double support (0.6 s), then ramps on: the robot lifts its first
    foot 0.6 s after the goal, at 0.2 m/s. Without the hold each replan of the ramp restarts that
    double support, and the first lift-off waits for the full goal (1.0 s + 0.6 s)."""
    sent, lift = {}, {}
    for hold in (True, False):
        tick, _, _ = make(heading=False, goal_ramp=True, goal_max_acceleration=(0.4, 0.1, 0.5),
                          goal_hold_in_start=hold)
        tick.queue_velocity(0, 0.6, 0.0, 0.0)
        sent[hold] = []
        for k in range(0, 301):
            tick.tick(10 * MS * k)
            if k % 50 == 0:
                sent[hold].append(round(tick.sender.sent[0], 9))
        lift[hold] = _first_lift_off(tick)
    assert sent[True][:5] == [0.2, 0.2, 0.4, 0.6, 0.6], sent[True]
    assert sent[False][:4] == [0.2, 0.4, 0.6, 0.6], sent[False]
    assert abs(lift[True] - 0.6) < 1e-6, lift
    assert abs(lift[False] - 1.6) < 1e-6, lift
    # slowing down is never held: a stop sent inside the start comes down at once
    tick, _, _ = make(heading=False, goal_ramp=True, goal_hold_in_start=True)
    tick.queue_velocity(0, 0.6, 0.0, 0.0)
    tick.queue_velocity(400 * MS, 0.1, 0.0, 0.0)
    for k in range(0, 51):
        tick.tick(10 * MS * k)
    assert round(tick.sender.sent[0], 9) == 0.1


def test_a_swing_foot_loaded_early_lands_at_the_next_reference_tick():
    """touchdown_force: a measured normal force above it on the foot in swing lands that foot at
    the next reference tick (a new reference, early_touchdowns on /diagnostics); a swing foot
    measured below it, loaded within touchdown_margin of its planned impact, or loaded since its
    lift-off (it never left the ground), lands as planned."""
    from dcm_walking.planning.step_adjustment import StepAdjustmentConfig
    sa = StepAdjustmentConfig(True, deadband=1.0, min_remaining_swing=0.1, max_forward=0.3,
                              max_backward=0.2, min_width=0.12, max_width=0.3,
                              touchdown_force=60.0, touchdown_margin=0.05)
    tick, sink, _ = make(heading=False, reference_ns=50 * MS, step_adjustment=sa)
    tick.queue_velocity(0, 0.3, 0.0, 0.0)
    first_load, swing = None, None
    for k in range(0, 401):
        t = 10 * MS * k
        tick.tick(t)
        s = t / 1e9
        f = tick.planner.swing_at(s + 0.01)      # the swing of the next tick's reference
        forces = [300.0, 300.0]
        if f is not None:
            side = 0 if f.foot == 'left' else 1
            forces[side] = 40.0                  # a swing foot in the air (below the threshold)
            if 1.2 <= f.lift_off_time < 1.9:
                forces[side] = 80.0              # never left the ground (late lift-off): no touchdown
                held = f
            if swing is None and s >= 2.0 and s + 0.01 - f.lift_off_time >= 0.12:
                first_load, swing = round(s, 2), f   # this swing's foot hits the ground early
            if swing is not None and f.lift_off_time == swing.lift_off_time:
                forces[side] = 80.0
            if s >= 3.0 and f.impact_time - (s + 0.01) < 0.04:
                forces[side] = 80.0              # later swings: loaded in their last 40 ms only
        tick.measured(t, tick.planner.state_at(s).xi_ref[:2], forces)
    assert tick.touchdowns == 1 and tick.adjustments == 0
    g = next(g for g in tick.planner.footsteps()
             if g.foot == swing.foot and g.lift_off_time == swing.lift_off_time)
    # the first reference tick after the measurement that showed the load
    t_land = (int(round(first_load * 1e9)) // (50 * MS) + 1) * 50 * MS
    assert int(round(g.impact_time * 1e9)) == t_land and t_land in [r[0] for r in sink.replans]
    assert swing.impact_time - g.impact_time > 0.05          # landed early
    assert any(h.foot == held.foot and h.lift_off_time == held.lift_off_time and h.impact_time == held.impact_time
               for h in tick.planner.footsteps())             # the swing loaded throughout: as planned
    assert ('early_touchdowns', '1') in tick.diag_pairs()


class SwayingImu(FlatImu):
    """The heading is the sample's q_z (a stand-in: these tests only need a heading that varies)."""

    def heading(self, q):
        return q[2]


def _walk_with_imu_ahead(ahead):
    """10 s at 0.3 m/s with a swaying heading; the IMU samples of the next `ahead` ticks arrive
    before each /joint_states (as when the bridge's IMU runs ahead of the planner's reader)."""
    tick, sink, _ = make(heading=True)
    tick.imu_heading = SwayingImu()
    tick.queue_velocity(0, 0.3, 0.0, 0.0)
    q = lambda k: (0.0, 0.0, 0.04 * np.sin(0.9 * k * 0.01) + 0.01, 1.0)
    sent = 0
    for k in range(0, 1001):
        while sent <= min(k + ahead, 1000):
            tick.imu(10 * MS * sent, q(sent))
            sent += 1
        tick.tick(10 * MS * k)
    return sink, tick


def test_a_replan_takes_in_exactly_the_imu_samples_up_to_its_stamp():
    """The same samples, in time and ahead of the ticks, give bit-identical references (the
    lockstep determinism defect of a9cac89: the heading hold took in whatever had arrived)."""
    a, ta = _walk_with_imu_ahead(0)
    b, tb = _walk_with_imu_ahead(7)
    assert [r[0] for r in a.replans] == [r[0] for r in b.replans] and len(a.replans) == 21
    assert max(abs(ta.heading.last_correction), abs(tb.heading.last_correction)) > 1e-3  # it acts
    for (_, sa, fa), (_, sb, fb) in zip(a.replans, b.replans):
        for name, va in vars(sa).items():
            assert np.array_equal(np.asarray(va), np.asarray(getattr(sb, name))), name
    assert list(tb.headings) == []  # the last replan took in every sample


def test_touchdown_at_measured_lands_the_foot_where_the_kinematics_put_it_beside_the_stance():
    """touchdown_at_measured: the landed footprint is the swing sole's measured pose relative to
    the stance sole's, on the plan's stance footprint, whatever the odometry's drift (here the
    measured soles are the plan's turned by 0.2 rad and moved by (0.3, -0.2) m); the swing foot,
    loaded 3 cm short of its reference and 1 deg turned, lands there, not at the reference."""
    from dcm_walking.planning.step_adjustment import StepAdjustmentConfig
    sa = StepAdjustmentConfig(True, deadband=1.0, min_remaining_swing=0.1, max_forward=0.3,
                              max_backward=0.2, min_width=0.12, max_width=0.3,
                              touchdown_force=60.0, touchdown_margin=0.05, touchdown_at_measured=True)
    tick, sink, _ = make(heading=False, reference_ns=50 * MS, step_adjustment=sa)
    tick.queue_velocity(0, 0.3, 0.0, 0.0)
    a, off = 0.2, np.array([0.3, -0.2])
    R = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    drift = lambda p, yaw: tuple(R @ np.asarray(p)[:2] + off) + (yaw + a,)
    swing, wanted = None, None
    for k in range(0, 401):
        t = 10 * MS * k
        tick.tick(t)
        s = t / 1e9
        st = tick.planner.state_at(s)
        soles = {'left': (st.p_world_lsole, st.yaw_world_lsole), 'right': (st.p_world_rsole, st.yaw_world_rsole)}
        f = tick.planner.swing_at(s + 0.01)
        forces = [300.0, 300.0]
        if f is not None:
            side = 0 if f.foot == 'left' else 1
            forces[side] = 40.0
            if swing is None and s >= 2.0 and s + 0.01 - f.lift_off_time >= 0.12:
                swing = f
            if swing is not None and f.lift_off_time == swing.lift_off_time:
                forces[side] = 80.0
                stance = 'right' if f.foot == 'left' else 'left'
                ys = soles[stance][1]
                p, yaw = soles[f.foot]
                p = np.asarray(p)[:2] - 0.03 * np.array([np.cos(ys), np.sin(ys)])   # short of its reference
                soles[f.foot] = (p, yaw + 0.0175)
                wanted = (p[0], p[1], yaw + 0.0175)
        tick.measured(t, st.xi_ref[:2], forces, {k: drift(*v) for k, v in soles.items()})
        if tick.touchdowns:
            break
    assert tick.touchdowns == 1
    g = next(g for g in tick.planner.footsteps()
             if g.foot == swing.foot and g.lift_off_time == swing.lift_off_time)
    assert swing.impact_time - g.impact_time > 0.05                 # landed early ...
    assert np.allclose((g.x, g.y, g.yaw), wanted, atol=1e-9), ((g.x, g.y, g.yaw), wanted)  # ... where measured


def _touchdowns_with_bouncing_lift_offs(liftoff_force, liftoff_time):
    """Forces on 4 s at 0.3 m/s, and the lift-offs of the swings that touched down early. Every
    swing foot carries 80 N (above touchdown_force) from 0.06 s after its lift-off; before that:
    swings starting in [1.2, 1.9) s bounce (5 N for one 10 ms measurement, else 80 N), swings in
    [1.9, 2.6) carry 40 N (under touchdown_force, above liftoff_force), later ones 5 N (in the air)."""
    from dcm_walking.planning.step_adjustment import StepAdjustmentConfig
    sa = StepAdjustmentConfig(True, deadband=1.0, min_remaining_swing=0.1, max_forward=0.3,
                              max_backward=0.2, min_width=0.12, max_width=0.3, touchdown_force=60.0,
                              touchdown_margin=0.05, liftoff_force=liftoff_force, liftoff_time=liftoff_time)
    tick, sink, _ = make(heading=False, reference_ns=50 * MS, step_adjustment=sa)
    tick.queue_velocity(0, 0.3, 0.0, 0.0)
    planned, landed = {}, []
    for k in range(0, 401):
        t = 10 * MS * k
        tick.tick(t)
        s = t / 1e9
        f = tick.planner.swing_at(s + 0.01)
        forces = [300.0, 300.0]
        if f is not None and f.lift_off_time >= 1.2:
            planned.setdefault(f.lift_off_time, f.impact_time)
            side, into = (0 if f.foot == 'left' else 1), s + 0.01 - f.lift_off_time
            if into >= 0.06:
                forces[side] = 80.0
            elif f.lift_off_time < 1.9:
                forces[side] = 5.0 if abs(into - 0.02) < 0.005 else 80.0
            else:
                forces[side] = 40.0 if f.lift_off_time < 2.6 else 5.0
        tick.measured(t, tick.planner.state_at(s).xi_ref[:2], forces)
    for g in tick.planner.footsteps():
        if g.lift_off_time in planned and planned[g.lift_off_time] - g.impact_time > 0.05:
            landed.append(g.lift_off_time)
    return landed


def test_a_contact_bouncing_as_the_foot_unloads_is_not_a_lift_off():
    """liftoff_force / liftoff_time: a swing foot is off the ground (and may touch down early) only
    once it has carried at most liftoff_force for liftoff_time; a one-tick bounce to 5 N, or 40 N
    throughout, is not a lift-off (the in-place touchdown 0.3 s early of the predictive/position
    forward push of 2026-12-25). Without them (liftoff_force = touchdown_force, one measurement)
    both count."""
    strict = _touchdowns_with_bouncing_lift_offs(20.0, 0.03)
    loose = _touchdowns_with_bouncing_lift_offs(None, 0.0)
    assert strict and all(lo >= 2.6 for lo in strict)
    assert any(lo < 1.9 for lo in loose) and any(1.9 <= lo < 2.6 for lo in loose)
    import pytest
    from dcm_walking.planning.step_adjustment import StepAdjustmentConfig
    with pytest.raises(ValueError, match='liftoff_force must be at most touchdown_force'):
        StepAdjustmentConfig(True, 0.0, 0.0, 0.5, 0.5, 0.0, 1.0, touchdown_force=60.0, liftoff_force=80.0)
    with pytest.raises(ValueError, match='liftoff_time'):
        StepAdjustmentConfig(True, 0.0, 0.0, 0.5, 0.5, 0.0, 1.0, touchdown_force=60.0, liftoff_time=-0.01)


def _walk_with_an_unloaded_landing(unloaded_for, max_hold=0.3, zmp_out=0.044):
    """4 s at 0.3 m/s; swing feet carry 5 N, stance feet 300 N, except the first foot to land
    after 2 s: it carries 5 N for `unloaded_for` s after its planned impact (a landing foot held
    above the floor: the robot rolled onto its stance sole's outer edge), while the measured ZMP
    sits zmp_out outward of the stance sole's centre line (the soles measured at their footprints).
    Returns (tick, (that foot, its lift-off time, its planned impact))."""
    from dcm_walking.planning.step_adjustment import StepAdjustmentConfig
    sa = StepAdjustmentConfig(True, deadband=1.0, min_remaining_swing=0.1, max_forward=0.3,
                              max_backward=0.2, min_width=0.12, max_width=0.3,
                              hold_force=30.0, max_hold=max_hold, hold_edge=0.01)
    tick, sink, _ = make(heading=False, reference_ns=50 * MS, step_adjustment=sa)
    tick.queue_velocity(0, 0.3, 0.0, 0.0)
    target = None                                # (foot, lift-off, planned impact)
    for k in range(0, 401):
        t = 10 * MS * k
        tick.tick(t)
        s = t / 1e9
        forces = {'left': 300.0, 'right': 300.0}
        f = tick.planner.swing_at(s + 0.01)
        if f is not None:
            forces[f.foot] = 5.0
            if target is None and f.impact_time >= 2.0:
                target = (f.foot, f.lift_off_time, f.impact_time)
        zmp = None
        if target is not None and target[2] <= s + 0.01 < target[2] + unloaded_for:
            forces[target[0]] = 5.0
        soles = {h.foot: (h.x, h.y, h.yaw) for h in tick.planner.footsteps_after(s)[:2]}
        if target is not None and target[2] <= s + 0.01:
            stance = 'left' if target[0] == 'right' else 'right'
            x, y, _ = soles[stance]
            zmp = (x, y + (zmp_out if stance == 'left' else -zmp_out))
        tick.measured(t, tick.planner.state_at(s).xi_ref[:2], [forces['left'], forces['right']], soles, zmp)
    return tick, target


def test_a_landing_foot_that_carries_nothing_holds_the_double_support():
    """hold_force / max_hold / hold_edge (late touchdown): while the foot that landed last has
    carried at most hold_force since its planned impact and the measured ZMP is on the stance
    sole's outer edge, the other foot does not lift off (the double support
    restarts at the last reference tick before its lift-off); the held foot waits at its landing
    pose; a foot loaded at its impact is not held; a foot never loaded is held max_hold at most."""
    tick, (foot, lift, impact) = _walk_with_an_unloaded_landing(0.2)
    fs = tick.planner.footsteps()
    g = next(h for h in fs if h.foot == foot and h.lift_off_time == lift)
    assert g.held_from == impact and g.impact_time > impact and tick.holds >= 2
    assert [h for h in fs if h.held_from is not None] == [g]       # every other landing was loaded
    nxt = min(h.lift_off_time for h in fs if h.lift_off_time is not None and h.lift_off_time > impact)
    assert nxt >= impact + 0.2 - 1e-9                      # the other foot waited for the load
    traj = tick.planner._left if foot == 'left' else tick.planner._right
    e = traj.evaluate(np.linspace(impact, g.impact_time, 7))
    np.testing.assert_allclose(e['pos'], np.tile([g.x, g.y, g.z], (7, 1)), atol=1e-12)
    np.testing.assert_allclose(e['lin_vel'], 0.0, atol=1e-12)
    assert ('landing_holds', '%d' % tick.holds) in tick.diag_pairs()
    # the DCM reference stays C1 across each hold (the replan starts from the old plan's state)
    for t_h in np.arange(impact, g.impact_time + 1e-9, 0.05):
        a, b = tick.planner.state_at(t_h - 1e-6), tick.planner.state_at(t_h + 1e-6)
        np.testing.assert_allclose(a.xi_ref, b.xi_ref, atol=1e-4)
    # never loaded: held up to max_hold (+ one reference tick), then the walk goes on
    tick, (foot, lift, impact) = _walk_with_an_unloaded_landing(10.0, max_hold=0.15)
    g = next(h for h in tick.planner.footsteps() if h.foot == foot and h.lift_off_time == lift)
    assert impact < g.impact_time <= impact + 0.15 + 0.05 + 1e-9
    assert any(h.impact_time > g.impact_time + 0.5 for h in tick.planner.footsteps())
    # loaded at its impact, or unloaded with the ZMP off the outer edge (2 cm in, or on the
    # inner edge: a landing foot slow to load after a backward push): no hold
    for kw in ({'unloaded_for': 0.0}, {'unloaded_for': 0.2, 'zmp_out': 0.02},
               {'unloaded_for': 0.2, 'zmp_out': -0.045}):
        tick, _ = _walk_with_an_unloaded_landing(**kw)
        assert tick.holds == 0 and all(h.held_from is None for h in tick.planner.footsteps())
