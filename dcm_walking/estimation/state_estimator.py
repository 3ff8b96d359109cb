"""State estimation for the simplified-model layer: floating base (legged odometry), CoM and DCM
from kinematics, ZMP from the foot F/T sensors, with input validation.

Order within a tick:
 1. validate the inputs (shapes, finiteness); a rejected tick keeps the last valid estimate;
 2. optional first-order low-pass of the joint velocities (paper: off);
 3. base pose from the current stance foot (legged_odometry.py);
 4. ZMP and foot normal forces (zmp.py) with the sensor poses of that base estimate;
 5. stance-foot choice (forces with hysteresis, or the planner's contacts), base twist;
 6. CoM x and xdot (pinocchio), DCM xi = x + xdot / omega (Sec. II-C).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Tuple

import numpy as np
import pinocchio as pin

from dcm_walking.control.lipm import lipm_omega
from dcm_walking.estimation.com_filter import LipmComFilter, LipmComFilterConfig
from dcm_walking.estimation.legged_odometry import (BaseEstimate, LeggedOdometry,
                                                     LeggedOdometryConfig)
from dcm_walking.estimation.tilt_dcm import TiltDcm, TiltDcmConfig
from dcm_walking.estimation.zmp import ZmpEstimate, ZmpEstimator, ZmpEstimatorConfig, ZmpValidity
from dcm_walking.robot import icub


@dataclass(frozen=True)
class StateEstimatorConfig:
    """Suggested: dt 0.01, com_height 0.53, gravity 9.81, filter_joint_velocities False,
    joint_velocity_cutoff_hz 10.0 (used only when filtering)."""
    dt: float                          #: control period [s]
    com_height: float                  #: LIPM height for omega [m]
    gravity: float                     #: [m/s^2]
    odometry: LeggedOdometryConfig
    zmp: ZmpEstimatorConfig
    filter_joint_velocities: bool      #: first-order low-pass of sdot (paper: off)
    joint_velocity_cutoff_hz: float    #: cutoff of that filter [Hz], 0 < f < 1/(2 dt)
    #: LIPM Kalman filter of the planar CoM with the measured ZMP as input (com_filter.py);
    #: None: the kinematic CoM and velocity as they are (the paper)
    com_filter: Optional[LipmComFilterConfig] = None
    #: the step adjustment's DCM corrected for the stance sole's unseen tilt (tilt_dcm.py, needs the
    #: IMU); None: that DCM is xi
    tilt_dcm: Optional[TiltDcmConfig] = None

    def __post_init__(self):
        if not (np.isfinite(self.dt) and self.dt > 0):
            raise ValueError('dt must be > 0, got %r' % (self.dt,))
        lipm_omega(self.com_height, self.gravity)
        if not isinstance(self.odometry, LeggedOdometryConfig):
            raise ValueError('odometry must be a LeggedOdometryConfig')
        if not isinstance(self.zmp, ZmpEstimatorConfig):
            raise ValueError('zmp must be a ZmpEstimatorConfig')
        if abs(self.zmp.gravity - self.gravity) > 1e-12:
            raise ValueError('zmp.gravity (%r) differs from gravity (%r)'
                             % (self.zmp.gravity, self.gravity))
        if not isinstance(self.filter_joint_velocities, (bool, np.bool_)):
            raise ValueError('filter_joint_velocities must be a bool')
        fc = self.joint_velocity_cutoff_hz
        if not (np.isfinite(fc) and 0 < fc < 0.5 / self.dt):
            raise ValueError('joint_velocity_cutoff_hz must be in (0, %g) (Nyquist), got %r'
                             % (0.5 / self.dt, fc))
        for name, cls in (('com_filter', LipmComFilterConfig), ('tilt_dcm', TiltDcmConfig)):
            sub = getattr(self, name)       # optional parts on the estimator's period and LIPM
            if sub is None:
                continue
            if not isinstance(sub, cls):
                raise ValueError('%s must be a %s or None' % (name, cls.__name__))
            if abs(sub.dt - self.dt) > 1e-12 or \
                    abs(sub.omega - lipm_omega(self.com_height, self.gravity)) > 1e-9:
                raise ValueError('%s.dt / omega differ from the estimator\'s' % name)

    @property
    def needs_imu(self) -> bool:
        """Whether update() needs R_world_imu (the odometry's roll / pitch, or the tilt DCM)."""
        o = self.odometry
        return ((o.use_imu_roll_pitch and o.base_source == 'legged_odometry')
                or (self.tilt_dcm is not None and self.tilt_dcm.enabled))

    @property
    def needs_ground_truth(self) -> bool:
        """Whether update() needs T_world_base_gt / v_base_gt (base_source ground_truth)."""
        return self.odometry.base_source == 'ground_truth'


@dataclass
class EstimatorInput:
    """One tick of sensor data, joint vectors in pinocchio order (IcubModel.joint_names)."""
    s: np.ndarray                     #: joint positions [rad]
    sdot: np.ndarray                  #: joint velocities [rad/s]
    wrench_left: np.ndarray           #: [f, tau] foot-on-leg (URDF child_to_parent), l_foot_ft_sensor frame (iCub)
    wrench_right: np.ndarray          #: same, right foot
    R_world_imu: Optional[np.ndarray] = None        #: IMU orientation (if config.needs_imu)
    gyro_imu: Optional[np.ndarray] = None           #: IMU angular velocity, IMU frame (if use_imu_gyro)
    planned_contact: Optional[Tuple[bool, bool]] = None   #: (left, right) ('schedule')
    T_world_base_gt: Optional[pin.SE3] = None       #: ground truth (base_source ground_truth)
    v_base_gt: Optional[np.ndarray] = None          #: ground-truth LOCAL base twist (6)


@dataclass
class StateEstimate:
    base: BaseEstimate
    p_world_com: np.ndarray       #: CoM (3) [m]
    v_world_com: np.ndarray       #: CoM velocity (3) [m/s]
    xi: np.ndarray                #: DCM (2) [m], x + xdot / omega (planar)
    zmp: ZmpEstimate
    T_world_lsole: pin.SE3
    T_world_rsole: pin.SE3
    sdot_used: np.ndarray         #: joint velocities after the optional filter
    xi_step: np.ndarray           #: DCM for the step adjustment (2) [m] (tilt_dcm.py; = xi without it)


@dataclass
class _Kinematics:
    """The joint-state part of one update() (StateEstimator.prepare / _kinematics)."""
    inputs: tuple                 #: the input objects it was computed from
    sdot_f: Optional[np.ndarray]  #: the joint-velocity filter's state after this tick
    sdot: np.ndarray              #: joint velocities used
    T_world_base: pin.SE3         #: base from the odometry, before this tick's stance update
    T_world_ls: pin.SE3           #: left F/T sensor
    T_world_rs: pin.SE3
    T_world_lsole: pin.SE3
    T_world_rsole: pin.SE3
    J_com: np.ndarray             #: CoM Jacobian, base at the identity
    com_base: np.ndarray          #: CoM in the base frame

    def holds(self, inputs: tuple) -> bool:
        return all(a is b for a, b in zip(self.inputs, inputs))


def _finite(a, shape) -> bool:
    a = np.asarray(a)
    return a.shape == shape and a.dtype.kind in 'fiu' and bool(np.isfinite(a).all())


class StateEstimator:
    """update(inp) -> '' if accepted, else the reason (last valid estimate kept); output()."""

    def __init__(self, config: StateEstimatorConfig, robot: icub.IcubModel):
        self.config = config
        self.robot = robot
        self.nj = robot.nj
        self.omega = lipm_omega(config.com_height, config.gravity)
        self.odometry = LeggedOdometry(config.odometry, robot)
        self.zmp = ZmpEstimator(config.zmp, robot.model, icub.L_FOOT_FT, icub.R_FOOT_FT)
        self.fid_ls = robot.frame_id(icub.L_FOOT_FT)
        self.fid_rs = robot.frame_id(icub.R_FOOT_FT)
        self.fid_l = robot.frame_id(icub.L_SOLE)
        self.fid_r = robot.frame_id(icub.R_SOLE)
        self._alpha = 1.0 - np.exp(-2.0 * np.pi * config.joint_velocity_cutoff_hz * config.dt)
        self._sdot_f = None
        self._prepared = None
        self.prepared_used = 0    #: updates that started from prepare()'s kinematics
        self._out = None
        self.rejected_count = 0
        self.com_filter = None if config.com_filter is None else LipmComFilter(config.com_filter)
        self.tilt_dcm = (TiltDcm(config.tilt_dcm) if config.tilt_dcm is not None and config.tilt_dcm.enabled
                         else None)
        self.fid_imu = robot.frame_id(icub.IMU)

    # initialization delegates to the odometry
    def reset_from_base(self, s, T_world_base: pin.SE3, stance: str) -> None:
        self.odometry.reset_from_base(s, T_world_base, stance)
        self._reset_common()

    def reset_on_ground(self, s, stance: str, p_world_mid=(0.0, 0.0), yaw: float = 0.0) -> None:
        self.odometry.reset_on_ground(s, stance, p_world_mid, yaw)
        self._reset_common()

    def _reset_common(self) -> None:
        if self.com_filter is not None:
            self.com_filter.reset()
        if self.tilt_dcm is not None:
            self.tilt_dcm.reset()
        self._sdot_f = None
        self._prepared = None
        self._out = None
        self.zmp.reset()
        self.rejected_count = 0

    @property
    def has_estimate(self) -> bool:
        return self._out is not None

    def validate(self, inp: EstimatorInput) -> str:
        """'' if the input is usable, else a reason naming the offending field."""
        n = self.nj
        if not _finite(inp.s, (n,)):
            return 'joint positions rejected: need %d finite values, got %s' % (
                n, _describe(inp.s))
        if not _finite(inp.sdot, (n,)):
            return 'joint velocities rejected: need %d finite values, got %s' % (
                n, _describe(inp.sdot))
        for name in ('wrench_left', 'wrench_right'):
            if not _finite(getattr(inp, name), (6,)):
                return '%s rejected: need 6 finite values, got %s' % (
                    name, _describe(getattr(inp, name)))
        oc = self.config.odometry
        if self.config.needs_imu:
            R = inp.R_world_imu
            if R is None or not _finite(R, (3, 3)):
                return 'IMU orientation rejected: need a finite 3x3 rotation, got %s' % (
                    _describe(R),)
            if np.linalg.norm(np.asarray(R).T @ R - np.eye(3)) > 1e-3:
                return 'IMU orientation rejected: not a rotation matrix'
            if oc.use_imu_roll_pitch and oc.use_imu_gyro and not _finite(inp.gyro_imu, (3,)):
                return 'IMU angular velocity rejected: need 3 finite values, got %s' % (_describe(inp.gyro_imu),)
        if oc.base_source == 'ground_truth':
            if inp.T_world_base_gt is None or inp.v_base_gt is None:
                return 'ground-truth base missing (base_source is ground_truth)'
            T = inp.T_world_base_gt
            if not (_finite(T.translation, (3,)) and _finite(T.rotation, (3, 3))
                    and _finite(inp.v_base_gt, (6,))):
                return 'ground-truth base rejected: not finite'
        if oc.stance_source == 'schedule' and inp.planned_contact is not None:
            if len(inp.planned_contact) != 2:
                return 'planned_contact rejected: need (left, right)'
        return ''

    def prepare(self, inp: EstimatorInput) -> bool:
        """The joint-state part of the next update(), ahead of the tick's other inputs (the F/T
        wrenches, which may be None here): the joint-velocity filter, the legged odometry (the
        base from the stance foot of the last tick), the CoM Jacobian and the sensor and sole
        frames. An update() whose input holds these same s, sdot (and IMU / ground-truth)
        objects starts from it; the estimate is the same either way. Returns False (nothing
        prepared) before the first estimate, or when the joint state would be refused or the
        odometry lacks an input."""
        self._prepared = None
        n = self.nj
        if self._out is None or not (_finite(inp.s, (n,)) and _finite(inp.sdot, (n,))):
            return False        # before the first estimate (no stance foot yet) or refused
        try:
            self._prepared = self._kinematics(inp)
        except ValueError:      # e.g. the IMU the odometry uses is not in yet: update() says so
            return False
        return True

    def _odometry_inputs(self, inp: EstimatorInput) -> tuple:
        """The input objects the joint-state part depends on: the IMU only when the odometry
        uses it (the tilt DCM reads it in update(), after prepare())."""
        o = self.config.odometry
        imu = o.use_imu_roll_pitch and o.base_source == 'legged_odometry'
        return (inp.s, inp.sdot, inp.R_world_imu if imu else None, inp.gyro_imu if imu else None,
                inp.T_world_base_gt, inp.v_base_gt)

    def _kinematics(self, inp: EstimatorInput) -> '_Kinematics':
        c = self.config
        sdot = np.asarray(inp.sdot, float)
        sdot_f = self._sdot_f
        if c.filter_joint_velocities:
            sdot_f = sdot.copy() if sdot_f is None else sdot_f + self._alpha * (sdot - sdot_f)
            sdot = sdot_f.copy()
        odo = self.odometry
        key = self._odometry_inputs(inp)
        odo.set_input(np.asarray(inp.s, float), sdot, key[2], inp.T_world_base_gt,
                      inp.v_base_gt, key[3])
        odo.advance()
        T_wb = odo.output().T_world_base
        # CoM from the relative kinematics (base at identity), then one rigid transform
        Jcom = pin.jacobianCenterOfMass(self.robot.model, odo.data, odo._q_rel, False).copy()
        return _Kinematics(
            key,
            sdot_f, sdot, T_wb, T_wb * odo.T_base(self.fid_ls), T_wb * odo.T_base(self.fid_rs),
            T_wb * odo.T_base(self.fid_l), T_wb * odo.T_base(self.fid_r), Jcom,
            odo.data.com[0].copy())

    def update(self, inp: EstimatorInput) -> str:
        reason = self.validate(inp)
        if reason:
            self.rejected_count += 1
            return reason
        kin, self._prepared = self._prepared, None
        if kin is not None and kin.holds(self._odometry_inputs(inp)):
            self.prepared_used += 1
        else:
            kin = self._kinematics(inp)
        self._sdot_f = kin.sdot_f
        odo = self.odometry
        self.zmp.set_input(inp.wrench_left, inp.wrench_right, kin.T_world_ls, kin.T_world_rs,
                           kin.T_world_lsole, kin.T_world_rsole)
        self.zmp.advance()
        z = self.zmp.output()
        odo.update_stance(z.fz_left, z.fz_right, inp.planned_contact)
        base = odo.output()
        v = base.v
        T_wb = kin.T_world_base
        p_com = T_wb.act(kin.com_base)
        v_com = T_wb.rotation @ (kin.J_com @ v)
        if self.com_filter is not None:
            r = z.p_world_zmp[:2] if z.validity == ZmpValidity.OK else None
            self.com_filter.set_input(p_com[:2], v_com[:2], r)
            self.com_filter.advance()
            p_xy, v_xy = self.com_filter.output()
            p_com = np.array([p_xy[0], p_xy[1], p_com[2]])
            v_com = np.array([v_xy[0], v_xy[1], v_com[2]])
        xi = p_com[:2] + v_com[:2] / self.omega
        xi_step = xi
        if self.tilt_dcm is not None:
            R_world_base_imu = np.asarray(inp.R_world_imu, float) @ odo.T_base(self.fid_imu).rotation.T
            fz = {'left': max(z.fz_left, 0.0), 'right': max(z.fz_right, 0.0)}
            total = fz['left'] + fz['right']
            share = fz[base.stance] / total if total > 0 else 0.0
            self.tilt_dcm.set_input(R_world_base_imu, base.T_world_base.rotation, p_com,
                                    base.T_world_stance.translation, base.stance_switches, xi, share)
            self.tilt_dcm.advance()
            xi_step = self.tilt_dcm.output()
        self._out = StateEstimate(base=base, p_world_com=p_com, v_world_com=v_com, xi=xi, xi_step=xi_step,
                                  zmp=z, T_world_lsole=kin.T_world_lsole,
                                  T_world_rsole=kin.T_world_rsole, sdot_used=kin.sdot)
        return ''

    def output(self) -> StateEstimate:
        if self._out is None:
            raise RuntimeError('StateEstimator.output() before the first accepted update()')
        return self._out


def _describe(a) -> str:
    if a is None:
        return 'None'
    try:
        arr = np.asarray(a, dtype=float)
    except (TypeError, ValueError):
        return type(a).__name__
    bad = int(np.sum(~np.isfinite(arr))) if arr.size else 0
    return 'shape %s%s' % (arr.shape, ', %d non-finite' % bad if bad else '')
