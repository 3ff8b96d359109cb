"""Whole-body QP IK (dcm_walking.wbc): task Jacobians, closed loops, infeasibility, bad input."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pinocchio as pin
import pytest

from dcm_walking.robot.icub import (ARM_JOINTS, LEG_JOINTS, TORSO_JOINTS, IcubModel,
                                    StandingPostureConfig, standing_posture)
from dcm_walking.wbc import (MinJerkJointInterpolator, PrepareRobotConfig, SyntheticWalkConfig,
                             SyntheticWalkingReference, WbcConfig, WbcReferences, WholeBodyIK,
                             assemble_qp, rotation_angle)

DT = 0.01
CONTROLLED = tuple(LEG_JOINTS + TORSO_JOINTS + ARM_JOINTS)
SEED = (('l_hip_pitch', 0.5), ('r_hip_pitch', 0.5), ('l_knee', -1.0), ('r_knee', -1.0),
        ('l_ankle_pitch', -0.5), ('r_ankle_pitch', -0.5), ('l_shoulder_roll', 0.3),
        ('r_shoulder_roll', 0.3), ('l_elbow', 0.5), ('r_elbow', 0.5))


def make_cfg(mode='position', **kw) -> WbcConfig:
    d = dict(mode=mode, dt=DT, controlled_joints=CONTROLLED, frame_l_sole='l_sole',
             frame_r_sole='r_sole', frame_torso='chest',
             com_kp=(50.0,) * 3, com_ki=(100.0,) * 3, foot_kp=(50.0,) * 3, foot_ki=(100.0,) * 3,
             foot_k_rot=(50.0,) * 3, torso_k_rot=(10.0,) * 3, torso_weight=(100.0,) * 3,
             base_k_rot=(10.0,) * 3, base_weight=(0.0,) * 3,
             postural_gain=5.0, postural_weights=(1.0,) * len(CONTROLLED),
             base_regularization=1e-6, joint_velocity_limit=10.0, joint_limit_margin=0.01,
             integral_limit=0.02, relaxed_hard_weight=1e4, residual_tolerance=1e-3,
             osqp_eps_abs=1e-5, osqp_eps_rel=1e-5, osqp_max_iter=4000, osqp_polishing=False,
             command_delay_ticks=0)
    d.update(kw)
    return WbcConfig(**d)


@pytest.fixture(scope='module')
def robot():
    return IcubModel()


@pytest.fixture(scope='module')
def q_stand(robot):
    return standing_posture(robot, StandingPostureConfig(
        com_height=0.50, foot_width=0.14, com_x_offset=0.0, torso_pitch=0.1, s_seed=SEED))


def walking_reference(ik, q0, n_steps=10):
    K = ik.task_jacobians(q0)
    return SyntheticWalkingReference(
        SyntheticWalkConfig(t_start=1.0, n_steps=n_steps, step_time=0.85, swing_time=0.6,
                            step_length=0.15, step_height=0.025, sway=0.03),
        K.p_world_com, K.T_world_lsole, K.T_world_rsole, K.R_world_torso)


def errors(ik, q, ref: WbcReferences):
    K = ik.task_jacobians(q)
    return dict(
        com=np.linalg.norm(K.p_world_com - ref.p_world_com),
        l_pos=np.linalg.norm(K.T_world_lsole.translation - ref.T_world_lsole.translation),
        r_pos=np.linalg.norm(K.T_world_rsole.translation - ref.T_world_rsole.translation),
        l_rot=rotation_angle(K.T_world_lsole.rotation, ref.T_world_lsole.rotation),
        r_rot=rotation_angle(K.T_world_rsole.rotation, ref.T_world_rsole.rotation),
        torso=rotation_angle(K.R_world_torso, ref.R_world_torso))


def within_limits(robot, q, tol=1e-9):
    s = q[7:]
    return bool(np.all(s >= robot.lower - tol) and np.all(s <= robot.upper + tol))


# ------------------------------------------------------------------------------------------
# Jacobians vs finite differences
# ------------------------------------------------------------------------------------------
def test_task_jacobians_finite_differences(robot, q_stand):
    ik = WholeBodyIK(robot, make_cfg())
    rng = np.random.default_rng(0)
    model, data = robot.model, robot.data
    fl, fr, ft = (model.getFrameId(n) for n in ('l_sole', 'r_sole', 'chest'))
    for trial in range(2):
        # random base pose (exercises the mixed base columns) and random joints within limits
        s = robot.lower + (robot.upper - robot.lower) * rng.uniform(0.2, 0.8, robot.nj)
        R = pin.rpy.rpyToMatrix(*rng.uniform(-0.5, 0.5, 3))
        q = robot.make_q(rng.uniform(-1, 1, 3), R, s) if trial else q_stand.copy()
        K = ik.task_jacobians(q)

        def quantities(qq):
            pin.forwardKinematics(model, data, qq)
            pin.updateFramePlacements(model, data)
            c = pin.centerOfMass(model, data, qq, False).copy()
            return c, pin.SE3(data.oMf[fl]), pin.SE3(data.oMf[fr]), data.oMf[ft].rotation.copy()

        h = 1e-5
        for i in range(ik.n):
            e = np.zeros(ik.n)
            e[i] = 1.0
            v = ik.kin.nu_to_v(q, e)
            cp, lp, rp, tp = quantities(pin.integrate(model, q, h * v))
            cm, lm, rm, tm = quantities(pin.integrate(model, q, -h * v))
            fd_com = (cp - cm) / (2 * h)
            fd_l = np.concatenate([(lp.translation - lm.translation) / (2 * h),
                                   pin.log3(lp.rotation @ lm.rotation.T) / (2 * h)])
            fd_r = np.concatenate([(rp.translation - rm.translation) / (2 * h),
                                   pin.log3(rp.rotation @ rm.rotation.T) / (2 * h)])
            fd_t = pin.log3(tp @ tm.T) / (2 * h)
            np.testing.assert_allclose(K.J_com[:, i], fd_com, atol=1e-6, err_msg='com col %d' % i)
            np.testing.assert_allclose(K.J_lsole[:, i], fd_l, atol=1e-6, err_msg='l_sole %d' % i)
            np.testing.assert_allclose(K.J_rsole[:, i], fd_r, atol=1e-6, err_msg='r_sole %d' % i)
            np.testing.assert_allclose(K.J_torso[:, i], fd_t, atol=1e-6, err_msg='torso %d' % i)
        # nu <-> v round trip
        nu = rng.normal(size=ik.n)
        np.testing.assert_allclose(ik.kin.v_to_nu(q, ik.kin.nu_to_v(q, nu)), nu, atol=1e-12)


# ------------------------------------------------------------------------------------------
# kinematic closed loops
# ------------------------------------------------------------------------------------------
def run_walk(robot, ik, ref, q_robot0, T, actuator_gain=None):
    """Closed loop for T seconds. Position mode: the IK's integrated state is the robot.
    Velocity mode: the robot integrates the command (joints * actuator_gain, base twist of the
    QP as a perfect base estimate) and the IK reads the resulting measured q."""
    q = q_robot0.copy()
    errs, limits_ok, statuses = [], True, []
    for k in range(int(round(T / DT))):
        t = k * DT
        r = ref.sample(t)
        if ik.cfg.mode == 'position':
            q = ik.q
            assert ik.set_input(r) is None
        else:
            assert ik.set_input(r, q) is None
        errs.append(errors(ik, q, r))
        limits_ok &= within_limits(robot, q)
        ik.advance()
        out = ik.output()
        statuses.append(out.status)
        assert np.all(np.isfinite(out.nu))
        if ik.cfg.mode == 'velocity':
            nu = out.nu.copy()
            if actuator_gain is not None:
                nu[6:] *= actuator_gain
            q = pin.integrate(robot.model, q, ik.kin.nu_to_v(q, nu) * DT)
    e = {key: np.array([x[key] for x in errs]) for key in errs[0]}
    return e, limits_ok, statuses


@pytest.mark.parametrize('mode', ['position', 'velocity'])
def test_look_ahead_changes_no_command(robot, q_stand, mode):
    """look_ahead() of the next tick's references (the node's order: after each command) leaves
    every command bit-identical to ticks without it, the CoM reference being read at the tick
    (here offset from the one looked at). Every 9th tick gets equal but new reference objects:
    it evaluates in full, with the same numbers."""
    ref = walking_reference(WholeBodyIK(robot, make_cfg(mode)), q_stand)

    def run(look):
        ik = WholeBodyIK(robot, make_cfg(mode))
        ik.reset(q_stand)
        q = q_stand.copy()
        nus, nxt = [], None
        for k in range(250):
            r = nxt if nxt is not None else ref.sample(k * DT)
            if look and k % 9 == 4:
                r = ref.sample(k * DT)            # not the objects looked at
            if look and mode == 'velocity':      # velocity: the joint state's part ahead too
                assert ik.prepare_measured(q[7:] + (1e-6 if k % 7 == 3 else 0.0)) is None
            r = dataclasses.replace(r, p_world_com=r.p_world_com + [0.002, -0.001, 0.0])
            assert ik.set_input(r, None if mode == 'position' else q) is None
            ik.advance()
            out = ik.output()
            assert out.status == 'solved'
            nus.append(out.nu.copy())
            if mode == 'velocity':
                q = pin.integrate(robot.model, q, ik.kin.nu_to_v(q, out.nu) * DT)
            nxt = ref.sample((k + 1) * DT)
            if look:
                assert ik.look_ahead(dataclasses.replace(nxt, p_world_com=None,
                                                         v_world_com=None)) is None
        assert ik.look_ahead_hits == (221 if look else 0)     # 249 looked at, 28 of them missed
        # velocity: 250 joint states prepared, 36 of them not the tick's, and the first one
        # before any look-ahead says the base task is off (these references have none)
        assert ik.measured_hits == (213 if look and mode == 'velocity' else 0)
        return np.array(nus)

    np.testing.assert_array_equal(run(True), run(False))


def test_velocity_mode_base_frame_qp_is_the_world_qp(robot, q_stand):
    """The velocity mode solves eq. (19) in the base frame (qp_ik's doc): at base poses far
    from the identity (roll, pitch, yaw up to 0.6 rad, and off the origin) its nu is the
    optimum of the same QP written in the world frame (the task rows on the world Jacobians,
    solved from their KKT system here), and it meets the world hard tasks, to rounding."""
    rng = np.random.default_rng(3)
    ik = WholeBodyIK(robot, make_cfg('velocity'))
    ref = walking_reference(ik, q_stand)
    for trial in range(6):
        R = pin.rpy.rpyToMatrix(*rng.uniform(-0.6, 0.6, 3))
        T = pin.SE3(R, rng.uniform(-1.0, 1.0, 3))
        q = robot.make_q(T.translation, R, q_stand[7:] + rng.normal(0.0, 0.003, robot.nj))
        T_world_base0 = pin.XYZQUATToSE3(q_stand[:7])
        moved = lambda M: T * T_world_base0.inverse() * M      # the references moved with it
        r = ref.sample(0.01 * trial)
        r = WbcReferences(
            p_world_com=moved(pin.SE3(np.eye(3), r.p_world_com)).translation + [0.01, 0, 0],
            v_world_com=R @ r.v_world_com, T_world_lsole=moved(r.T_world_lsole),
            v_world_lsole=np.concatenate([R @ r.v_world_lsole[:3], R @ r.v_world_lsole[3:]]),
            T_world_rsole=moved(r.T_world_rsole),
            v_world_rsole=np.concatenate([R @ r.v_world_rsole[:3], R @ r.v_world_rsole[3:]]),
            R_world_torso=moved(pin.SE3(r.R_world_torso, np.zeros(3))).rotation,
            R_world_base=pin.rpy.rpyToMatrix(0.0, 0.0, 0.3))
        ik.reset(q_stand)
        assert ik.set_input(r, q) is None
        Kw = ik.kin.compute(ik.q)                                # world Jacobians
        rows = [row for row in (t.rows(Kw, ik.q, r) for t in ik.tasks) if row is not None]
        H, g, J, b = assemble_qp(rows, ik.n)
        n, m = ik.n, J.shape[0]
        kkt = np.block([[H, J.T], [J, np.zeros((m, m))]])
        nu_world = np.linalg.solve(kkt, np.concatenate([-g, b]))[:n]
        ik.advance()
        out = ik.output()
        assert out.status == 'solved' and out.solver_status == 'solved (equality KKT)'
        np.testing.assert_allclose(out.nu, nu_world, rtol=0, atol=1e-9 * np.abs(nu_world).max())
        np.testing.assert_allclose(J @ out.nu, b, rtol=0, atol=1e-9)
        assert np.abs(nu_world[:6]).max() > 0.05       # the base moves: the rotation matters


def test_velocity_mode_needs_axis_free_weights_and_prepares_only_joint_states(robot, q_stand):
    """A world-axis weight does not carry over to the base frame: velocity mode refuses one
    that differs between the axes, naming it. prepare_measured refuses what the tick would."""
    for name in ('torso_weight', 'base_weight'):
        with pytest.raises(ValueError, match=name + '.*base frame'):
            make_cfg('velocity', **{name: (100.0, 100.0, 50.0)}).validate()
        make_cfg('position', **{name: (100.0, 100.0, 50.0)}).validate()
    ik = WholeBodyIK(robot, make_cfg('velocity'))
    with pytest.raises(RuntimeError):
        ik.prepare_measured(q_stand[7:])
    ik.reset(q_stand)
    assert 'not finite' in ik.prepare_measured(np.full(robot.nj, np.nan))
    assert 'expected (%d,)' % robot.nj in ik.prepare_measured(q_stand[8:])
    assert ik.prepare_measured(q_stand[7:]) is None
    pos = WholeBodyIK(robot, make_cfg('position'))
    pos.reset(q_stand)
    assert 'velocity mode' in pos.prepare_measured(q_stand[7:])


def test_look_ahead_refuses_what_the_tick_refuses(robot, q_stand):
    ik = WholeBodyIK(robot, make_cfg('position'))
    with pytest.raises(RuntimeError):
        ik.look_ahead(None)
    ik.reset(q_stand)
    r = walking_reference(ik, q_stand).sample(0.0)
    bad = dataclasses.replace(r, v_world_rsole=np.full(6, np.nan))
    assert 'v_world_rsole is not finite' in ik.look_ahead(bad)
    assert 'v_world_rsole is not finite' in ik.set_input(bad)
    assert 'must be a WbcReferences' in ik.look_ahead('x')
    assert ik.look_ahead(r) is None
    assert ik.set_input(r) is None
    ik.advance()
    assert ik.output().status == 'solved'


def hard_max(e, k0=0):
    return max(np.max(e[key][k0:]) for key in ('com', 'l_pos', 'r_pos'))


def test_position_mode_tracks_10s_walk(robot, q_stand):
    ik = WholeBodyIK(robot, make_cfg('position'))
    ik.reset(q_stand)
    ref = walking_reference(ik, q_stand)
    e, limits_ok, statuses = run_walk(robot, ik, ref, q_stand, 10.0)
    assert hard_max(e) < 1e-3, {k: v.max() for k, v in e.items()}
    assert max(e['l_rot'].max(), e['r_rot'].max()) < np.deg2rad(0.1)
    assert e['torso'].max() < np.deg2rad(1.0)
    assert limits_ok
    assert statuses.count('solved') == len(statuses)
    # the reference really walks: the feet moved ~1.2 m
    assert ref.sample(10.0).T_world_lsole.translation[0] > 1.0
    assert ik.output().fallback_count == 0


def test_position_mode_tracks_planner_walk(robot):
    """Same closed loop on the real planner's references (dcm_walking.planning, paper preset:
    0.2 m/s goal, CoM height 0.53 m, 0.16 m step width)."""
    planning = pytest.importorskip('dcm_walking.planning.walking_planner')
    from dcm_walking.planning.config import PAPER_PRESET, PlannerConfig
    q0 = standing_posture(robot, StandingPostureConfig(
        com_height=PAPER_PRESET['dcm']['com_height'],
        foot_width=PAPER_PRESET['footsteps']['nominal_step_width'], com_x_offset=0.0,
        torso_pitch=PAPER_PRESET['swing']['torso_pitch'], s_seed=SEED))
    ik = WholeBodyIK(robot, make_cfg('position'))
    ik.reset(q0)
    K = ik.task_jacobians(q0)
    pl = planning.WalkingPlanner(PlannerConfig.from_dict(PAPER_PRESET))
    pl.initialize(planning.InitialState(
        0.0, planning.SolePose(*K.T_world_lsole.translation, 0.0),
        planning.SolePose(*K.T_world_rsole.translation, 0.0), tuple(K.p_world_com[:2])))
    pl.set_goal(0.2, 0.0, 0.0, 1.0)

    def Rz(a):
        return pin.utils.rpyToMatrix(0.0, 0.0, a)

    worst = {}
    for k in range(1000):
        t = k * DT
        pl.advance(t)
        p = pl.state_at(t)
        ref = WbcReferences(
            np.r_[p.p_world_com[:2], K.p_world_com[2]], np.asarray(p.v_world_com, float),
            pin.SE3(Rz(p.yaw_world_lsole), np.asarray(p.p_world_lsole, float)),
            np.r_[p.v_world_lsole, 0.0, 0.0, p.yaw_rate_world_lsole],
            pin.SE3(Rz(p.yaw_world_rsole), np.asarray(p.p_world_rsole, float)),
            np.r_[p.v_world_rsole, 0.0, 0.0, p.yaw_rate_world_rsole],
            Rz(p.yaw_world_torso) @ K.R_world_torso)
        for key, val in errors(ik, ik.q, ref).items():
            worst[key] = max(worst.get(key, 0.0), val)
        assert within_limits(robot, ik.q)
        assert ik.set_input(ref) is None
        ik.advance()
        assert ik.output().status == 'solved', ik.output().reason
    assert max(worst['com'], worst['l_pos'], worst['r_pos']) < 1e-3, worst
    assert worst['torso'] < np.deg2rad(1.0)
    assert p.p_world_lsole[0] > 1.0      # it walked


def perturbed(robot, q, rng, joint_sigma=0.01, base=0.005):
    qp = q.copy()
    idx = 7 + robot.joint_indices(CONTROLLED)
    qp[idx] += rng.uniform(-joint_sigma, joint_sigma, len(idx))
    qp[:3] += rng.uniform(-base, base, 3)
    return qp


def test_position_mode_perturbed_initial_state_converges(robot, q_stand):
    ik = WholeBodyIK(robot, make_cfg('position'))
    q_start = perturbed(robot, q_stand, np.random.default_rng(1))
    ik.reset(q_start)
    ik.set_postural_reference(q_stand[7:])
    ref = walking_reference(ik, q_stand)
    e, limits_ok, _ = run_walk(robot, ik, ref, q_start, 6.0)
    assert hard_max(e, 0) > 3e-3           # a real initial error...
    assert hard_max(e, 150) < 1e-3          # ...gone after 1.5 s, while walking
    assert e['torso'][150:].max() < np.deg2rad(1.0)
    assert limits_ok


def test_velocity_mode_closed_loop_converges(robot, q_stand):
    ik = WholeBodyIK(robot, make_cfg('velocity'))
    ik.reset(q_stand)
    ref = walking_reference(ik, q_stand)
    q_start = perturbed(robot, q_stand, np.random.default_rng(2))
    e, limits_ok, _ = run_walk(robot, ik, ref, q_start, 6.0)
    assert hard_max(e, 0) > 3e-3
    assert hard_max(e, 150) < 1e-3
    assert e['torso'][150:].max() < np.deg2rad(1.0)
    assert limits_ok


def test_velocity_mode_actuator_gain_error_bounded(robot, q_stand):
    """Imperfect actuator (joints move at 80 % of the command): the measured-state feedback
    (Sec. III-C.1) keeps the errors bounded (a few mm at 0.75 m/s swing speed)."""
    ik = WholeBodyIK(robot, make_cfg('velocity'))
    ik.reset(q_stand)
    ref = walking_reference(ik, q_stand, n_steps=6)
    e, limits_ok, _ = run_walk(robot, ik, ref, q_stand, 8.0, actuator_gain=0.8)
    assert hard_max(e) < 6e-3, {k: v.max() for k, v in e.items()}
    assert hard_max(e, 700) < 1e-3      # standing again at the end: converged
    assert e['torso'].max() < np.deg2rad(3.0)   # soft task, lowest priority
    assert limits_ok


def _delayed_walk(robot, q_stand, plant_delay, compensated, T=4.0):
    """Velocity mode on a robot that applies each command `plant_delay` ticks (a fraction
    allowed) after the state it was solved on: over tick k the robot moves with the command of
    tick k - m - 1 for f of it, then with that of tick k - m (plant_delay = m + f; the real-time
    bridge applies a command from the physics step it arrives in). Compensated:
    command_delay_ticks = plant_delay and the references of the moment the command acts at (as
    WbcTick gives them). Errors are against the references of the measured state's own tick."""
    d = plant_delay if compensated else 0
    m = int(math.floor(plant_delay))
    f = plant_delay - m
    ik = WholeBodyIK(robot, make_cfg('velocity', command_delay_ticks=d))
    ik.reset(q_stand)
    ref = walking_reference(ik, q_stand, n_steps=4)
    q, sent, errs = q_stand.copy(), [], []
    nu_of = lambda i: sent[i] if i >= 0 else np.zeros(ik.n)     # noqa: E731
    for k in range(int(round(T / DT))):
        assert ik.set_input(ref.sample((k + d) * DT), q) is None
        errs.append(errors(ik, q, ref.sample(k * DT)))
        ik.advance()
        sent.append(ik.output().nu.copy())
        for i, share in ((k - m - 1, f), (k - m, 1.0 - f)):
            if share > 0:
                q = pin.integrate(robot.model, q, ik.kin.nu_to_v(q, nu_of(i)) * share * DT)
    return hard_max({key: np.array([x[key] for x in errs]) for key in errs[0]})


