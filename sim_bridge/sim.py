"""`IcubSim`: MuJoCo simulation of iCub with iCub-like sensors (pure Python, no ROS).

Usage::

    sim = IcubSim(default_sim_config())
    st = sim.state()                        # measurement at t = 0 (standing posture)
    err = sim.set_command(names, values)    # None if accepted, else the reason (str)
    sim.step_control(0.01)                  # 5 physics steps of 2 ms
    st = sim.state()

Joint order of every joint vector in `SimState` is pinocchio's (`IcubModel.joint_names`, the
URDF depth-first order: l_leg, r_leg, torso, l_arm, neck, r_arm).

Sign convention of the foot F/T wrenches (`SimState.ft_wrench`, 6 = [force, torque])
---------------------------------------------------------------------------------------
iCub convention, as declared in the URDF (``<measure_direction>child_to_parent``) and in the
iCub F/T documentation ("the sensor measures the wrench that its upper part applies on its lower
part", where *upper/lower* refer to the sensor's own z axis, which for the foot sensors points
down, towards the sole): the wrench that the **foot** (``{l,r}_foot`` link, the child, below the
sensor) applies on the **leg** (``{l,r}_ankle_2``, the parent), expressed in the sensor frame
(``{l,r}_foot_ft_sensor`` = origin and axes of the ``{l,r}_foot`` link), torque about the sensor
origin. MuJoCo's force/torque sensors report the opposite (the parent on the child subtree), so
the bridge negates them.

Standing, the sensor z axis points down (world -z), and the foot pushes the leg up, so **Fz is
negative**: Fz ~= -(m_robot/2 - m_foot) g ~= -158 N per foot for the 33.06 kg iCubGazeboV2_7
(m_foot = 0.383 kg below each sensor). To get the ground reaction on a foot in the world:
f_ground = R_world_sensor f - m_foot g_vec (g_vec = [0, 0, -9.81]).

IMU (``SimState.imu_*``), at the URDF frame ``root_link_imu_frame``
--------------------------------------------------------------------
``imu_quat_xyzw``: orientation of the IMU frame in the world (x, y, z, w);
``imu_gyro``: angular velocity of the IMU frame, in the IMU frame [rad/s];
``imu_acc``: proper acceleration (a - g) in the IMU frame [m/s^2]: standing still it reads
+9.81 along the IMU axis that points up.

Sensor profiles (`SensorConfig`, all numbers are config fields; `default_sensor_config`)
----------------------------------------------------------------------------------------
``ideal``: exact joint positions and velocities (MuJoCo state), exact wrenches and IMU.

``realistic`` (seeded ``numpy.random.Generator``, so runs are bit-identical for a seed):

- F/T white noise sigma 0.25 N (forces) and 0.005 N m (torques): the "typical effective
  resolution" of iCub's 6-axis F/T sensors, obtained after dropping 3 counts of noise (iCub tech
  documentation, "F/T sensors" page; docs/design.md, "MuJoCo iCub model facts"). Range (saturation): 1500 N Fx/Fy,
  2000 N Fz, 35 N m Tx/Ty, 25 N m Tz.
- F/T bias: zero at start (iCub removes F/T offsets at start-up) then an Ornstein-Uhlenbeck
  drift with stationary sigma 1.0 N / 0.02 N m and time constant 60 s. The magnitude is our
  choice, in the range of the temperature-driven offset drifts reported by the in-situ
  calibration work on iCub (Andrade Chavez et al., "Model-based in situ calibration of six axis
  force torque sensors", Humanoids 2016 / 2018); it is not a datasheet figure.
- joint encoders: quantized to 2 pi / 4096 rad (0.088 deg): iCub's joint encoders are AEA
  absolute magnetic encoders (iCub tech documentation, joint specification tables: "Joint
  encoder: AEA"); the AEA (Avago AEAT-6012) sensor has 12-bit resolution. Joint velocities are
  the finite difference of the quantized positions over the control period, as the iCub
  firmware estimates them from encoder differences.
- IMU (XSens MTi-class sensor in the root link, the one the URDF's gazebo plugin simulates):
  gyro white noise 0.005 rad/s and accelerometer white noise 0.02 m/s^2 per sample at 100 Hz
  (noise densities ~0.05 deg/s/sqrt(Hz) and ~0.002 m/s^2/sqrt(Hz) of the MTx datasheet times
  sqrt(50 Hz)), orientation white noise 0.2 deg per axis (datasheet static accuracy 0.5 deg
  roll/pitch; modelled as white noise, a simplification).
- optional delay of `delay_ticks` control ticks (0 or 1) on every measured signal (joints, F/T,
  IMU). Ground truth (base pose/twist, contacts, links) is never delayed nor noisy.

Measurements are sampled once per control tick (at the end of `step_control` and at `reset`),
so calling `state()` several times returns the same values and does not consume random draws.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Optional

import mujoco
import numpy as np

from dcm_walking.robot import icub
from dcm_walking.robot.icub import IcubModel, StandingPostureConfig, standing_posture

from .mapping import JointMap, quat_wxyz_to_matrix, quat_wxyz_to_xyzw
from .model import (BASE_BODY, FLOOR_GEOM, FOOT_FT_SITES, SOLE_GEOMS, ModelConfig, build_model,
                    default_model_config)

__all__ = ['IcubSim', 'SimConfig', 'SensorConfig', 'SimState', 'Contact', 'default_sim_config',
           'default_sensor_config', 'default_posture', 'STANDING_SEED', 'LIMIT_TOLERANCE']

#: a position command may exceed a joint limit by this much (then it is clipped) [rad]
LIMIT_TOLERANCE = 1e-6
#: F/T saturation (iCub F/T documentation): Fx, Fy, Fz [N], Tx, Ty, Tz [N m]
FT_RANGE = np.array([1500.0, 1500.0, 2000.0, 35.0, 35.0, 25.0])


@dataclass(frozen=True)
class SensorConfig:
    """Sensor realism (all fields required; see the module docstring for the sources)."""
    profile: str                #: 'ideal' | 'realistic'
    seed: int                   #: seed of the numpy Generator (realistic profile)
    delay_ticks: int            #: 0 or 1 control ticks of delay on the measured signals
    ft_force_noise: float       #: white noise sigma [N]
    ft_torque_noise: float      #: white noise sigma [N m]
    ft_force_bias: float        #: stationary sigma of the bias drift [N]
    ft_torque_bias: float       #: stationary sigma of the bias drift [N m]
    ft_bias_time_constant: float  #: correlation time of the bias drift [s]
    encoder_resolution: float   #: joint position quantum [rad]; 0 disables
    gyro_noise: float           #: white noise sigma [rad/s]
    acc_noise: float            #: white noise sigma [m/s^2]
    orientation_noise: float    #: white noise sigma of the IMU orientation, per axis [rad]

    def __post_init__(self):
        if self.profile not in ('ideal', 'realistic'):
            raise ValueError('sensors profile must be ideal or realistic, not %r' % self.profile)
        if self.delay_ticks not in (0, 1):
            raise ValueError('delay_ticks must be 0 or 1')


def default_sensor_config(profile: str = 'realistic', seed: int = 0,
                          delay_ticks: int = 0) -> SensorConfig:
    return SensorConfig(profile=profile, seed=seed, delay_ticks=delay_ticks,
                        ft_force_noise=0.25, ft_torque_noise=0.005,
                        ft_force_bias=1.0, ft_torque_bias=0.02, ft_bias_time_constant=60.0,
                        encoder_resolution=2 * math.pi / 4096,
                        gyro_noise=0.005, acc_noise=0.02,
                        orientation_noise=math.radians(0.2))


@dataclass(frozen=True)
class SimConfig:
    """Everything `IcubSim` needs (all fields required)."""
    model: ModelConfig
    sensors: SensorConfig
    posture: StandingPostureConfig   #: initial standing posture (icub.standing_posture)
    fall_base_height: float          #: fallen if the root_link origin goes below this [m]


#: knees-bent seed for the standing IK (docs/design.md, "MuJoCo iCub model facts"), arms slightly away from the body
STANDING_SEED = (('l_hip_pitch', 0.54), ('r_hip_pitch', 0.54), ('l_knee', -1.04),
                 ('r_knee', -1.04), ('l_ankle_pitch', -0.5), ('r_ankle_pitch', -0.5),
                 ('l_shoulder_pitch', -0.16), ('r_shoulder_pitch', -0.16),
                 ('l_shoulder_roll', 0.35), ('r_shoulder_roll', 0.35),
                 ('l_elbow', 0.5), ('r_elbow', 0.5))


def default_posture() -> StandingPostureConfig:
    return StandingPostureConfig(com_height=0.51, foot_width=0.14, com_x_offset=0.0,
                                 torso_pitch=0.0, s_seed=STANDING_SEED)


def default_sim_config(sensors: str = 'ideal', seed: int = 0, **model_overrides) -> SimConfig:
    return SimConfig(model=default_model_config(**model_overrides),
                     sensors=default_sensor_config(sensors, seed),
                     posture=default_posture(), fall_base_height=0.35)


@dataclass
class Contact:
    """One MuJoCo contact (ground truth). force_world: force on geom2's body from geom1's."""
    geom1: str
    geom2: str
    body1: str
    body2: str
    pos: np.ndarray          #: contact point in the world [m]
    force_world: np.ndarray  #: [N], world frame


@dataclass
class SimState:
    """Measurements + ground truth at sim time `time` (see the module docstring)."""
    time: float
    joint_names: list                  #: pinocchio order (IcubModel.joint_names)
    joint_positions: np.ndarray        #: [rad] (quantized in the realistic profile)
    joint_velocities: np.ndarray       #: [rad/s] (finite differences in the realistic profile)
    joint_efforts: np.ndarray          #: actuator torques [N m] (exact)
    ft_wrench: dict                    #: {'l': (6,), 'r': (6,)} [Fx Fy Fz Tx Ty Tz], iCub sign
    ft_frames: dict                    #: {'l': 'l_foot_ft_sensor', 'r': 'r_foot_ft_sensor'}
    imu_quat_xyzw: np.ndarray          #: IMU frame orientation in the world
    imu_gyro: np.ndarray               #: [rad/s] in the IMU frame
    imu_acc: np.ndarray                #: proper acceleration [m/s^2] in the IMU frame
    base_q: np.ndarray                 #: ground truth pinocchio q = [p, quat xyzw, s] (true s)
    base_pose: np.ndarray              #: ground truth root_link pose [x y z qx qy qz qw]
    base_twist: np.ndarray             #: ground truth [v (world), w (world)] of root_link origin
    base_twist_local: np.ndarray       #: ground truth pinocchio v[:6] (both in the base frame)
    fallen: bool
    fall_time: Optional[float]
    fall_reason: str
    contacts: list = field(default_factory=list)   #: [Contact] (ground truth)
    link_poses: dict = field(default_factory=dict)  #: {body: [x y z qx qy qz qw]} if asked


class IcubSim:
    """MuJoCo iCub: reset to the standing posture, commands by joint name, iCub-like sensors."""

    def __init__(self, cfg: SimConfig, robot: Optional[IcubModel] = None,
                 model: Optional[mujoco.MjModel] = None):
        self.cfg = cfg
        self.robot = robot if robot is not None else IcubModel(cfg.model.robot_name)
        self.model = model if model is not None else build_model(cfg.model)
        self.data = mujoco.MjData(self.model)
        self.map = JointMap(self.model, self.robot.joint_names)
        if np.any(self.map.actuator_ids < 0):
            missing = [n for n, a in zip(self.robot.joint_names, self.map.actuator_ids) if a < 0]
            raise ValueError('joints without actuator: %s' % ', '.join(missing))
        self.joint_names = list(self.robot.joint_names)
        self._jidx = {n: i for i, n in enumerate(self.joint_names)}
        self.mode = cfg.model.actuation
        self.dt_physics = float(self.model.opt.timestep)
        m = self.model
        self._sens = {}
        for name in ('l_foot_ft_force', 'l_foot_ft_torque', 'r_foot_ft_force',
                     'r_foot_ft_torque', 'imu_gyro', 'imu_acc', 'imu_quat'):
            s = m.sensor(name)
            a = int(m.sensor_adr[s.id])
            self._sens[name] = slice(a, a + int(m.sensor_dim[s.id]))
        self._floor = m.geom(FLOOR_GEOM).id
        self._sole_geoms = {m.geom(g).id for g in SOLE_GEOMS}
        self._sole_sites = {s: m.site(s + '_sole').id for s in 'lr'}
        self._base_body = m.body(BASE_BODY).id
        # geoms that mean "fallen" when touching the floor: every colliding geom but the soles
        mask = (m.geom_contype != 0) | (m.geom_conaffinity != 0)
        mask[self._floor] = False
        for g in self._sole_geoms:
            mask[g] = False
        self._fall_geom = mask
        self._geom_names = [m.geom(i).name for i in range(m.ngeom)]
        self._geom_body_names = [m.body(m.geom_bodyid[i]).name for i in range(m.ngeom)]
        self._last_names, self._last_idx = None, None
        lo, hi = self.robot.lower, self.robot.upper
        self._lower, self._upper = lo.copy(), hi.copy()
        vmax = self.robot.velocity_limit.copy()
        vmax[(vmax <= 0) | (vmax >= 1e4)] = np.inf
        self._vmax = vmax
        mc = cfg.model
        self._kv_over_kp = np.array([mc.position_kv.of(n) / mc.position_kp.of(n)
                                     for n in self.joint_names])
        self.reset()

    # ------------------------------------------------------------------------------------
    def reset(self, q: Optional[np.ndarray] = None) -> None:
        """Reset to q (pinocchio convention; default: standing_posture(cfg.posture)), zero
        velocity, soles exactly on the floor (z shifted so the lower sole is at z = 0), command
        = the initial joint positions (position mode) or zeros (velocity mode), wrenches
        cleared, sensor noise generator re-seeded."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        if q is None:
            q = standing_posture(self.robot, self.cfg.posture)
        q = np.asarray(q, float).copy()
        d.qpos[:] = self.map.q_to_qpos(q)
        mujoco.mj_kinematics(m, d)
        z_min = min(d.site_xpos[s][2] for s in self._sole_sites.values())
        d.qpos[self.map.free_qpos + 2] -= z_min
        self.q0 = self.map.qpos_to_q(d.qpos)
        self._s0 = self.q0[7:].copy()
        self._cmd = self._s0.copy() if self.mode == 'position' else np.zeros(self.map.nj)
        self._ff_offset = np.zeros(self.map.nj)
        self._apply_ctrl()
        d.xfrc_applied[:] = 0.0
        mujoco.mj_forward(m, d)
        self.fallen, self.fall_time, self.fall_reason = False, None, ''
        sc = self.cfg.sensors
        self.rng = np.random.default_rng(sc.seed)
        self._ft_sig = np.array([sc.ft_force_noise] * 3 + [sc.ft_torque_noise] * 3)
        self._ft_bsig = np.array([sc.ft_force_bias] * 3 + [sc.ft_torque_bias] * 3)
        self._ft_bias = {s: np.zeros(6) for s in 'lr'}
        self._q_meas_prev = None
        self._dt_control = None
        self._meas_prev = None
        self._meas = self._measure()
        self._meas_prev = self._meas

    # ------------------------------------------------------------------------------------
    def set_command(self, names, values, velocity_feedforward=None) -> Optional[str]:
        """Set joint targets by name: positions [rad] in position mode, velocities [rad/s] in
        velocity mode. `names` may be any subset of the joints; the others keep their last
        command. Returns None if accepted, else the reason (and the last valid command is held):
        unknown or duplicated joint, len(names) != len(values), NaN/inf, position outside the
        URDF limits (more than LIMIT_TOLERANCE; within it the value is clipped), velocity above
        the URDF velocity limit.

        Position mode, `velocity_feedforward` (rad/s, same joints): the joint controller becomes
        a PD on the tracking error, tau = kp (q_ref - q) + kv (qdot_ref - qdot), as a real
        position loop tracking a trajectory does. MuJoCo's position actuator damps the absolute
        velocity (tau = kp (ctrl - q) - kv qdot), which lags a moving reference by kv/kp
        seconds; the feed-forward is applied as ctrl = q_ref + (kv/kp) qdot_ref."""
        names = list(names)
        try:
            vals = np.asarray(values, dtype=float).reshape(-1)
        except (TypeError, ValueError) as e:
            return 'command values are not numbers: %s' % e
        if len(names) != vals.size:
            return 'command has %d names but %d values' % (len(names), vals.size)
        if len(names) == 0:
            return 'empty command'
        if names == self._last_names:
            idx = self._last_idx
        else:
            unknown = [n for n in names if n not in self._jidx]
            if unknown:
                return 'unknown joint(s) in command: %s' % ', '.join(map(str, unknown))
            if len(set(names)) != len(names):
                dup = sorted({n for n in names if names.count(n) > 1})
                return 'duplicated joint(s) in command: %s' % ', '.join(dup)
            idx = np.array([self._jidx[n] for n in names], dtype=int)
            self._last_names, self._last_idx = names, idx
        if not np.isfinite(vals).all():
            bad = [n for n, x in zip(names, vals) if not np.isfinite(x)]
            return 'non-finite command for joint(s): %s' % ', '.join(bad)
        if self.mode == 'position':
            lo, hi = self._lower[idx], self._upper[idx]
            out = (vals < lo - LIMIT_TOLERANCE) | (vals > hi + LIMIT_TOLERANCE)
            if np.any(out):
                return 'position command outside the joint limits: ' + ', '.join(
                    '%s=%.4f not in [%.4f, %.4f]' % (names[k], vals[k], lo[k], hi[k])
                    for k in np.flatnonzero(out))
            vals = np.clip(vals, lo, hi)
            ff = np.zeros_like(vals)
            if velocity_feedforward is not None:
                ff = np.asarray(velocity_feedforward, dtype=float).reshape(-1)
                if ff.size != vals.size:
                    return 'velocity feed-forward has %d values for %d joints' % (ff.size, vals.size)
                if not np.isfinite(ff).all():
                    return 'non-finite velocity feed-forward'
            self._ff_offset[idx] = self._kv_over_kp[idx] * ff
        else:
            vm = self._vmax[idx]
            out = np.abs(vals) > vm
            if np.any(out):
                return 'velocity command above the joint velocity limit: ' + ', '.join(
                    '%s=%.3f (limit %.3f)' % (names[k], vals[k], vm[k])
                    for k in np.flatnonzero(out))
        self._cmd[idx] = vals
        self._apply_ctrl()
        return None

    @property
    def command(self) -> np.ndarray:
        """The command currently applied (pinocchio joint order)."""
        return self._cmd.copy()

    def _apply_ctrl(self):
        if self.mode == 'position':
            self.data.ctrl[self.map.actuator_ids] = self._cmd + self._ff_offset
        else:
            self.data.ctrl[self.map.actuator_ids] = self._cmd

    # ------------------------------------------------------------------------------------
    def apply_wrench(self, body_name: str, force_world, torque_world) -> None:
        """Apply an external force [N] and torque [N m], world frame, at the CoM of body
        `body_name` (MuJoCo xfrc_applied), held until replaced (zeros to remove)."""
        try:
            bid = self.model.body(body_name).id
        except KeyError:
            raise ValueError('unknown body %r; bodies: %s' % (body_name, ', '.join(
                self.model.body(i).name for i in range(1, self.model.nbody)))) from None
        f = np.asarray(force_world, float).reshape(3)
        t = np.asarray(torque_world, float).reshape(3)
        if not (np.isfinite(f).all() and np.isfinite(t).all()):
            raise ValueError('non-finite wrench for body %r' % body_name)
        self.data.xfrc_applied[bid, :3] = f
        self.data.xfrc_applied[bid, 3:] = t

    def clear_wrenches(self) -> None:
        self.data.xfrc_applied[:] = 0.0

    # ------------------------------------------------------------------------------------
    def physics_steps_per_control(self, dt_control: float) -> int:
        """n = dt_control / timestep physics steps per control period (must be an integer)."""
        n = int(round(dt_control / self.dt_physics))
        if n < 1 or abs(n * self.dt_physics - dt_control) > 1e-9:
            raise ValueError('control period %.6g s is not a multiple of the physics step %.6g s'
                             % (dt_control, self.dt_physics))
        return n

    def physics_steps_due(self, elapsed_s: float, dt_control: float) -> int:
        """Physics steps of a control period that have begun `elapsed_s` into it: a command that
        arrives then acts from the next step boundary (ceil(elapsed / timestep), at most n)."""
        n = self.physics_steps_per_control(dt_control)
        return min(n, max(0, math.ceil(elapsed_s / self.dt_physics - 1e-9)))

    def step_physics(self, nstep: int) -> None:
        """Advance nstep physics steps holding the current command, without sampling the sensors
        (a control period split at the step a new command arrives: step_control(dt, done=nstep))."""
        if nstep > 0:
            mujoco.mj_step(self.model, self.data, nstep=nstep)

    def step_control(self, dt_control: float, done: int = 0) -> None:
        """Advance to the end of the control period, of which `done` physics steps were already
        taken with step_physics, holding the current command; then sample the sensors and check
        for a fall (once per control tick, on the state at the end of the period)."""
        n = self.physics_steps_per_control(dt_control)
        if not 0 <= done <= n:
            raise ValueError('%d physics steps done of %d per control period' % (done, n))
        m, d = self.model, self.data
        self.step_physics(n - done)
        mujoco.mj_forward(m, d)  # sensors and contacts consistent with the new state
        if not self.fallen:
            self._check_fall()
        self._dt_control = dt_control
        self._meas_prev = self._meas
        self._meas = self._measure()

    @property
    def time(self) -> float:
        return float(self.data.time)

    def _check_fall(self):
        d = self.data
        z = d.xpos[self._base_body][2]
        if z < self.cfg.fall_base_height:
            self.fallen, self.fall_time = True, float(d.time)
            self.fall_reason = 'base height %.3f m below %.3f m' % (z, self.cfg.fall_base_height)
            return
        ncon = d.ncon
        if ncon:
            g = d.contact.geom[:ncon]
            hit = self._fall_geom[g[:, 0]] | self._fall_geom[g[:, 1]]
            if np.any(hit):
                k = int(np.flatnonzero(hit)[0])
                g1, g2 = g[k]
                gid = g1 if self._fall_geom[g1] else g2
                body = self.model.body(self.model.geom_bodyid[gid]).name
                self.fallen, self.fall_time = True, float(d.time)
                self.fall_reason = 'link %s touches the floor' % body

    # ------------------------------------------------------------------------------------
    def _raw_ft(self, side):
        sd = self.data.sensordata
        site = FOOT_FT_SITES[side]
        # MuJoCo: parent on child subtree; iCub: child (foot) on parent (leg) -> negate
        return -np.concatenate([sd[self._sens[site + '_force']], sd[self._sens[site + '_torque']]])

    def _measure(self) -> dict:
        d, sc = self.data, self.cfg.sensors
        q_true = self.map.joints_from_qpos(d.qpos).copy()
        v_true = self.map.joints_from_qvel(d.qvel).copy()
        sd = d.sensordata
        ft = {s: self._raw_ft(s) for s in 'lr'}
        quat = sd[self._sens['imu_quat']].copy()
        gyro = sd[self._sens['imu_gyro']].copy()
        acc = sd[self._sens['imu_acc']].copy()
        if sc.profile == 'realistic':
            rng = self.rng
            dt = self._dt_control
            sig, bsig = self._ft_sig, self._ft_bsig
            for s in 'lr':
                if dt is not None and sc.ft_bias_time_constant > 0:
                    a = dt / sc.ft_bias_time_constant
                    self._ft_bias[s] += -a * self._ft_bias[s] + bsig * math.sqrt(2 * a) * \
                        rng.standard_normal(6)
                ft[s] = np.clip(ft[s] + self._ft_bias[s] + sig * rng.standard_normal(6),
                                -FT_RANGE, FT_RANGE)
            res = sc.encoder_resolution
            q = np.round(q_true / res) * res if res > 0 else q_true
            if self._q_meas_prev is None or dt is None:
                v = np.zeros_like(q)
            else:
                v = (q - self._q_meas_prev) / dt
            self._q_meas_prev = q
            gyro = gyro + sc.gyro_noise * rng.standard_normal(3)
            acc = acc + sc.acc_noise * rng.standard_normal(3)
            rv = sc.orientation_noise * rng.standard_normal(3)
            if sc.orientation_noise > 0:
                dq, out = np.zeros(4), np.zeros(4)
                dq[0] = 1.0
                mujoco.mju_quatIntegrate(dq, rv, 1.0)   # dq = exp(rv), rotation in the IMU frame
                mujoco.mju_mulQuat(out, quat, dq)
                quat = out
        else:
            q, v = q_true, v_true
        return dict(q=q, v=v, ft=ft, quat=quat_wxyz_to_xyzw(quat), gyro=gyro, acc=acc)

    # ------------------------------------------------------------------------------------
    def state(self, links: bool = False, contacts: bool = True) -> SimState:
        """Measurements (delayed by cfg.sensors.delay_ticks) and ground truth at self.time."""
        d = self.data
        meas = self._meas_prev if self.cfg.sensors.delay_ticks == 1 else self._meas
        f = self.map.free_qpos
        fd = self.map.free_dof
        R = quat_wxyz_to_matrix(d.qpos[f + 3:f + 7])
        v_lin_world = d.qvel[fd:fd + 3].copy()
        w_local = d.qvel[fd + 3:fd + 6].copy()
        base_q = self.map.qpos_to_q(d.qpos)
        st = SimState(
            time=float(d.time), joint_names=self.joint_names,
            joint_positions=meas['q'].copy(), joint_velocities=meas['v'].copy(),
            joint_efforts=d.actuator_force[self.map.actuator_ids].copy(),
            ft_wrench={s: w.copy() for s, w in meas['ft'].items()},
            ft_frames={'l': icub.L_FOOT_FT, 'r': icub.R_FOOT_FT},
            imu_quat_xyzw=meas['quat'].copy(), imu_gyro=meas['gyro'].copy(),
            imu_acc=meas['acc'].copy(),
            base_q=base_q, base_pose=base_q[:7].copy(),
            base_twist=np.concatenate([v_lin_world, R @ w_local]),
            base_twist_local=np.concatenate([R.T @ v_lin_world, w_local]),
            fallen=self.fallen, fall_time=self.fall_time, fall_reason=self.fall_reason)
        if contacts:
            st.contacts = self.contacts()
        if links:
            st.link_poses = self.link_poses()
        return st

    def contacts(self) -> list:
        m, d = self.model, self.data
        out = []
        f6 = np.zeros(6)
        ncon = d.ncon
        if ncon == 0:
            return out
        con = d.contact
        geoms, frames, pos = con.geom[:ncon], con.frame[:ncon], con.pos[:ncon]
        gn, gb = self._geom_names, self._geom_body_names
        for i in range(ncon):
            mujoco.mj_contactForce(m, d, i, f6)
            g1, g2 = int(geoms[i, 0]), int(geoms[i, 1])
            out.append(Contact(geom1=gn[g1], geom2=gn[g2], body1=gb[g1], body2=gb[g2],
                               pos=pos[i].copy(), force_world=frames[i].reshape(3, 3).T @ f6[:3]))
        return out

    def link_poses(self) -> dict:
        """World pose [x y z qx qy qz qw] of every MuJoCo body (ground truth)."""
        m, d = self.model, self.data
        return {m.body(i).name: np.concatenate([d.xpos[i], quat_wxyz_to_xyzw(d.xquat[i])])
                for i in range(1, m.nbody)}

    def sole_positions(self) -> dict:
        """Ground-truth world positions of the sole frames (sites l_sole / r_sole)."""
        return {s: self.data.site_xpos[i].copy() for s, i in self._sole_sites.items()}
