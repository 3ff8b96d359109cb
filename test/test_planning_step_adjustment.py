"""DCM step adjustment (planning/step_adjustment.py): eq. (SA-1) against its closed form, the new
plan through the measured DCM, C1 DCM / continuous CoM, ZMP and swing foot at the adjustment,
the step limits, the deadband, and a closed LIPM loop that a push topples without it."""
import math
from dataclasses import replace

import numpy as np
import pytest

from dcm_walking.planning import PAPER_PRESET, InitialState, PlannerConfig, SolePose, WalkingPlanner
from dcm_walking.planning.step_adjustment import StepAdjustmentConfig, landing_shift

CFG = PlannerConfig.from_dict(PAPER_PRESET)
W = CFG.dcm.omega
SA = StepAdjustmentConfig(enabled=True, deadband=0.0, min_remaining_swing=0.05, max_forward=0.5,
                          max_backward=0.5, min_width=0.10, max_width=0.6)


def walking(speed=0.2, t_end=4.0):
    p = WalkingPlanner(CFG)
    p.initialize(InitialState(0.0, SolePose(0.0, 0.08, 0.0, 0.0), SolePose(0.0, -0.08, 0.0, 0.0), (0.0, 0.0)))
    p.set_goal(speed, 0.0, 0.0, 0.5)
    for k in range(0, int(round(t_end / 0.01)) + 1):
        p.advance(k * 0.01)
    return p


def mid_swing(p, t_from):
    f = next(f for f in p.footsteps() if f.lift_off_time is not None and f.lift_off_time > t_from)
    return f, round(0.5 * (f.lift_off_time + f.impact_time), 2)


def test_shift_is_sa1_and_the_new_plan_passes_through_the_measured_dcm():
    p = walking()
    f, t = mid_swing(p, 3.0)
    old_steps = p.footsteps()
    tau = next(s.tau for s in p.dcm_steps() if abs(s.t_lift_off - f.lift_off_time) < 1e-9)
    before = p.sample_times(np.array([t - 0.2, t - 0.01]))
    xi_ref = p.state_at(t).xi_ref[:2]
    e = np.array([0.01, -0.015])
    d = p.adjust_step(t, xi_ref + e, SA)
    np.testing.assert_allclose(d, e * math.exp(W * (tau - t)), atol=1e-12)
    # the reference now passes through the measured DCM at t
    np.testing.assert_allclose(p.state_at(t).xi_ref[:2], xi_ref + e, atol=1e-9)
    # the past is unchanged
    after = p.sample_times(np.array([t - 0.2, t - 0.01]))
    for name in ("xi_ref", "p_world_com", "p_world_lsole", "p_world_rsole"):
        np.testing.assert_array_equal(getattr(before, name), getattr(after, name))
    # this landing and every later footprint moved by d, the earlier ones did not
    new_steps = p.footsteps()
    assert len(new_steps) == len(old_steps)
    for a, b in zip(old_steps, new_steps):
        moved = a.impact_time >= f.impact_time
        np.testing.assert_allclose([b.x - a.x, b.y - a.y], d if moved else [0.0, 0.0], atol=1e-12)
        assert (a.impact_time, a.lift_off_time, a.yaw) == (b.impact_time, b.lift_off_time, b.yaw)


