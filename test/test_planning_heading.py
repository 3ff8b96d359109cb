"""Heading hold (planning/heading.py): the correction law, the filter, anti-windup, and a closed
loop with the real planner in which every stance foot turns on the floor (yaw slip)."""
import math

import numpy as np
import pytest

from dcm_walking.planning import PAPER_PRESET, InitialState, PlannerConfig, SolePose, WalkingPlanner
from dcm_walking.estimation.imu_heading import heading_from_rotation
from dcm_walking.planning.heading import GoalSender, HeadingConfig, HeadingFeedback


def cfg(**kw):
    d = dict(enabled=True, gain=0.5, max_correction=0.15, max_error=0.3, filter_time_constant=0.0)
    d.update(kw)
    return HeadingConfig(**d)


@pytest.mark.parametrize('bad', [dict(gain=0.0), dict(gain=float('nan')), dict(max_correction=-1.0),
                                 dict(max_error=0.0), dict(filter_time_constant=-0.1),
                                 dict(enabled=1)])
def test_config_refuses_bad_values(bad):
    with pytest.raises(ValueError):
        cfg(**bad)


def test_correction_law_and_saturation():
    h = HeadingFeedback(cfg())
    h.add_measurement(0.0, 0.2)
    # the reference is the heading when the walk starts: no correction yet
    assert h.goal(0.0, 0.3, 0.0, 0.0) == (0.3, 0.0, 0.0)
    h.add_measurement(0.5, 0.2 + 0.1)              # turned 0.1 rad left
    vx, vy, wz = h.goal(0.5, 0.3, 0.0, 0.0)
    assert (vx, vy) == (0.3, 0.0) and wz == pytest.approx(-0.5 * 0.1)
    h.add_measurement(1.0, 0.2 + 0.29)             # 0.29 rad: -0.145 rad/s
    assert h.goal(1.0, 0.3, 0.0, 0.2)[2] == pytest.approx(0.2 - 0.145)
    h.set_rate(1.0, 0.2)                           # the plan turns from t = 1
    # the commanded yaw rate (0.2 rad/s from t = 1) advances the reference: turning as asked is
    # no error, the 0.29 rad stay
    for k in range(1, 51):
        h.add_measurement(1.0 + 0.01 * k, 0.49 + 0.2 * 0.01 * k)
    assert h.goal(1.5, 0.3, 0.0, 0.2)[2] == pytest.approx(0.2 - 0.145, abs=1e-12)
    assert h.reference == pytest.approx(0.2 + 0.1, abs=1e-12)


def test_anti_windup_and_bound():
    h = HeadingFeedback(cfg())
    h.add_measurement(0.0, 0.0)
    h.goal(0.0, 0.0, 0.0, 0.3)
    h.set_rate(0.0, 0.3)
    # the robot does not turn at all for 10 s: the reference stays within max_error of it
    for k in range(1, 21):
        h.add_measurement(0.5 * k, 0.0)
        wz = h.goal(0.5 * k, 0.0, 0.0, 0.3)[2]
    assert h.reference == pytest.approx(0.3)
    assert wz == pytest.approx(0.3 + 0.15)         # saturated at max_correction
    # once it turns, it is not asked to make up the 2.7 rad it missed
    h.add_measurement(10.5, 0.3)
    assert h.goal(10.5, 0.0, 0.0, 0.3)[2] == pytest.approx(0.3 + 0.5 * 0.15)


def test_zero_goal_resets_and_disabled_passes_through():
    h = HeadingFeedback(cfg())
    h.add_measurement(0.0, 0.0)
    h.goal(0.0, 0.3, 0.0, 0.0)
    h.add_measurement(1.0, 0.2)
    assert h.goal(1.0, 0.0, 0.0, 0.0) == (0.0, 0.0, 0.0)   # stop: no correction
    assert h.reference is None
    assert h.goal(1.5, 0.3, 0.0, 0.0) == (0.3, 0.0, 0.0)   # new walk holds the new heading
    assert h.reference == pytest.approx(0.2)
    off = HeadingFeedback(cfg(enabled=False))
    off.add_measurement(0.0, 0.0)
    off.goal(0.0, 0.3, 0.0, 0.0)
    off.add_measurement(1.0, 0.4)
    assert off.goal(1.0, 0.3, 0.0, 0.05) == (0.3, 0.0, 0.05)


