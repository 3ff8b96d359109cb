"""DCM / CoM / ZMP references against the paper's equations (Sec. III-A, eq. (3)-(6), DS cubic)."""
import math

import numpy as np
import pytest
from scipy.spatial import ConvexHull

from dcm_walking.planning import (PAPER_PRESET, InitialState, PlannerConfig, SolePose,
                                  WalkingPlanner, dcm_eos_recursion, hermite_cubic)
from dcm_walking.planning.dcm import KIND_DS, KIND_SS
from dcm_walking.planning.geometry import foot_corners, point_in_foot

CFG = PlannerConfig.from_dict(PAPER_PRESET)
W = CFG.dcm.omega


def make_planner(goal=(0.2, 0.0, 0.0), t_goal=0.5, t_stop=6.0, t_end=12.0, com=(0.0, 0.0)):
    p = WalkingPlanner(CFG)
    p.initialize(InitialState(0.0, SolePose(0.0, 0.08, 0.0, 0.0), SolePose(0.0, -0.08, 0.0, 0.0), com))
    p.set_goal(*goal, t_goal)
    p.stop(t_stop)
    for t in np.arange(0.0, t_end, 0.05):
        p.advance(float(t))
    return p


@pytest.fixture(scope="module")
def straight():
    return make_planner()


@pytest.fixture(scope="module")
def turning():
    return make_planner(goal=(0.15, 0.25, 0.0), t_stop=8.0, t_end=14.0)


PLANS = ["straight", "turning"]


def test_omega():
    assert W == pytest.approx(math.sqrt(9.81 / 0.53))


def test_recursion_function_matches_eq5():
    rng = np.random.default_rng(0)
    r = rng.normal(size=(5, 2))
    rf = rng.normal(size=2)
    tau = np.cumsum(rng.uniform(0.7, 1.0, size=5))
    ios, eos = dcm_eos_recursion(r, rf, tau, 0.0, W)
    assert np.allclose(eos[-1], rf, atol=0)
    T = np.diff(np.concatenate([[0.0], tau]))
    for i in range(5):
        assert np.allclose(ios[i], r[i] + np.exp(-W * T[i]) * (eos[i] - r[i]), atol=1e-12)
        if i > 0:
            assert np.allclose(eos[i - 1], ios[i], atol=1e-12)


def test_hermite_boundary_conditions():
    xa, va, xb, vb, T = np.array([1.0, 2.0]), np.array([0.3, -1.0]), np.array([0.5, 0.1]), np.array([2.0, 0.0]), 0.37
    c = hermite_cubic(xa, va, xb, vb, T)
    pos = c[0] + c[1] * T + c[2] * T**2 + c[3] * T**3
    vel = c[1] + 2 * c[2] * T + 3 * c[3] * T**2
    assert np.allclose(c[0], xa) and np.allclose(c[1], va)
    assert np.allclose(pos, xb, atol=1e-12) and np.allclose(vel, vb, atol=1e-12)


@pytest.mark.parametrize("plan", PLANS)
def test_eq5_step_ends(plan, request):
    p = request.getfixturevalue(plan)
    steps = p.dcm_steps()
    assert len(steps) >= 6
    for k, s in enumerate(steps):
        # eq. (5): xi_ios = r_i + exp(-omega T_i)(xi_eos - r_i)
        T = s.tau - s.tau_prev
        assert np.allclose(s.xi_ios, s.r_zmp + np.exp(-W * T) * (s.xi_eos - s.r_zmp), atol=1e-12)
        nxt = steps[k + 1] if k + 1 < len(steps) else None
        if nxt is not None and nxt.fragment == s.fragment:
            assert np.allclose(s.xi_eos, nxt.xi_ios, atol=1e-12)  # xi_{i-1}^eos = xi_i^ios
            assert np.allclose(s.r_next, nxt.r_zmp, atol=0)
    # the final step of the (last) plan: xi_{N-1}^eos = r_N^zmp = final mid-feet ZMP
    last = steps[-1]
    s_end = p.sample(p.t_standing + 0.5, 1, 0.01)
    assert np.allclose(last.xi_eos, last.r_next, atol=0)
    assert np.allclose(s_end.p_world_zmp[0, :2], last.r_next, atol=1e-12)