def test_dcm_c1_com_zmp_and_swing_foot_continuous_after_an_adjustment():
    p = walking()
    f, t = mid_swing(p, 3.0)
    p.adjust_step(t, p.state_at(t).xi_ref[:2] + np.array([0.02, 0.01]), SA)
    D = p.dcm_trajectory
    # C1 DCM and continuous CoM exactly at every segment boundary from the previous one to t
    for i in range(1, len(D.t0)):
        if D.t0[i] < t - 1.0:
            continue
        a, b = D.evaluate_segment(i - 1, D.t0[i]), D.evaluate_segment(i, D.t0[i])
        for key in ("xi", "xi_dot", "com", "com_dot"):
            if key != "com" and abs(D.t0[i] - t) < 1e-12:
                continue   # at t the DCM jumps to the measured one (by design), so does xdot (eq. (3))
            assert np.max(np.abs(a[key] - b[key])) < 1e-9, (key, D.t0[i])
    # the CoM does not jump at t (it integrates the new DCM from the old CoM)
    s = p.sample(t - 1e-6, 3, 1e-6)
    assert np.max(np.abs(np.diff(s.p_world_com[:, :2], axis=0))) < 1e-6
    # the swing foot: continuous position and velocity at t, lands on the moved footprint at rest
    side = f.foot
    for dt in (1e-4, 1e-6):
        s = p.sample(t - dt, 3, dt)
        pos = getattr(s, 'p_world_lsole' if side == 'left' else 'p_world_rsole')
        vel = getattr(s, 'v_world_lsole' if side == 'left' else 'v_world_rsole')
        assert np.max(np.abs(np.diff(pos, axis=0))) < 2 * dt, dt
        assert np.max(np.abs(np.diff(vel, axis=0))) < 1e-2, dt
    g = next(g for g in p.footsteps() if g.foot == side and g.impact_time == f.impact_time)
    land = p.state_at(f.impact_time)
    np.testing.assert_allclose(getattr(land, 'p_world_lsole' if side == 'left' else 'p_world_rsole')[:2],
                               [g.x, g.y], atol=1e-12)
    np.testing.assert_allclose(getattr(land, 'v_world_lsole' if side == 'left' else 'v_world_rsole'),
                               0.0, atol=1e-12)


def test_limits_and_deadband():
    p = walking()
    f, t = mid_swing(p, 3.0)
    stance = [g for g in p.footsteps() if g.foot != f.foot and g.impact_time <= t][-1]
    inward = -0.5 if f.foot == 'left' else 0.5
    tight = StepAdjustmentConfig(True, 0.0, 0.05, 0.05, 0.05, 0.12, 0.2)
    xi = p.state_at(t).xi_ref[:2]
    d = p.adjust_step(t, xi + np.array([0.3, inward]), tight)
    g = next(g for g in p.footsteps() if g.impact_time == f.impact_time and g.foot == f.foot)
    assert abs(g.y - stance.y) == pytest.approx(0.12)     # never closer than min_width
    assert g.x - stance.x == pytest.approx(0.05)          # never further than max_forward
    assert d is not None
    # below the deadband, and too late in the swing: nothing moves
    q = walking()
    f, t = mid_swing(q, 3.0)
    steps = q.footsteps()
    big = StepAdjustmentConfig(True, 0.05, 0.05, 0.5, 0.5, 0.1, 0.6)
    assert q.adjust_step(t, q.state_at(t).xi_ref[:2] + 0.001, big) is None
    late = f.impact_time - 0.02
    assert q.adjust_step(late, q.state_at(late).xi_ref[:2] + 0.05, SA) is None
    assert q.footsteps() == steps


def test_landing_shift_rotates_with_the_stance_foot():
    cfg = StepAdjustmentConfig(True, 0.0, 0.0, 0.1, 0.1, 0.1, 0.3)
    # stance facing +y (yaw pi/2): forward is +y, the left foot lands at -x of a right stance
    d = landing_shift(cfg, W, 0.0, 0.0, (0.0, 1.0), (0.0, 0.0), (-0.14, 0.0), (0.0, 0.0), math.pi / 2, 'left')
    np.testing.assert_allclose(d, [0.0, 0.1], atol=1e-12)   # clipped at max_forward along +y