def test_unwrap_and_low_pass():
    h = HeadingFeedback(cfg())
    h.add_measurement(0.0, math.pi - 0.01)
    h.goal(0.0, 0.3, 0.0, 0.0)
    # a step from pi - 0.01 to -pi + 0.01 is +0.02 rad, not -2 pi
    h.add_measurement(0.01, -math.pi + 0.01)
    assert h.heading == pytest.approx(math.pi + 0.01)
    assert h.error == pytest.approx(0.02)
    # first-order response of the error: after one time constant 63 % of a step
    g = HeadingFeedback(cfg(filter_time_constant=0.5))
    g.add_measurement(0.0, 0.0)
    g.goal(0.0, 0.3, 0.0, 0.0)
    for k in range(1, 51):
        g.add_measurement(0.01 * k, 0.1)
    assert g.error == pytest.approx(0.1 * (1 - math.exp(-1.0)), rel=1e-9)
    # a commanded turn is followed without lag: no error however long the filter
    r = HeadingFeedback(cfg(filter_time_constant=2.0))
    r.add_measurement(0.0, 0.0)
    r.goal(0.0, 0.0, 0.0, 0.3)
    r.set_rate(0.8, 0.3)        # the plan starts turning at 0.8 s (initial double support)
    for k in range(1, 301):
        r.add_measurement(0.01 * k, 0.3 * max(0.0, 0.01 * k - 0.8))
    assert abs(r.error) < 1e-12 and r.goal(3.0, 0.0, 0.0, 0.3)[2] == pytest.approx(0.3)
    # had the reference turned from the command (t = 0), that lag would read as a 0.24 rad error
    late = HeadingFeedback(cfg())
    late.add_measurement(0.0, 0.0)
    late.goal(0.0, 0.0, 0.0, 0.3)
    late.set_rate(0.0, 0.3)
    late.add_measurement(0.8, 0.0)
    assert late.error == pytest.approx(-0.24)


def test_heading_from_rotation():
    yaw = 0.7
    Rz = np.array([[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0], [0, 0, 1]])
    assert heading_from_rotation(Rz, [1.0, 0.0, 0.0]) == pytest.approx(yaw)
    assert heading_from_rotation(Rz, [-1.0, 0.0, 0.0]) == pytest.approx(yaw - math.pi)
    with pytest.raises(ValueError):
        heading_from_rotation(np.eye(3), [0.0, 0.0, 1.0])


def _walk_with_slip(enabled: bool, slip_per_step: float, t_end: float = 30.0, yaw_rate: float = 0.0,
                    t_stop: float = None):
    """The planner as the node runs it (replan every 0.5 s), driving a 'robot' that follows the plan
    exactly except that each new stance foot turns by slip_per_step on the floor: the world heading
    is the plan's heading plus the slip accumulated so far (invisible to the plan)."""
    config = PlannerConfig.from_dict(PAPER_PRESET)
    p = WalkingPlanner(config)
    p.initialize(InitialState(0.0, SolePose(0.0, 0.07, 0.0, 0.0), SolePose(0.0, -0.07, 0.0, 0.0), (0.0, 0.0)))
    h = HeadingFeedback(cfg(enabled=enabled, filter_time_constant=0.5))
    sender = GoalSender(p, h)
    dt, heading, goals = 0.01, [], []
    t_stop = t_end if t_stop is None else t_stop
    for k in range(int(round(t_end / dt)) + 1):
        t = k * dt
        landed = sum(1 for f in p.footsteps() if f.lift_off_time is not None and f.impact_time <= t)
        psi_world = float(p.state_at(t).yaw_world_torso) + slip_per_step * landed
        h.add_measurement(t, psi_world)
        heading.append(psi_world)
        if k % 50 == 0:
            walking = 1.0 <= t < t_stop
            goals.append(sender.update(t, (0.2, 0.0, yaw_rate) if walking else (0.0, 0.0, 0.0)))
            p.advance(t)
            p.ensure_horizon(t)
    n_steps = sum(1 for f in p.footsteps() if f.lift_off_time is not None and f.impact_time <= t_end)
    return np.array(heading), goals, n_steps


