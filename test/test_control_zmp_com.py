"""ZMP-CoM controller, eq. (13): gain conditions, closed loops, min-jerk gain schedule."""
import numpy as np
import pytest

from dcm_walking.control import presets
from dcm_walking.control.dcm_instantaneous import DcmInstantaneousController
from dcm_walking.control.lipm import min_jerk
from dcm_walking.control.synthetic import straight_walk
from dcm_walking.control.zmp_com import (GainSchedule, SpeedScheduledKzmp, StableDcmModel,
                                         ZmpComController, planned_speed)

OMEGA = np.sqrt(presets.GRAVITY / presets.COM_HEIGHT)   # 4.34 at the YAML's 0.52 m


@pytest.mark.parametrize('field,value,bound', [
    ('walking_k_zmp', (1.0, 4.5), 'omega'), ('walking_k_zmp', (0.0, 1.0), 'omega'),
    ('standing_k_zmp', (-1.0, 1.0), 'omega'), ('walking_k_com', (4.0, 6.0), 'omega'),
    ('standing_k_com', (6.0, 4.3), 'omega'), ('slow_walking_k_zmp', (1.0, 4.4), 'omega')])
def test_gain_conditions_raise_naming_the_gain(field, value, bound):
    with pytest.raises(ValueError) as e:
        presets.zmp_com(**{field: value})
    assert field in str(e.value) and bound in str(e.value)


def test_paper_conditions_boundaries():
    presets.zmp_com(walking_k_zmp=(OMEGA - 1e-6,) * 2, walking_k_com=(OMEGA + 1e-6,) * 2)
    with pytest.raises(ValueError, match='gain_transition_duration'):
        presets.zmp_com(gain_transition_duration=-0.1)


def walk():
    return straight_walk(n_steps=10, step_length=0.1, step_width=0.14, step_time=0.85,
                         ds_time=0.2, dt=presets.DT, com_height=presets.COM_HEIGHT,
                         gravity=presets.GRAVITY, t_start=1.0, t_end=1.0)


class LagRobot:
    """LIPM CoM whose velocity follows the command with a first-order lag tau (the whole-body
    layer); its ZMP is the LIPM one, r = x - xddot / omega^2, sampled at the tick.

    Note: sampled at 100 Hz, the ZMP feedback of eq. (13) through this plant is stable only
    for K_zmp / (tau omega^2) small enough (tau = 0.05: K_zmp <~ 1; tau = 0.02: K_zmp <~ 0.5),
    the measured ZMP being a derivative of the commanded velocity."""

    def __init__(self, x0, tau):
        self.x, self.xd, self.cmd, self.tau = np.array(x0, float), np.zeros(2), np.zeros(2), tau

    def measure(self):
        xdd = (self.cmd - self.xd) / self.tau
        return self.x.copy(), self.xd.copy(), self.x - xdd / OMEGA ** 2

    def step(self, cmd, dt):
        self.cmd = np.asarray(cmd, float)
        e = np.exp(-dt / self.tau)
        self.x = self.x + self.cmd * dt + (self.xd - self.cmd) * self.tau * (1 - e)
        self.xd = self.cmd + (self.xd - self.cmd) * e


def test_zmp_com_inner_loop_converges():
    """Planned ZMP and CoM as references (no DCM loop), 1 cm initial CoM offset."""
    W = walk()
    zc = ZmpComController(presets.zmp_com())
    robot = LagRobot(W.com[0] + [0.01, -0.01], tau=0.05)
    zc.reset(robot.x, walking=False)
    err = []
    for k in range(len(W.t)):
        x, xd, r = robot.measure()
        zc.set_phase(np.linalg.norm(W.xi_dot[k]) > 1e-3)
        zc.set_input(W.zmp[k], r, W.com[k], W.com_dot[k], x)
        zc.advance()
        robot.step(zc.output().xdot_star, W.dt)
        err.append(np.linalg.norm(x - W.com[k]))
    err = np.array(err)
    assert err[0] > 0.013 and err[200:].max() < 0.01 and err[-1] < 1e-3


def test_cascade_dcm_law_and_zmp_com_converges():
    """eq. (7) -> eq. (13) -> robot; DCM measured as x + xdot / omega from the robot."""
    W = walk()
    dcm = DcmInstantaneousController(presets.instantaneous())
    zc = ZmpComController(presets.zmp_com())
    robot = LagRobot(W.com[0] + [0.01, -0.01], tau=0.05)
    zc.reset(robot.x, walking=False)
    e_com, e_dcm, walking = [], [], []
    for k in range(len(W.t)):
        x, xd, r = robot.measure()
        xi = x + xd / OMEGA
        dcm.set_input(xi, W.xi[k], W.xi_dot[k])
        dcm.advance()
        zc.set_phase(np.linalg.norm(W.xi_dot[k]) > 1e-3)
        zc.set_input(dcm.output().r_zmp_ref, r, W.com[k], W.com_dot[k], x)
        zc.advance()
        o = zc.output()
        robot.step(o.xdot_star, W.dt)
        e_com.append(np.linalg.norm(x - W.com[k]))
        e_dcm.append(np.linalg.norm(xi - W.xi[k]))
        walking.append(o.walking)
        # x* is the integral of xdot*
    e_com, e_dcm = np.array(e_com), np.array(e_dcm)
    assert any(walking) and not walking[-1]
    assert e_com[200:].max() < 0.01 and e_dcm[200:].max() < 0.015
    assert e_com[-1] < 1e-3 and e_dcm[-1] < 1e-3


