"""Whole-body QP inverse kinematics (paper Sec. III-C, eq. (14)-(19), and III-C.1).

    nu* = argmin 1/2 (v_T* - J_T nu)^T K_T (v_T* - J_T nu) + 1/2 (sdot - sdot*)^T Lambda (sdot - sdot*)
          s.t.   J_C nu = v_C*,  J_LF nu = v_LF*,  J_RF nu = v_RF*          (hard tasks, eq. (16))
                 max(sdot-, (s_min - s)/dt) <= sdot <= min(sdot+, (s_max - s)/dt)   (eq. (18) + limits)

with v_T* = -K_wT sk(R_T R_T*^T)^vee (eq. (14)), sdot* = -K_s (s - s_d) (eq. (15)),
v_C* = xdot* - K_C^p (x - x*) - K_C^i int(x - x*) (eq. after (17)) and
v_#F* = [p_dot*; omega*] - [K^p e^p + K^i int e^p;  K_w sk(R R*^T)^vee] (eq. (17)).

When no bound of eq. (18) is active, the QP's optimum is that of its equality-constrained part,
solved exactly from the KKT system (`_solve_equality_qp`; no OSQP call). Otherwise it is solved
with OSQP, set up once with a dense sparsity pattern (so the pattern never changes) and
updated every tick (Px, Ax, q, l, u), warm-started. If OSQP does not return `solved`, a relaxed
QP (hard tasks as heavily weighted soft tasks, only the joint bounds kept) is solved instead;
the per-task residuals of that solve name the task(s) that could not be met.

Each task is a small class of ik_tasks.py giving its rows (Jacobian block, v*, weight or hard);
WholeBodyIK.tasks lists them and ik_tasks.assemble_qp builds H, g, A_c, b_c from their rows.

Modes (Sec. III-C.1):
  * position: the IK integrates nu (pinocchio.integrate over dt) and evaluates every * quantity on
    the integrated (desired) state; output joint positions (+ velocity as feed-forward).
  * velocity: the * quantities are evaluated on the measured state (joint encoders + the base
    pose estimated by the estimation layer, passed as q_measured); output joint velocities.
    The QP is solved in the base frame (root_link's axes): there its H, its hard-task Jacobian
    and so its KKT matrix depend on the joint positions only, not on the base pose (the weights
    of the world-vector soft tasks are the same on the three axes, WbcConfig.validate), so
    `prepare_measured(s)` can build and factorize them when the joint state arrives, before
    the base estimate; the tick rotates the task targets into that frame and solves. The
    optimum is the world frame's, rotated (test_velocity_mode_base_frame_qp_is_the_world_qp).
The base twist of the measured state is not needed: eq. (19) is first order.
"""
from __future__ import annotations

import collections
import math
import time
from dataclasses import dataclass, fields
from typing import Optional

import numpy as np
import osqp
import pinocchio as pin
import scipy.sparse as sp
from scipy.linalg.lapack import dgetrf as _getrf, dgetrs as _getrs

from .ik_tasks import (BaseDampingTask, BaseOrientationTask, ComTask, FootPoseTask,
                       JointVelocityBounds, PostureTask, TaskRows, TorsoOrientationTask,
                       assemble_hard, assemble_soft, soft_gradient, soft_hessian)
from .tasks import TaskJacobians, TaskKinematics

MODES = ('position', 'velocity')
HARD_TASKS = ('com', 'l_foot', 'r_foot')   #: names of the hard tasks of WholeBodyIK.tasks
#: the references look_ahead() checks ahead of the tick: all but the CoM's (the dcm_controller's
#: command of that tick)
AHEAD_FIELDS = ('T_world_lsole', 'v_world_lsole', 'T_world_rsole', 'v_world_rsole',
                'R_world_torso', 'R_world_base')


@dataclass
class _Partial:
    """The part of a tick that needs neither the CoM reference nor (velocity mode) the measured
    state: computed by look_ahead() before the tick, or by advance() itself."""
    src: dict                        #: the reference objects it was computed from, by field
    clean: dict                      #: their checked copies
    q: Optional[np.ndarray] = None   #: the state evaluated (position mode), else None
    K: Optional[TaskJacobians] = None
    rows: Optional[list] = None      #: TaskRows of every task but the CoM's, in task order
    H: Optional[np.ndarray] = None   #: soft part of eq. (14) (the CoM task is hard)
    g: Optional[np.ndarray] = None
    lb: Optional[np.ndarray] = None  #: eq. (18)
    ub: Optional[np.ndarray] = None


@dataclass
class _Measured:
    """Velocity mode: the part of a tick that needs only the measured joint positions `s` (and
    whether the base orientation task is on), in the base frame: the kinematics at the base
    frame, each task's Jacobian block, H of eq. (14), the hard rows of eq. (16), the LU of the
    KKT matrix (None: singular) and the bounds (18). Built by prepare_measured() when the joint
    state arrives, or by the tick itself; the numbers are the same."""
    s: np.ndarray
    base_on: bool
    K: TaskJacobians
    J: list
    H: np.ndarray
    J_hard: np.ndarray
    lu: Optional[tuple]
    lb: np.ndarray
    ub: np.ndarray


