"""Swing foot (cubic / quintic), stance feet constant, contact schedule, torso reference, sampling API."""
import copy
import math
import time

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from dcm_walking.planning import (PAPER_PRESET, FootTrajectory, InitialState, PlannerConfig,
                                  SolePose, WalkingPlanner)
from dcm_walking.planning.config import SwingConfig


def planner(interp="cubic", apex=0.5, pitch=0.1):
    d = copy.deepcopy(PAPER_PRESET)
    d["swing"].update(interpolation=interp, apex_time_ratio=apex, torso_pitch=pitch)
    p = WalkingPlanner(PlannerConfig.from_dict(d))
    p.initialize(InitialState(0.0, SolePose(0.0, 0.08, 0.0, 0.0), SolePose(0.0, -0.08, 0.0, 0.0), (0.0, 0.0)))
    p.set_goal(0.2, 0.2, 0.0, 0.3)
    for t in np.arange(0.0, 6.0, 0.1):
        p.advance(float(t))
    return p


def swings(p, side):
    fs = [f for f in p.footsteps() if f.foot == side]
    return list(zip(fs[:-1], fs[1:]))


def foot(p, side):
    return p._left if side == "left" else p._right


@pytest.mark.parametrize("interp", ["cubic", "quintic"])
@pytest.mark.parametrize("apex", [0.5, 0.3])
def test_swing_boundary_conditions(interp, apex):
    p = planner(interp, apex)
    h = p.config.swing.step_height
    n = 0
    for side in ("left", "right"):
        tr = foot(p, side)
        for prev, f in swings(p, side)[:4]:
            t0, t1 = f.lift_off_time, f.impact_time
            e = tr.evaluate(np.array([t0, t1]))
            assert np.allclose(e["lin_vel"], 0.0, atol=1e-12) and np.allclose(e["yaw_rate"], 0.0, atol=1e-12)
            assert np.allclose(e["pos"][0], prev.position, atol=1e-12)
            assert np.allclose(e["pos"][1], f.position, atol=1e-12)
            assert e["yaw"][1] == pytest.approx(f.yaw, abs=1e-12)
            ta = t0 + apex * (t1 - t0)
            ea = tr.evaluate(ta)
            assert ea["pos"][0, 2] == pytest.approx(h, abs=1e-12)
            assert ea["lin_vel"][0, 2] == pytest.approx(0.0, abs=1e-9)
            tt = np.linspace(t0, t1, 2001)
            z = tr.evaluate(tt)["pos"][:, 2]
            assert z.max() <= h + 1e-12 and z.min() >= -1e-12
            if interp == "quintic":
                assert np.allclose(e["lin_acc"], 0.0, atol=1e-9) and np.allclose(e["yaw_acc"], 0.0, atol=1e-9)
                # C2 at the apex
                ev = tr.evaluate(np.array([ta - 1e-9, ta + 1e-9]))
                assert abs(ev["lin_acc"][0, 2] - ev["lin_acc"][1, 2]) < 1e-4
            # velocities are the derivatives of the positions
            ee = tr.evaluate(tt)
            fd = np.gradient(ee["pos"], tt, axis=0)
            assert np.max(np.abs(fd[2:-2] - ee["lin_vel"][2:-2])) < 1e-3
            n += 1
    assert n == 8


def test_stance_exactly_constant_and_contacts():
    p = planner()
    t = np.arange(0.0, p.footsteps()[-1].impact_time + 1.0, 0.001)
    s = p.sample_times(t)
    for side, pos, yaw, contact in (("left", s.p_world_lsole, s.yaw_world_lsole, s.contact_left),
                                    ("right", s.p_world_rsole, s.yaw_world_rsole, s.contact_right)):
        fs = [f for f in p.footsteps() if f.foot == side]
        for j, f in enumerate(fs):
            end = fs[j + 1].lift_off_time if j + 1 < len(fs) else np.inf
            m = (t >= f.impact_time) & (t <= end)
            assert np.all(pos[m] == f.position) and np.all(yaw[m] == f.yaw)
            assert np.all(contact[m])
            if j + 1 < len(fs):
                sw = (t > fs[j + 1].lift_off_time) & (t < fs[j + 1].impact_time)
                assert sw.any() and not np.any(contact[sw])
    assert np.all(s.contact_left | s.contact_right)  # never both feet in the air


