"""Floating-base estimation by legged odometry.

The stance foot is assumed fixed at its stored world pose T_world_stance. Given the joint
positions s, the base pose is the one that keeps the stance sole there:
    T_world_base = T_world_stance * T_base_stance(s)^-1.
At each contact switch the new stance foot's pose is taken from kinematics with the current
base estimate: T_world_new = T_world_base * T_base_new(s), so the estimate is continuous.
The base twist comes from the stance-foot zero-velocity constraint J_stance nu = 0 with
J = [J_b J_s] (LOCAL, 6 x 6+n): v_base = -J_b^-1 J_s sdot.

Optionally the base roll and pitch are taken from the IMU orientation (yaw stays from the
odometry), and the base position is recomputed so that the stance sole origin stays put.

`base_source = ground_truth` (diagnosis only) uses the base pose and twist given by the caller.

Kinematics are computed once per tick with the base at the identity (every frame relative to the
base); world quantities follow by one rigid transform. pinocchio conventions: v_base = [linear,
angular] in the base frame ("LOCAL").
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np
import pinocchio as pin

from dcm_walking.robot import icub

BASE_SOURCES = ('legged_odometry', 'ground_truth')
STANCE_SOURCES = ('force', 'schedule')
LEFT, RIGHT = 'left', 'right'


@dataclass(frozen=True)
class LeggedOdometryConfig:
    """Suggested: base_source 'legged_odometry', stance_source 'force',
    stance_switch_hysteresis 20.0, use_imu_roll_pitch False."""
    base_source: str                 #: 'legged_odometry' | 'ground_truth' (diagnosis only)
    stance_source: str               #: 'force' (larger normal force) | 'schedule' (planner)
    stance_switch_hysteresis: float  #: switch if fz_other > fz_stance + this [N] ('force')
    use_imu_roll_pitch: bool         #: base roll/pitch from the IMU orientation
    flat_ground_reprojection: bool   #: new stance sole put on z = 0, flat (x, y, yaw kept)
    use_imu_gyro: bool = False       #: base angular velocity from the IMU gyro (with use_imu_roll_pitch):
    #: the stance sole may roll on its edge; its origin is held still instead of the whole sole

    def __post_init__(self):
        if self.base_source not in BASE_SOURCES:
            raise ValueError('base_source must be one of %s, got %r'
                             % (BASE_SOURCES, self.base_source))
        if self.stance_source not in STANCE_SOURCES:
            raise ValueError('stance_source must be one of %s, got %r'
                             % (STANCE_SOURCES, self.stance_source))
        if not (np.isfinite(self.stance_switch_hysteresis) and self.stance_switch_hysteresis >= 0):
            raise ValueError('stance_switch_hysteresis must be >= 0, got %r'
                             % (self.stance_switch_hysteresis,))
        if not isinstance(self.flat_ground_reprojection, (bool, np.bool_)):
            raise ValueError('flat_ground_reprojection must be a bool, got %r'
                             % (self.flat_ground_reprojection,))
        if not isinstance(self.use_imu_roll_pitch, (bool, np.bool_)):
            raise ValueError('use_imu_roll_pitch must be a bool, got %r'
                             % (self.use_imu_roll_pitch,))
        if not isinstance(self.use_imu_gyro, (bool, np.bool_)):
            raise ValueError('use_imu_gyro must be a bool, got %r' % (self.use_imu_gyro,))
        if self.use_imu_gyro and not self.use_imu_roll_pitch:
            raise ValueError('use_imu_gyro needs use_imu_roll_pitch (the orientation and its rate '
                             'from the same sensor)')


@dataclass
class BaseEstimate:
    q: np.ndarray                 #: pinocchio configuration [p, quat xyzw, s]
    v: np.ndarray                 #: pinocchio velocity [v_base local (6), sdot]
    T_world_base: pin.SE3
    v_world_base: np.ndarray      #: base origin linear velocity in the world (3)
    w_world_base: np.ndarray      #: base angular velocity in the world (3)
    stance: str                   #: 'left' | 'right'
    T_world_stance: pin.SE3       #: stored pose of the stance sole
    stance_switches: int          #: number of contact switches since reset


def _yaw(R: np.ndarray) -> float:
    return float(np.arctan2(R[1, 0], R[0, 0]))


class LeggedOdometry:
    """Per tick: set_input(s, sdot[, R_world_imu, T_world_base_gt, v_base_gt]); advance();
    update_stance(fz_left, fz_right, planned_contact); output().

    Initialize with reset_from_base(...) or reset_on_ground(...) before the first tick.
    """

    def __init__(self, config: LeggedOdometryConfig, robot: icub.IcubModel):
        self.config = config
        self.robot = robot
        self.model = robot.model
        self.data = self.model.createData()
        self.nj = robot.nj
        self.fid = {LEFT: robot.frame_id(icub.L_SOLE), RIGHT: robot.frame_id(icub.R_SOLE)}
        self.fid_imu = robot.frame_id(icub.IMU)
        self._q_rel = np.zeros(self.model.nq)
        self._q_rel[6] = 1.0
        self._stance = None
        self._T_world_stance = None
        self._switches = 0
        self._inp = None
        self._out = None
        self._J = {}

    # -- initialization ---------------------------------------------------------------------
    def _relative(self, s: np.ndarray) -> None:
        """Kinematics with the base at the identity: data.oMf[f] = T_base_f."""
        self._q_rel[7:] = s
        pin.computeJointJacobians(self.model, self.data, self._q_rel)
        pin.updateFramePlacements(self.model, self.data)

    def T_base(self, frame_id: int) -> pin.SE3:
        """T_base_frame from the last advance() / reset (relative kinematics)."""
        return self.data.oMf[frame_id]

    def reset_from_base(self, s: np.ndarray, T_world_base: pin.SE3, stance: str) -> None:
        """Start from a known base pose: the stance sole's world pose follows from kinematics."""
        if stance not in (LEFT, RIGHT):
            raise ValueError('stance must be %r or %r, got %r' % (LEFT, RIGHT, stance))
        self._relative(np.asarray(s, float))
        self._stance = stance
        self._T_world_stance = T_world_base * self.data.oMf[self.fid[stance]]
        self._switches = 0
        self._out = None

    def reset_on_ground(self, s: np.ndarray, stance: str, p_world_mid=(0.0, 0.0),
                        yaw: float = 0.0) -> None:
        """Start with the stance sole flat on z = 0, the midpoint of both soles at p_world_mid
        (x, y) and the mean heading of the soles equal to yaw."""
        if stance not in (LEFT, RIGHT):
            raise ValueError('stance must be %r or %r, got %r' % (LEFT, RIGHT, stance))
        self._relative(np.asarray(s, float))
        T_bs = self.data.oMf[self.fid[stance]]
        T_bl, T_br = self.data.oMf[self.fid[LEFT]], self.data.oMf[self.fid[RIGHT]]
        # base orientation such that the stance sole is level, up to yaw
        R_flat = T_bs.rotation.T  # R_world_base candidate with R_world_stance = I
        R_ws_l = R_flat @ T_bl.rotation
        R_ws_r = R_flat @ T_br.rotation
        heading = np.arctan2(np.sin(_yaw(R_ws_l)) + np.sin(_yaw(R_ws_r)),
                             np.cos(_yaw(R_ws_l)) + np.cos(_yaw(R_ws_r)))
        R_yaw = pin.utils.rpyToMatrix(0.0, 0.0, yaw - heading)
        R_wb = R_yaw @ R_flat
        mid = 0.5 * (R_wb @ T_bl.translation + R_wb @ T_br.translation)
        p_ws = R_wb @ T_bs.translation
        p_wb = np.array([p_world_mid[0] - mid[0], p_world_mid[1] - mid[1], -p_ws[2]])
        self._stance = stance
        self._T_world_stance = pin.SE3(R_wb, p_wb) * T_bs
        self._switches = 0
        self._out = None

    # -- runtime ----------------------------------------------------------------------------
    def set_input(self, s: np.ndarray, sdot: np.ndarray, R_world_imu: Optional[np.ndarray] = None,
                  T_world_base_gt: Optional[pin.SE3] = None,
                  v_base_gt: Optional[np.ndarray] = None, gyro_imu: Optional[np.ndarray] = None) -> None:
        """Joint positions/velocities (pinocchio order); the IMU orientation (world <- IMU frame)
        if use_imu_roll_pitch, its angular velocity (IMU frame) if use_imu_gyro; the true base
        pose and LOCAL twist if base_source is ground_truth."""
        self._gyro = None if gyro_imu is None else np.asarray(gyro_imu, float)
        self._inp = (np.asarray(s, float), np.asarray(sdot, float), R_world_imu,
                     T_world_base_gt, v_base_gt)

    def _base_twist(self, sdot: np.ndarray) -> np.ndarray:
        J = pin.getFrameJacobian(self.model, self.data, self.fid[self._stance], pin.LOCAL)
        return -np.linalg.solve(J[:, :6], J[:, 6:] @ sdot)

    def _base_twist_gyro(self, sdot: np.ndarray) -> np.ndarray:
        """LOCAL base twist with the angular part from the gyro (the base link holds the IMU) and
        the linear part that keeps the stance sole's origin still: J_lin [v; w; sdot] = 0 (a sole
        rolling on its edge moves its origin by ~4 mm per 0.1 rad; a flat-sole twist would miss
        the whole tipping rate)."""
        if self._gyro is None or not np.isfinite(self._gyro).all():
            raise ValueError('use_imu_gyro is on but no finite IMU angular velocity was given')
        w = self.data.oMf[self.fid_imu].rotation @ self._gyro      # base frame (base <- IMU)
        J = pin.getFrameJacobian(self.model, self.data, self.fid[self._stance], pin.LOCAL)
        v = -np.linalg.solve(J[:3, :3], J[:3, 3:6] @ w + J[:3, 6:] @ sdot)
        return np.concatenate([v, w])

    def advance(self) -> bool:
        if self._inp is None:
            raise RuntimeError('LeggedOdometry.advance() before set_input()')
        if self._stance is None:
            raise RuntimeError('LeggedOdometry.advance() before reset_from_base/reset_on_ground')
        s, sdot, R_imu, T_gt, v_gt = self._inp
        self._relative(s)
        if self.config.base_source == 'ground_truth':
            if T_gt is None or v_gt is None:
                raise ValueError('base_source is ground_truth but no ground-truth base was given')
            T_wb = pin.SE3(T_gt)
            v_b = np.asarray(v_gt, float).copy()
        else:
            T_bs = self.data.oMf[self.fid[self._stance]]
            T_wb = self._T_world_stance * T_bs.inverse()
            if self.config.use_imu_roll_pitch:
                if R_imu is None:
                    raise ValueError('use_imu_roll_pitch is on but no IMU orientation was given')
                R_wb_imu = np.asarray(R_imu, float) @ self.data.oMf[self.fid_imu].rotation.T
                rpy_imu = pin.rpy.matrixToRpy(R_wb_imu)
                R = pin.utils.rpyToMatrix(rpy_imu[0], rpy_imu[1], pin.rpy.matrixToRpy(
                    T_wb.rotation)[2])
                p = self._T_world_stance.translation - R @ T_bs.translation
                T_wb = pin.SE3(R, p)
            v_b = self._base_twist_gyro(sdot) if self.config.use_imu_gyro else self._base_twist(sdot)
        self._T_wb = T_wb
        self._v_b = v_b
        self._sdot = sdot
        self._s = s
        self._make_output()
        return True

    def update_stance(self, fz_left: Optional[float], fz_right: Optional[float],
                      planned_contact=None) -> bool:
        """Choose the stance foot after advance(); True if it switched.

        'force': switch to the other foot if its normal force exceeds the stance foot's by
        stance_switch_hysteresis. 'schedule': planned_contact = (left, right) flags from the
        planner; switch when the stance foot is no longer planned in contact and the other is.
        The new stance pose comes from kinematics with the current base estimate.
        """
        cur = self._stance
        other = RIGHT if cur == LEFT else LEFT
        switch = False
        if self.config.stance_source == 'force':
            if fz_left is None or fz_right is None:
                raise ValueError("stance_source 'force' needs fz_left and fz_right")
            fz = {LEFT: float(fz_left), RIGHT: float(fz_right)}
            switch = fz[other] > fz[cur] + self.config.stance_switch_hysteresis
        else:
            if planned_contact is not None:
                pc = {LEFT: bool(planned_contact[0]), RIGHT: bool(planned_contact[1])}
                switch = (not pc[cur]) and pc[other]
        if switch:
            self._stance = other
            T = self._T_wb * self.data.oMf[self.fid[other]]
            if self.config.flat_ground_reprojection:
                # flat ground: the sole that takes over is on z = 0 and flat, only its planar
                # pose comes from kinematics (stops drift in height / tilt across steps)
                yaw = _yaw(T.rotation)
                c, sn = np.cos(yaw), np.sin(yaw)
                R = np.array([[c, -sn, 0.0], [sn, c, 0.0], [0.0, 0.0, 1.0]])
                T = pin.SE3(R, np.array([T.translation[0], T.translation[1], 0.0]))
            self._T_world_stance = T
            self._switches += 1
            if self.config.base_source != 'ground_truth':
                self._v_b = (self._base_twist_gyro(self._sdot) if self.config.use_imu_gyro
                             else self._base_twist(self._sdot))
            self._make_output()
        return switch

    def _make_output(self) -> None:
        T_wb = self._T_wb
        q = self.robot.make_q(T_wb.translation, T_wb.rotation, self._s)
        v = np.concatenate([self._v_b, self._sdot])
        self._out = BaseEstimate(q=q, v=v, T_world_base=pin.SE3(T_wb),
                                 v_world_base=T_wb.rotation @ self._v_b[:3],
                                 w_world_base=T_wb.rotation @ self._v_b[3:],
                                 stance=self._stance,
                                 T_world_stance=pin.SE3(self._T_world_stance),
                                 stance_switches=self._switches)

    def output(self) -> BaseEstimate:
        if self._out is None:
            raise RuntimeError('LeggedOdometry.output() before advance()')
        return self._out
