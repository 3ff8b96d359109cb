"""Tasks of the whole-body QP (paper Sec. III-C, eq. (14)-(19)), one small class each.

Each task has one function, `rows(K, q, refs)`, that gives its rows of the QP as a `TaskRows`:
a Jacobian block over some columns of nu, the desired task velocity v*, and either a cost
weight (soft task, a term 1/2 (v* - J nu)^T W (v* - J nu) of eq. (14)) or `weight=None` (hard
task, an equality J nu = v* of eq. (16)). `assemble_qp` turns the rows of all tasks into the
H, g of eq. (14) and the stacked A_c, b_c of eq. (16); the joint velocity bounds of eq. (18)
are `JointVelocityBounds`. So adding a task to the IK means adding one class here and one
line to `WholeBodyIK`'s task list (as in the `pink` library).

Tasks with an integral term (CoM, feet) keep the integral of their error: `rows` computes the
candidate integral of this tick, `commit()` keeps it (called only once the tick's command is
committed), `reset()` clears it.

The arithmetic is the one WholeBodyIK.advance used to write inline, in the same order, so the
QP matrices are bit-identical to the previous inline version.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np
import pinocchio as pin

from .tasks import TaskJacobians, rotation_angle, rotation_error


@dataclass
class TaskRows:
    """The rows one task adds to the QP of eq. (19), over the columns `cols` of nu."""
    name: str
    cols: slice                     #: columns of nu the task acts on
    J: Optional[np.ndarray]         #: (m, len(cols)); None: the identity (a selector of nu[cols])
    v_des: np.ndarray               #: (m,) desired task velocity v*
    weight: Optional[np.ndarray]    #: (m,) cost weight of a soft task; None: hard task
    errors: dict                    #: tracking errors at the evaluated state [m] / [rad]
    residual_reported: bool         #: |J nu - v*| goes into WbcOutput.task_residuals

    @property
    def hard(self) -> bool:
        return self.weight is None

    def residual(self, nu: np.ndarray) -> float:
        x = nu[self.cols]
        Jx = x if self.J is None else self.J @ x
        return float(np.linalg.norm(Jx - self.v_des))


class IkTask:
    """A task of the QP: `rows` gives its rows at the evaluated state (None: off this tick).
    `hard` says whether the rows are equalities (eq. (16)) or cost terms (eq. (14)); a hard
    task also gives `dim`, its number of rows (the constraint pattern is fixed at setup).
    `reset` and `commit` do nothing unless the task keeps state (an error integral).

    `rows` is `jacobian` (the Jacobian block, from K's Jacobians only) with `target` (v* and
    the errors, from K's placements, q and the references). The velocity mode's QP takes the
    two apart: it has the Jacobian blocks from the joint positions alone, in the base frame,
    before the tick, and the targets at the tick (WholeBodyIK). `world_rows`: the rows are
    world 3-vectors (linear, angular velocities), which that QP rotates into the base frame;
    False: joint space."""
    name = ''
    hard = False
    dim = 0
    world_rows = True
    residual_reported = False
    weight: Optional[np.ndarray] = None     #: cost weight per row of a soft task; hard: None

    def reset(self) -> None:
        """Clear the task's state (WholeBodyIK.reset)."""

    def commit(self) -> None:
        """Keep the state computed by this tick's `rows` (the tick's command is committed)."""

    def cols(self, n: int) -> slice:
        """The columns of nu (n of them) the task acts on."""
        return slice(0, n)

    def jacobian(self, K: TaskJacobians) -> Optional[np.ndarray]:
        """The task's Jacobian block over cols(); None: the identity (a selector)."""
        return None

    def target(self, K: TaskJacobians, q: np.ndarray, refs):
        """(v*, errors) at the evaluated state, or None: the task is off this tick."""
        raise NotImplementedError

    def rows(self, K: TaskJacobians, q: np.ndarray, refs) -> Optional[TaskRows]:
        t = self.target(K, q, refs)
        if t is None:
            return None
        J = self.jacobian(K)
        n = K.J_com.shape[1]
        return TaskRows(self.name, self.cols(n), J, t[0], self.weight, t[1],
                        self.residual_reported)


class _IntegralTask(IkTask):
    """A hard position task with the PI law of eq. (16)-(17): gains K^p, K^i and the clamped
    integral of its position error (`_integrate` gives this tick's candidate, `commit` keeps it)."""
    hard = True

    def __init__(self, kp, ki, dt: float, integral_limit: float):
        self.kp, self.ki = np.asarray(kp, float), np.asarray(ki, float)
        self.dt, self.integral_limit = dt, integral_limit
        self.reset()

    def reset(self) -> None:
        self._integral = np.zeros(3)
        self._pending = self._integral

    def commit(self) -> None:
        self._integral = self._pending

    def _integrate(self, e: np.ndarray) -> np.ndarray:
        self._pending = np.clip(self._integral + e * self.dt, -self.integral_limit,
                                self.integral_limit)
        return self._pending


class ComTask(_IntegralTask):
    """Hard CoM position task, eq. (16): J_C nu = v_C* with
    v_C* = xdot* - K_C^p (x - x*) - K_C^i int(x - x*) dt (the equation after eq. (17))."""
    name = 'com'
    dim = 3
    residual_reported = True

    def jacobian(self, K: TaskJacobians) -> np.ndarray:
        return K.J_com

    def target(self, K: TaskJacobians, q: np.ndarray, refs):
        e = K.p_world_com - refs.p_world_com
        integral = self._integrate(e)
        v = refs.v_world_com - self.kp * e - self.ki * integral
        return v, {'com': float(np.linalg.norm(e))}


class FootPoseTask(_IntegralTask):
    """Hard sole pose task, eq. (16)-(17): J_#F nu = v_#F* with
    v_#F* = [p_dot*; omega*] - [K^p e^p + K^i int e^p dt;  K_w sk(R R*^T)^vee].
    `side` is 'l' or 'r': the task reads T_world_<side>sole and J_<side>sole."""
    dim = 6
    residual_reported = True

    def __init__(self, side: str, kp, ki, k_rot, dt: float, integral_limit: float):
        if side not in ('l', 'r'):
            raise ValueError('FootPoseTask.side: %r is not one of l, r' % (side,))
        self.side = side
        self.name = side + '_foot'
        self.k_rot = np.asarray(k_rot, float)
        super().__init__(kp, ki, dt, integral_limit)

    def jacobian(self, K: TaskJacobians) -> np.ndarray:
        return K.J_lsole if self.side == 'l' else K.J_rsole

    def target(self, K: TaskJacobians, q: np.ndarray, refs):
        if self.side == 'l':
            T_world_sole, T_world_sole_des, v_world_sole_des = (
                K.T_world_lsole, refs.T_world_lsole, refs.v_world_lsole)
        else:
            T_world_sole, T_world_sole_des, v_world_sole_des = (
                K.T_world_rsole, refs.T_world_rsole, refs.v_world_rsole)
        e = T_world_sole.translation - T_world_sole_des.translation
        integral = self._integrate(e)
        e_rot = rotation_error(T_world_sole.rotation, T_world_sole_des.rotation)
        v = v_world_sole_des - np.concatenate([self.kp * e + self.ki * integral,
                                               self.k_rot * e_rot])
        errors = {self.name + '_pos': float(np.linalg.norm(e)),
                  self.name + '_rot': rotation_angle(T_world_sole.rotation,
                                                     T_world_sole_des.rotation)}
        return v, errors


class TorsoOrientationTask(IkTask):
    """Soft torso orientation task, eq. (14): weight K_T, v_T* = -K_wT sk(R_T R_T*^T)^vee."""
    name = 'torso'
    hard = False
    residual_reported = True

    def __init__(self, k_rot, weight):
        self.k_rot, self.weight = np.asarray(k_rot, float), np.asarray(weight, float)

    def jacobian(self, K: TaskJacobians) -> np.ndarray:
        return K.J_torso

    def target(self, K: TaskJacobians, q: np.ndarray, refs):
        v = -self.k_rot * rotation_error(K.R_world_torso, refs.R_world_torso)
        return v, {'torso_rot': rotation_angle(K.R_world_torso, refs.R_world_torso)}


class PostureTask(IkTask):
    """Soft postural task, eq. (14)-(15): weight Lambda on sdot, sdot* = -K_s (s - s^d).
    The posture s^d is set with `set_reference` (controlled joints only)."""
    name = 'posture'
    hard = False
    world_rows = False

    def __init__(self, gain: float, weights, controlled_v_idx: np.ndarray):
        self.gain, self.weights = gain, np.asarray(weights, float)
        self.weight = self.weights
        self.jidx = np.asarray(controlled_v_idx, dtype=int)   # index in s of each variable
        self.s_des: Optional[np.ndarray] = None

    def set_reference(self, s_des_controlled: np.ndarray) -> None:
        self.s_des = np.asarray(s_des_controlled, dtype=float).copy()

    def cols(self, n: int) -> slice:
        return slice(6, 6 + len(self.jidx))

    def target(self, K: TaskJacobians, q: np.ndarray, refs):
        s = q[7:][self.jidx]
        return -self.gain * (s - self.s_des), {}


class BaseDampingTask(IkTask):
    """Soft zero-velocity task on the base twist nu[0:6] with a small weight: a regularization
    (not in the paper) that keeps H > 0 when the base is otherwise unconstrained in the cost."""
    name = 'base_damping'
    hard = False

    def __init__(self, weight: float):
        self.weight = np.full(6, float(weight))
        self._zero = np.zeros(6)

    def cols(self, n: int) -> slice:
        return slice(0, 6)

    def target(self, K: TaskJacobians, q: np.ndarray, refs):
        return self._zero, {}


class BaseOrientationTask(IkTask):
    """Soft root_link (pelvis) orientation task, the form of eq. (14) applied to the base:
    weight K_B on omega_base, v_B* = -K_wB sk(R_B R_B*^T)^vee. In the mixed representation
    omega_base is nu[3:6], so the Jacobian is the selector of those columns. Without it the
    redundancy is resolved by rotating the (free) pelvis by +-0.2 rad while walking.
    Off (no rows) when refs.R_world_base is None."""
    name = 'base'
    hard = False

    def __init__(self, k_rot, weight):
        self.k_rot, self.weight = np.asarray(k_rot, float), np.asarray(weight, float)

    def cols(self, n: int) -> slice:
        return slice(3, 6)

    def target(self, K: TaskJacobians, q: np.ndarray, refs):
        if refs.R_world_base is None:
            return None
        R_world_base = pin.Quaternion(q[3:7]).toRotationMatrix()
        return -self.k_rot * rotation_error(R_world_base, refs.R_world_base), {}


class JointVelocityBounds:
    """Bounds of eq. (18) on the controlled joint velocities, intersected with the position
    limits over one control period: max(sdot-, (s_min - s)/dt) <= sdot <= min(sdot+, (s_max - s)/dt).
    Outside a position limit the bound still allows moving back and stays ordered."""

    def __init__(self, s_min: np.ndarray, s_max: np.ndarray, v_max: np.ndarray, dt: float):
        self.s_min, self.s_max, self.v_max, self.dt = s_min, s_max, v_max, dt

    def bounds(self, s: np.ndarray):
        lb = np.maximum(-self.v_max, (self.s_min - s) / self.dt)
        ub = np.minimum(self.v_max, (self.s_max - s) / self.dt)
        lb = np.minimum(lb, self.v_max)
        ub = np.maximum(ub, -self.v_max)
        ub = np.maximum(ub, lb)
        return lb, ub


def soft_hessian(rows: list, n: int) -> np.ndarray:
    """H of eq. (14) from the soft rows of `rows` (in list order; hard rows are skipped)."""
    H = np.zeros((n, n))
    for r in rows:
        if r.hard:
            continue
        if r.J is None:
            idx = np.arange(r.cols.start, r.cols.stop)
            H[idx, idx] += r.weight
        else:
            H[r.cols, r.cols] += (r.J.T * r.weight) @ r.J
    return H


def soft_gradient(rows: list, n: int) -> np.ndarray:
    """g of eq. (14) from the soft rows of `rows` (in list order; hard rows are skipped)."""
    g = np.zeros(n)
    for r in rows:
        if r.hard:
            continue
        if r.J is None:
            g[r.cols] -= r.weight * r.v_des
        else:
            g[r.cols] -= (r.J.T * r.weight) @ r.v_des
    return g


def assemble_soft(rows: list, n: int):
    """H, g of eq. (14) from the soft rows of `rows` (in list order; hard rows are skipped)."""
    return soft_hessian(rows, n), soft_gradient(rows, n)


def assemble_hard(rows: list, n: int):
    """A_c, b_c of eq. (16): the hard rows of `rows`, stacked in list order."""
    J_hard, b_hard = [], []
    for r in rows:
        if r.hard:
            if r.J is None or r.cols != slice(0, n):
                raise ValueError('hard task %r must give a full-width Jacobian' % r.name)
            J_hard.append(r.J)
            b_hard.append(r.v_des)
    return np.vstack(J_hard), np.concatenate(b_hard)


def assemble_qp(rows: list, n: int):
    """H, g of eq. (14) from the soft rows (in list order) and A_c, b_c of eq. (16) from the
    hard rows (stacked in list order). Returns (H, g, J_hard, b_hard)."""
    return (*assemble_soft(rows, n), *assemble_hard(rows, n))
