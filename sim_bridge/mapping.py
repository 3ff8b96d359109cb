"""Name-based mapping between MuJoCo and pinocchio configurations / velocities of iCub.

Conventions:

- pinocchio: q = [p_world_base (3), quat xyzw (4), s (n, pinocchio joint order)],
  v = [v_base (3, base frame), w_base (3, base frame), sdot (n)]  ("local" free flyer).
- MuJoCo free joint: qpos = [p_world_base (3), quat wxyz (4), joints (MuJoCo order)],
  qvel = [v_base (3, WORLD frame), w_base (3, BASE frame), joints].
  Both linear velocities are those of the base frame origin.

So q -> qpos reorders the joints by name and rotates the quaternion coefficients;
v -> qvel additionally rotates the linear part into the world: qvel[0:3] = R v[0:3].
"""
from __future__ import annotations

import mujoco
import numpy as np


def quat_xyzw_to_wxyz(q) -> np.ndarray:
    q = np.asarray(q, float)
    return np.array([q[3], q[0], q[1], q[2]])


def quat_wxyz_to_xyzw(q) -> np.ndarray:
    q = np.asarray(q, float)
    return np.array([q[1], q[2], q[3], q[0]])


def quat_wxyz_to_matrix(q) -> np.ndarray:
    R = np.empty(9)
    mujoco.mju_quat2Mat(R, np.asarray(q, float))
    return R.reshape(3, 3)


class JointMap:
    """Index maps between a MuJoCo model with a free joint and pinocchio's joint order.

    `joint_names` is the pinocchio order (IcubModel.joint_names). `qpos_adr[i]` / `dof_adr[i]`
    are the qpos / qvel addresses in MuJoCo of pinocchio joint i; `actuator_ids[i]` the
    actuator (if any) driving it.
    """

    def __init__(self, model: mujoco.MjModel, joint_names, free_joint: str = 'root'):
        self.joint_names = list(joint_names)
        self.nj = len(self.joint_names)
        fj = model.joint(free_joint)
        if model.jnt_type[fj.id] != mujoco.mjtJoint.mjJNT_FREE:
            raise ValueError('joint %r is not a free joint' % free_joint)
        self.free_qpos = int(model.jnt_qposadr[fj.id])
        self.free_dof = int(model.jnt_dofadr[fj.id])
        self.base_body = int(model.jnt_bodyid[fj.id])
        qa, da = [], []
        for n in self.joint_names:
            try:
                j = model.joint(n)
            except KeyError:
                raise ValueError('joint %r not in the MuJoCo model' % n) from None
            qa.append(model.jnt_qposadr[j.id])
            da.append(model.jnt_dofadr[j.id])
        self.qpos_adr = np.array(qa, dtype=int)
        self.dof_adr = np.array(da, dtype=int)
        if model.nq != 7 + self.nj or model.nv != 6 + self.nj:
            raise ValueError('MuJoCo model has nq=%d nv=%d, expected %d and %d'
                             % (model.nq, model.nv, 7 + self.nj, 6 + self.nj))
        act = np.full(self.nj, -1, dtype=int)
        for a in range(model.nu):
            if model.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT:
                jid = model.actuator_trnid[a, 0]
                name = model.joint(jid).name
                if name in self.joint_names:
                    act[self.joint_names.index(name)] = a
        self.actuator_ids = act

    # -- configurations ---------------------------------------------------------------------
    def q_to_qpos(self, q) -> np.ndarray:
        """pinocchio q -> MuJoCo qpos."""
        q = np.asarray(q, float)
        qpos = np.zeros(7 + self.nj)
        f = self.free_qpos
        qpos[f:f + 3] = q[:3]
        qpos[f + 3:f + 7] = quat_xyzw_to_wxyz(q[3:7])
        qpos[self.qpos_adr] = q[7:]
        return qpos

    def qpos_to_q(self, qpos) -> np.ndarray:
        """MuJoCo qpos -> pinocchio q."""
        qpos = np.asarray(qpos, float)
        f = self.free_qpos
        return np.concatenate([qpos[f:f + 3], quat_wxyz_to_xyzw(qpos[f + 3:f + 7]),
                               qpos[self.qpos_adr]])

    # -- velocities -------------------------------------------------------------------------
    def v_to_qvel(self, q, v) -> np.ndarray:
        """pinocchio (q, v) -> MuJoCo qvel (linear base velocity rotated to the world)."""
        q, v = np.asarray(q, float), np.asarray(v, float)
        R = quat_wxyz_to_matrix(quat_xyzw_to_wxyz(q[3:7]))
        qvel = np.zeros(6 + self.nj)
        d = self.free_dof
        qvel[d:d + 3] = R @ v[:3]
        qvel[d + 3:d + 6] = v[3:6]
        qvel[self.dof_adr] = v[6:]
        return qvel

    def qvel_to_v(self, qpos, qvel) -> np.ndarray:
        """MuJoCo (qpos, qvel) -> pinocchio v (local free-flyer velocity)."""
        qpos, qvel = np.asarray(qpos, float), np.asarray(qvel, float)
        f, d = self.free_qpos, self.free_dof
        R = quat_wxyz_to_matrix(qpos[f + 3:f + 7])
        return np.concatenate([R.T @ qvel[d:d + 3], qvel[d + 3:d + 6], qvel[self.dof_adr]])

    # -- joint vectors ----------------------------------------------------------------------
    def joints_from_qpos(self, qpos) -> np.ndarray:
        return np.asarray(qpos)[self.qpos_adr]

    def joints_from_qvel(self, qvel) -> np.ndarray:
        return np.asarray(qvel)[self.dof_adr]