# ------------------------------------------------------------------------------------------
# configuration
# ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class WbcConfig:
    """Configuration of the whole-body QP IK. Every field is required (no silent defaults)."""
    mode: str                          #: 'position' | 'velocity' (Sec. III-C.1)
    dt: float                          #: control period [s], also the limit horizon
    controlled_joints: tuple           #: joint names that are QP variables; others held fixed
    frame_l_sole: str                  #: left foot frame (hard task, eq. (17))
    frame_r_sole: str                  #: right foot frame
    frame_torso: str                   #: torso frame (soft orientation task, eq. (14))
    com_kp: tuple                      #: K_C^p diagonal (3) [1/s]
    com_ki: tuple                      #: K_C^i diagonal (3) [1/s^2]
    foot_kp: tuple                     #: K_x^p diagonal (3), both feet [1/s]
    foot_ki: tuple                     #: K_x^i diagonal (3), both feet [1/s^2]
    foot_k_rot: tuple                  #: K_w diagonal (3), both feet [1/s]
    torso_k_rot: tuple                 #: K_wT diagonal (3) [1/s]
    torso_weight: tuple                #: K_T diagonal (3), cost weight
    base_k_rot: tuple                  #: K_wB diagonal (3) [1/s], soft root_link orientation
    base_weight: tuple                 #: K_B diagonal (3), cost weight (0 = task off)
    postural_gain: float               #: K_s (scalar) [1/s], eq. (15)
    postural_weights: tuple            #: Lambda diagonal, one per controlled joint, eq. (14)
    base_regularization: float         #: small weight on the base twist (keeps H > 0)
    joint_velocity_limit: float        #: |sdot| bound [rad/s] (intersected with the URDF's)
    joint_limit_margin: float          #: position limits shrunk by this [rad]
    integral_limit: float              #: clamp of each integral-error component [m s]
    relaxed_hard_weight: float         #: weight of the hard tasks in the relaxed fallback QP
    residual_tolerance: float          #: task velocity residual above which a task "failed"
    osqp_eps_abs: float
    osqp_eps_rel: float
    osqp_max_iter: int
    osqp_polishing: bool
    #: velocity mode: ticks (a fraction allowed) from the measured state to the moment the command
    #: computed on it starts to act (0 in lockstep: the simulator waits for the command; in real
    #: time the controllers' latency). The QP is evaluated on the measured state moved that far
    #: by the commands in flight (a Smith predictor of the loop delay). Position mode: unused.
    command_delay_ticks: float

    def validate(self) -> None:
        """Raise ValueError naming the first offending field."""
        def fail(name, why):
            raise ValueError('WbcConfig.%s: %s' % (name, why))
        if self.mode not in MODES:
            fail('mode', '%r is not one of %s' % (self.mode, MODES))
        for name in ('dt', 'postural_gain', 'joint_velocity_limit', 'integral_limit',
                     'relaxed_hard_weight', 'residual_tolerance', 'osqp_eps_abs', 'osqp_eps_rel'):
            val = getattr(self, name)
            if not isinstance(val, (int, float)) or isinstance(val, bool) \
                    or not math.isfinite(val) or val <= 0:
                fail(name, 'must be a finite number > 0, got %r' % (val,))
        for name in ('base_regularization', 'joint_limit_margin'):
            val = getattr(self, name)
            if not isinstance(val, (int, float)) or isinstance(val, bool) \
                    or not math.isfinite(val) or val < 0:
                fail(name, 'must be a finite number >= 0, got %r' % (val,))
        if not isinstance(self.osqp_max_iter, int) or isinstance(self.osqp_max_iter, bool) \
                or self.osqp_max_iter <= 0:
            fail('osqp_max_iter', 'must be a positive int, got %r' % (self.osqp_max_iter,))
        d = self.command_delay_ticks
        if not isinstance(d, (int, float)) or isinstance(d, bool) or not math.isfinite(d) \
                or not 0 <= d <= 5:
            fail('command_delay_ticks', 'must be a number in [0, 5], got %r' % (d,))
        if not isinstance(self.osqp_polishing, bool):
            fail('osqp_polishing', 'must be a bool, got %r' % (self.osqp_polishing,))
        for name in ('frame_l_sole', 'frame_r_sole', 'frame_torso'):
            if not isinstance(getattr(self, name), str) or not getattr(self, name):
                fail(name, 'must be a non-empty frame name')
        cj = self.controlled_joints
        if isinstance(cj, str) or len(cj) == 0 or not all(isinstance(n, str) for n in cj):
            fail('controlled_joints', 'must be a non-empty list of joint names')
        if len(set(cj)) != len(cj):
            fail('controlled_joints', 'duplicate names')
        for name, positive in (('com_kp', True), ('com_ki', False), ('foot_kp', True),
                               ('foot_ki', False), ('foot_k_rot', True), ('torso_k_rot', True),
                               ('torso_weight', True), ('base_k_rot', True),
                               ('base_weight', False)):
            v = np.asarray(getattr(self, name), dtype=float)
            if v.shape != (3,) or not np.isfinite(v).all():
                fail(name, 'must be 3 finite numbers, got %r' % (getattr(self, name),))
            if np.any(v < 0) or (positive and np.any(v <= 0)):
                fail(name, 'must be %s' % ('> 0' if positive else '>= 0'))
        w = np.asarray(self.postural_weights, dtype=float)
        if w.shape != (len(cj),):
            fail('postural_weights', 'needs one weight per controlled joint (%d), got %d'
                 % (len(cj), w.size))
        if not np.isfinite(w).all() or np.any(w <= 0):
            fail('postural_weights', 'must all be finite and > 0')
        for name in ('com_kp', 'foot_kp', 'foot_k_rot'):
            if np.max(getattr(self, name)) * self.dt >= 2.0:
                fail(name, 'gain * dt >= 2 makes the discrete loop unstable')
        if self.mode == 'velocity':
            for name in ('torso_weight', 'base_weight'):
                v = getattr(self, name)
                if len(set(float(x) for x in v)) != 1:
                    fail(name, 'velocity mode solves the QP in the base frame, where a weight '
                         'of a world-axis task holds only if it is the same on the three axes; '
                         'got %r' % (v,))