def test_closed_loop_holds_heading_against_yaw_slip():
    slip = 0.02  # rad per step, the order measured on iCub in MuJoCo with the default soft friction
    open_loop, _, n = _walk_with_slip(False, slip)
    closed, goals, n2 = _walk_with_slip(True, slip)
    assert n >= 25 and abs(n2 - n) <= 2          # it walks (the start is not held up by the corrections)
    assert open_loop[-1] == pytest.approx(slip * n, rel=0.05)   # the veer without feedback: n slips
    # with feedback the heading error settles near drift / gain (0.02 rad per 0.85 s step / 0.5 /s)
    drift = slip / PAPER_PRESET['footsteps']['nominal_step_duration']
    assert abs(closed[-1]) < 2.0 * drift / 0.5
    assert np.max(np.abs(closed[-500:])) < 2.0 * drift / 0.5
    assert np.max(np.abs(closed)) < 0.3 * open_loop[-1]
    # and it turns against the slip: negative yaw-rate corrections, within the bound
    wz = np.array([g[2] for g in goals])
    assert np.all(wz >= -0.15 - 1e-12) and np.mean(wz[-20:]) < -0.5 * drift


def test_commanded_turn_is_not_an_error():
    """No slip, a 0.2 rad/s turn for 8 s then stop: the hold must not add to the turn (its
    reference starts turning when the plan does, not when the command arrives)."""
    open_loop, _, _ = _walk_with_slip(False, 0.0, t_end=14.0, yaw_rate=0.2, t_stop=9.0)
    closed, goals, _ = _walk_with_slip(True, 0.0, t_end=14.0, yaw_rate=0.2, t_stop=9.0)
    assert open_loop[-1] == pytest.approx(1.6, rel=0.15)
    # measured: 1.765 vs 1.700 rad (the plan's torso yaw turns in steps, during the swings only);
    # with the reference turning from the command it was 1.880
    assert abs(closed[-1] - open_loop[-1]) < 0.08
    corr = np.array([g[2] for g in goals if g[0] != 0.0]) - 0.2
    assert np.max(np.abs(corr)) < 0.04          # measured 0.031 (0.08 with the old reference)


def test_imu_heading_from_the_urdf_mounting():
    """iCub's IMU is mounted rotated on root_link, whose x axis points backward: a base yawed by
    a has the heading a + pi, whatever the IMU's own axes (roll and pitch of Rz Ry Rx leave the forward axis's yaw), and
    bad quaternions are refused."""
    import pinocchio as pin
    from dcm_walking.estimation.imu_heading import ImuHeading
    from dcm_walking.robot.icub import BASE, IMU, IcubModel
    robot = IcubModel('iCubGazeboV2_7')
    m = robot.model
    R_base_imu = (m.frames[m.getFrameId(BASE)].placement.inverse() * m.frames[m.getFrameId(IMU)].placement).rotation
    ih = ImuHeading(robot)
    for a in (0.0, 0.4, -2.5):
        R_world_imu = pin.utils.rpyToMatrix(0.05, -0.1, a) @ R_base_imu     # slight roll / pitch too
        q = pin.Quaternion(R_world_imu)
        psi = ih.heading([q.x, q.y, q.z, q.w])
        assert math.remainder(psi - (a + math.pi), 2 * math.pi) == pytest.approx(0.0, abs=1e-9)
    for bad in ([math.nan, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 3.0]):
        with pytest.raises(ValueError):
            ih.heading(bad)
