"""iCub description: URDF from the `icub-models` package, pinocchio model, names of frames.

This is the one place that knows where the iCub URDF lives and how its frames are called.
The simulator (sim_bridge) and the controllers use the same URDF, and the same pinocchio model,
so that kinematics agree (the sim test checks CoM and sole poses to 1e-9).

Conventions (pinocchio): q = [p_world_base (3), quat_world_base xyzw (4), s (n)],
v = [v_base (3, local), w_base (3, local), sdot (n)].
"""
from __future__ import annotations

import functools
import os
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

#: frames used by the walking stack
L_SOLE = 'l_sole'
R_SOLE = 'r_sole'
TORSO = 'chest'
BASE = 'root_link'
L_FOOT_FT = 'l_foot_ft_sensor'
R_FOOT_FT = 'r_foot_ft_sensor'
IMU = 'root_link_imu_frame'
#: root_link's x axis points backward: the robot's heading is the base yaw + BASE_YAW_OFFSET
BASE_YAW_OFFSET = 3.141592653589793

LEG_JOINTS = ['l_hip_pitch', 'l_hip_roll', 'l_hip_yaw', 'l_knee', 'l_ankle_pitch', 'l_ankle_roll',
              'r_hip_pitch', 'r_hip_roll', 'r_hip_yaw', 'r_knee', 'r_ankle_pitch', 'r_ankle_roll']
TORSO_JOINTS = ['torso_pitch', 'torso_roll', 'torso_yaw']
ARM_JOINTS = ['l_shoulder_pitch', 'l_shoulder_roll', 'l_shoulder_yaw', 'l_elbow',
              'r_shoulder_pitch', 'r_shoulder_roll', 'r_shoulder_yaw', 'r_elbow']

#: iCub's foot sole (paper Sec. IV: 19 x 9 cm). The sole frame lies under the ankle, so the foot
#: rectangle spans x in [-0.064, +0.126] in the sole frame (docs/design.md, MuJoCo iCub model facts), y in [-0.045, 0.045].
FOOT_X_MIN = -0.064
FOOT_X_MAX = 0.126
FOOT_Y_HALF = 0.045


def urdf_path(robot_name: str) -> str:
    """Absolute path of `model.urdf` of `robot_name` in the installed icub-models package."""
    import icub_models
    names = icub_models.get_robot_names()
    if robot_name not in names:
        raise ValueError('unknown iCub model %r; icub-models provides: %s'
                         % (robot_name, ', '.join(sorted(names))))
    return str(icub_models.get_model_file(robot_name))


def share_dir(robot_name: str) -> str:
    """The `share/iCub` folder that `package://iCub/` URIs refer to (three levels above the URDF)."""
    return os.path.dirname(os.path.dirname(os.path.dirname(urdf_path(robot_name))))


@functools.lru_cache(maxsize=8)
def urdf_text(robot_name: str) -> str:
    """The URDF text as shipped (package:// URIs), as robot_state_publisher would publish it."""
    with open(urdf_path(robot_name)) as f:
        return f.read()


def urdf_text_absolute(robot_name: str) -> str:
    """The URDF text with `package://iCub/` replaced by the absolute share folder."""
    return urdf_text(robot_name).replace('package://iCub/', share_dir(robot_name) + '/')


def sole_polygon(T_world_sole: pin.SE3, margin: float = 0.0) -> np.ndarray:
    """Corners (4x2, counter-clockwise) of a foot rectangle in the world plane, shrunk by margin."""
    local = np.array([[FOOT_X_MIN + margin, -FOOT_Y_HALF + margin, 0.0],
                      [FOOT_X_MAX - margin, -FOOT_Y_HALF + margin, 0.0],
                      [FOOT_X_MAX - margin, FOOT_Y_HALF - margin, 0.0],
                      [FOOT_X_MIN + margin, FOOT_Y_HALF - margin, 0.0]])
    return (T_world_sole.rotation @ local.T).T[:, :2] + T_world_sole.translation[:2]