def simulate_push(adjust: bool, push_dv):
    """LIPM (xi_dot = omega (xi - r)) with the plan's ZMP plus a DCM P law (eq. (7) without I),
    the ZMP clipped to the soles in contact (support polygon); a push adds push_dv [m/s] of CoM
    velocity (the DCM jumps by push_dv / omega) in the middle of a left swing. Returns the
    largest DCM error."""
    p = walking(0.2, 2.0)
    f, t_push = mid_swing(p, 2.5)
    dt, k_dcm = 0.01, 2.0
    x = p.state_at(2.0).p_world_com[:2].copy()
    xi = p.state_at(2.0).xi_ref[:2].copy()
    worst = 0.0
    geo = CFG.foot
    for k in range(200, 700):
        t = k * 0.01
        p.advance(t)
        if abs(t - t_push) < 1e-9:
            xi = xi + np.asarray(push_dv) / W
        if adjust and k % 5 == 0:
            p.adjust_step(t, xi, SA)
        s = p.state_at(t)
        r = s.p_world_zmp[:2] + (1.0 + k_dcm / W) * (xi - s.xi_ref[:2]) - 0 * x
        # clip to the sole(s) in contact (axis aligned: straight walking)
        feet = [s.p_world_lsole[:2]] * bool(s.contact_left) + [s.p_world_rsole[:2]] * bool(s.contact_right)
        lo = np.min(feet, axis=0) - [geo.foot_back, geo.foot_width / 2]
        hi = np.max(feet, axis=0) + [geo.foot_front, geo.foot_width / 2]
        r = np.clip(r, lo, hi)
        xi = xi + dt * W * (xi - r)
        worst = max(worst, float(np.linalg.norm(xi - s.xi_ref[:2])))
        if worst > 0.5:
            break
    return worst


@pytest.mark.parametrize('push_dv', [(0.0, 0.35), (0.5, 0.0), (-0.5, 0.0)],
                         ids=['outward', 'forward', 'backward'])
def test_closed_loop_lipm_survives_a_push_only_with_step_adjustment(push_dv):
    # (a push towards the stance side needs the stance foot to step first: a quicker double
    # support, i.e. step timing adaptation, which is not done)
    assert simulate_push(False, push_dv) > 0.5          # the ZMP saturates: the DCM runs away
    assert simulate_push(True, push_dv) < 0.15          # the swing foot lands where it catches it


def test_deadbands_act_per_axis_of_the_stance_sole():
    """forward_deadband along the stance sole's +x, deadband backward (without backward_deadband)
    and sideways: only the part
    beyond them is stepped out (a yawed stance: the axes turn with it)."""
    cfg = StepAdjustmentConfig(True, 0.01, 0.0, 0.5, 0.5, 0.0, 1.0, forward_deadband=0.06)
    yaw = math.pi / 2                                   # stance facing world +y
    R = np.array([[0.0, -1.0], [1.0, 0.0]])
    stance, landing = np.zeros(2), R @ np.array([0.1, 0.2])   # left foot ahead and beside
    grow = math.exp(W * 0.3)

    def shift(e_stance):
        xi_ref = np.array([0.3, 0.4])
        return landing_shift(cfg, W, 0.0, 0.3, xi_ref + R @ np.asarray(e_stance, float), xi_ref,
                             landing, stance, yaw, 'left')
    assert shift([0.05, 0.0]) is None                                    # forward, within 6 cm
    np.testing.assert_allclose(shift([0.08, 0.0]), R @ [0.02 * grow, 0.0], atol=1e-12)
    np.testing.assert_allclose(shift([-0.05, 0.0]), R @ [-0.04 * grow, 0.0], atol=1e-12)   # backward: 1 cm
    np.testing.assert_allclose(shift([0.05, 0.03]), R @ [0.0, 0.02 * grow], atol=1e-12)    # sideways only
    assert shift([0.0, 0.005]) is None
    # backward_deadband along -x: the walk's own lag behind the plan can be left to the DCM law
    # while sideways errors are still stepped out from 1 cm
    cfg = replace(cfg, backward_deadband=0.03)
    assert shift([-0.025, 0.0]) is None
    np.testing.assert_allclose(shift([-0.05, 0.0]), R @ [-0.02 * grow, 0.0], atol=1e-12)
    np.testing.assert_allclose(shift([-0.02, 0.03]), R @ [0.0, 0.02 * grow], atol=1e-12)
    np.testing.assert_allclose(shift([0.08, 0.0]), R @ [0.02 * grow, 0.0], atol=1e-12)    # forward: unchanged
    for bad in ({'forward_deadband': -0.1}, {'backward_deadband': -0.1}, {'backward_deadband': math.nan}):
        with pytest.raises(ValueError, match=next(iter(bad))):
            StepAdjustmentConfig(True, 0.0, 0.0, 0.5, 0.5, 0.0, 1.0, **bad)


