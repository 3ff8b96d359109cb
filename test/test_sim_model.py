"""MuJoCo model vs pinocchio model, name mapping, model cache (pure library, no ROS)."""
import os

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from dcm_walking.robot import icub
from sim_bridge.mapping import JointMap
from sim_bridge.model import build_model, cache_path, default_model_config, _prepared_urdf


@pytest.fixture(scope='module')
def models():
    robot = icub.IcubModel('iCubGazeboV2_7')
    model = build_model(default_model_config())
    return robot, model


def _random_q(robot, rng):
    s = rng.uniform(robot.lower, robot.upper)
    R = pin.utils.rpyToMatrix(*rng.uniform(-np.pi, np.pi, 3))
    return robot.make_q(rng.uniform(-1, 1, 3), R, s)


def test_model_structure(models):
    robot, m = models
    assert m.nq == 7 + robot.nj and m.nv == 6 + robot.nj and m.nu == robot.nj
    assert abs(m.body_subtreemass[m.body('root_link').id] - robot.mass) < 1e-9
    # every actuator named like its joint, in pinocchio order, legs force-limited from URDF
    for i, n in enumerate(robot.joint_names):
        assert m.actuator(i).name == n
        if n in icub.LEG_JOINTS:
            assert m.actuator_forcelimited[i]
            assert m.actuator_forcerange[i, 1] == pytest.approx(robot.effort_limit[i])
        j = m.joint(n).id
        assert m.jnt_range[j] == pytest.approx([robot.lower[i], robot.upper[i]])
    # meshes are visuals only; only the floor, the sole boxes and (floor-only) link geoms collide
    for g in range(m.ngeom):
        if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH and m.geom_group[g] == 1:
            assert m.geom_contype[g] == 0 and m.geom_conaffinity[g] == 0
    for side in 'lr':
        assert m.body(side + '_foot').id > 0   # kept by the F/T sensor site


def test_mujoco_pinocchio_agree(models):
    """CoM, soles, F/T sensor and IMU frames agree to 1e-9 for random configurations."""
    robot, m = models
    d = mujoco.MjData(m)
    jm = JointMap(m, robot.joint_names)
    rng = np.random.default_rng(1)
    pairs = [('l_sole', icub.L_SOLE), ('r_sole', icub.R_SOLE), ('l_foot_ft', icub.L_FOOT_FT),
             ('r_foot_ft', icub.R_FOOT_FT), ('imu', icub.IMU)]
    for _ in range(20):
        q = _random_q(robot, rng)
        d.qpos[:] = jm.q_to_qpos(q)
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        robot.forward(q)
        np.testing.assert_allclose(d.subtree_com[0], robot.data.com[0], atol=1e-9)
        for site, frame in pairs:
            T = robot.T_world(frame)
            np.testing.assert_allclose(d.site_xpos[m.site(site).id], T.translation, atol=1e-9)
            np.testing.assert_allclose(d.site_xmat[m.site(site).id].reshape(3, 3), T.rotation,
                                       atol=1e-9)
        np.testing.assert_allclose(jm.qpos_to_q(d.qpos), q, atol=1e-15)


def test_velocity_mapping(models):
    """pinocchio local free-flyer velocity <-> MuJoCo qvel: same frame velocities."""
    robot, m = models
    d = mujoco.MjData(m)
    jm = JointMap(m, robot.joint_names)
    rng = np.random.default_rng(2)
    q = _random_q(robot, rng)
    v = rng.normal(size=robot.model.nv)
    d.qpos[:] = jm.q_to_qpos(q)
    d.qvel[:] = jm.v_to_qvel(q, v)
    np.testing.assert_allclose(jm.qvel_to_v(d.qpos, d.qvel), v, atol=1e-12)
    mujoco.mj_forward(m, d)
    sid = m.site('l_sole').id
    vel = np.zeros(6)   # [angular, linear] in the world frame
    mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_SITE, sid, vel, 0)
    pin.forwardKinematics(robot.model, robot.data, q, v)
    pin.updateFramePlacements(robot.model, robot.data)
    vw = pin.getFrameVelocity(robot.model, robot.data, robot.frame_id(icub.L_SOLE),
                              pin.LOCAL_WORLD_ALIGNED)
    np.testing.assert_allclose(vel[3:], vw.linear, atol=1e-9)
    np.testing.assert_allclose(vel[:3], vw.angular, atol=1e-9)


def test_cache_key(tmp_path):
    cfg = default_model_config(cache_dir=str(tmp_path))
    urdf = _prepared_urdf(cfg.robot_name)
    p = cache_path(cfg, urdf)
    assert p.startswith(str(tmp_path))
    assert cache_path(default_model_config(cache_dir=str(tmp_path), armature=0.03), urdf) != p
    assert cache_path(default_model_config(cache_dir=str(tmp_path), actuation='velocity'),
                      urdf) != p
    m1 = build_model(cfg)
    assert os.path.exists(p)
    m2 = build_model(cfg)   # from the cache
    assert m2.nq == m1.nq and np.array_equal(m2.body_mass, m1.body_mass)


def test_friction_cone_options(tmp_path):
    m = build_model(default_model_config(cache_dir=str(tmp_path), friction_cone='elliptic', impratio=10.0))
    assert m.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC and m.opt.impratio == 10.0
    urdf = _prepared_urdf('iCubGazeboV2_7')
    assert (cache_path(default_model_config(cache_dir=str(tmp_path), friction_cone='elliptic'), urdf)
            != cache_path(default_model_config(cache_dir=str(tmp_path)), urdf))
    for bad in (dict(friction_cone='cone'), dict(impratio=0.5), dict(impratio=float('nan')),
                dict(impratio=10.0)):   # > 1 with the pyramidal cone: refused
        with pytest.raises(ValueError):
            default_model_config(**bad)