def test_velocity_mode_command_delay_compensation_recovers_the_undelayed_loop(robot, q_stand):
    """WbcConfig.command_delay_ticks: eq. (19) on the measured state moved by the commands in
    flight, with the references of the moment the command acts at, gives the tracking of the
    loop without delay, for whole and fractional delays (measured: 0.46 mm without delay; 0.40,
    0.46, 0.40 mm for 0.6, 1 and 1.5 ticks compensated; 1.15, 1.85, 2.78 mm uncompensated)."""
    base = _delayed_walk(robot, q_stand, 0, False)
    for delay in (0.6, 1, 1.5):
        late = _delayed_walk(robot, q_stand, delay, False)
        fixed = _delayed_walk(robot, q_stand, delay, True)
        assert late > 2.0 * base, (delay, late, base)
        assert fixed < 1.05 * base, (delay, fixed, base)


def test_equality_kkt_solution_is_the_bounded_qps_optimum(robot):
    """With no joint bound active, eq. (19) is solved exactly from its KKT system, without
    OSQP: on a synthetic walk from the shipped walking posture (ankles off their stops) every
    tick takes that path, and its nu equals OSQP's solve of the same bounded QP at tight
    tolerance 1e-7 (the two IKs get the same measured state each tick)."""
    seed = (('l_hip_pitch', 0.54), ('r_hip_pitch', 0.54), ('l_knee', -1.04), ('r_knee', -1.04),
            ('l_ankle_pitch', -0.5), ('r_ankle_pitch', -0.5), ('l_shoulder_roll', 0.35),
            ('r_shoulder_roll', 0.35), ('l_elbow', 0.5), ('r_elbow', 0.5))
    q0 = standing_posture(robot, StandingPostureConfig(
        com_height=0.52, foot_width=0.14, com_x_offset=0.0, torso_pitch=0.3, s_seed=seed))
    fast = WholeBodyIK(robot, make_cfg('velocity'))
    ref_ik = WholeBodyIK(robot, make_cfg('velocity', osqp_eps_abs=1e-7, osqp_eps_rel=1e-7,
                                         osqp_max_iter=100000, osqp_polishing=False))
    ref_ik._equality_solution = lambda *a: (None, None)     # OSQP on every tick
    fast.reset(q0)
    ref_ik.reset(q0)
    ref = walking_reference(fast, q0, n_steps=3)
    q, worst, ticks = q0.copy(), 0.0, 300
    for k in range(ticks):
        r = ref.sample(k * DT)
        for ik in (fast, ref_ik):
            assert ik.set_input(r, q) is None
            ik.advance()
        a, b = fast.output(), ref_ik.output()
        assert a.status == b.status == 'solved'
        worst = max(worst, float(np.max(np.abs(a.nu - b.nu))))
        q = pin.integrate(robot.model, q, fast.kin.nu_to_v(q, a.nu) * DT)
    assert fast.equality_solves == ticks and ref_ik.equality_solves == 0
    assert worst < 1e-5, worst       # rad/s; OSQP at eps 1e-7 (nu is up to ~1 rad/s)