# ------------------------------------------------------------------------------------------
# inputs / outputs
# ------------------------------------------------------------------------------------------
@dataclass
class WbcReferences:
    """Desired quantities at the current tick (world frame; velocities in mixed representation)."""
    p_world_com: np.ndarray         #: x* (3,)
    v_world_com: np.ndarray         #: xdot* (3,), output of the ZMP-CoM controller eq. (13)
    T_world_lsole: pin.SE3          #: desired left sole pose
    v_world_lsole: np.ndarray       #: (6,) [p_dot*, omega*] of the left sole, world coordinates
    T_world_rsole: pin.SE3
    v_world_rsole: np.ndarray
    R_world_torso: np.ndarray       #: R_T* (3, 3)
    R_world_base: Optional[np.ndarray] = None   #: R_B* (3, 3) of root_link; None: task off


@dataclass
class WbcOutput:
    """Command and diagnostics of one tick. Joint arrays are over ALL joints, pinocchio order
    (`WholeBodyIK.joint_names`); joints not controlled keep their held value / zero velocity."""
    valid: bool                    #: a command has been computed since reset()
    s_command: np.ndarray          #: desired joint positions at t + dt
    sdot_command: np.ndarray       #: joint velocities (velocity mode command / position feed-fwd)
    nu: np.ndarray                 #: QP solution (mixed base twist + controlled sdot)
    q_desired: np.ndarray          #: position mode: integrated state at t + dt; velocity: q_meas
    status: str                    #: 'solved' | 'relaxed' | 'held' | 'not_started'
    solver_status: str             #: OSQP status of the main QP ('' if not run)
    qp_iterations: int             #: OSQP iterations (main + relaxed if run)
    solve_time: float              #: wall time of advance() [s]
    task_residuals: dict           #: |J nu - v*| per task ('com', 'l_foot', 'r_foot', 'torso')
    failed_tasks: tuple            #: hard tasks above residual_tolerance, worst first
    tracking_errors: dict          #: errors at the evaluated state [m] / [rad]
    fallback_count: int            #: ticks solved by the relaxed fallback since reset()
    rejected_count: int            #: inputs rejected since reset()
    reason: str                    #: why the tick was relaxed/held/rejected ('' if nominal)


def _check_vec(name, x, n):
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        return None, '%s is not numeric' % name
    if a.shape != (n,):
        return None, '%s has shape %s, expected (%d,)' % (name, a.shape, n)
    if not np.isfinite(a).all():
        return None, '%s is not finite' % name
    return a, ''


_I3 = np.eye(3)


def _check_rot(name, R):
    try:
        a = np.asarray(R, dtype=float)
    except (TypeError, ValueError):
        return None, '%s is not numeric' % name
    if a.shape != (3, 3):
        return None, '%s has shape %s, expected (3, 3)' % (name, a.shape)
    if not np.isfinite(a).all():
        return None, '%s is not finite' % name
    e = a.T @ a
    e -= _I3
    # det(a) = a0 . (a1 x a2), written out (np.linalg.det and np.cross cost ~10 us each here)
    det = (a[0, 0] * (a[1, 1] * a[2, 2] - a[1, 2] * a[2, 1])
           + a[0, 1] * (a[1, 2] * a[2, 0] - a[1, 0] * a[2, 2])
           + a[0, 2] * (a[1, 0] * a[2, 1] - a[1, 1] * a[2, 0]))
    if abs(e).max() > 1e-6 or det < 0:
        return None, '%s is not a rotation matrix' % name
    return a, ''


def _check_se3(name, T):
    if not isinstance(T, pin.SE3):
        return None, '%s must be a pinocchio.SE3' % name
    R, why = _check_rot(name + '.rotation', T.rotation)
    if R is None:
        return None, why
    p, why = _check_vec(name + '.translation', T.translation, 3)
    if p is None:
        return None, why
    return pin.SE3(R, p), ''


_ZERO3 = np.zeros(3)


def _check_field(name: str, x):
    """(checked copy, '') of one WbcReferences field, or (None, reason)."""
    if name == 'R_world_base' and x is None:
        return None, ''
    if name.startswith('T_'):
        return _check_se3(name, x)
    if name.startswith('R_'):
        return _check_rot(name, x)
    return _check_vec(name, x, 6 if 'sole' in name else 3)


