"""MuJoCo model of iCub built from the icub-models URDF with `mujoco.MjSpec` (no ROS).

What the builder does (docs/design.md, "MuJoCo iCub model facts" has the verified facts behind each step):

- loads the URDF with ``<mujoco><compiler discardvisual="false" fusestatic="true"
  strippath="false"/></mujoco>`` injected right after ``<robot name="iCub">``;
- adds a free joint ``root`` on ``root_link`` (floating base) and a floor plane at z = 0;
- makes every URDF mesh a visual only (contype = conaffinity = 0, group 1);
- replaces the URDF foot boxes by a ``foot_box_size`` box per foot (``l_sole_box``,
  ``r_sole_box``) whose bottom face lies on the ``*_sole`` plane and spans x from
  ``foot_box_x_min`` to ``foot_box_x_min + foot_box_size[0]`` in the sole frame;
- with ``body_floor_collision`` the URDF collision meshes of all other links collide with the
  floor only (never with each other): used for fall detection and so that a fallen robot lies
  on the floor. Without it those geoms collide with nothing;
- joint armature, damping and dry friction (frictionloss) from the config (URDF values ignored);
  joint limits from the URDF;
- one actuator per joint (named like the joint), in pinocchio's joint order:
  ``position`` mode: force = kp (u - q) - kv qdot, ctrlrange = URDF joint limits;
  ``velocity`` mode: force = kv (u - qdot), ctrlrange = +-URDF velocity limit where the URDF
  gives a real one (legs: 5.1 / 7.64 rad/s);
  force limited to +-URDF effort limit where the URDF gives a real one (< 1e4: the legs,
  55.5 N m at the hip pitch, 37 N m elsewhere; the other joints have the 5e4 placeholder);
- sites ``l_foot_ft`` / ``r_foot_ft`` at the frames of the URDF fixed joints
  ``l_foot_ft_sensor`` / ``r_foot_ft_sensor`` (= origin of the ``{l,r}_foot`` links) carrying
  MuJoCo force + torque sensors; the sensors keep the ``{l,r}_foot`` bodies unfused so that the
  sensor sees exactly the foot link below it;
- site ``imu`` at ``root_link_imu_frame`` with gyro, accelerometer and framequat sensors;
- sites ``l_sole`` / ``r_sole`` at the sole frames (used by tests and fall/slip checks).

The compiled model is cached on disk (``mj_saveModel`` / ``MjModel.from_binary_path``), keyed by
a SHA-256 of the URDF text, every builder parameter (but cache_dir), the builder source file
and the mujoco version.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import tempfile
from dataclasses import dataclass

import mujoco
import numpy as np

from dcm_walking.robot import icub

#: bump when the builder changes what it produces (invalidates caches)
BUILDER_VERSION = 3

GROUPS = ('legs', 'torso', 'arms', 'head')
FOOT_FT_SITES = {'l': 'l_foot_ft', 'r': 'r_foot_ft'}
SOLE_GEOMS = ('l_sole_box', 'r_sole_box')
FLOOR_GEOM = 'floor'
BASE_BODY = 'root_link'
FREE_JOINT = 'root'
IMU_SITE = 'imu'
#: URDF effort / velocity limits at or above this are placeholders ("unlimited")
_PLACEHOLDER_LIMIT = 1e4


#: [rad] position actuators' ctrlrange beyond the joint limits (room for the feed-forward)
CTRL_MARGIN = 0.3


def joint_group(name: str) -> str:
    """'legs', 'torso', 'arms' (shoulders, elbows, wrists) or 'head' (neck) for an iCub joint."""
    if name in icub.LEG_JOINTS:
        return 'legs'
    if name in icub.TORSO_JOINTS:
        return 'torso'
    if name.startswith('neck_'):
        return 'head'
    if name.startswith(('l_shoulder', 'r_shoulder', 'l_elbow', 'r_elbow', 'l_wrist', 'r_wrist')):
        return 'arms'
    raise ValueError('joint %r belongs to no actuator group' % name)


@dataclass(frozen=True)
class GroupGains:
    """One gain per joint group (see `joint_group`)."""
    legs: float
    torso: float
    arms: float
    head: float

    def of(self, joint_name: str) -> float:
        return float(getattr(self, joint_group(joint_name)))


@dataclass(frozen=True)
class ModelConfig:
    """Every parameter of the MuJoCo model (all required; the ROS node fills it from YAML)."""
    robot_name: str                 #: icub-models robot, e.g. 'iCubGazeboV2_7'
    timestep: float                 #: physics step [s], e.g. 0.002
    integrator: str                 #: 'implicitfast' | 'implicit' | 'euler' | 'rk4'
    actuation: str                  #: 'position' | 'velocity'
    position_kp: GroupGains         #: position mode stiffness [N m / rad]
    position_kv: GroupGains         #: position mode damping [N m s / rad]
    velocity_kv: GroupGains         #: velocity mode gain [N m s / rad]
    armature: float                 #: reflected rotor inertia added to every joint [kg m^2]
    damping: float                  #: viscous joint damping [N m s / rad]
    frictionloss: float             #: dry joint friction [N m]
    contact_friction: tuple         #: (sliding, torsional, rolling) of the foot boxes and floor
    contact_solref: tuple           #: foot-floor contact (timeconst [s], dampratio); MuJoCo default (0.02, 1)
    foot_condim: int                #: 3 (sliding only), 4 (+ torsional) or 6 (+ rolling) friction
    friction_cone: str              #: 'pyramidal' (MuJoCo default) | 'elliptic'
    impratio: float                 #: friction-to-normal constraint impedance ratio (>= 1; > 1 elliptic only)
    foot_box_size: tuple            #: (length x, width y, thickness z) [m]
    foot_box_x_min: float           #: rear edge of the box in the sole frame [m]
    body_floor_collision: bool      #: other links' collision meshes collide with the floor
    cache_dir: str                  #: compiled-model cache; '' -> ~/.cache/dcm_walking

    def __post_init__(self):
        if self.actuation not in ('position', 'velocity'):
            raise ValueError('actuation must be position or velocity, not %r' % self.actuation)
        if self.integrator not in _INTEGRATORS:
            raise ValueError('integrator must be one of %s, not %r'
                             % (', '.join(_INTEGRATORS), self.integrator))
        if not self.timestep > 0:
            raise ValueError('timestep must be > 0')
        if self.foot_condim not in (3, 4, 6):
            raise ValueError('foot_condim must be 3, 4 or 6, not %r' % (self.foot_condim,))
        if self.friction_cone not in CONES:
            raise ValueError('friction_cone must be one of %s, not %r'
                             % (', '.join(CONES), self.friction_cone))
        if not (math.isfinite(self.impratio) and self.impratio >= 1.0):
            raise ValueError('impratio must be >= 1, got %r' % (self.impratio,))
        if self.impratio > 1.0 and self.friction_cone != 'elliptic':
            raise ValueError('impratio > 1 needs friction_cone elliptic (MuJoCo applies it to elliptic '
                             'cones; with pyramidal cones it destabilizes the contacts: measured, iCub '
                             'falls after 5 s)')
        if len(self.contact_solref) != 2 or not self.contact_solref[0] >= 2 * self.timestep:
            raise ValueError('contact_solref must be (timeconst >= 2 * timestep, dampratio), got %r'
                             % (self.contact_solref,))


CONES = {'pyramidal': mujoco.mjtCone.mjCONE_PYRAMIDAL, 'elliptic': mujoco.mjtCone.mjCONE_ELLIPTIC}

_INTEGRATORS = {'euler': mujoco.mjtIntegrator.mjINT_EULER,
                'rk4': mujoco.mjtIntegrator.mjINT_RK4,
                'implicit': mujoco.mjtIntegrator.mjINT_IMPLICIT,
                'implicitfast': mujoco.mjtIntegrator.mjINT_IMPLICITFAST}


def default_model_config(**overrides) -> ModelConfig:
    """The values verified in docs/design.md, "MuJoCo iCub model facts" (stands 10 s); overrides by keyword."""
    cfg = dict(
        robot_name='iCubGazeboV2_7', timestep=0.002, integrator='implicitfast',
        actuation='position',
        position_kp=GroupGains(legs=1000.0, torso=100.0, arms=100.0, head=100.0),
        position_kv=GroupGains(legs=20.0, torso=5.0, arms=5.0, head=5.0),
        velocity_kv=GroupGains(legs=50.0, torso=50.0, arms=20.0, head=20.0),
        armature=0.02, damping=0.0, frictionloss=0.0,
        contact_friction=(1.0, 0.005, 0.0001), contact_solref=(0.02, 1.0), foot_condim=3,
        friction_cone='pyramidal', impratio=1.0,
        foot_box_size=(0.19, 0.09, 0.01), foot_box_x_min=icub.FOOT_X_MIN,
        body_floor_collision=True, cache_dir='')
    cfg.update(overrides)
    return ModelConfig(**cfg)


def _config_dict(cfg: ModelConfig) -> dict:
    d = dataclasses.asdict(cfg)
    d.pop('cache_dir')
    return d


def cache_key(cfg: ModelConfig, urdf: str) -> str:
    h = hashlib.sha256()
    h.update(urdf.encode())
    h.update(json.dumps(_config_dict(cfg), sort_keys=True, default=list).encode())
    h.update(('builder=%d mujoco=%s' % (BUILDER_VERSION, mujoco.__version__)).encode())
    with open(__file__, 'rb') as f:  # any edit of this builder invalidates the cache
        h.update(f.read())
    return h.hexdigest()[:32]


def cache_path(cfg: ModelConfig, urdf: str) -> str:
    d = cfg.cache_dir or os.path.join(os.path.expanduser('~'), '.cache', 'dcm_walking')
    return os.path.join(d, 'icub_%s_%s.mjb' % (cfg.robot_name, cache_key(cfg, urdf)))


def _prepared_urdf(robot_name: str) -> str:
    txt = icub.urdf_text_absolute(robot_name)
    tag = '<robot name="iCub">'
    if tag not in txt:
        raise ValueError('URDF of %s does not start with %r' % (robot_name, tag))
    flags = ('<mujoco><compiler discardvisual="false" fusestatic="true" strippath="false"/>'
             '</mujoco>')
    return txt.replace(tag, tag + flags, 1)


def build_spec(cfg: ModelConfig) -> mujoco.MjSpec:
    """The MjSpec of iCub + floor + sensors + actuators (not compiled)."""
    robot = icub.IcubModel(cfg.robot_name)
    spec = mujoco.MjSpec.from_string(_prepared_urdf(cfg.robot_name))
    spec.modelname = 'icub_' + cfg.robot_name
    spec.option.timestep = cfg.timestep
    spec.option.integrator = _INTEGRATORS[cfg.integrator]
    spec.option.cone = CONES[cfg.friction_cone]
    spec.option.impratio = float(cfg.impratio)
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 960

    # floating base
    spec.body(BASE_BODY).add_freejoint(name=FREE_JOINT)

    # geoms: URDF collision meshes -> floor-only collision (or none), visuals stay visual
    friction = np.asarray(cfg.contact_friction, float)
    for g in list(spec.geoms):
        if g.contype == 0 and g.conaffinity == 0:  # visual
            g.group = 1
            continue
        if g.type == mujoco.mjtGeom.mjGEOM_BOX:       # the URDF's own foot boxes: replaced
            spec.delete(g)
            continue
        g.group = 3
        g.contype = 2 if cfg.body_floor_collision else 0
        g.conaffinity = 0
        g.rgba = [0.8, 0.2, 0.2, 0.3]

    # floor: collides with the soles (bit 0) and, optionally, the other links (bit 1)
    spec.add_texture(name='grid', type=mujoco.mjtTexture.mjTEXTURE_2D,
                           builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
                           rgb1=[0.25, 0.3, 0.35], rgb2=[0.45, 0.5, 0.55], width=256, height=256)
    spec.add_material(name='grid', textures=['', 'grid'], texrepeat=[4, 4], reflectance=0.1)
    spec.worldbody.add_geom(name=FLOOR_GEOM, type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.05],
                            contype=1 | 2, conaffinity=1 | 2, friction=friction, material='grid',
                            group=0)
    spec.worldbody.add_light(name='sun', pos=[0, 0, 4], dir=[0, 0, -1],
                             type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
                             diffuse=[0.7, 0.7, 0.7], castshadow=1)

    # foot contact boxes on the sole frames (the sole frame's body is fused into {l,r}_foot)
    lx, ly, lz = (float(x) for x in cfg.foot_box_size)
    for side in 'lr':
        sole = spec.body(side + '_sole')
        sole.add_site(name=side + '_sole')
        sole.add_geom(name=side + '_sole_box', type=mujoco.mjtGeom.mjGEOM_BOX,
                      size=[lx / 2, ly / 2, lz / 2],
                      pos=[cfg.foot_box_x_min + lx / 2, 0.0, lz / 2],  # sole z points up
                      contype=1, conaffinity=0, condim=int(cfg.foot_condim), friction=friction,
                      solref=[float(x) for x in cfg.contact_solref], group=2,
                      rgba=[0.2, 0.6, 0.2, 0.5], mass=0.0)

    # F/T sensors at the sensor frames (= {l,r}_foot link frames)
    for side, site in FOOT_FT_SITES.items():
        spec.body(side + '_foot').add_site(name=site)
        spec.add_sensor(name=site + '_force', type=mujoco.mjtSensor.mjSENS_FORCE,
                        objtype=mujoco.mjtObj.mjOBJ_SITE, objname=site)
        spec.add_sensor(name=site + '_torque', type=mujoco.mjtSensor.mjSENS_TORQUE,
                        objtype=mujoco.mjtObj.mjOBJ_SITE, objname=site)

    # IMU
    spec.body(icub.IMU).add_site(name=IMU_SITE)
    for name, typ in (('imu_gyro', mujoco.mjtSensor.mjSENS_GYRO),
                      ('imu_acc', mujoco.mjtSensor.mjSENS_ACCELEROMETER),
                      ('imu_quat', mujoco.mjtSensor.mjSENS_FRAMEQUAT)):
        spec.add_sensor(name=name, type=typ, objtype=mujoco.mjtObj.mjOBJ_SITE, objname=IMU_SITE)

    # joints and actuators (pinocchio order)
    for i, jn in enumerate(robot.joint_names):
        j = spec.joint(jn)
        if j is None:
            raise ValueError('joint %r of the pinocchio model not found in the MuJoCo spec' % jn)
        j.armature = cfg.armature
        j.damping = [cfg.damping, 0.0, 0.0]  # mujoco 4: polynomial coefficients
        j.frictionloss = cfg.frictionloss
        j.range = [robot.lower[i], robot.upper[i]]
        j.limited = mujoco.mjtLimited.mjLIMITED_TRUE
        a = spec.add_actuator(name=jn, target=jn, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        if cfg.actuation == 'position':
            a.set_to_position(kp=cfg.position_kp.of(jn), kv=cfg.position_kv.of(jn))
            a.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
            # wider than the joint range: the velocity feed-forward (sim.set_command) offsets
            # the target by (kv/kp) qdot_ref; commands outside the joint limits are refused
            # by IcubSim.set_command, and the joint limits themselves still hold.
            a.ctrlrange = [robot.lower[i] - CTRL_MARGIN, robot.upper[i] + CTRL_MARGIN]
        else:
            a.set_to_velocity(kv=cfg.velocity_kv.of(jn))
            vmax = robot.velocity_limit[i]
            if 0 < vmax < _PLACEHOLDER_LIMIT:
                a.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
                a.ctrlrange = [-vmax, vmax]
            else:
                a.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
        tau = robot.effort_limit[i]
        if 0 < tau < _PLACEHOLDER_LIMIT:
            a.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
            a.forcerange = [-tau, tau]
        else:
            a.forcelimited = mujoco.mjtLimited.mjLIMITED_FALSE
    return spec


def build_model(cfg: ModelConfig, use_cache: bool = True) -> mujoco.MjModel:
    """Compiled model; read from / written to the cache unless use_cache is False."""
    path = cache_path(cfg, _prepared_urdf(cfg.robot_name))
    if use_cache and os.path.exists(path):
        try:
            return mujoco.MjModel.from_binary_path(path)
        except Exception:  # corrupt or incompatible file: rebuild
            pass
    model = build_spec(cfg).compile()
    if use_cache:
        os.makedirs(os.path.dirname(path), exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=os.path.dirname(path), suffix='.mjb.tmp')
        os.close(fd)
        try:
            mujoco.mj_saveModel(model, tmp, None)
            os.replace(tmp, path)
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)
    return model