def test_joint_limits_respected_when_posture_asks_beyond(robot, q_stand):
    ik = WholeBodyIK(robot, make_cfg('position'))
    ik.reset(q_stand)
    K = ik.task_jacobians(q_stand)
    s_bad = q_stand[7:].copy()
    i_el, i_tp = robot.joint_index('l_elbow'), robot.joint_index('torso_roll')
    s_bad[i_el] = robot.upper[i_el] + 1.0
    s_bad[i_tp] = robot.lower[i_tp] - 1.0
    assert ik.set_postural_reference(s_bad) is None
    ref = WbcReferences(K.p_world_com, np.zeros(3), K.T_world_lsole, np.zeros(6),
                        K.T_world_rsole, np.zeros(6), K.R_world_torso)
    for _ in range(200):
        ik.set_input(ref)
        ik.advance()
        q = ik.q
        assert within_limits(robot, q)
        assert np.all(np.abs(ik.output().sdot_command) <= ik.cfg.joint_velocity_limit + 1e-12)
    s = ik.q[7:]
    assert s[i_el] == pytest.approx(robot.upper[i_el] - 0.01, abs=1e-6)   # at the margin
    assert errors(ik, ik.q, ref)['com'] < 1e-4
    assert ik.equality_solves < 200      # the ticks at a bound went to OSQP