# ------------------------------------------------------------------------------------------
# dense-pattern sparse helpers
# ------------------------------------------------------------------------------------------
def _pattern_csc(mask: np.ndarray):
    """CSC matrix with ones on `mask` (no zero ever dropped) + (row, col) of each stored entry."""
    rows, cols = np.nonzero(mask)
    M = sp.csc_matrix((np.ones(len(rows)), (rows, cols)), shape=mask.shape)
    M.sort_indices()
    col_of = np.repeat(np.arange(mask.shape[1]), np.diff(M.indptr))
    return M, M.indices.copy(), col_of


# ------------------------------------------------------------------------------------------
# solver
# ------------------------------------------------------------------------------------------
class WholeBodyIK:
    """The whole-body QP of eq. (19); one class for both modes (Sec. III-C.1).

    Usage per tick:  reason = set_input(refs, q_measured);  advance();  out = output()
    `set_input` returns None when accepted, else the rejection reason (the last valid command
    is then held by advance()).
    """

    def __init__(self, robot, cfg: WbcConfig):
        cfg.validate()
        self.cfg = cfg
        self.robot = robot
        self.model = robot.model
        self.nq, self.nv, self.nj = self.model.nq, self.model.nv, robot.nj
        self.joint_names = list(robot.joint_names)
        for fname, attr in ((cfg.frame_l_sole, 'frame_l_sole'), (cfg.frame_r_sole, 'frame_r_sole'),
                            (cfg.frame_torso, 'frame_torso')):
            if not self.model.existFrame(fname):
                raise ValueError('WbcConfig.%s: frame %r does not exist in the model'
                                 % (attr, fname))
        jidx = []
        for n in cfg.controlled_joints:
            try:
                jidx.append(robot.joint_index(n))
            except ValueError:
                raise ValueError('WbcConfig.controlled_joints: joint %r does not exist in the '
                                 'model' % n) from None
        self.jidx = np.asarray(jidx, dtype=int)            # index in s
        self.nc = len(jidx)
        self.n = 6 + self.nc
        self.kin = TaskKinematics(self.model, 6 + self.jidx,
                                  self.model.getFrameId(cfg.frame_l_sole),
                                  self.model.getFrameId(cfg.frame_r_sole),
                                  self.model.getFrameId(cfg.frame_torso))
        # joint bounds (controlled joints)
        self.s_min = robot.lower[self.jidx] + cfg.joint_limit_margin
        self.s_max = robot.upper[self.jidx] - cfg.joint_limit_margin
        bad = np.nonzero(self.s_min > self.s_max)[0]
        if bad.size:
            raise ValueError('WbcConfig.joint_limit_margin: %.3f leaves no range for joint %r'
                             % (cfg.joint_limit_margin, cfg.controlled_joints[bad[0]]))
        urdf_v = robot.velocity_limit[self.jidx]
        self.v_max = np.where(urdf_v > 0, np.minimum(urdf_v, cfg.joint_velocity_limit),
                              cfg.joint_velocity_limit)
        self.bounds = JointVelocityBounds(self.s_min, self.s_max, self.v_max, cfg.dt)
        self.posture = PostureTask(cfg.postural_gain, cfg.postural_weights, self.jidx)
        #: the tasks of eq. (14)-(17), in assembly order (hard rows stacked in this order;
        #: soft terms added to H, g in this order)
        self.tasks = (
            ComTask(cfg.com_kp, cfg.com_ki, cfg.dt, cfg.integral_limit),
            FootPoseTask('l', cfg.foot_kp, cfg.foot_ki, cfg.foot_k_rot, cfg.dt,
                         cfg.integral_limit),
            FootPoseTask('r', cfg.foot_kp, cfg.foot_ki, cfg.foot_k_rot, cfg.dt,
                         cfg.integral_limit),
            TorsoOrientationTask(cfg.torso_k_rot, cfg.torso_weight),
            self.posture,
            BaseDampingTask(cfg.base_regularization),
            BaseOrientationTask(cfg.base_k_rot, cfg.base_weight),
        )
        self._setup_qps()
        self._q0: Optional[np.ndarray] = None

    # -- QP structure (set up once) -------------------------------------------------------
    def _setup_qps(self):
        """Both OSQP problems are set up once; afterwards only values change (fixed pattern:
        P dense upper triangle, A dense task rows + identity bound rows)."""
        n, nc = self.n, self.nc
        nh = sum(t.dim for t in self.tasks if t.hard)      # rows of A_c, eq. (16)
        cfg = self.cfg
        self._nh = nh
        P_mask = np.triu(np.ones((n, n), dtype=bool))
        P0, self._P_r, self._P_c = _pattern_csc(P_mask)
        A_mask = np.zeros((nh + nc, n), dtype=bool)
        A_mask[:nh, :] = True
        A_mask[nh + np.arange(nc), 6 + np.arange(nc)] = True
        A0, self._A_r, self._A_c = _pattern_csc(A_mask)
        self._A = np.zeros((nh + nc, n))
        self._A[nh + np.arange(nc), 6 + np.arange(nc)] = 1.0
        Ab_mask = np.zeros((nc, n), dtype=bool)
        Ab_mask[np.arange(nc), 6 + np.arange(nc)] = True
        Ab0, _, _ = _pattern_csc(Ab_mask)
        # placeholder values: nonzero on the whole pattern, P diagonally dominant (PD)
        P_ph = np.full((n, n), 1e-3) + n * np.eye(n)
        P_init = sp.csc_matrix((P_ph[self._P_r, self._P_c], P0.indices, P0.indptr), shape=(n, n))
        A_init = sp.csc_matrix((np.ones(A0.nnz), A0.indices, A0.indptr), shape=A0.shape)
        settings = dict(verbose=False, eps_abs=cfg.osqp_eps_abs, eps_rel=cfg.osqp_eps_rel,
                        max_iter=cfg.osqp_max_iter, polishing=cfg.osqp_polishing,
                        warm_starting=True)
        lo = np.concatenate([np.zeros(nh), -np.ones(nc)])
        up = np.concatenate([np.zeros(nh), np.ones(nc)])
        self._qp = osqp.OSQP()
        self._qp.setup(P_init, np.zeros(n), A_init, lo, up, **settings)
        self._qp_r = osqp.OSQP()
        Ab_init = sp.csc_matrix((np.ones(nc), Ab0.indices, Ab0.indptr), shape=Ab0.shape)
        self._qp_r.setup(P_init.copy(), np.zeros(n), Ab_init, -np.ones(nc), np.ones(nc),
                         **settings)

    # -- state -----------------------------------------------------------------------------
    def reset(self, q0: np.ndarray) -> None:
        """Start from configuration q0 (nq): integrated state (position mode), held values of
        the uncontrolled joints, postural reference s_d = q0's joints; integrals cleared."""
        q0, why = _check_vec('q0', q0, self.nq)
        if q0 is None:
            raise ValueError(why)
        q0 = q0.copy()
        q0[3:7] /= np.linalg.norm(q0[3:7])
        self._q0 = q0
        self._q = q0.copy()                 # state the * quantities are evaluated on
        self.posture.set_reference(q0[7:][self.jidx])
        for task in self.tasks:
            task.reset()
        self._refs: Optional[WbcReferences] = None
        self._ahead: Optional[_Partial] = None
        self._ahead_matched: Optional[_Partial] = None
        self.look_ahead_hits = 0    #: ticks that found their references checked by look_ahead()
        self._measured: Optional[_Measured] = None
        self.measured_hits = 0      #: velocity ticks whose QP prepare_measured() had built
        self._rejected_reason = ''
        self._fallbacks = 0
        self._rejected = 0
        self._solved_once = False
        nu0 = np.zeros(self.n)
        self._out = WbcOutput(valid=False, s_command=q0[7:].copy(), sdot_command=np.zeros(self.nj),
                              nu=nu0, q_desired=q0.copy(), status='not_started', solver_status='',
                              qp_iterations=0, solve_time=0.0, task_residuals={},
                              failed_tasks=(), tracking_errors={}, fallback_count=0,
                              rejected_count=0, reason='')
        self._qp.warm_start(x=np.zeros(self.n), y=np.zeros(self._nh + self.nc))
        self._kkt = np.zeros((self.n + self._nh, self.n + self._nh))
        self._kkt_solves = 0
        # velocity mode: the commands still (partly) in flight after the measured state
        self._sent = collections.deque(maxlen=math.ceil(self.cfg.command_delay_ticks))

    def set_postural_reference(self, s_full: np.ndarray) -> Optional[str]:
        """Postural target s_d (all joints, pinocchio order) of eq. (15)."""
        s, why = _check_vec('s_postural', s_full, self.nj)
        if s is None:
            return why
        self.posture.set_reference(s[self.jidx])
        self._ahead = None
        return None

    def look_ahead(self, refs: WbcReferences) -> Optional[str]:
        """The next tick's work that needs neither its CoM reference nor (velocity mode) its
        measured state, done now, off the control path: the other references are checked
        (refs.p_world_com and v_world_com are not read), and in position mode the kinematics of
        the integrated state that tick evaluates, the rows of every task but the CoM's, the soft
        part of eq. (14) and the bounds (18) are computed. A set_input() with these same, unchanged
        reference objects then checks only the CoM's and the measured state, and advance()
        completes the QP from the rest; the numbers are those of a tick without look-ahead.
        Returns None, or the reason the references are refused (the tick refuses them too)."""
        if self._q0 is None:
            raise RuntimeError('WholeBodyIK.reset(q0) must be called first')
        self._ahead = None
        if not isinstance(refs, WbcReferences):
            return 'references must be a WbcReferences'
        src, clean = {}, {}
        for name in AHEAD_FIELDS:
            x = src[name] = getattr(refs, name)
            a, why = _check_field(name, x)
            if why:
                return 'rejected reference: ' + why
            clean[name] = a
        pre = _Partial(src, clean)
        if self.cfg.mode == 'position':
            self._evaluate(pre, self._q, WbcReferences(p_world_com=_ZERO3, v_world_com=_ZERO3,
                                                       **clean))
        self._ahead = pre
        return None

    def prepare_measured(self, s_full: np.ndarray) -> Optional[str]:
        """Velocity mode: the next tick's QP from its measured joint positions `s_full` (all
        joints, pinocchio order), before its base estimate and CoM reference arrive: the
        kinematics, H, the hard rows and the KKT factorization in the base frame, and the
        bounds (18) (class doc). A tick whose measured state has these same joint positions
        only adds the targets and solves; the numbers are those of a tick without it. Returns
        None, or why nothing was prepared (the tick then judges its own input)."""
        if self._q0 is None:
            raise RuntimeError('WholeBodyIK.reset(q0) must be called first')
        self._measured = None
        if self.cfg.mode != 'velocity':
            return 'prepare_measured is for the velocity mode'
        s, why = _check_vec('s', s_full, self.nj)
        if s is None:
            return why
        ahead = self._ahead
        base_on = ahead is None or ahead.clean['R_world_base'] is not None
        self._measured = self._measure(s.copy(), base_on)
        return None

    def _measure(self, s: np.ndarray, base_on: bool) -> _Measured:
        q_b = np.concatenate([np.zeros(6), [1.0], s])       # the base frame: root_link at I
        K = self.kin.compute(q_b)
        n = self.n
        J = [task.jacobian(K) for task in self.tasks]
        on = [base_on or not isinstance(t, BaseOrientationTask) for t in self.tasks]
        rows = [TaskRows(t.name, t.cols(n), Jt, None, t.weight, {}, False)
                for t, Jt, o in zip(self.tasks, J, on) if o]
        H = soft_hessian(rows, n)                                       # eq. (14)
        J_hard = np.vstack([Jt for t, Jt in zip(self.tasks, J) if t.hard])   # eq. (16)
        Kkt = self._kkt_matrix(H, J_hard, np.zeros_like(self._kkt))
        lu, piv, info = _getrf(Kkt)         # LAPACK's LU (what np.linalg.solve runs, in parts)
        lu = (lu, piv) if info == 0 else None      # info > 0: singular
        lb, ub = self.bounds.bounds(s[self.jidx])                        # eq. (18)
        return _Measured(s, base_on, K, J, H, J_hard, lu, lb, ub)

    def _evaluate_base_frame(self, q: np.ndarray, refs: WbcReferences):
        """Velocity mode: the rows of eq. (14)-(16) in the base frame at the measured state q
        (the prepared _Measured if its joint positions are q's). Returns (rows, R_world_base,
        _Measured, g)."""
        base_on = refs.R_world_base is not None
        m = self._measured
        self._measured = None
        if m is not None and m.base_on == base_on and np.array_equal(m.s, q[7:]):
            self.measured_hits += 1
        else:
            m = self._measure(q[7:].copy(), base_on)
        R = pin.Quaternion(q[3:7]).toRotationMatrix()
        T_world_base = pin.SE3(R, q[:3])
        Kb = m.K
        Kw = TaskJacobians(                           # the world placements; no Jacobian
            p_world_com=q[:3] + R @ Kb.p_world_com, T_world_lsole=T_world_base * Kb.T_world_lsole,
            T_world_rsole=T_world_base * Kb.T_world_rsole, R_world_torso=R @ Kb.R_world_torso,
            J_com=None, J_lsole=None, J_rsole=None, J_torso=None)
        rows, n = [], self.n
        for task, J in zip(self.tasks, m.J):
            t = task.target(Kw, q, refs)
            if t is None:
                continue
            v = (t[0].reshape(-1, 3) @ R).ravel() if task.world_rows else t[0]   # R^T v
            rows.append(TaskRows(task.name, task.cols(n), J, v, task.weight, t[1],
                                 task.residual_reported))
        return rows, R, m, soft_gradient(rows, n)

    def _evaluate(self, pre: _Partial, q: np.ndarray, refs: WbcReferences) -> _Partial:
        pre.q, pre.K = q, self.kin.compute(q)
        pre.rows = [r for r in (task.rows(pre.K, q, refs) for task in self.tasks[1:])
                    if r is not None]
        pre.H, pre.g = assemble_soft(pre.rows, self.n)                     # eq. (14)
        pre.lb, pre.ub = self.bounds.bounds(q[7:][self.jidx])              # eq. (18)
        return pre

    def set_input(self, refs: WbcReferences, q_measured: Optional[np.ndarray] = None
                  ) -> Optional[str]:
        """Give this tick's references (and, in velocity mode, the measured state
        q = [p_world_base, quat_world_base xyzw, s] with the estimated base pose).
        Returns None if accepted, else the reason; nothing is changed on rejection."""
        if self._q0 is None:
            raise RuntimeError('WholeBodyIK.reset(q0) must be called first')
        reason = self._validate(refs, q_measured)
        if reason:
            self._rejected_reason = reason
            return reason
        self._rejected_reason = ''
        self._refs = self._clean
        if q_measured is not None and self.cfg.mode == 'velocity':
            q = self._clean_q
            if self._sent:
                # the command solved now acts command_delay_ticks = m + f later; meanwhile the
                # commands already sent move the robot (the m newest for a whole tick, the one
                # before for f of one): evaluate eq. (19) on the state where it will act (the
                # caller gives the references of that moment too)
                d = self.cfg.command_delay_ticks
                v = sum(min(1.0, d - age) * self.kin.nu_to_v(q, nu)
                        for age, nu in enumerate(reversed(self._sent)))
                q = pin.integrate(self.model, q, v * self.cfg.dt)
            self._q = q
        return None

    def _validate(self, refs, q_measured) -> str:
        if not isinstance(refs, WbcReferences):
            return 'references must be a WbcReferences'
        out = {}
        ahead = self._ahead_matched = self._ahead
        for f in fields(WbcReferences):
            x = getattr(refs, f.name)
            if ahead is not None and f.name in ahead.src:
                if x is ahead.src[f.name]:
                    out[f.name] = ahead.clean[f.name]       # checked by look_ahead()
                    continue
                self._ahead_matched = None
            a, why = _check_field(f.name, x)
            if why:
                return 'rejected reference: ' + why
            out[f.name] = a
        self._clean = WbcReferences(**out)
        self._clean_q = None
        if self.cfg.mode == 'velocity' and q_measured is None:
            return 'rejected joint state: velocity mode needs q_measured'
        if q_measured is not None:
            q, why = _check_vec('q_measured', q_measured, self.nq)
            if q is None:
                return 'rejected joint state: ' + why
            nq = np.linalg.norm(q[3:7])
            if abs(nq - 1.0) > 1e-3:
                return 'rejected joint state: base quaternion norm %.4f' % nq
            q = q.copy()
            q[3:7] /= nq
            self._clean_q = q
        return ''

    # -- one tick ----------------------------------------------------------------------------
    def advance(self) -> None:
        """Solve eq. (19) for the current input; in position mode integrate nu over dt."""
        t_start = time.perf_counter()
        if self._q0 is None:
            raise RuntimeError('WholeBodyIK.reset(q0) must be called first')
        pre = self._ahead_matched          # the look_ahead() set_input() found for this tick
        self._ahead, self._ahead_matched = None, None
        if self._rejected_reason or self._refs is None:
            if self._rejected_reason:
                reason = self._rejected_reason
                self._rejected += 1
                self._rejected_reason = ''   # holds this tick; the next input is judged anew
            else:
                reason = 'no reference yet'
            self._out = WbcOutput(**{**self._out.__dict__, 'status': 'held', 'reason': reason,
                                     'rejected_count': self._rejected,
                                     'solve_time': time.perf_counter() - t_start})
            return
        cfg, refs, q = self.cfg, self._refs, self._q
        if pre is not None:
            self.look_ahead_hits += 1
        R_base = None                  # velocity mode: the QP is in the base frame (class doc)
        if cfg.mode == 'velocity':
            rows, R_base, m, g = self._evaluate_base_frame(q, refs)
            H, J_hard, lb, ub = m.H, m.J_hard, m.lb, m.ub
            b_hard = np.concatenate([r.v_des for r in rows if r.hard])
            x, lam = self._equality_solution(
                None if m.lu is None else _getrs(*m.lu, np.concatenate([-g, b_hard]))[0],
                J_hard, b_hard, lb, ub)
        else:
            if pre is None or pre.K is None or pre.q is not q:
                pre = self._evaluate(_Partial({}, {}), q, refs)
            rows = [self.tasks[0].rows(pre.K, q, refs)] + pre.rows      # the CoM task is tasks[0]
            H, g, lb, ub = pre.H, pre.g, pre.lb, pre.ub                  # eq. (14), (18)
            J_hard, b_hard = assemble_hard(rows, self.n)                 # eq. (16)
            x, lam = self._solve_equality_qp(H, g, J_hard, b_hard, lb, ub)
        n = self.n
        qp = self._qp
        status, reason = 'solved', ''
        if x is not None:
            # the bounds are inactive: this is the QP's exact optimum (no OSQP call); keep OSQP
            # warm for the ticks where a bound becomes active
            iters, solver_status, ok = 0, 'solved (equality KKT)', True
            self._kkt_solves += 1
            qp.warm_start(x=x, y=np.concatenate([lam, np.zeros(self.nc)]))
        else:
            # the bounded QP (only assembled for OSQP when the exact path does not apply)
            self._A[:self._nh] = J_hard
            lo = np.concatenate([b_hard, lb])
            up = np.concatenate([b_hard, ub])
            qp.update(Px=H[self._P_r, self._P_c], Ax=self._A[self._A_r, self._A_c], q=g,
                      l=lo, u=up)
            res = qp.solve(raise_error=False)
            iters = int(res.info.iter)
            solver_status = str(res.info.status)
            x = res.x
            ok = (x is not None and np.isfinite(x).all()
                  and (res.info.status_val == osqp.SolverStatus.OSQP_SOLVED
                       or (res.info.status_val == osqp.SolverStatus.OSQP_SOLVED_INACCURATE
                           and np.max(np.abs(J_hard @ x - b_hard)) <= cfg.residual_tolerance)))
        if not ok:
            # relaxed QP: hard tasks as heavily weighted soft tasks, only bounds kept
            w = cfg.relaxed_hard_weight
            Hr = H + w * (J_hard.T @ J_hard)
            gr = g - w * (J_hard.T @ b_hard)
            self._qp_r.update(Px=Hr[self._P_r, self._P_c], q=gr, l=lb, u=ub)
            rr = self._qp_r.solve(raise_error=False)
            iters += int(rr.info.iter)
            xr = rr.x
            self._fallbacks += 1
            if xr is not None and np.isfinite(xr).all():
                x = xr
                status = 'relaxed'
            else:
                x = np.zeros(n)
                status = 'held'
            qp.warm_start(x=x, y=np.zeros(self._nh + self.nc))
        x = x.copy()
        x[6:] = np.clip(x[6:], lb, ub)        # bounded command, also within OSQP tolerance
        if R_base is None:
            x[:6] = np.clip(x[:6], -1e3, 1e3)
        residuals = {r.name: r.residual(x) for r in rows if r.residual_reported}
        failed = tuple(sorted((r.name for r in rows
                               if r.hard and residuals[r.name] > cfg.residual_tolerance),
                              key=lambda t: -residuals[t]))
        if status != 'solved':
            if failed:
                reason = 'hard task(s) %s could not be met (residual %s); OSQP status %r' % (
                    ', '.join(failed), ', '.join('%.3g' % residuals[t] for t in failed),
                    solver_status)
            else:
                reason = 'OSQP status %r; relaxed solve meets all hard tasks' % solver_status
            if status == 'held':
                reason += '; relaxed solve failed too (%s): zero velocity' % rr.info.status
        # ---- commit ---------------------------------------------------------------------
        for task in self.tasks:
            task.commit()
        if R_base is not None:
            # base frame -> the mixed representation; pinocchio's free-flyer velocity is the
            # base-frame twist itself
            v = np.zeros(self.nv)
            v[self.kin.cols] = x
            x[0:3] = R_base @ x[0:3]
            x[3:6] = R_base @ x[3:6]
            if np.abs(x[:6]).max() > 1e3:
                x[:6] = np.clip(x[:6], -1e3, 1e3)
                v = self.kin.nu_to_v(q, x)
        else:
            v = self.kin.nu_to_v(q, x)
        sdot_full = np.zeros(self.nj)
        sdot_full[self.jidx] = x[6:]
        q_next = pin.integrate(self.model, q, v * cfg.dt)
        if cfg.mode == 'position':
            self._q = q_next
            s_cmd = q_next[7:].copy()
        else:
            s_cmd = q_next[7:].copy()           # convenience: measured + dt * command
            if self._sent.maxlen:
                self._sent.append(x.copy())
        errors = {}
        for r in rows:
            errors.update(r.errors)
        self._out = WbcOutput(valid=True, s_command=s_cmd, sdot_command=sdot_full, nu=x,
                              q_desired=q_next if cfg.mode == 'position' else q.copy(),
                              status=status, solver_status=solver_status, qp_iterations=iters,
                              solve_time=time.perf_counter() - t_start, task_residuals=residuals,
                              failed_tasks=failed, tracking_errors=errors,
                              fallback_count=self._fallbacks, rejected_count=self._rejected,
                              reason=reason)

    def _solve_equality_qp(self, H, g, J_hard, b_hard, lb, ub):
        """Exact solution of eq. (19) when no joint bound of eq. (18) is active.

        Without the bounds, eq. (19) is an equality-constrained QP (H > 0 by the posture and
        base regularization terms): its KKT system [[H, J^T], [J, 0]] [nu; lambda] = [-g; b]
        has one solution when the hard-task Jacobian J has full row rank. If that nu satisfies
        the bounds, it is the optimum of the bounded QP too (the bounded feasible set is a subset
        and contains it). Returns (nu, lambda), or (None, None) when a bound is violated or the
        system is singular or ill-conditioned (the caller then solves the bounded QP with OSQP).
        """
        K = self._kkt_matrix(H, J_hard, self._kkt)
        rhs = np.concatenate([-g, b_hard])
        try:
            sol = np.linalg.solve(K, rhs)
        except np.linalg.LinAlgError:
            return None, None
        return self._equality_solution(sol, J_hard, b_hard, lb, ub)

    def _kkt_matrix(self, H, J_hard, K):
        """[[H, J^T], [J, 0]] of eq. (19)'s equality part, written into K (its zero block kept)."""
        n = self.n
        K[:n, :n] = H
        K[:n, n:] = J_hard.T
        K[n:, :n] = J_hard
        return K

    def _equality_solution(self, sol, J_hard, b_hard, lb, ub):
        """(nu, lambda) of a KKT solution `sol` if it is trusted and within the bounds, else
        (None, None) (also for sol None: a singular system)."""
        n = self.n
        if sol is None or not np.isfinite(sol).all():
            return None, None
        x = sol[:n]
        # a near-singular J gives a solution that misses its own equations: not trusted
        if np.max(np.abs(J_hard @ x - b_hard)) > 1e-9 * (1.0 + np.max(np.abs(b_hard))):
            return None, None
        s = x[6:]
        if np.any(s < lb) or np.any(s > ub):
            return None, None
        return x, sol[n:]

    @property
    def equality_solves(self) -> int:
        """Ticks solved exactly by the equality-constrained KKT system (bounds inactive)."""
        return self._kkt_solves

    def output(self) -> WbcOutput:
        return self._out

    # -- helpers -----------------------------------------------------------------------------
    @property
    def q(self) -> np.ndarray:
        """State the next tick's * quantities are evaluated on (integrated or measured)."""
        return self._q.copy()

    def task_jacobians(self, q: np.ndarray) -> TaskJacobians:
        """Task quantities + Jacobians (mixed representation) at q (for tests/diagnostics)."""
        return self.kin.compute(q)
