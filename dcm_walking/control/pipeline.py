"""One tick of the simplified-model control layer (paper Fig. 2, middle block), ROS-free:

    sensors -> StateEstimator (base, CoM, DCM xi, ZMP)
            -> DCM law: instantaneous eq. (7) | predictive eq. (12)  -> r_zmp_ref
            -> ZMP-CoM eq. (13) with the gain schedule              -> x*, xdot* (for the IK)

References come from the planner as a DcmReference window (samples every dt from t0). When no
reference covers the current time (none received, or the window ended more than
reference_timeout ago), a safe standing reference is used: the DCM and CoM go to the middle of
the current support polygon with zero velocity, and the output says `stale_reference`.
Invalid sensor data (NaN/inf, wrong sizes) is rejected: the last valid estimate is kept, the
controllers run on it, and `reason` tells the node what to warn about.
"""
from __future__ import annotations

import dataclasses

import time
from dataclasses import dataclass, field
from typing import Dict, Optional

import numpy as np

from dcm_walking.control.dcm_instantaneous import (DcmInstantaneousConfig,
                                                    DcmInstantaneousController)
from dcm_walking.control.dcm_mpc import DcmMpcConfig, DcmMpcController
from dcm_walking.control.knots import KnotSampler
from dcm_walking.control.lipm import lipm_omega
from dcm_walking.control.polygon import centroid, support_polygon
from dcm_walking.control.zmp_com import StableDcmModel, ZmpComConfig, ZmpComController, planned_speed
from dcm_walking.estimation.reanchor import planar_transform, reanchor
from dcm_walking.estimation.state_estimator import (EstimatorInput, StateEstimate,
                                                     StateEstimator, StateEstimatorConfig)
from dcm_walking.estimation.zmp import ZmpValidity
from dcm_walking.robot import icub

DCM_CONTROLLERS = ('instantaneous', 'predictive')
COM_REFERENCE_SOURCES = ('planner', 'stable_dcm_model')


FEEDBACK_FRAMES = ('odometry', 'plan_stance_foot')


@dataclass(frozen=True)
class PipelineConfig:
    """Suggested: dt 0.01, com_height 0.53, gravity 9.81, dcm_controller 'instantaneous'
    (or 'predictive'), com_reference_source 'planner', support_margin 0.01,
    reference_timeout 0.1, walking_dcm_velocity_threshold 0.001 (walking-controllers' value).
    Sub-configs must agree on dt, com_height and gravity."""
    dt: float
    com_height: float
    gravity: float
    dcm_controller: str                       #: 'instantaneous' | 'predictive'
    instantaneous: DcmInstantaneousConfig
    mpc: DcmMpcConfig
    zmp_com: ZmpComConfig
    estimator: StateEstimatorConfig
    com_reference_source: str                 #: 'planner' | 'stable_dcm_model'
    support_margin: float                     #: foot rectangle shrink for ZMP constraints [m]
    reference_timeout: float                  #: hold the last sample this long past the window
    walking_dcm_velocity_threshold: float     #: walking gains if |xidot_ref| > this [m/s]
    feedback_frame: str                       #: 'odometry' | 'plan_stance_foot' (estimation/reanchor.py)

    def __post_init__(self):
        if self.feedback_frame not in FEEDBACK_FRAMES:
            raise ValueError('feedback_frame must be one of %s, got %r'
                             % (FEEDBACK_FRAMES, self.feedback_frame))
        if self.dcm_controller not in DCM_CONTROLLERS:
            raise ValueError('dcm_controller must be one of %s, got %r'
                             % (DCM_CONTROLLERS, self.dcm_controller))
        if self.com_reference_source not in COM_REFERENCE_SOURCES:
            raise ValueError('com_reference_source must be one of %s, got %r'
                             % (COM_REFERENCE_SOURCES, self.com_reference_source))
        lipm_omega(self.com_height, self.gravity)
        if not (np.isfinite(self.dt) and self.dt > 0):
            raise ValueError('dt must be > 0, got %r' % (self.dt,))
        for sub in ('instantaneous', 'mpc', 'zmp_com', 'estimator'):
            c = getattr(self, sub)
            for f in ('dt', 'com_height', 'gravity'):
                if abs(getattr(c, f) - getattr(self, f)) > 1e-12:
                    raise ValueError('%s.%s (%r) differs from %s (%r)'
                                     % (sub, f, getattr(c, f), f, getattr(self, f)))
        stride = self.mpc.knot_dt / self.dt
        if abs(stride - round(stride)) > 1e-6 or round(stride) < 1:
            raise ValueError('mpc.knot_dt (%g) must be an integer multiple of dt (%g)'
                             % (self.mpc.knot_dt, self.dt))
        if not (np.isfinite(self.support_margin) and 0 <= self.support_margin < icub.FOOT_Y_HALF):
            raise ValueError('support_margin must be in [0, %g), got %r'
                             % (icub.FOOT_Y_HALF, self.support_margin))
        if not (np.isfinite(self.reference_timeout) and self.reference_timeout >= 0):
            raise ValueError('reference_timeout must be >= 0, got %r' % (self.reference_timeout,))
        if not (np.isfinite(self.walking_dcm_velocity_threshold)
                and self.walking_dcm_velocity_threshold > 0):
            raise ValueError('walking_dcm_velocity_threshold must be > 0, got %r'
                             % (self.walking_dcm_velocity_threshold,))