def test_x_star_integrates_xdot_star():
    zc = ZmpComController(presets.zmp_com())
    zc.reset([0.1, 0.2], walking=True)
    acc = np.array([0.1, 0.2])
    for k in range(50):
        zc.set_input([0.01 * k, 0], [0, 0.002 * k], [0.0, 0.1], [0.1, 0], [0.02, 0.0])
        zc.advance()
        o = zc.output()
        acc = acc + o.xdot_star * presets.DT
        np.testing.assert_allclose(o.x_star, acc, atol=1e-15)
    # eq. (13) itself
    np.testing.assert_allclose(o.xdot_star, np.array([0.1, 0]) - o.k_zmp * (
        np.array([0.49, 0]) - np.array([0, 0.098])) + o.k_com * (np.array([-0.02, 0.1])))


def test_min_jerk_gain_blend_is_c2():
    dt, T = 1e-3, 0.5
    gs = GainSchedule(np.array([1.0, 5.0]), np.array([3.0, 8.0]), T, dt, walking_now=False)
    vals = []
    for k in range(1500):
        if k == 200:
            gs.set_phase(True)
        vals.append(gs.advance().copy())
    v = np.array(vals)
    np.testing.assert_allclose(v[:201], [[1.0, 5.0]] * 201)
    np.testing.assert_allclose(v[200 + int(T / dt):], [[3.0, 8.0]] * (1300 - int(T / dt)))
    for j, (a, b) in enumerate(((1.0, 3.0), (5.0, 8.0))):
        tau = np.clip((np.arange(1500) - 200) * dt / T, 0, 1)
        np.testing.assert_allclose(v[:, j], a + (b - a) * np.array([min_jerk(x)[0] for x in tau]),
                                   atol=1e-12)
        d1 = np.diff(v[:, j]) / dt
        d2 = np.diff(v[:, j], 2) / dt ** 2
        peak1, peak2 = np.abs(d1).max(), np.abs(d2).max()
        assert np.isclose(peak1, 1.875 * (b - a) / T, rtol=1e-2)   # max of s' is 15/8
        # continuity: no jumps in the first and second derivative anywhere (incl. junctions)
        assert np.abs(np.diff(d1)).max() < 2 * peak2 * dt
        assert np.abs(np.diff(d2)).max() < 0.05 * peak2
        # derivatives vanish at both junctions
        for kj in (200, 200 + int(T / dt)):
            assert abs(d1[kj - 2]) < 1e-3 * peak1 and abs(d1[kj + 1]) < 1e-2 * peak1
            assert abs(d2[kj - 2]) < 0.05 * peak2 and abs(d2[kj]) < 0.05 * peak2


def test_schedule_reversal_starts_from_current_gains():
    gs = GainSchedule(np.array([1.0]), np.array([3.0]), 1.0, 0.01, walking_now=False)
    gs.set_phase(True)
    for _ in range(50):
        g = gs.advance().copy()
    gs.set_phase(False)
    g2 = gs.advance()
    np.testing.assert_allclose(g2, g)          # continuous: the new blend starts here
    for _ in range(200):
        g3 = gs.advance()
    np.testing.assert_allclose(g3, [1.0])


def test_zmp_com_schedule_in_controller():
    zc = ZmpComController(presets.zmp_com(gain_transition_duration=0.0))
    zc.reset([0, 0], walking=False)
    zc.set_input([0, 0], [0, 0], [0, 0], [0, 0], [0, 0])
    zc.advance()
    np.testing.assert_allclose(zc.output().k_zmp, [0.5, 0.5])
    zc.set_phase(True)
    zc.advance()
    np.testing.assert_allclose(zc.output().k_zmp, [1.0, 1.0])


def test_speed_scheduled_k_zmp_is_linear_between_the_speed_bounds():
    c = presets.zmp_com(walking_k_zmp=(1.5, 2.0), slow_walking_k_zmp=(1.0, 1.0), k_zmp_speed_range=(0.25, 0.35))
    for v, k in ((0.0, [1.0, 1.0]), (0.25, [1.0, 1.0]), (0.30, [1.25, 1.5]), (0.35, [1.5, 2.0]), (0.6, [1.5, 2.0])):
        np.testing.assert_allclose(SpeedScheduledKzmp(c).target(v), k, atol=1e-12)
    for bad in ((0.3, 0.3), (0.4, 0.3), (-0.1, 0.3)):
        with pytest.raises(ValueError, match='k_zmp_speed_range'):
            presets.zmp_com(k_zmp_speed_range=bad)
    with pytest.raises(ValueError, match='k_zmp_speed_window'):
        presets.zmp_com(k_zmp_speed_window=0.0)