# ------------------------------------------------------------------------------------------
# infeasible hard constraints
# ------------------------------------------------------------------------------------------
def test_infeasible_foot_target_reported_bounded(robot, q_stand):
    ik = WholeBodyIK(robot, make_cfg('position'))
    ik.reset(q_stand)
    K = ik.task_jacobians(q_stand)
    T_far = pin.SE3(K.T_world_lsole.rotation, K.T_world_lsole.translation + [0.8, 0.3, 0.2])
    ref = WbcReferences(K.p_world_com, np.zeros(3), T_far, np.zeros(6),
                        K.T_world_rsole, np.zeros(6), K.R_world_torso)
    for k in range(100):
        assert ik.set_input(ref) is None
        ik.advance()
        out = ik.output()
        assert out.status == 'relaxed', (k, out.status, out.reason)
        assert out.failed_tasks[0] == 'l_foot'
        assert 'l_foot' in out.reason
        assert np.all(np.isfinite(out.nu)) and np.all(np.isfinite(out.s_command))
        assert np.all(np.abs(out.sdot_command) <= ik.cfg.joint_velocity_limit + 1e-12)
        assert within_limits(robot, ik.q)
    assert out.fallback_count == 100
    # the right foot (feasible) is still held, by the relaxed solve
    assert errors(ik, ik.q, ref)['r_pos'] < 1e-2
    # back to a feasible reference: the main QP solves again
    ref_ok = dataclasses.replace(ref, T_world_lsole=ik.task_jacobians(ik.q).T_world_lsole)
    ik.set_input(ref_ok)
    ik.advance()
    assert ik.output().status in ('solved', 'relaxed')