@pytest.mark.parametrize("plan", PLANS)
def test_eq6_single_support(plan, request):
    p = request.getfixturevalue(plan)
    for s in p.dcm_steps():
        t = np.linspace(s.t_lift_off, s.t_impact, 41)
        e = p.dcm_trajectory.evaluate(t)
        ex = np.exp(W * (t - s.tau))[:, None]
        xi6 = s.r_zmp + ex * (s.xi_eos - s.r_zmp)
        assert np.max(np.abs(e["xi"] - xi6)) < 1e-9
        assert np.max(np.abs(e["xi_dot"] - W * ex * (s.xi_eos - s.r_zmp))) < 1e-9
        # eq. (4) from the step's initial DCM xi_ios at tau_prev
        xi4 = s.r_zmp + np.exp(W * (t - s.tau_prev))[:, None] * (s.xi_ios - s.r_zmp)
        assert np.max(np.abs(e["xi"] - xi4)) < 1e-9


@pytest.mark.parametrize("plan", PLANS)
def test_c1_at_every_boundary(plan, request):
    p = request.getfixturevalue(plan)
    d = p.dcm_trajectory
    assert np.sum(d.kind == KIND_DS) >= 6
    for i in range(1, len(d.t0)):
        tb = d.t0[i]
        left, right = d.evaluate_segment(i - 1, tb), d.evaluate_segment(i, tb)
        for key in ("xi", "xi_dot", "com", "com_dot"):
            assert np.max(np.abs(left[key] - right[key])) < 1e-9, (key, i, tb)
        # the DS cubic uses the paper's boundary conditions: the neighbouring SS exponentials
        if d.kind[i] == KIND_DS and d.kind[i - 1] == KIND_SS:
            assert np.allclose(d.c[i, 0], left["xi"][0], atol=1e-12)
            assert np.allclose(d.c[i, 1], left["xi_dot"][0], atol=1e-12)


@pytest.mark.parametrize("plan", PLANS)
def test_zmp_continuous(plan, request):
    p = request.getfixturevalue(plan)
    jumps = []
    for dt in (1e-2, 1e-3, 1e-4):
        s = p.sample(0.0, int(round(p.t_standing / dt)) + 10, dt)
        z = s.p_world_zmp[:, :2]
        jumps.append(np.max(np.linalg.norm(np.diff(z, axis=0), axis=1)))
    assert jumps[0] < 0.02
    assert jumps[1] < jumps[0] / 5 and jumps[2] < jumps[1] / 5  # -> 0 as dt -> 0 (Lipschitz)


@pytest.mark.parametrize("plan", PLANS)
def test_zmp_in_support_polygon(plan, request):
    p = request.getfixturevalue(plan)
    s = p.sample(0.0, int(p.t_standing / 0.005) + 100, 0.005)
    zx, zy = s.p_world_zmp[:, 0], s.p_world_zmp[:, 1]
    ss_l = s.contact_left & ~s.contact_right
    ss_r = s.contact_right & ~s.contact_left
    assert ss_l.sum() > 100 and ss_r.sum() > 100
    for mask, pos, yaw in ((ss_l, s.p_world_lsole, s.yaw_world_lsole), (ss_r, s.p_world_rsole, s.yaw_world_rsole)):
        assert np.all(point_in_foot(zx[mask], zy[mask], pos[mask, 0], pos[mask, 1], yaw[mask], CFG.foot))
    # double support: inside the convex hull of both feet
    ds = np.flatnonzero(s.contact_left & s.contact_right)
    for k in ds[::5]:
        pts = np.concatenate([
            foot_corners(s.p_world_lsole[k, 0], s.p_world_lsole[k, 1], s.yaw_world_lsole[k], CFG.foot),
            foot_corners(s.p_world_rsole[k, 0], s.p_world_rsole[k, 1], s.yaw_world_rsole[k], CFG.foot)])
        h = ConvexHull(pts)
        assert np.all(h.equations[:, :2] @ np.array([zx[k], zy[k]]) + h.equations[:, 2] <= 1e-9), s.t[k]


