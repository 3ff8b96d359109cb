"""Task kinematics of the whole-body QP (paper Sec. III-C, eq. (14)-(17)).

Velocity representation ("mixed", as in the paper): the QP variable is

    nu = [ p_dot_world_base (3), omega_world_base (3), sdot_controlled (nc) ]

i.e. the linear velocity of the base origin and the angular velocity of the base, both
expressed in the world frame, followed by the velocities of the *controlled* joints only
(the other joints are held fixed: they are not variables). Task velocities use the same
convention (pinocchio's LOCAL_WORLD_ALIGNED): linear velocity of the frame origin and angular
velocity, both in world coordinates.

Pinocchio's free-flyer velocity is body-local for both parts; `nu_to_v` converts.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin


def sk_vee(A: np.ndarray) -> np.ndarray:
    """(sk(A))^vee with sk(A) = (A - A^T)/2 (eq. (14), (17)); vee of a skew matrix -> R^3."""
    return 0.5 * np.array([A[2, 1] - A[1, 2], A[0, 2] - A[2, 0], A[1, 0] - A[0, 1]])


def rotation_error(R_world_frame: np.ndarray, R_world_frame_des: np.ndarray) -> np.ndarray:
    """sk(R R*^T)^vee: world-frame orientation error, ~ theta for small errors (eq. (17))."""
    return sk_vee(R_world_frame @ R_world_frame_des.T)


def rotation_angle(R_a: np.ndarray, R_b: np.ndarray) -> float:
    """Geodesic angle between two rotations [rad]."""
    return float(np.linalg.norm(pin.log3(R_a @ R_b.T)))


@dataclass
class TaskJacobians:
    """Kinematic quantities at one configuration, in the mixed representation.

    All Jacobians map nu (6 + nc) to task velocities in world coordinates.
    """
    p_world_com: np.ndarray      #: (3,)
    T_world_lsole: pin.SE3
    T_world_rsole: pin.SE3
    R_world_torso: np.ndarray    #: (3, 3)
    J_com: np.ndarray            #: (3, n)   d p_world_com / dt = J_com nu
    J_lsole: np.ndarray          #: (6, n)   [p_dot_world_lsole; omega_world_lsole]
    J_rsole: np.ndarray          #: (6, n)
    J_torso: np.ndarray          #: (3, n)   omega_world_torso


class TaskKinematics:
    """Computes CoM, sole and torso quantities + Jacobians w.r.t. nu with pinocchio.

    Owns its own pinocchio Data (thread/aliasing safety with other users of the model).
    """

    def __init__(self, model: pin.Model, controlled_v_idx: np.ndarray, fid_lsole: int,
                 fid_rsole: int, fid_torso: int):
        self.model = model
        self.data = model.createData()
        #: columns of pinocchio's v kept as variables: base (0..5) + controlled joints
        self.cols = np.concatenate([np.arange(6), np.asarray(controlled_v_idx, dtype=int)])
        self.n = len(self.cols)
        self.fid_lsole, self.fid_rsole, self.fid_torso = fid_lsole, fid_rsole, fid_torso

    def _to_mixed(self, J: np.ndarray, R_base: np.ndarray) -> np.ndarray:
        Jm = J[:, self.cols]
        # v_pin_lin = R^T p_dot, v_pin_ang = R^T omega (free-flyer velocity is body-local)
        Jm[:, 0:3] = J[:, 0:3] @ R_base.T
        Jm[:, 3:6] = J[:, 3:6] @ R_base.T
        return Jm

    def compute(self, q: np.ndarray) -> TaskJacobians:
        m, d = self.model, self.data
        pin.computeJointJacobians(m, d, q)          # also forward kinematics
        pin.updateFramePlacements(m, d)
        J_com_pin = pin.jacobianCenterOfMass(m, d, q, False)  # also d.com[0]
        R_base = d.oMi[1].rotation
        rf = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        J_l = pin.getFrameJacobian(m, d, self.fid_lsole, rf)
        J_r = pin.getFrameJacobian(m, d, self.fid_rsole, rf)
        J_t = pin.getFrameJacobian(m, d, self.fid_torso, rf)
        return TaskJacobians(
            p_world_com=d.com[0].copy(),
            T_world_lsole=pin.SE3(d.oMf[self.fid_lsole]),
            T_world_rsole=pin.SE3(d.oMf[self.fid_rsole]),
            R_world_torso=d.oMf[self.fid_torso].rotation.copy(),
            J_com=self._to_mixed(J_com_pin, R_base),
            J_lsole=self._to_mixed(J_l, R_base),
            J_rsole=self._to_mixed(J_r, R_base),
            J_torso=self._to_mixed(J_t[3:6], R_base),
        )

    def nu_to_v(self, q: np.ndarray, nu: np.ndarray) -> np.ndarray:
        """Pinocchio velocity v (nv,) from nu (mixed base twist + controlled joints)."""
        R_base = pin.Quaternion(q[3:7]).toRotationMatrix()
        v = np.zeros(self.model.nv)
        v[0:3] = R_base.T @ nu[0:3]
        v[3:6] = R_base.T @ nu[3:6]
        v[self.cols[6:]] = nu[6:]
        return v

    def v_to_nu(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Inverse of nu_to_v restricted to the controlled columns."""
        R_base = pin.Quaternion(q[3:7]).toRotationMatrix()
        nu = np.empty(self.n)
        nu[0:3] = R_base @ v[0:3]
        nu[3:6] = R_base @ v[3:6]
        nu[6:] = v[self.cols[6:]]
        return nu