# ------------------------------------------------------------------------------------------
# bad input, bad config
# ------------------------------------------------------------------------------------------
def test_bad_input_rejected_last_command_held(robot, q_stand):
    ik = WholeBodyIK(robot, make_cfg('velocity'))
    ik.reset(q_stand)
    ref = walking_reference(ik, q_stand).sample(0.5)
    assert ik.set_input(ref, q_stand) is None
    ik.advance()
    good = ik.output()
    assert good.status == 'solved' and good.valid
    bad_com = dataclasses.replace(ref, p_world_com=np.array([np.nan, 0.0, 0.5]))
    reason = ik.set_input(bad_com, q_stand)
    assert reason and 'p_world_com' in reason
    ik.advance()
    held = ik.output()
    assert held.status == 'held' and held.rejected_count == 1 and 'p_world_com' in held.reason
    np.testing.assert_array_equal(held.sdot_command, good.sdot_command)
    np.testing.assert_array_equal(held.s_command, good.s_command)
    bad_twist = dataclasses.replace(ref, v_world_lsole=np.array([0, 0, np.inf, 0, 0, 0]))
    assert 'v_world_lsole' in ik.set_input(bad_twist, q_stand)
    reason = ik.set_input(ref, q_stand[:-1])
    assert 'q_measured' in reason and 'shape' in reason
    reason = ik.set_input(ref, None)
    assert 'q_measured' in reason
    q_nan = q_stand.copy()
    q_nan[10] = np.nan
    assert 'q_measured' in ik.set_input(ref, q_nan)
    ik.advance()
    out = ik.output()
    assert out.status == 'held' and out.rejected_count == 2
    np.testing.assert_array_equal(out.sdot_command, good.sdot_command)
    # a valid input resumes
    assert ik.set_input(ref, q_stand) is None
    ik.advance()
    assert ik.output().status == 'solved'