def test_ankle_share_leaves_what_the_stance_zmp_can_absorb_to_the_dcm_law():
    """(SA-2): an error e with |e| <= room (1 - exp(-omega T)) per axis is absorbed by a ZMP held
    within the sole (the LIPM's end-of-step DCM returns to the plan's, closed form), so it moves
    no landing; the part beyond it is stepped out by (SA-1). Room is measured from the planned
    ZMP to the sole's edge in the error's direction."""
    from dcm_walking.planning.step_adjustment import ankle_room
    foot = CFG.foot
    cfg = StepAdjustmentConfig(True, 0.0, 0.0, 0.5, 0.5, 0.0, 1.0, ankle_share=1.0)
    stance, zmp, landing = np.zeros(2), np.array([0.01, -0.005]), np.array([0.0, 0.2])
    T = 0.3
    grow = math.exp(W * T)
    room = {'fwd': foot.foot_front - 0.01, 'bwd': foot.foot_back + 0.01,
            'left': 0.5 * foot.foot_width + 0.005, 'right': 0.5 * foot.foot_width - 0.005}
    np.testing.assert_allclose(ankle_room(foot, zmp, [1.0, 1.0]), [room['fwd'], room['left']])
    np.testing.assert_allclose(ankle_room(foot, zmp, [-1.0, -1.0]), [room['bwd'], room['right']])

    def shift(e):
        xi_ref = np.array([0.05, 0.02])
        return landing_shift(cfg, W, 0.0, T, xi_ref + np.asarray(e, float), xi_ref, landing, stance,
                             0.0, 'left', foot=foot, p_world_zmp=zmp)
    for axis, e_dir, key in ((1, 1.0, 'left'), (1, -1.0, 'right'), (0, 1.0, 'fwd'), (0, -1.0, 'bwd')):
        limit = room[key] * (1.0 - 1.0 / grow)
        e = np.zeros(2)
        e[axis] = 0.999 * e_dir * limit
        assert shift(e) is None, key
        # the LIPM: a ZMP moved by d = e / (1 - exp(-omega T)) (within the room) ends the step on the plan
        d = e / (1.0 - 1.0 / grow)
        assert abs(d[axis]) <= room[key]
        np.testing.assert_allclose(e * grow - d * (grow - 1.0), 0.0, atol=1e-12)
        e[axis] = e_dir * (limit + 0.01)
        want = np.zeros(2)
        want[axis] = e_dir * 0.01 * grow
        np.testing.assert_allclose(shift(e), want, atol=1e-12)
    # without the planned ZMP (or with ankle_share 0) the fixed deadbands alone act
    e = np.array([0.0, 0.01])
    np.testing.assert_allclose(landing_shift(cfg, W, 0.0, T, e, np.zeros(2), landing, stance, 0.0, 'left'),
                               [0.0, 0.01 * grow], atol=1e-12)
    with pytest.raises(ValueError, match='ankle_share'):
        StepAdjustmentConfig(True, 0.0, 0.0, 0.5, 0.5, 0.0, 1.0, ankle_share=-1.0)