class IcubModel:
    """Pinocchio model of iCub with a free-flyer base.

    `joint_names` is pinocchio's joint order (URDF names). Map every other ordering by name.
    """

    def __init__(self, robot_name: str = 'iCubGazeboV2_7'):
        self.robot_name = robot_name
        self.model = pin.buildModelFromUrdf(urdf_path(robot_name), pin.JointModelFreeFlyer())
        self.data = self.model.createData()
        self.joint_names = [n for n in self.model.names[2:]]  # skip universe, root_joint
        self.nj = len(self.joint_names)
        self._jidx = {n: i for i, n in enumerate(self.joint_names)}
        self.mass = float(sum(i.mass for i in self.model.inertias))
        self.lower = self.model.lowerPositionLimit[7:].copy()
        self.upper = self.model.upperPositionLimit[7:].copy()
        self.velocity_limit = self.model.velocityLimit[6:].copy()
        self.effort_limit = self.model.effortLimit[6:].copy()

    # -- names ------------------------------------------------------------------------------
    def frame_id(self, name: str) -> int:
        if not self.model.existFrame(name):
            raise ValueError('frame %r does not exist in %s' % (name, self.robot_name))
        return self.model.getFrameId(name)

    def joint_index(self, name: str) -> int:
        """Index of joint `name` in s (0-based, pinocchio order); ValueError naming it if unknown."""
        try:
            return self._jidx[name]
        except KeyError:
            raise ValueError('joint %r does not exist in %s' % (name, self.robot_name)) from None

    def joint_indices(self, names) -> np.ndarray:
        return np.array([self.joint_index(n) for n in names], dtype=int)

    # -- configurations ---------------------------------------------------------------------
    def neutral_s(self) -> np.ndarray:
        """Zero joint vector clipped into the joint limits (iCub's elbows cannot reach 0)."""
        return np.clip(np.zeros(self.nj), self.lower, self.upper)

    @staticmethod
    def make_q(p_world_base, R_world_base, s) -> np.ndarray:
        """q = [p, quat xyzw, s] from a base position, base rotation matrix and joint vector."""
        quat = pin.Quaternion(np.asarray(R_world_base, dtype=float))
        quat.normalize()
        return np.concatenate([np.asarray(p_world_base, float), quat.coeffs(), np.asarray(s, float)])

    def s_from_named(self, names, values, s_default=None) -> np.ndarray:
        s = np.zeros(self.nj) if s_default is None else np.array(s_default, dtype=float)
        for n, x in zip(names, values):
            s[self.joint_index(n)] = x
        return s

    # -- kinematics -------------------------------------------------------------------------
    def forward(self, q: np.ndarray) -> None:
        """Frame placements, CoM (pinocchio) for configuration q, stored in self.data."""
        pin.forwardKinematics(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        pin.centerOfMass(self.model, self.data, q, False)

    def T_world(self, frame: str) -> pin.SE3:
        """Placement of `frame` after forward(q)."""
        return self.data.oMf[self.frame_id(frame)]

    def body_names(self):
        """Every URDF link (BODY frame) but the universe, in the order of body_poses."""
        if not hasattr(self, '_body_frames'):
            self._body_frames = [(f.name, i) for i, f in enumerate(self.model.frames)
                                 if f.type == pin.FrameType.BODY and f.name != 'universe']
        return [name for name, _ in self._body_frames]

    def body_poses(self, q: np.ndarray):
        """(p_world_link (n, 3), q_world_link_xyzw (n, 4)) of every link of body_names() for
        configuration q (what /tf carries). One forward kinematics pass, then every link as its
        joint's placement times the link's fixed placement, batched (iCub has 214 links on 34
        joints: 0.3 ms instead of 1.7 ms for a loop over data.oMf)."""
        if not hasattr(self, '_body_local'):
            self.body_names()
            frames = [self.model.frames[fid] for _, fid in self._body_frames]
            self._body_parent = np.array([f.parentJoint for f in frames])
            self._body_local = np.array([f.placement.homogeneous for f in frames])
        pin.forwardKinematics(self.model, self.data, q)
        H_world_joint = np.array([M.homogeneous for M in self.data.oMi])
        H = H_world_joint[self._body_parent] @ self._body_local
        from scipy.spatial.transform import Rotation
        return H[:, :3, 3].copy(), Rotation.from_matrix(H[:, :3, :3]).as_quat()

    def body_placements(self, q: np.ndarray):
        """[(link name, translation (3,), quaternion xyzw (4,))] of body_poses(q)."""
        P, Q = self.body_poses(q)
        return list(zip(self.body_names(), P, Q))

    def com(self, q: np.ndarray) -> np.ndarray:
        return pin.centerOfMass(self.model, self.data, q).copy()

    def com_and_velocity(self, q: np.ndarray, v: np.ndarray):
        pin.centerOfMass(self.model, self.data, q, v)
        return self.data.com[0].copy(), self.data.vcom[0].copy()


def R_world_torso_upright(robot: IcubModel, frame: str = TORSO) -> np.ndarray:
    """Orientation of the TORSO frame (chest) of the robot upright and facing +x: base yaw pi,
    torso joints at zero. The chest frame's axes are not the world's, so a torso orientation
    reference R (e.g. yaw about z, pitch about y, in world terms) means R @ this."""
    q0 = robot.make_q([0, 0, 0], pin.utils.rpyToMatrix(0.0, 0.0, np.pi), robot.neutral_s())
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q0)
    return data.oMf[robot.frame_id(frame)].rotation.copy()