def test_config_errors_name_the_culprit(robot):
    with pytest.raises(ValueError, match='l_knee_typo'):
        WholeBodyIK(robot, make_cfg(controlled_joints=CONTROLLED[:-1] + ('l_knee_typo',)))
    with pytest.raises(ValueError, match='no_such_frame'):
        WholeBodyIK(robot, make_cfg(frame_torso='no_such_frame'))
    with pytest.raises(ValueError, match='postural_weights'):
        WholeBodyIK(robot, make_cfg(postural_weights=(1.0,) * 3))
    with pytest.raises(ValueError, match='mode'):
        WholeBodyIK(robot, make_cfg(mode='torque'))
    with pytest.raises(ValueError, match='foot_kp'):
        WholeBodyIK(robot, make_cfg(foot_kp=(50.0, -1.0, 50.0)))
    with pytest.raises(ValueError, match='dt'):
        WholeBodyIK(robot, make_cfg(dt=float('nan')))
    for bad in (-1, 6, float('nan'), True):
        with pytest.raises(ValueError, match='command_delay_ticks'):
            WholeBodyIK(robot, make_cfg(mode='velocity', command_delay_ticks=bad))


# ------------------------------------------------------------------------------------------
# prepare robot
# ------------------------------------------------------------------------------------------
def test_prepare_robot_min_jerk(robot, q_stand):
    with pytest.raises(ValueError, match='duration'):
        MinJerkJointInterpolator(PrepareRobotConfig(duration=0.0))
    interp = MinJerkJointInterpolator(PrepareRobotConfig(duration=2.0))
    s0 = robot.neutral_s()
    s1 = q_stand[7:]
    assert interp.set_input(s0, s1[:-1]) is not None
    assert interp.set_input(s0, s1) is None
    out = interp.output()
    np.testing.assert_allclose(out.s, s0)
    assert not out.done and np.all(out.sdot == 0)
    prev = s0
    vmax = 0.0
    for _ in range(250):
        interp.advance(DT)
        o = interp.output()
        vmax = max(vmax, np.max(np.abs(o.sdot)))
        # numerical derivative agrees with the analytic velocity
        np.testing.assert_allclose((o.s - prev) / DT, o.sdot, atol=2e-2)
        prev = o.s
    assert o.done
    np.testing.assert_allclose(o.s, s1)
    np.testing.assert_allclose(o.sdot, 0.0)
    mid = interp.sample(1.0)
    np.testing.assert_allclose(mid.s, 0.5 * (s0 + s1))
    np.testing.assert_allclose(np.max(np.abs(mid.sdot)), 1.875 * np.max(np.abs(s1 - s0)) / 2.0)
    assert vmax <= 1.875 * np.max(np.abs(s1 - s0)) / 2.0 + 1e-12