def test_early_touchdown_lands_the_swing_foot_where_it_is_and_the_plan_goes_on_earlier():
    """WalkingPlanner.touch_down: the swing foot's footprint becomes its reference pose at t,
    impact t; the DCM stays C1 and the CoM and ZMP continuous at t, the past is unchanged, both
    feet are in contact after t, and the next steps come earlier by the time saved (same DS)."""
    p = walking()
    f, t = mid_swing(p, 3.0)
    old = p.footsteps()
    side = "lsole" if f.foot == "left" else "rsole"
    eps = 1e-7
    past = p.sample_times(np.array([t - 0.3, t - 0.05]))
    s0, s_minus = p.state_at(t), p.state_at(t - eps)
    landed = p.touch_down(t)
    assert landed.impact_time == t and landed.retargets == ()
    np.testing.assert_allclose([landed.x, landed.y], getattr(s0, "p_world_" + side)[:2], atol=1e-12)
    s1, s_plus = p.state_at(t), p.state_at(t + eps)
    for name in ("xi_ref", "xi_dot_ref", "p_world_com", "v_world_com"):
        np.testing.assert_allclose(getattr(s1, name), getattr(s0, name), atol=1e-9)
    np.testing.assert_allclose(s_plus.p_world_zmp, s_minus.p_world_zmp, atol=1e-5)
    after = p.sample_times(np.array([t - 0.3, t - 0.05]))
    np.testing.assert_array_equal(past.xi_ref, after.xi_ref)
    assert s_plus.contact_left and s_plus.contact_right
    # the landed foot holds its pose on the ground until its next lift-off
    nxt = next(g for g in p.footsteps() if g.foot == f.foot and g.impact_time > t)
    hold = p.sample_times(np.linspace(t + 1e-3, nxt.lift_off_time - 1e-3, 7))
    np.testing.assert_allclose(getattr(hold, "p_world_" + side)[:, :2], [[landed.x, landed.y]] * 7, atol=1e-12)
    np.testing.assert_allclose(getattr(hold, "p_world_" + side)[:, 2], 0.0, atol=1e-12)
    # the other foot lifts off a DS after t, as it did a DS after the planned impact
    lift_old = next(g.lift_off_time for g in old if g.lift_off_time is not None and g.lift_off_time > f.impact_time)
    lift_new = next(g.lift_off_time for g in p.footsteps() if g.lift_off_time is not None and g.lift_off_time > t)
    assert abs((lift_new - t) - (lift_old - f.impact_time)) < 1e-9 and lift_new < lift_old - 0.1
    # no swing left at t, nothing to land twice
    assert p.swing_at(t) is None and p.touch_down(t) is None