@dataclass
class DcmReference:
    """Planner output sampled every dt from t0 (world frame, planar). M samples.

    pose_world_lsole / pose_world_rsole are the planar poses (x, y, yaw) of the sole frames; the contact
    flags say which feet are planned on the ground (both: double support)."""
    t0: float
    dt: float
    xi: np.ndarray                #: (M, 2) DCM
    xi_dot: np.ndarray            #: (M, 2)
    com: np.ndarray               #: (M, 2) CoM (eq. (13) x_ref when com_reference_source=planner)
    com_dot: np.ndarray           #: (M, 2)
    left_contact: np.ndarray      #: (M,) bool
    right_contact: np.ndarray     #: (M,) bool
    pose_world_lsole: np.ndarray         #: (M, 3)
    pose_world_rsole: np.ndarray        #: (M, 3)

    def validate(self) -> str:
        M = len(self.xi)
        if M < 1:
            return 'reference has no samples'
        if not (np.isfinite(self.t0) and np.isfinite(self.dt) and self.dt > 0):
            return 'reference t0/dt invalid'
        for name, shape in (('xi', (M, 2)), ('xi_dot', (M, 2)), ('com', (M, 2)),
                            ('com_dot', (M, 2)), ('pose_world_lsole', (M, 3)), ('pose_world_rsole', (M, 3)),
                            ('left_contact', (M,)), ('right_contact', (M,))):
            a = np.asarray(getattr(self, name))
            if a.shape != shape:
                return 'reference %s has shape %s, expected %s' % (name, a.shape, shape)
            if a.dtype.kind == 'f' and not np.isfinite(a).all():
                return 'reference %s is not finite' % name
        if not np.all(np.asarray(self.left_contact) | np.asarray(self.right_contact)):
            return 'reference has samples with no foot in contact'
        return ''


@dataclass
class PipelineOutput:
    t: float
    input_valid: bool                 #: this tick's sensor input was accepted
    reason: str                       #: why it was not ('' if accepted)
    stale_reference: bool             #: the safe standing reference is in use
    estimate: StateEstimate           #: the estimate the controllers used
    zmp_feedback_used: bool           #: the measured ZMP entered eq. (13) (validity ok)
    xi_ref: np.ndarray                #: DCM reference used now (2)
    xi_dot_ref: np.ndarray
    r_zmp_ref: np.ndarray             #: DCM controller output (desired ZMP) (2)
    com_ref: np.ndarray               #: x_ref, xdot_ref of eq. (13)
    com_dot_ref: np.ndarray
    com_star: np.ndarray              #: x* (2), the IK's CoM target (z: com_height)
    com_dot_star: np.ndarray          #: xdot* (2)
    walking: bool                     #: gain set targeted by the schedule
    gain_blend: float
    k_zmp: np.ndarray
    k_com: np.ndarray
    mpc_status: str                   #: '' for the instantaneous law
    mpc_fallback_used: bool
    mpc_fallback_count: int
    mpc_infeasible_count: int         #: ticks OSQP called infeasible (false: the QP is softened)
    mpc_slack_count: int              #: solved ticks with an active ZMP-constraint slack
    mpc_slack_max: float              #: this tick's largest slack [m]
    mpc_iterations: int               #: 0 when solved by the equality KKT map (dcm_mpc.py)
    mpc_equality_solves: int          #: ticks solved without OSQP (no ZMP constraint active)
    rejected_inputs: int              #: total rejected sensor ticks
    timing: Dict[str, float] = field(default_factory=dict)  #: stage -> seconds (perf_counter)