def test_planned_speed_is_the_highest_mean_reference_speed_ahead():
    dt = 0.01
    t = np.arange(0, 3.0 + dt / 2, dt)
    # 0.3 m/s forward with a lateral sway of period 1 s (two steps): over 2 s the sway cancels
    xi = np.column_stack([0.3 * t, 0.03 * np.sin(2 * np.pi * t)])
    assert planned_speed(xi, 0, dt, 2.0) == pytest.approx(0.3, rel=1e-9)
    assert planned_speed(xi, 150, dt, 2.0) == pytest.approx(0.3, rel=1e-9)    # 1.5 s left: their mean
    assert planned_speed(xi, len(t) - 1, dt, 2.0) == 0.0                       # nothing ahead
    assert planned_speed(np.zeros((300, 2)), 0, dt, 2.0) == 0.0
    # a start: 1 s standing, then 0.4 m/s; the speed ahead is seen from the start
    start = np.column_stack([np.maximum(0.0, 0.4 * (t - 1.0)), 0 * t])
    assert planned_speed(start, 0, dt, 1.0) == pytest.approx(0.4, rel=1e-9)
    # a stop: 0.4 m/s for 1 s, then standing; the gain stays up while there is speed ahead
    stop = np.column_stack([0.4 * np.minimum(t, 1.0), 0 * t])
    assert planned_speed(stop, 0, dt, 1.0) == pytest.approx(0.4, rel=1e-9)
    assert planned_speed(stop, 50, dt, 1.0) == pytest.approx(0.2, rel=1e-9)    # half the window moving
    assert planned_speed(stop, 150, dt, 1.0) == 0.0


def test_controller_walking_gain_follows_the_planned_speed():
    c = presets.zmp_com(gain_transition_duration=0.0, walking_k_zmp=(1.5, 1.5), slow_walking_k_zmp=(1.0, 1.0),
                        k_zmp_speed_range=(0.25, 0.35), k_zmp_rate_limits=(1e3, 1e3))
    zc = ZmpComController(c)
    zc.reset([0, 0], walking=True)
    for v, k in ((0.2, 1.0), (0.3, 1.25), (0.5, 1.5), (float('nan'), 1.5), (0.0, 1.0)):
        zc.set_planned_speed(v)
        zc.set_input([0.01, 0], [0, 0], [0, 0], [0, 0], [0, 0])
        zc.advance()
        np.testing.assert_allclose(zc.output().k_zmp, [k, k])
        # eq. (13) with that gain: xdot* = -K_zmp (r_ref - r)
        np.testing.assert_allclose(zc.output().xdot_star, [-0.01 * k, 0.0])
    # standing gains are not scheduled
    zc.set_phase(False)
    zc.set_planned_speed(0.5)
    zc.set_input([0, 0], [0, 0], [0, 0], [0, 0], [0, 0])
    zc.advance()
    np.testing.assert_allclose(zc.output().k_zmp, [0.5, 0.5])


def test_scheduled_gain_moves_at_its_rate_limits():
    """Rise 1 /s per s, fall 0.25: 1.0 -> 1.5 in 0.5 s, back in 2 s, linear, never a step."""
    c = presets.zmp_com(gain_transition_duration=0.0, walking_k_zmp=(1.5, 1.5), slow_walking_k_zmp=(1.0, 1.0),
                        k_zmp_speed_range=(0.22, 0.28), k_zmp_rate_limits=(1.0, 0.25))
    with pytest.raises(ValueError, match='k_zmp_rate_limits'):
        presets.zmp_com(k_zmp_rate_limits=(1.0, 0.0))
    zc = ZmpComController(c)
    zc.reset([0, 0], walking=True)

    def run(v, n):
        ks = []
        for _ in range(n):
            zc.set_planned_speed(v)
            zc.set_input([0, 0], [0, 0], [0, 0], [0, 0], [0, 0])
            zc.advance()
            ks.append(zc.output().k_zmp[0])
        return np.array(ks)
    up = run(0.5, 60)
    np.testing.assert_allclose(up[:50], 1.0 + 0.01 * np.arange(1, 51), atol=1e-12)
    assert np.all(up[50:] == pytest.approx(1.5))
    down = run(0.0, 210)
    np.testing.assert_allclose(down[:200], 1.5 - 0.0025 * np.arange(1, 201), atol=1e-12)
    assert np.all(down[200:] == pytest.approx(1.0))
    assert np.max(np.abs(np.diff(np.r_[up, down]))) <= 0.01 + 1e-12


def test_stable_dcm_model():
    m = StableDcmModel(OMEGA, 0.01)
    m.reset([0.0, 0.0])
    for k in range(100):
        m.set_input([0.1, -0.05])
        m.advance()
        x, xd = m.output()
        np.testing.assert_allclose(x, np.array([0.1, -0.05]) * (1 - np.exp(-OMEGA * 0.01 * k)),
                                   atol=1e-12)
        np.testing.assert_allclose(xd, OMEGA * (np.array([0.1, -0.05]) - x))