@pytest.mark.parametrize("plan", PLANS)
def test_com_ode(plan, request):
    p = request.getfixturevalue(plan)
    dt = 1e-4
    s = p.sample(0.0, int(p.t_standing / dt) + 100, dt)
    x, xd, xi = s.p_world_com[:, :2], s.v_world_com[:, :2], s.xi_ref[:, :2]
    # analytic derivative satisfies xdot = -omega (x - xi) (eq. (3)) exactly
    assert np.max(np.abs(xd + W * (x - xi))) < 1e-9
    # finite differences of the position agree (the CoM is C1, piecewise smooth)
    fd = (x[2:] - x[:-2]) / (2 * dt)
    assert np.max(np.abs(fd + W * (x[1:-1] - xi[1:-1]))) < 1e-5
    fda = (xd[2:] - xd[:-2]) / (2 * dt)
    assert np.max(np.abs(fda - s.a_world_com[1:-1, :2])) < 5e-3  # a_world_com jumps only at DS ends
    # LIPM eq. (1): com_ddot = omega^2 (x - r_zmp), with r_zmp = xi - xidot/omega
    assert np.max(np.abs(s.a_world_com[:, :2] - W**2 * (x - s.p_world_zmp[:, :2]))) < 1e-8
    assert np.allclose(s.p_world_com[:, 2], CFG.dcm.com_height) and np.allclose(s.p_world_zmp[:, 2], 0.0)


def test_com_starts_from_measured_com():
    p = make_planner(com=(0.05, 0.01), t_end=2.0)
    s = p.state_at(0.0)
    assert np.allclose(s.p_world_com[:2], [0.05, 0.01], atol=1e-15)


@pytest.mark.parametrize("plan", PLANS)
def test_starts_and_ends_standing(plan, request):
    p = request.getfixturevalue(plan)
    a = p.state_at(0.0)
    mid0 = 0.5 * (np.array([0.031, 0.08]) + np.array([0.031, -0.08]))
    assert np.allclose(a.xi_ref[:2], mid0) and np.allclose(a.xi_dot_ref, 0.0)
    t_end = p.t_standing
    assert math.isfinite(t_end)
    s = p.sample(t_end, 100, 0.01)
    fl, fr = p.footsteps_after(t_end)[:2]
    zl = np.array([fl.x, fl.y]) + 0.031 * np.array([math.cos(fl.yaw), math.sin(fl.yaw)])
    zr = np.array([fr.x, fr.y]) + 0.031 * np.array([math.cos(fr.yaw), math.sin(fr.yaw)])
    assert np.allclose(s.xi_ref[:, :2], 0.5 * (zl + zr), atol=1e-12)
    assert np.allclose(s.xi_dot_ref, 0.0, atol=1e-12)
    assert np.all(s.contact_left & s.contact_right)
    # feet side by side at nominal width
    assert abs(fl.yaw - fr.yaw) < 1e-9
    assert np.hypot(fl.x - fr.x, fl.y - fr.y) == pytest.approx(CFG.footsteps.nominal_step_width)


@pytest.mark.parametrize("plan", PLANS)
def test_footsteps_after_are_in_time_order(plan, request):
    """/walking/footsteps: each foot's last footprint, then the later ones, by impact time; at
    every time of the walk the first two are one per foot and nothing has landed in between."""
    p = request.getfixturevalue(plan)
    for t in np.arange(0.0, p.t_standing + 0.5, 0.05):
        steps = p.footsteps_after(t)
        times = [f.impact_time for f in steps]
        assert times == sorted(times), t
        assert {steps[0].foot, steps[1].foot} == {"left", "right"}
        assert all(f.impact_time <= t for f in steps[:2]) or times[0] == 0.0
        assert all(f.impact_time > t for f in steps[2:])