class DcmControllerPipeline:
    """estimation + DCM law + ZMP-CoM for one tick.

    reset_from_base(...) / reset_on_ground(...) once; then per tick set_reference(ref) whenever
    the planner publishes, set_input(t, EstimatorInput), advance(), output().
    A reference whose t0 is in the future is kept pending until t >= t0.
    advance() returns False (and output() raises) only while no sensor input has ever been
    accepted; last_reason then says why.
    """

    def __init__(self, config: PipelineConfig, robot: icub.IcubModel):
        self.config = config
        self.robot = robot
        self.omega = lipm_omega(config.com_height, config.gravity)
        self.estimator = StateEstimator(config.estimator, robot)
        self.inst = DcmInstantaneousController(config.instantaneous)
        self.mpc = (DcmMpcController(config.mpc, config.instantaneous)
                    if config.dcm_controller == 'predictive' else None)
        self.zmp_com = ZmpComController(config.zmp_com)
        self.stable_dcm = StableDcmModel(self.omega, config.dt)
        self.knots = KnotSampler(config.mpc.n_knots, config.mpc.max_polygon_edges,
                                 int(round(config.mpc.knot_dt / config.dt)), config.support_margin)
        self._ref: Optional[DcmReference] = None
        self._pending: Optional[DcmReference] = None
        self._standing = None
        self._initialized = False
        self._inp = None
        self._out = None
        self._look_ahead = None
        self.last_reason = ''   #: reason of the last rejected sensor input ('' if accepted)

    # -- initialization ---------------------------------------------------------------------
    def reset_from_base(self, s, T_world_base, stance: str) -> None:
        self.estimator.reset_from_base(s, T_world_base, stance)
        self._reset_controllers()

    def reset_on_ground(self, s, stance: str, p_world_mid=(0.0, 0.0), yaw: float = 0.0) -> None:
        self.estimator.reset_on_ground(s, stance, p_world_mid, yaw)
        self._reset_controllers()

    def set_instantaneous_config(self, config: DcmInstantaneousConfig) -> None:
        """New eq. (7) gains at run time (the law itself, and the MPC's fallback); validated as
        the file's (Kp > I, Ki > 0). Raises ValueError and changes nothing when refused."""
        self.config = dataclasses.replace(self.config, instantaneous=config)   # __post_init__ checks
        self.inst.set_config(config)
        if self.mpc is not None:
            self.mpc.fallback.set_config(config)

    def _reset_controllers(self) -> None:
        self.inst.reset()
        self._initialized = False   # controllers start from the first estimate
        self._standing = None
        self._out = None
        self._A = None              # estimate -> plan transform (feedback_frame plan_stance_foot)
        self._A_switches = None     # the estimator's stance_switches when _A was computed
        self._look_ahead = None     # (reference, index, knots) sampled ahead by look_ahead()

    # -- inputs -----------------------------------------------------------------------------
    def set_reference(self, ref: DcmReference) -> str:
        """'' if accepted, else the reason (the previous reference stays in use)."""
        reason = ref.validate()
        if reason:
            return reason
        ref = DcmReference(
            t0=float(ref.t0), dt=float(ref.dt), xi=np.asarray(ref.xi, float),
            xi_dot=np.asarray(ref.xi_dot, float), com=np.asarray(ref.com, float),
            com_dot=np.asarray(ref.com_dot, float),
            left_contact=np.asarray(ref.left_contact, bool),
            right_contact=np.asarray(ref.right_contact, bool),
            pose_world_lsole=np.asarray(ref.pose_world_lsole, float),
            pose_world_rsole=np.asarray(ref.pose_world_rsole, float))
        if abs(ref.dt - self.config.dt) > 1e-9:
            return 'reference dt %g differs from the control dt %g' % (ref.dt, self.config.dt)
        self._pending = ref
        return ''

    def set_input(self, t: float, inp: EstimatorInput) -> None:
        self._inp = (float(t), inp)

    # -- helpers ----------------------------------------------------------------------------
    def _current_reference(self, t: float, consume: bool = True):
        """(reference, index of t) or (None, None) if stale. consume: a pending reference that
        covers t becomes the current one (else it is only looked at)."""
        dt = self.config.dt
        ref = self._ref
        if self._pending is not None and t >= self._pending.t0 - 0.5 * dt:
            ref = self._pending
            if consume:
                self._ref, self._pending = self._pending, None
        if ref is None:
            return None, None
        M = len(ref.xi)
        k = int(np.floor((t - ref.t0) / dt + 0.5))
        if k < 0:
            return None, None
        if k > M - 1:
            if t - (ref.t0 + (M - 1) * dt) > self.config.reference_timeout + 1e-9:
                return None, None
            k = M - 1
        return ref, k

    def look_ahead(self, t_next: float) -> Optional[float]:
        """The part of the tick at t_next that needs no measurement, done ahead of it (after the
        previous tick's command is out, or when a new reference arrives), so that it leaves the
        control path: the MPC's knots (control/knots.py) and their QP data
        (DcmMpcController.preload, where a changed ZMP constraint matrix is factorized).
        advance() at t_next uses it if the reference is still the one looked at; the output is
        the same either way. Returns its duration [s], or None when there is nothing to do
        (eq. (7), no tick solved yet, or no reference covering t_next)."""
        if self.mpc is None or not self._initialized:
            return None
        t0 = time.perf_counter()
        ref, k = self._current_reference(float(t_next), consume=False)
        if ref is None:
            return None
        if self._looked_at(ref, k) is not None:
            return None                         # already done for this reference
        knots = self.knots.sample(ref, k)
        if not self.mpc.preload(*knots):
            return None
        self._look_ahead = (ref, k, knots)
        return time.perf_counter() - t0

    def _looked_at(self, ref, k):
        """The knots look_ahead() sampled and preloaded for (ref, k), else None."""
        la = self._look_ahead
        return la[2] if la is not None and la[0] is ref and la[1] == k else None

    def knot_constraints(self, ref: DcmReference, k: int):
        """The MPC's knot inputs at reference index k (control/knots.py)."""
        return self.knots.sample(ref, k)

    def _measured_support(self, est: StateEstimate):
        z = est.zmp
        lc, rc = z.contact_left, z.contact_right
        if not (lc or rc):
            lc = rc = True
        Tl, Tr = est.T_world_lsole, est.T_world_rsole
        lp = (Tl.translation[0], Tl.translation[1],
              np.arctan2(Tl.rotation[1, 0], Tl.rotation[0, 0]))
        rp = (Tr.translation[0], Tr.translation[1],
              np.arctan2(Tr.rotation[1, 0], Tr.rotation[0, 0]))
        return lp, rp, lc, rc

    # -- tick -------------------------------------------------------------------------------
    def advance(self) -> bool:
        if self._inp is None:
            raise RuntimeError('DcmControllerPipeline.advance() before set_input()')
        t, inp = self._inp
        c = self.config
        timing = {}
        t_start = time.perf_counter()
        reason = self.estimator.update(inp)
        self.last_reason = reason
        if not self.estimator.has_estimate:
            # nothing to fall back on yet: no output this tick (advance() returns False)
            self._out = None
            return False
        est = self.estimator.output()
        t_est = time.perf_counter()
        timing['estimation'] = t_est - t_start
        x = est.p_world_com[:2]
        xi = est.xi
        zmp_ok = est.zmp.validity == ZmpValidity.OK
        if not self._initialized:
            self.zmp_com.reset(x, walking=False)
            self.stable_dcm.reset(x)
            if self.mpc is not None:
                self.mpc.reset(est.zmp.p_world_zmp if zmp_ok else xi)
            self._initialized = True

        # references
        ref, k = self._current_reference(t)
        stale = ref is None
        if c.feedback_frame == 'plan_stance_foot':
            est = self._reanchored(est, ref, k)
            x, xi = est.p_world_com[:2], est.xi
        if stale:
            if self._standing is None:
                lp, rp, lc, rc = self._measured_support(est)
                poly = support_polygon(lp, rp, lc, rc, c.support_margin)
                self._standing = (centroid(poly), poly)
            xi_ref = self._standing[0].copy()
            xi_dot_ref = np.zeros(2)
            com_planned, com_dot_planned = xi_ref.copy(), np.zeros(2)
            polygon_now = self._standing[1]
        else:
            self._standing = None
            xi_ref = np.asarray(ref.xi[k], float)
            xi_dot_ref = np.asarray(ref.xi_dot[k], float)
            com_planned = np.asarray(ref.com[k], float)
            com_dot_planned = np.asarray(ref.com_dot[k], float)
            polygon_now = None
            if c.instantaneous.saturate_zmp:
                polygon_now = support_polygon(ref.pose_world_lsole[k], ref.pose_world_rsole[k],
                                              bool(ref.left_contact[k]),
                                              bool(ref.right_contact[k]), c.support_margin)

        # DCM law
        t0 = time.perf_counter()
        c0 = time.thread_time()
        mpc_status, fb_used, fb_count, iters = '', False, 0, 0
        infeasible, slack_count, slack_max, eq_solves = 0, 0, 0.0, 0
        if self.mpc is None:
            self.inst.set_input(xi, xi_ref, xi_dot_ref, polygon_now)
            self.inst.advance()
            r_zmp_ref = self.inst.output().r_zmp_ref
        else:
            ahead = None if stale else self._looked_at(ref, k)
            if stale:
                xi_knots, A, b = self.knots.constant(xi_ref, polygon_now)
            elif ahead is not None:
                xi_knots, A, b = ahead          # sampled (and preloaded) by look_ahead()
            else:
                xi_knots, A, b = self.knots.sample(ref, k)
            self._look_ahead = None
            timing['mpc_assembly'] = time.perf_counter() - t0
            self.mpc.set_input(xi, xi_knots, xi_dot_ref, A, b)
            self.mpc.advance()
            mo = self.mpc.output()
            r_zmp_ref = mo.r_zmp_ref
            mpc_status, fb_used, fb_count, iters = (mo.status, mo.fallback_used,
                                                    mo.fallback_count, mo.iterations)
            infeasible, slack_count, slack_max, eq_solves = (mo.infeasible_count, mo.slack_count,
                                                             mo.slack_max, mo.equality_solves)
        t1 = time.perf_counter()
        timing['dcm_controller'] = t1 - t0
        timing['dcm_controller_cpu'] = time.thread_time() - c0   # without the time other processes held the core

        # CoM reference and ZMP-CoM law
        if c.com_reference_source == 'stable_dcm_model':
            self.stable_dcm.set_input(xi_ref)
            self.stable_dcm.advance()
            com_ref, com_dot_ref = self.stable_dcm.output()
        else:
            com_ref, com_dot_ref = com_planned, com_dot_planned
        walking = (not stale and float(np.linalg.norm(xi_dot_ref))
                   > c.walking_dcm_velocity_threshold)
        if not stale:
            self.zmp_com.set_planned_speed(planned_speed(ref.xi, k, ref.dt, c.zmp_com.k_zmp_speed_window))
        self.zmp_com.set_phase(walking)
        r_meas = est.zmp.p_world_zmp if zmp_ok else r_zmp_ref
        self.zmp_com.set_input(r_zmp_ref, r_meas, com_ref, com_dot_ref, x)
        self.zmp_com.advance()
        zo = self.zmp_com.output()
        t2 = time.perf_counter()
        timing['zmp_com'] = t2 - t1
        timing['total'] = t2 - t_start
        self._out = PipelineOutput(
            t=t, input_valid=not reason, reason=reason, stale_reference=stale, estimate=est,
            zmp_feedback_used=zmp_ok, xi_ref=xi_ref, xi_dot_ref=xi_dot_ref,
            r_zmp_ref=np.asarray(r_zmp_ref, float).copy(), com_ref=np.asarray(com_ref).copy(),
            com_dot_ref=np.asarray(com_dot_ref).copy(), com_star=zo.x_star,
            com_dot_star=zo.xdot_star, walking=zo.walking, gain_blend=zo.blend, k_zmp=zo.k_zmp,
            k_com=zo.k_com, mpc_status=mpc_status, mpc_fallback_used=fb_used,
            mpc_fallback_count=fb_count, mpc_iterations=iters, mpc_equality_solves=eq_solves,
            mpc_infeasible_count=infeasible, mpc_slack_count=slack_count, mpc_slack_max=slack_max,
            rejected_inputs=self.estimator.rejected_count, timing=timing)
        return True

    def _reanchored(self, est, ref, k):
        """est in the planner's frame at the stance foot (estimation/reanchor.py). A is
        updated while the plan has the estimator's stance foot on the ground, else held."""
        # both soles are fixed during a stance: A is computed once per stance (the first tick the
        # plan also has that foot on the ground) and reused until the next contact switch
        switches = est.base.stance_switches
        if ref is not None and self._A_switches != switches:
            left = est.base.stance == 'left'
            if bool(ref.left_contact[k] if left else ref.right_contact[k]):
                plan = ref.pose_world_lsole[k] if left else ref.pose_world_rsole[k]
                self._A = planar_transform(est.base.T_world_stance, plan)
                self._A_switches = switches
        if self._A is None:
            return est
        return reanchor(est, self._A)

    def output(self) -> PipelineOutput:
        if self._out is None:
            raise RuntimeError('DcmControllerPipeline.output() before advance()')
        return self._out