@dataclass(frozen=True)
class StandingPostureConfig:
    """Targets of the standing / walking posture IK (all in meters / radians)."""
    com_height: float          #: CoM height above the ground
    foot_width: float          #: lateral distance between the sole frames
    com_x_offset: float        #: CoM x relative to the mid point of the sole frames (forward +)
    torso_pitch: float         #: chest pitch about world y (forward lean +)
    s_seed: tuple = ()         #: (joint, value) pairs used as IK seed and posture bias


def standing_posture(robot: IcubModel, cfg: StandingPostureConfig, max_iter: int = 200,
                     tol: float = 1e-10) -> np.ndarray:
    """Configuration q with both soles flat on z = 0, side by side, facing +x, CoM at
    (com_x_offset, 0, com_height) above the sole midpoint, chest pitched by torso_pitch.

    Solved by damped Gauss-Newton on the pinocchio model (base + legs + torso); arms and head
    stay at the seed. Raises RuntimeError if the IK does not converge or a joint limit is hit.
    """
    model, data = robot.model, robot.data
    s = robot.neutral_s()
    for name, val in cfg.s_seed:
        s[robot.joint_index(name)] = val
    # iCub's root_link x axis points backward: yaw pi so the robot faces +x (docs/design.md, MuJoCo iCub model facts).
    R_base = pin.utils.rpyToMatrix(0.0, 0.0, np.pi)
    q = robot.make_q([0.0, 0.0, cfg.com_height + 0.1], R_base, s)
    fl, fr, ft = robot.frame_id(L_SOLE), robot.frame_id(R_SOLE), robot.frame_id(TORSO)
    T_l = pin.SE3(np.eye(3), np.array([0.0, cfg.foot_width / 2, 0.0]))
    T_r = pin.SE3(np.eye(3), np.array([0.0, -cfg.foot_width / 2, 0.0]))
    R_torso = pin.utils.rpyToMatrix(0.0, cfg.torso_pitch, 0.0) @ R_world_torso_upright(robot)
    com_des = np.array([cfg.com_x_offset, 0.0, cfg.com_height])
    active = np.zeros(model.nv, dtype=bool)
    active[:6] = True
    active[6 + robot.joint_indices(LEG_JOINTS + TORSO_JOINTS)] = True
    err = np.full(15, np.inf)
    for it in range(max_iter):
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        com = pin.centerOfMass(model, data, q, False)
        rows, errs = [], []
        for fid, T_des in ((fl, T_l), (fr, T_r)):
            iMd = data.oMf[fid].actInv(T_des)
            errs.append(pin.log6(iMd).vector)
            rows.append(-pin.Jlog6(iMd.inverse()) @ pin.computeFrameJacobian(model, data, q, fid,
                                                                              pin.LOCAL))
        errs.append(com - com_des)
        rows.append(pin.jacobianCenterOfMass(model, data, q, False))
        iRd = data.oMf[ft].rotation.T @ R_torso
        errs.append(pin.log3(iRd))
        rows.append(-pin.Jlog3(iRd.T) @ pin.computeFrameJacobian(model, data, q, ft,
                                                                  pin.LOCAL)[3:])
        err = np.concatenate(errs)
        if np.linalg.norm(err) < tol:
            break
        J = np.vstack(rows)[:, active]
        dv = np.zeros(model.nv)
        dv[active] = -J.T @ np.linalg.solve(J @ J.T + 1e-10 * np.eye(J.shape[0]), err)
        q = pin.integrate(model, q, dv)
    else:
        raise RuntimeError('standing posture IK did not converge (|err|=%.3g) for com_height=%.3f'
                           % (np.linalg.norm(err), cfg.com_height))
    s = q[7:]
    bad = [(n, s[i], robot.lower[i], robot.upper[i]) for i, n in enumerate(robot.joint_names)
           if s[i] < robot.lower[i] - 1e-9 or s[i] > robot.upper[i] + 1e-9]
    if bad:
        raise RuntimeError('standing posture violates joint limits: ' + ', '.join(
            '%s=%.3f not in [%.3f, %.3f]' % b for b in bad))
    return q
