"""DcmControllerPipeline: estimation + DCM law + ZMP-CoM on a standing iCub (static sensors)."""
import numpy as np
import pinocchio as pin
import pytest

from dcm_walking.control import presets
from dcm_walking.control.pipeline import DcmControllerPipeline, DcmReference
from dcm_walking.control.polygon import centroid, support_polygon
from dcm_walking.control.synthetic import straight_walk
from dcm_walking.estimation.state_estimator import EstimatorInput
from dcm_walking.robot import icub

from helpers_robot import q0, robot  # noqa: F401 (pytest fixtures)

G = presets.GRAVITY


def static_wrench(robot, q, sensor, cop, fz):
    """iCub-convention wrench (foot on leg = URDF child_to_parent, sensor frame) for a vertical ground force fz at cop,
    the foot's own weight included (pinocchio inertia of the link below the sensor)."""
    robot.forward(q)
    T_s = robot.T_world(sensor)
    fs = robot.model.frames[robot.frame_id(sensor)]
    m, c = fs.inertia.mass, T_s.act(fs.inertia.lever)
    g = np.array([0, 0, -G * m])
    f = np.array([0, 0, fz])
    f_leg = -(f + g)
    tau_leg = -(np.cross(cop, f) + np.cross(c, g))
    R, p = T_s.rotation, T_s.translation
    # the sensor reports the foot on the leg: the opposite of the leg on the foot
    return -np.concatenate([R.T @ f_leg, R.T @ (tau_leg - np.cross(p, f_leg))])


def standing_input(robot, q):
    """Sensors of a robot standing still: ground forces split so that the ZMP is under the CoM."""
    robot.forward(q)
    com = robot.com(q)
    yl, yr = robot.T_world(icub.L_SOLE).translation[1], robot.T_world(icub.R_SOLE).translation[1]
    W = robot.mass * G
    fl = W * (com[1] - yr) / (yl - yr)
    wl = static_wrench(robot, q, icub.L_FOOT_FT, np.array([com[0], yl, 0.0]), fl)
    wr = static_wrench(robot, q, icub.R_FOOT_FT, np.array([com[0], yr, 0.0]), W - fl)
    return EstimatorInput(s=q[7:].copy(), sdot=np.zeros(robot.nj), wrench_left=wl,
                          wrench_right=wr)


def make(robot, q, **kw):
    p = DcmControllerPipeline(presets.pipeline(**kw), robot)
    p.reset_from_base(q[7:], pin.XYZQUATToSE3(q[:7]), 'left')
    return p


def standing_reference(robot, q, t0, n, xi):
    robot.forward(q)
    lf = [*robot.T_world(icub.L_SOLE).translation[:2], 0.0]
    rf = [*robot.T_world(icub.R_SOLE).translation[:2], 0.0]
    return DcmReference(t0=t0, dt=presets.DT, xi=np.tile(xi, (n, 1)), xi_dot=np.zeros((n, 2)),
                        com=np.tile(xi, (n, 1)), com_dot=np.zeros((n, 2)),
                        left_contact=np.ones(n, bool), right_contact=np.ones(n, bool),
                        pose_world_lsole=np.tile(lf, (n, 1)), pose_world_rsole=np.tile(rf, (n, 1)))


def test_standing_without_reference_is_safe(robot, q0):
    p = make(robot, q0)
    inp = standing_input(robot, q0)
    com = robot.com(q0)
    for k in range(20):
        p.set_input(k * presets.DT, inp)
        p.advance()
        o = p.output()
        assert o.input_valid and o.reason == '' and o.stale_reference and not o.walking
    np.testing.assert_allclose(o.estimate.p_world_com, com, atol=1e-12)
    np.testing.assert_allclose(o.estimate.zmp.p_world_zmp, com[:2], atol=1e-9)
    robot.forward(q0)
    Tl, Tr = robot.T_world(icub.L_SOLE), robot.T_world(icub.R_SOLE)
    poly = support_polygon((*Tl.translation[:2], 0.0), (*Tr.translation[:2], 0.0), True, True,
                           0.01)
    np.testing.assert_allclose(o.xi_ref, centroid(poly), atol=1e-9)
    np.testing.assert_array_equal(o.xi_dot_ref, [0, 0])
    assert np.all(np.isfinite(o.com_star)) and np.linalg.norm(o.com_star - com[:2]) < 0.05
    for key in ('estimation', 'dcm_controller', 'zmp_com', 'total'):
        assert o.timing[key] > 0
    assert 0.0 <= o.timing['dcm_controller_cpu'] <= o.timing['dcm_controller'] + 1e-3