def test_step_timing_cuts_the_impact_when_the_step_limits_clip_the_landing():
    """(SA-3): with the landing clipped at max_forward, the impact (and everything after it) comes
    earlier by the cut that leaves the least error; for that cut the shift is
    e exp(omega (tau - c - t)) - E (1 - exp(-omega c)) clipped; the DCM stays C1, the CoM
    continuous, the swing foot continuous at t and at rest on the moved footprint at the new
    impact; an unclipped landing keeps its timing."""
    from dcm_walking.planning.step_adjustment import landing_and_cut
    p = walking()
    f = next(f for f in p.footsteps() if f.lift_off_time is not None and f.lift_off_time > 3.0)
    t = round(f.lift_off_time + 0.04, 2)
    stance = [g for g in p.footsteps() if g.foot != f.foot and g.impact_time <= t][-1]
    old = p.footsteps()
    tight = StepAdjustmentConfig(True, 0.0, 0.05, f.x - stance.x + 0.02, 0.5, 0.1, 0.6,
                                 max_time_cut=0.1, time_cut_cost=0.01)
    no_cut = StepAdjustmentConfig(True, 0.0, 0.05, f.x - stance.x + 0.02, 0.5, 0.1, 0.6)
    e = np.array([0.03, 0.0])
    xi_m = p.state_at(t).xi_ref[:2] + e
    i0 = int(np.searchsorted(p.dcm_trajectory.t0, t, side="right")) - 1
    E = p.dcm_trajectory.E[i0].copy()
    tau = next(s.tau for s in p.dcm_steps() if abs(s.t_lift_off - f.lift_off_time) < 1e-9)
    side = "lsole" if f.foot == "left" else "rsole"
    s_minus = p.sample(t - 1e-6, 2, 1e-6)
    d = p.adjust_step(t, xi_m, tight)
    c = p.last_cut
    assert 0.0 < c <= 0.1 + 1e-12
    # the shift is (SA-3) for that cut, clipped at max_forward
    want = e * math.exp(W * (tau - c - t)) - E * (1.0 - math.exp(-W * c))
    g = next(g for g in p.footsteps() if g.foot == f.foot and g.lift_off_time == f.lift_off_time)
    assert g.x - stance.x == pytest.approx(tight.max_forward) and want[0] > d[0]
    assert g.impact_time == pytest.approx(f.impact_time - c) and g.retime == (t, f.impact_time)
    # everything after it comes earlier by c and moves by d
    for a, b in zip(old, p.footsteps()):
        if a.impact_time > f.impact_time + 1e-9:
            assert b.impact_time == pytest.approx(a.impact_time - c)
            assert b.lift_off_time == pytest.approx(a.lift_off_time - c)
            np.testing.assert_allclose([b.x - a.x, b.y - a.y], d, atol=1e-12)
    # less error left to the DCM law than with the planned timing
    q = walking()
    q.adjust_step(t, xi_m, no_cut)
    assert (np.linalg.norm(p.state_at(t).xi_ref[:2] - xi_m)
            < np.linalg.norm(q.state_at(t).xi_ref[:2] - xi_m) - 1e-3)
    # C1 DCM and continuous CoM at every boundary after t
    D = p.dcm_trajectory
    for i in range(1, len(D.t0)):
        if D.t0[i] <= t + 1e-9:
            continue
        a, b = D.evaluate_segment(i - 1, D.t0[i]), D.evaluate_segment(i, D.t0[i])
        for key in ("xi", "xi_dot", "com", "com_dot"):
            assert np.max(np.abs(a[key] - b[key])) < 1e-9, (key, D.t0[i])
    # the swing foot: position continuous at t, faster after it, at rest on the footprint at impact
    s_plus = p.sample(t + 1e-6, 2, 1e-6)
    pos = np.vstack([getattr(s_minus, "p_world_" + side), getattr(s_plus, "p_world_" + side)])
    assert np.max(np.abs(np.diff(pos, axis=0))) < 1e-4
    land = p.state_at(g.impact_time)
    np.testing.assert_allclose(getattr(land, "p_world_" + side)[:2], [g.x, g.y], atol=1e-12)
    np.testing.assert_allclose(getattr(land, "p_world_" + side)[2], 0.0, atol=1e-12)
    np.testing.assert_allclose(getattr(land, "v_world_" + side), 0.0, atol=1e-9)
    assert not getattr(p.state_at(g.impact_time - 1e-3), "contact_" + f.foot)
    assert getattr(p.state_at(g.impact_time + 1e-3), "contact_" + f.foot)
    # not twice in a swing; an unclipped landing keeps its timing (cut 0, the SA-1 shift)
    p.adjust_step(t + 0.02, p.state_at(t + 0.02).xi_ref[:2] + e, tight)
    assert p.last_cut == 0.0
    wide = StepAdjustmentConfig(True, 0.0, 0.05, 0.5, 0.5, 0.1, 0.6, max_time_cut=0.1, time_cut_cost=0.01)
    shift, cut = landing_and_cut(wide, W, 0.0, 0.3, e, (0.0, 0.0), (0.2, 0.1), (0.0, 0.0), 0.0, 'left',
                                 E_eos=np.array([0.05, 0.03]), max_cut=0.1)
    assert cut == 0.0
    np.testing.assert_allclose(shift, e * math.exp(W * 0.3), atol=1e-12)