def test_torso_reference():
    p = planner(pitch=0.1)
    s = p.sample(0.0, 8000, 0.001)
    yaw = 0.5 * (s.yaw_world_lsole + s.yaw_world_rsole)
    assert np.allclose(s.yaw_world_torso, yaw, atol=1e-12)
    R = Rotation.from_euler("ZY", np.stack([s.yaw_world_torso, np.full(8000, 0.1)], axis=1))
    q = R.as_quat()
    assert np.allclose(np.abs(np.sum(q * s.quat_world_torso, axis=1)), 1.0, atol=1e-12)
    fd = np.gradient(s.yaw_world_torso, s.t)
    assert np.max(np.abs(fd[1:-1] - s.yaw_rate_world_torso[1:-1])) < 2e-3
    assert np.max(np.abs(np.diff(s.yaw_world_torso))) < 1e-3  # smooth


def test_sampling_api_shapes_and_speed():
    p = planner()
    s = p.sample(1.0, 300, 0.01)
    assert len(s) == 300 and s.t[0] == 1.0 and s.t[-1] == pytest.approx(3.99)
    for name in ("xi_ref", "xi_dot_ref", "p_world_com", "v_world_com", "a_world_com", "p_world_zmp",
                 "p_world_lsole", "v_world_lsole", "p_world_rsole", "v_world_rsole"):
        assert getattr(s, name).shape == (300, 3), name
    for name in ("yaw_world_lsole", "yaw_rate_world_lsole", "yaw_world_torso", "contact_left"):
        assert getattr(s, name).shape == (300,), name
    assert s.quat_world_torso.shape == (300, 4) and s.contact_left.dtype == bool
    one = p.state_at(1.5)
    assert np.allclose(one.xi_ref, s.xi_ref[50]) and one.contact_left == s.contact_left[50]
    best = math.inf
    for _ in range(20):
        t0 = time.perf_counter()
        p.sample(1.0, 300, 0.01)
        best = min(best, time.perf_counter() - t0)
    assert best < 5e-3
    fs = p.footsteps()
    assert fs[0].impact_time == 0.0 and {fs[0].foot, fs[1].foot} == {"left", "right"}
    assert all(a.impact_time <= b.impact_time for a, b in zip(fs, fs[1:]))
    assert fs[2].frame in ("l_sole", "r_sole")


def test_foot_trajectory_rejects_empty():
    with pytest.raises(ValueError):
        FootTrajectory(SwingConfig(0.02, 0.5, "cubic", 0.0), [])


def test_yaw_to_quat():
    from dcm_walking.planning.geometry import yaw_to_quat_xyzw
    y = np.linspace(-3, 3, 7)
    assert np.allclose(np.abs(np.sum(yaw_to_quat_xyzw(y) * Rotation.from_euler("z", y[:, None]).as_quat(), axis=1)), 1.0)


@pytest.mark.parametrize("retimed", [False, True])
def test_a_held_landing_waits_at_rest_at_its_pose(retimed):
    """Footstep.held_from (late touchdown, WalkingPlanner.hold_landing): the swing ends at its
    first impact (also when it was retimed earlier, SA-3) and the foot then rests at its landing
    pose until the later impact_time: position continuous, zero velocity, out of contact."""
    from dcm_walking.planning.footsteps import Footstep
    start = Footstep("left", 0.0, None, math.nan, 0.0, 0.08, 0.0, 0.0)
    # a 0.4 s swing to (0.2, 0.1) landed at 0.5 s (cut at 0.3 s from 0.6 s when retimed), held to 0.7 s
    first, retime = (0.5, (0.3, 0.6)) if retimed else (0.5, ())
    held = Footstep("left", 0.7, 0.1, 0.6, 0.2, 0.1, 0.0, 0.1, retime=retime, held_from=first)
    plain = Footstep("left", first, 0.1, 0.6, 0.2, 0.1, 0.0, 0.1, retime=retime)
    cfg = SwingConfig(0.03, 0.5, "cubic", 0.0)
    a, b = FootTrajectory(cfg, [start, held]), FootTrajectory(cfg, [start, plain])
    t_sw = np.linspace(0.1, first, 9)
    ea, eb = a.evaluate(t_sw), b.evaluate(t_sw)
    np.testing.assert_allclose(ea["pos"], eb["pos"], atol=1e-12)     # the swing itself unchanged
    np.testing.assert_allclose(ea["lin_vel"], eb["lin_vel"], atol=1e-12)
    t_h = np.linspace(first, 0.7 - 1e-6, 7)
    e = a.evaluate(t_h)
    np.testing.assert_allclose(e["pos"], np.tile([0.2, 0.1, 0.0], (7, 1)), atol=1e-12)
    np.testing.assert_allclose(e["lin_vel"], 0.0, atol=1e-12)
    np.testing.assert_allclose(e["yaw"], 0.1, atol=1e-12)
    assert not e["contact"][1:].any() and a.evaluate(np.array([0.7]))["contact"][0]