def test_reference_in_use_then_stale_after_timeout(robot, q0):
    p = make(robot, q0)
    inp = standing_input(robot, q0)
    com = robot.com(q0)[:2]
    assert p.set_reference(standing_reference(robot, q0, 0.0, 10, com)) == ''
    stale = []
    for k in range(25):
        p.set_input(k * presets.DT, inp)
        p.advance()
        o = p.output()
        stale.append(o.stale_reference)
        if not o.stale_reference:
            np.testing.assert_allclose(o.xi_ref, com)
            np.testing.assert_allclose(o.r_zmp_ref, com, atol=1e-12)  # no error: planned ZMP
            np.testing.assert_allclose(o.com_dot_star, 0, atol=1e-9)
    # 10 samples (t <= 0.09) + 0.1 s timeout
    assert stale == [False] * 20 + [True] * 5
    # a reference with a future t0 waits for its time
    assert p.set_reference(standing_reference(robot, q0, 0.3, 50, com)) == ''
    p.set_input(0.25, inp)
    p.advance()
    assert p.output().stale_reference
    p.set_input(0.30, inp)
    p.advance()
    assert not p.output().stale_reference


def test_bad_reference_rejected(robot, q0):
    p = make(robot, q0)
    ref = standing_reference(robot, q0, 0.0, 10, [0.0, 0.0])
    ref.xi[3, 0] = np.nan
    assert 'xi' in p.set_reference(ref)
    ref = standing_reference(robot, q0, 0.0, 10, [0.0, 0.0])
    ref.dt = 0.02
    assert 'dt' in p.set_reference(ref)


def test_invalid_sensor_input_keeps_last_estimate(robot, q0):
    p = make(robot, q0)
    inp = standing_input(robot, q0)
    p.set_input(0.0, inp)
    p.advance()
    est = p.output().estimate
    bad = standing_input(robot, q0)
    bad.wrench_left = bad.wrench_left.copy()
    bad.wrench_left[2] = np.nan
    p.set_input(0.01, bad)
    p.advance()
    o = p.output()
    assert not o.input_valid and 'wrench_left' in o.reason and o.rejected_inputs == 1
    assert o.estimate is est and np.all(np.isfinite(o.com_star))
    p.set_input(0.02, inp)
    p.advance()
    assert p.output().input_valid


@pytest.mark.parametrize('knot_dt', [0.01, 0.05])
def test_predictive_pipeline_follows_walk_reference(robot, q0, knot_dt):
    p = make(robot, q0, dcm_controller='predictive',
             mpc=presets.mpc(knot_dt=knot_dt, time_limit=0.0))
    W = straight_walk(n_steps=4, step_length=0.1, step_width=0.14, step_time=0.85, ds_time=0.2,
                      dt=presets.DT, com_height=presets.COM_HEIGHT, gravity=G, t_start=1.0,
                      t_end=1.0)
    assert p.set_reference(W.reference()) == ''
    inp = standing_input(robot, q0)
    for k in range(5):
        p.set_input(k * presets.DT, inp)
        p.advance()
        o = p.output()
        assert not o.stale_reference and o.mpc_status == 'solved' and not o.mpc_fallback_used
        assert 'mpc_assembly' in o.timing
    np.testing.assert_allclose(o.xi_ref, W.xi[4])


def test_look_ahead_moves_the_knots_off_the_tick_and_changes_no_output(robot, q0):
    """look_ahead(t + dt) after each tick (the node's order): the tick then finds its knots
    sampled and preloaded, and its outputs equal those of a pipeline without look-ahead, across a
    new reference arriving mid-run (looked at before its t0, used after it)."""
    W = straight_walk(n_steps=4, step_length=0.1, step_width=0.14, step_time=0.85, ds_time=0.2,
                      dt=presets.DT, com_height=presets.COM_HEIGHT, gravity=G, t_start=1.0,
                      t_end=1.0)
    inp = standing_input(robot, q0)

    def run(look):
        p = make(robot, q0, dcm_controller='predictive', mpc=presets.mpc(time_limit=0.0))
        assert p.look_ahead(0.0) is None                 # no tick solved yet
        assert p.set_reference(W.reference(0, 300)) == ''
        outs, ahead = [], 0
        for k in range(150):
            if k == 60:                                   # a replan, taking over at t = 0.8 s
                assert p.set_reference(W.reference(80, 300)) == ''
            p.set_input(k * presets.DT, inp)
            p.advance()
            o = p.output()
            outs.append(np.concatenate([o.r_zmp_ref, o.com_star, o.xi_ref]))
            if look:
                ahead += p.look_ahead((k + 1) * presets.DT) is not None
        return np.array(outs), ahead

    plain, _ = run(False)
    looked, ahead = run(True)
    assert ahead == 150
    np.testing.assert_array_equal(looked, plain)
    p = make(robot, q0, dcm_controller='instantaneous')
    p.set_reference(W.reference())
    p.set_input(0.0, inp)
    p.advance()
    assert p.look_ahead(presets.DT) is None              # eq. (7) has nothing to look ahead at


def test_estimator_prepare_ahead_of_the_wrenches_changes_no_estimate(robot, q0):
    """StateEstimator.prepare() on the joint state alone (the node: on /joint_states, before the
    F/T wrenches come) then update(): the same estimates, bit for bit, as update() alone, through
    stance switches (the weight moves from foot to foot), joint noise and the joint-velocity
    filter. An update() with other joint-state objects than the prepared ones computes in full."""
    from dcm_walking.estimation.state_estimator import StateEstimator
    rng = np.random.default_rng(5)
    robot.forward(q0)
    com = robot.com(q0)
    yl, yr = robot.T_world(icub.L_SOLE).translation[1], robot.T_world(icub.R_SOLE).translation[1]
    W = robot.mass * G
    inputs = []
    for k in range(240):
        share = 0.5 + 0.45 * np.sign(np.sin(2 * np.pi * k / 80))      # left share of the weight
        q = q0.copy()
        q[7:] += rng.normal(0, 1e-3, robot.nj)
        wl = static_wrench(robot, q0, icub.L_FOOT_FT, np.array([com[0], yl, 0.0]), share * W)
        wr = static_wrench(robot, q0, icub.R_FOOT_FT, np.array([com[0], yr, 0.0]), (1 - share) * W)
        inputs.append(EstimatorInput(s=q[7:], sdot=rng.normal(0, 0.05, robot.nj), wrench_left=wl,
                                     wrench_right=wr))

    def run(prepare):
        est = StateEstimator(presets.estimator(), robot)
        est.reset_from_base(q0[7:], pin.XYZQUATToSE3(q0[:7]), 'left')
        out, prepared = [], 0
        for k, inp in enumerate(inputs):
            if prepare:
                js_only = EstimatorInput(s=inp.s, sdot=inp.sdot, wrench_left=None, wrench_right=None)
                if k % 11 == 5:      # prepared on other objects (equal values): not used
                    js_only = EstimatorInput(s=inp.s.copy(), sdot=inp.sdot.copy(), wrench_left=None,
                                             wrench_right=None)
                prepared += est.prepare(js_only)
            assert est.update(inp) == ''
            o = est.output()
            out.append(np.concatenate([o.xi, o.p_world_com, o.v_world_com, o.base.q, o.zmp.p_world_zmp,
                                       [o.base.stance_switches]]))
        assert est.prepared_used == (217 if prepare else 0)     # 22 of them on other objects
        return np.array(out), prepared

    plain, _ = run(False)
    ahead, prepared = run(True)
    assert prepared == 239                   # every tick but the first (no estimate before it)
    assert plain[-1, -1] >= 4                 # the stance switched
    np.testing.assert_array_equal(ahead, plain)
    est = StateEstimator(presets.estimator(), robot)
    est.reset_from_base(q0[7:], pin.XYZQUATToSE3(q0[:7]), 'left')
    assert not est.prepare(inputs[0])          # no estimate yet
    est.update(inputs[0])
    bad = EstimatorInput(s=np.full(robot.nj, np.nan), sdot=inputs[1].sdot, wrench_left=None,
                         wrench_right=None)
    assert not est.prepare(bad)                # refused: update() gives the reason


def test_config_consistency_checks():
    with pytest.raises(ValueError, match='zmp_com.dt'):
        presets.pipeline(zmp_com=presets.zmp_com(dt=0.02))
    with pytest.raises(ValueError, match='knot_dt'):
        presets.pipeline(mpc=presets.mpc(knot_dt=0.025, horizon=2.0))
    with pytest.raises(ValueError, match='dcm_controller'):
        presets.pipeline(dcm_controller='mpc')


def test_first_input_invalid_gives_no_output(robot, q0):
    p = make(robot, q0)
    bad = standing_input(robot, q0)
    bad.s = bad.s[:-2]
    p.set_input(0.0, bad)
    assert p.advance() is False and 'joint positions' in p.last_reason
    with pytest.raises(RuntimeError):
        p.output()
    p.set_input(0.01, standing_input(robot, q0))
    assert p.advance() is True and p.output().input_valid


def test_stable_dcm_model_com_reference(robot, q0):
    p = make(robot, q0, com_reference_source='stable_dcm_model')
    inp = standing_input(robot, q0)
    target = robot.com(q0)[:2] + np.array([0.02, 0.0])
    p.set_reference(standing_reference(robot, q0, 0.0, 400, target))
    for k in range(300):
        p.set_input(k * presets.DT, inp)
        p.advance()
    o = p.output()
    # x_ref follows the DCM reference through xdot = omega (xi - x), from the measured CoM
    np.testing.assert_allclose(o.com_ref, target, atol=1e-6)
    np.testing.assert_allclose(o.com_dot_ref, 0.0, atol=1e-5)
