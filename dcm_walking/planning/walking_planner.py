"""Trajectory optimization layer (Sec. III-A): footsteps + DCM/CoM/ZMP + feet + torso references,
with online replanning.

Life cycle (BLF Advanceable-like)::

    planner = WalkingPlanner(PlannerConfig.from_dict(params))
    planner.initialize(InitialState(...))       # standing, DCM at mid feet
    planner.set_goal(forward=0.2, yaw_rate=0.0, lateral=0.0, t_apply=t)   # queued until t
    every tick: planner.advance(t); ref = planner.sample(t, 300, 0.01)

Merging: a goal due at time t is merged at the next merge point t_m >= t: the next impact
(start of a double support) of the current plan, or t itself when no step is under way (initial
double support of a start from standing, final double support, standing). Everything before t_m (footsteps, timing, DCM,
CoM, feet) is unchanged; from t_m a new fragment starts with a DS cubic from the old DCM state
(xi, xi_dot) at t_m to the new eq. (6) exponential, so the DCM is C1 and the ZMP continuous.
The CoM restarts from the old CoM at t_m (C1 as well since xdot = -omega (x - xi)).

Horizon: every fragment ends with a closing step and a final DS back to standing (eq. (5)
needs a final ZMP). While the goal is non-zero, ``advance(t)`` re-merges (with the same goal)
whenever the walking part (up to the closing step lift-off) does not cover t + horizon, so
the robot walks continuously; a zero goal keeps the closing step and the robot stops.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Optional, Tuple

import numpy as np

from .config import PlannerConfig
from .dcm import KIND_DS, KIND_SS, DcmStep, PiecewiseDcm, hermite_cubic
from .footsteps import (Footstep, GoalFn, PoseGoal, UnicycleFootstepPlanner, UnicycleState,
                        VelocityGoal, other_side)
from .geometry import wrap_angle
from .step_adjustment import StepAdjustmentConfig, landing_and_cut
from .swing import FootTrajectory

__all__ = ["SolePose", "InitialState", "PlanSample", "PlanState", "WalkingPlanner"]


@dataclass(frozen=True)
class SolePose:
    """Sole frame pose in the world: position and yaw (flat ground)."""

    x: float
    y: float
    z: float
    yaw: float

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError(f"SolePose.{f.name} must be a finite number, got {v!r}")


@dataclass(frozen=True)
class InitialState:
    """Standing start: both soles on the ground, measured CoM (only x, y are used)."""

    t0: float
    T_world_lsole: SolePose
    T_world_rsole: SolePose
    p_world_com: tuple  # (x, y) or (x, y, z)

    def __post_init__(self) -> None:
        if not isinstance(self.t0, (int, float)) or not math.isfinite(self.t0):
            raise ValueError("InitialState.t0 must be a finite number")
        for n in ("T_world_lsole", "T_world_rsole"):
            if not isinstance(getattr(self, n), SolePose):
                raise ValueError(f"InitialState.{n} must be a SolePose")
        c = np.asarray(self.p_world_com, float).ravel()
        if c.size not in (2, 3) or not np.isfinite(c).all():
            raise ValueError("InitialState.p_world_com must be 2 or 3 finite numbers")


@dataclass
class PlanSample:
    """References at times t (n,), world (odom) frame. Arrays are (n, 3) unless noted.

    xi_ref / p_world_com: z = ground + CoM height; p_world_zmp: z = ground.
    quat_world_torso is (n, 4) in scipy/ROS order (x, y, z, w) of R = Rz(yaw) Ry(pitch).
    """

    t: np.ndarray
    xi_ref: np.ndarray
    xi_dot_ref: np.ndarray
    p_world_com: np.ndarray
    v_world_com: np.ndarray
    a_world_com: np.ndarray
    p_world_zmp: np.ndarray
    p_world_lsole: np.ndarray
    yaw_world_lsole: np.ndarray  # (n,)
    v_world_lsole: np.ndarray
    yaw_rate_world_lsole: np.ndarray  # (n,)
    p_world_rsole: np.ndarray
    yaw_world_rsole: np.ndarray  # (n,)
    v_world_rsole: np.ndarray
    yaw_rate_world_rsole: np.ndarray  # (n,)
    quat_world_torso: np.ndarray  # (n, 4) xyzw
    yaw_world_torso: np.ndarray  # (n,)
    yaw_rate_world_torso: np.ndarray  # (n,)
    contact_left: np.ndarray  # (n,) bool
    contact_right: np.ndarray  # (n,) bool

    def at(self, k: int) -> "PlanState":
        return PlanState(**{f.name: getattr(self, f.name)[k] for f in fields(self)})

    def __len__(self) -> int:
        return len(self.t)


@dataclass
class PlanState:
    """PlanSample at a single time (same fields, one dimension less)."""

    t: float
    xi_ref: np.ndarray
    xi_dot_ref: np.ndarray
    p_world_com: np.ndarray
    v_world_com: np.ndarray
    a_world_com: np.ndarray
    p_world_zmp: np.ndarray
    p_world_lsole: np.ndarray
    yaw_world_lsole: float
    v_world_lsole: np.ndarray
    yaw_rate_world_lsole: float
    p_world_rsole: np.ndarray
    yaw_world_rsole: float
    v_world_rsole: np.ndarray
    yaw_rate_world_rsole: float
    quat_world_torso: np.ndarray
    yaw_world_torso: float
    yaw_rate_world_torso: float
    contact_left: bool
    contact_right: bool


class WalkingPlanner:
    """Unicycle footsteps + DCM (eq. (4)-(6) + DS cubic) + CoM/ZMP + feet/torso references."""

    def __init__(self, config: PlannerConfig) -> None:
        if not isinstance(config, PlannerConfig):
            raise ValueError("WalkingPlanner: config must be a PlannerConfig")
        self.config = config
        self.omega = config.dcm.omega
        self.footstep_planner = UnicycleFootstepPlanner(config.foot, config.footsteps)
        self._initialized = False

    # ---- setup -------------------------------------------------------------------------
    def initialize(self, state: InitialState) -> None:
        """Standing start at ``state.t0``: DCM = ZMP = mid feet, zero velocity."""
        if not isinstance(state, InitialState):
            raise ValueError("WalkingPlanner.initialize: expected an InitialState")
        lz, rz = state.T_world_lsole.z, state.T_world_rsole.z
        if abs(lz - rz) > 1e-3:
            raise ValueError("InitialState: soles not at the same height (flat ground assumed): "
                             f"T_world_lsole.z={lz}, T_world_rsole.z={rz}")
        self._ground_z = 0.5 * (lz + rz)
        self._t0 = float(state.t0)
        self._t_now = self._t0
        ls, rs = state.T_world_lsole, state.T_world_rsole
        self._footprints: list[Footstep] = [
            Footstep("left", self._t0, None, math.nan, ls.x, ls.y, self._ground_z, ls.yaw),
            Footstep("right", self._t0, None, math.nan, rs.x, rs.y, self._ground_z, rs.yaw),
        ]
        self._closing_impacts: set[float] = set()
        self._start_windows: list[tuple[float, float]] = []  # initial DS of starts from standing
        r_mid = self._mid_zmp({"left": (ls.x, ls.y, ls.yaw), "right": (rs.x, rs.y, rs.yaw)})
        com = np.asarray(state.p_world_com, float).ravel()[:2]
        self._dcm = PiecewiseDcm(self.omega)
        zero = np.zeros(2)
        self._dcm.splice(self._t0, [(0, self._t0, np.stack([r_mid, zero, zero, zero]), zero, self._t0)],
                         com, [])
        self._fragment = 0
        self._t_walk_cover = -math.inf  # walking (non-stopping) references valid up to here
        self._t_standing = self._t0  # standing (for good) from this time
        self._stopped = True  # current plan ends because the goal is zero / reached
        self._goal_fn: Optional[GoalFn] = None
        self._goal_key: tuple = ("velocity", VelocityGoal(forward=0.0, yaw_rate=0.0, lateral=0.0))
        self._pending: list[tuple[float, int, tuple]] = []
        self._seq = 0
        self.merge_times: list[float] = []
        self.last_cut = 0.0             # [s] the impact cut of the last adjust_step (SA-3)
        self._rebuild_feet()
        self._initialized = True

    def _check(self) -> None:
        if not self._initialized:
            raise RuntimeError("WalkingPlanner: initialize() first")

    # ---- goals -------------------------------------------------------------------------
    def set_goal(self, forward: float, yaw_rate: float, lateral: float, t_apply: float) -> VelocityGoal:
        """Velocity goal (robot heading frame), applied at ``t_apply`` (merged at the next merge
        point at or after it). Returns the goal after saturation to the configured limits.
        A zero goal means stop (closing step, back to standing)."""
        self._check()
        goal, _ = self.footstep_planner.saturate(VelocityGoal(forward=float(forward), yaw_rate=float(yaw_rate),
                                                              lateral=float(lateral)))
        self._queue(t_apply, ("velocity", goal))
        return goal

    def set_goal_pose(self, x: float, y: float, yaw: float, t_apply: float) -> None:
        """Goal-pose mode: walk the mid-feet point to (x, y) (world), turn to yaw, stop."""
        self._check()
        self._queue(t_apply, ("pose", PoseGoal(float(x), float(y), float(yaw))))

    def stop(self, t_apply: float) -> None:
        self.set_goal(forward=0.0, yaw_rate=0.0, lateral=0.0, t_apply=t_apply)

    def _queue(self, t_apply: float, key: tuple) -> None:
        if not isinstance(t_apply, (int, float)) or not math.isfinite(t_apply):
            raise ValueError(f"t_apply must be a finite number, got {t_apply!r}")
        self._seq += 1
        self._pending.append((float(t_apply), self._seq, key))
        self._pending.sort()
        self._apply_due(self._t_now)

    def _apply_due(self, t: float) -> bool:
        changed = False
        while self._pending and self._pending[0][0] <= t + 1e-12:
            _, _, key = self._pending.pop(0)
            if key == self._goal_key and not (key[0] == "pose"):
                continue  # same goal again (e.g. cmd_vel republished): nothing to do
            self._goal_key = key
            if key[0] == "velocity":
                g: VelocityGoal = key[1]
                self._goal_fn = None if g.is_zero() else (lambda u, g=g: g)
            else:
                c = self.config
                self._goal_fn = self.footstep_planner.pose_goal_fn(key[1], c.goal_pose_tolerance,
                                                                   c.goal_pose_speed, c.goal_pose_yaw_rate)
            if self._goal_fn is None and self._stopped:
                continue  # already stopping / standing
            self._replan(self._merge_time(t))
            changed = True
        return changed

    # ---- time --------------------------------------------------------------------------
    def advance(self, t: float) -> bool:
        """Move the planner clock to t: apply due goals, keep the horizon covered.
        Returns True if the plan changed (the node then republishes footsteps)."""
        self._check()
        if t < self._t_now - 1e-12:
            raise ValueError(f"advance: time went backwards ({t} < {self._t_now})")
        self._t_now = max(self._t_now, float(t))
        changed = self._apply_due(self._t_now)
        return self.ensure_horizon(self._t_now) or changed

    def ensure_horizon(self, t: float) -> bool:
        """Extend the plan (more unicycle integration, same goal) so that walking covers
        t + horizon. No-op when the goal is zero (stopping / standing)."""
        self._check()
        changed = False
        h = self.config.horizon
        while not self._stopped and self._t_walk_cover < t + h:
            t_trig = max(self._t_now, self._t_walk_cover - h)
            # same goal: extend from the next impact, never by restarting a start from standing
            # (with short steps the cover ran out within the 0.6 s initial double support, and
            # each extension restarted it: at 0.7 m/s the robot never left the ground)
            self._replan(self._merge_time(t_trig, restart_start=False))
            changed = True
        return changed

    # ---- replanning ----------------------------------------------------------------------
    def _merge_time(self, t: float, restart_start: bool = True) -> float:
        """Next merge point at or after t: t itself if it falls in the initial double support of a
        start from standing (no step begun yet) and `restart_start` (a new goal), else the next
        impact (DS start), else t (feet down for good: final double support or standing)."""
        if restart_start:
            for w0, w1 in self._start_windows:
                if w0 - 1e-12 <= t < w1:
                    return t
        impacts = [f.impact_time for f in self._footprints
                   if f.lift_off_time is not None and f.impact_time >= t - 1e-12]
        return min(impacts) if impacts else t

    def _replan(self, t_m: float) -> None:
        cfg = self.config
        kept = [f for f in self._footprints if f.impact_time <= t_m + 1e-12]
        last = {}
        for f in kept:
            last[f.foot] = f
        feet = {s: (last[s].x, last[s].y, last[s].yaw) for s in ("left", "right")}
        last_impact = max(f.impact_time for f in kept)
        mid_walk = (abs(last_impact - t_m) <= 1e-12 and kept[-1].lift_off_time is not None
                    and kept[-1].impact_time not in self._closing_impacts)
        xi_m, xi_dot_m, com_m = self._dcm.state(t_m)
        if self._goal_fn is None:
            goal_fn = (lambda u: None)
        else:
            goal_fn = self._goal_fn
        if mid_walk:
            swing = other_side(kept[-1].foot)
        else:
            lu = self.footstep_planner.unicycle_from_foot("left", *feet["left"])
            ru = self.footstep_planner.unicycle_from_foot("right", *feet["right"])
            mid = UnicycleState(0.5 * (lu.x + ru.x), 0.5 * (lu.y + ru.y),
                                lu.theta + 0.5 * float(wrap_angle(ru.theta - lu.theta)))
            g0 = goal_fn(mid)
            swing = self.footstep_planner.first_swing_side(g0)
        t_until = t_m + cfg.horizon + cfg.footsteps.nominal_step_duration
        steps, stopped = self.footstep_planner.plan(t_m, feet, swing, not mid_walk, goal_fn,
                                                    t_until, self._ground_z)
        # DCM fragment
        cur = dict(feet)
        r_zmp, t_lift, t_imp = [], [], []
        for s in steps:
            r_zmp.append(self._zmp_point(other_side(s.foot), cur[other_side(s.foot)]))
            t_lift.append(s.lift_off_time)
            t_imp.append(s.impact_time)
            cur[s.foot] = (s.x, s.y, s.yaw)
        r_final = self._mid_zmp(cur)
        self._fragment += 1
        segs, dsteps, t_end = PiecewiseDcm.fragment_segments(
            self.omega, t_m, xi_m, xi_dot_m, np.array(r_zmp).reshape(-1, 2), np.array(t_lift),
            np.array(t_imp), r_final, cfg.footsteps.final_double_support_duration, self._fragment)
        self._dcm.splice(t_m, segs, com_m, dsteps)
        # footprints
        self._closing_impacts = {t for t in self._closing_impacts if t <= t_m + 1e-12}
        if steps:
            self._closing_impacts.add(steps[-1].impact_time)
        self._footprints = kept + steps
        self._start_windows = [(w0, min(w1, t_m)) for w0, w1 in self._start_windows if w0 < t_m - 1e-12]
        if not mid_walk and steps:
            self._start_windows.append((t_m, steps[0].lift_off_time))
        self._stopped = stopped or self._goal_fn is None
        self._t_walk_cover = steps[-1].lift_off_time if steps else t_m
        self._t_standing = t_end
        self.merge_times.append(float(t_m))
        self._rebuild_feet()

    # ---- step adjustment (planning/step_adjustment.py) --------------------------------------
    def swing_at(self, t: float) -> Optional[Footstep]:
        """The footprint whose swing is under way at t (lift-off <= t < impact), else None."""
        self._check()
        for f in self._footprints:
            if f.lift_off_time is not None and f.lift_off_time <= t < f.impact_time:
                return f
        return None

    def adjust_step(self, t: float, xi_measured, cfg: StepAdjustmentConfig,
                    t_measured: Optional[float] = None) -> Optional[np.ndarray]:
        """Step adjustment at t from the DCM (x, y) measured at t_measured (default t; the
        error is taken against the reference at that time): moves the landing of the foot in
        swing at t, and every later footstep, by eq. (SA-1) within cfg's limits, and rebuilds the
        DCM from t (it then passes through the measured DCM propagated to t, up to the clipping).
        Returns the world shift (2,), or None when nothing moved (double support, too late in
        the swing, below the deadband)."""
        self._check()
        self.last_cut = 0.0
        f = self.swing_at(t)
        if f is None or f.impact_time - t < cfg.min_remaining_swing:
            return None
        step = [s for s in self._dcm.steps if abs(s.t_lift_off - f.lift_off_time) < 1e-9]
        stance = [g for g in self._footprints if g.foot != f.foot and g.impact_time <= t]
        i0 = int(np.searchsorted(self._dcm.t0, t, side="right")) - 1
        if (not step or not stance or self._dcm.kind[i0] != KIND_SS
                or i0 + 2 >= len(self._dcm.t0)):
            return None
        t_m = t if t_measured is None else float(t_measured)
        xi_ref = self._dcm.state(t_m)[0]
        # step timing (SA-3): not twice in a swing, not for a closing step (a stop keeps its plan)
        max_cut = 0.0
        if cfg.max_time_cut > 0.0 and not f.retime and f.impact_time not in self._closing_impacts:
            max_cut = min(cfg.max_time_cut, f.impact_time - t - cfg.min_remaining_swing)
        out = landing_and_cut(cfg, self.omega, t_m, step[-1].tau, xi_measured, xi_ref, (f.x, f.y),
                              (stance[-1].x, stance[-1].y), stance[-1].yaw, f.foot,
                              foot=self.config.foot, p_world_zmp=self._dcm.c[i0, 0],
                              E_eos=self._dcm.E[i0], max_cut=max_cut)
        if out is None:
            return None
        shift, cut = out
        self._shift_from(t, f, shift, cut)
        self.last_cut = cut
        return shift

    def touch_down(self, t: float, at: Optional[Tuple[float, float, float]] = None
                   ) -> Optional[Footstep]:
        """Early touchdown (step timing; beyond the paper): the foot in swing at t is on the
        ground before its planned impact. Its footprint becomes `at` (x, y, yaw in the plan's
        frame: where it was measured) or, with None, its swing reference's pose at t; impact t; the
        plan is re-planned from t as at an impact (eq. (5)-(6) from the DCM state of the old plan
        at t, the DS cubic first), so every later step comes earlier by the time saved. Returns the
        new footprint, or None (no swing at t, or a closing step: a stop keeps its plan)."""
        self._check()
        f = self.swing_at(t)
        if f is None or f.impact_time in self._closing_impacts:
            return None
        if at is None:
            traj = self._left if f.foot == "left" else self._right
            e = traj.evaluate(np.array([float(t)]))
            at = (e["pos"][0, 0], e["pos"][0, 1], e["yaw"][0])
        return self._land_at(t, f, replace(f, impact_time=float(t), x=float(at[0]), y=float(at[1]),
                                           yaw=float(at[2]), retargets=()))

    def _land_at(self, t: float, old: Footstep, new: Footstep) -> Footstep:
        """Footprint old becomes new, landed at t, and the plan is re-planned from t as at that
        impact (touch_down, hold_landing)."""
        self._footprints = [new if g is old else g for g in self._footprints]
        self._replan(float(t))     # keeps the footprints down by t (landed last), plans the rest
        return new

    def last_landing(self, t: float) -> Optional[Footstep]:
        """The footprint that landed last by t (a step's, not an initial stance), or None."""
        self._check()
        landed = [g for g in self._footprints if g.lift_off_time is not None and g.impact_time <= t]
        return max(landed, key=lambda h: h.impact_time) if landed else None

    def next_lift_off(self, t: float) -> Optional[float]:
        """The first lift-off after t (None: none planned)."""
        self._check()
        ts = [f.lift_off_time for f in self._footprints
              if f.lift_off_time is not None and f.lift_off_time > t]
        return min(ts) if ts else None

    def hold_landing(self, t: float) -> Optional[Footstep]:
        """Late touchdown (step timing; beyond the paper): in the double support at t, the foot
        that landed last is not carrying the robot yet, so the other one must not lift off. Its
        impact becomes t and the plan is re-planned from t as at that impact (touch_down's replan:
        the DS cubic from the DCM state of the old plan at t first), so the double support restarts
        and every later step comes later by the time held. Returns the held footprint, or None (a
        swing under way at t, no step landed yet, or a closing step)."""
        g = self.last_landing(t)
        if g is None or self.swing_at(t) is not None or g.impact_time in self._closing_impacts:
            return None
        return self._land_at(t, g, replace(g, impact_time=float(t),
                                           held_from=g.impact_time if g.held_from is None else g.held_from))

    def _shift_from(self, t: float, f: Footstep, d: np.ndarray, cut: float = 0.0) -> None:
        """Move footprint f (in swing at t) and all later ones by d, and with cut > 0 its impact
        and everything after it that much earlier (SA-3); rebuild the DCM from t. The segments
        after t are those of the plan shifted by d (eq. (5) is linear in the ZMPs) and by -cut in
        time, except the current single support (E + d, tau - cut, eq. (6)) and the DS cubic after
        it (its start state follows the new exponential)."""
        dx, dy, c_ = float(d[0]), float(d[1]), float(cut)

        def moved(g):
            if g.impact_time < f.impact_time - 1e-12:
                return g
            if g is f:
                return replace(g, x=g.x + dx, y=g.y + dy, impact_time=g.impact_time - c_,
                               duration=g.duration - c_, retargets=g.retargets + ((float(t), dx, dy),),
                               retime=(float(t), g.impact_time) if c_ > 0.0 else g.retime)
            return replace(g, x=g.x + dx, y=g.y + dy, impact_time=g.impact_time - c_,
                           lift_off_time=g.lift_off_time - c_)
        self._footprints = [moved(g) for g in self._footprints]
        if c_ > 0.0:
            after = f.impact_time - 1e-12
            self._closing_impacts = {x - c_ if x >= after else x for x in self._closing_impacts}
            self._t_walk_cover -= c_
            if math.isfinite(self._t_standing) and self._t_standing > t:
                self._t_standing -= c_
        D = self._dcm
        i0 = int(np.searchsorted(D.t0, t, side="right")) - 1
        w = self.omega
        r, E, tau = D.c[i0, 0], D.E[i0] + d, D.tau[i0] - c_
        segs = [(KIND_SS, float(t), np.stack([r, 0 * r, 0 * r, 0 * r]), E, tau)]
        if i0 + 2 < len(D.t0):
            t_imp, t_next = D.t0[i0 + 1] - c_, D.t0[i0 + 2]
            ex = math.exp(w * (t_imp - tau))
            nxt = D.evaluate_segment(i0 + 2, [t_next])
            segs.append((KIND_DS, float(t_imp), hermite_cubic(r + E * ex, w * E * ex, nxt["xi"][0] + d,
                                                               nxt["xi_dot"][0], t_next - c_ - t_imp),
                         np.zeros(2), float(t_imp)))
        for k in range(i0 + 2, len(D.t0)):
            c = D.c[k].copy()
            c[0] += d
            segs.append((int(D.kind[k]), float(D.t0[k]) - c_, c, D.E[k].copy(), float(D.tau[k]) - c_))
        com_t = D.state(t)[2]

        def step(s):
            if s.t_lift_off < f.lift_off_time - 1e-9:
                return s
            if abs(s.t_lift_off - f.lift_off_time) < 1e-9:
                return replace(s, t_impact=s.t_impact - c_, tau=s.tau - c_, xi_eos=s.xi_eos + d,
                               r_next=s.r_next + d)
            return replace(s, t_lift_off=s.t_lift_off - c_, t_impact=s.t_impact - c_,
                           tau_prev=s.tau_prev - c_, tau=s.tau - c_, r_zmp=s.r_zmp + d,
                           xi_ios=s.xi_ios + d, xi_eos=s.xi_eos + d, r_next=s.r_next + d)
        steps = [step(s) for s in D.steps]
        D.splice(t, segs, com_t, [])
        D.steps = steps
        self._rebuild_feet()

    def forget_before(self, t: float) -> None:
        """Drop history older than t (long runs): footprints no longer in contact at t and DCM
        segments ending before t. References before t are then no longer available (sampling
        clamps to the first kept segment)."""
        self._check()
        t = min(float(t), self._t_now)
        keep = []
        for side in ("left", "right"):
            fs = [f for f in self._footprints if f.foot == side]
            cur = [f for f in fs if f.impact_time <= t]
            keep.append(cur[-1] if cur else fs[0])
        kept = {id(f) for f in keep}
        rest = [f for f in self._footprints if f.impact_time > t and id(f) not in kept]
        first = min(f.impact_time for f in keep)
        self._footprints = sorted(keep, key=lambda f: f.impact_time) + rest
        self._dcm.forget_before(min(t, first))
        self._rebuild_feet()

    def _rebuild_feet(self) -> None:
        sw = self.config.swing
        self._left = FootTrajectory(sw, [f for f in self._footprints if f.foot == "left"])
        self._right = FootTrajectory(sw, [f for f in self._footprints if f.foot == "right"])

    def _zmp_point(self, side: str, pose: tuple) -> np.ndarray:
        """Stance ZMP: the configured offset in the sole frame (y mirrored for the right sole)."""
        d = self.config.dcm
        ox, oy = d.zmp_offset_x, d.zmp_offset_y if side == "left" else -d.zmp_offset_y
        c, s = math.cos(pose[2]), math.sin(pose[2])
        return np.array([pose[0] + c * ox - s * oy, pose[1] + s * ox + c * oy])

    def _mid_zmp(self, feet: dict) -> np.ndarray:
        return 0.5 * (self._zmp_point("left", feet["left"]) + self._zmp_point("right", feet["right"]))

    # ---- outputs -----------------------------------------------------------------------
    def sample(self, t0: float, n: int, dt: float) -> PlanSample:
        """References at t0 + k dt, k = 0..n-1 (vectorized)."""
        self._check()
        if n < 1 or dt <= 0:
            raise ValueError("sample: need n >= 1 and dt > 0")
        return self.sample_times(t0 + dt * np.arange(n))

    def sample_times(self, t: np.ndarray) -> PlanSample:
        self._check()
        t = np.atleast_1d(np.asarray(t, float))
        n = len(t)
        e = self._dcm.evaluate(t)
        zc = self._ground_z + self.config.dcm.com_height

        def lift(xy, z):
            out = np.empty((n, 3))
            out[:, :2] = xy
            out[:, 2] = z
            return out

        zmp = e["xi"] - e["xi_dot"] / self.omega
        L = self._left.evaluate(t)
        R = self._right.evaluate(t)
        yaw_t = L["yaw"] + 0.5 * wrap_angle(R["yaw"] - L["yaw"])
        yaw_rate_t = 0.5 * (L["yaw_rate"] + R["yaw_rate"])
        p = self.config.swing.torso_pitch
        hz, hp = 0.5 * yaw_t, 0.5 * p
        cz, sz, cp, sp = np.cos(hz), np.sin(hz), math.cos(hp), math.sin(hp)
        quat = np.stack([-sz * sp, cz * sp, sz * cp, cz * cp], axis=-1)  # Rz(yaw) Ry(pitch), xyzw
        return PlanSample(
            t=t, xi_ref=lift(e["xi"], zc), xi_dot_ref=lift(e["xi_dot"], 0.0),
            p_world_com=lift(e["com"], zc), v_world_com=lift(e["com_dot"], 0.0),
            a_world_com=lift(e["com_ddot"], 0.0), p_world_zmp=lift(zmp, self._ground_z),
            p_world_lsole=L["pos"], yaw_world_lsole=L["yaw"], v_world_lsole=L["lin_vel"],
            yaw_rate_world_lsole=L["yaw_rate"],
            p_world_rsole=R["pos"], yaw_world_rsole=R["yaw"], v_world_rsole=R["lin_vel"],
            yaw_rate_world_rsole=R["yaw_rate"],
            quat_world_torso=quat, yaw_world_torso=yaw_t, yaw_rate_world_torso=yaw_rate_t,
            contact_left=L["contact"], contact_right=R["contact"])

    def state_at(self, t: float) -> PlanState:
        return self.sample_times(np.array([float(t)])).at(0)

    def footsteps(self) -> list[Footstep]:
        """All footprints (initial stance of each foot first), sorted by impact time."""
        self._check()
        return sorted(self._footprints, key=lambda f: (f.impact_time, f.foot))

    def footsteps_after(self, t: float) -> list[Footstep]:
        """Each foot's last footprint at t (its stance, or the one a swing foot left), then all
        later footprints, in time order of their impacts (for /walking/footsteps)."""
        self._check()
        out = []
        for side in ("left", "right"):
            fs = [f for f in self._footprints if f.foot == side]
            cur = [f for f in fs if f.impact_time <= t]
            out.append(cur[-1] if cur else fs[0])
        later = [f for f in self._footprints if f.impact_time > t]
        return sorted(out, key=lambda f: f.impact_time) + sorted(later, key=lambda f: f.impact_time)

    def dcm_steps(self) -> list[DcmStep]:
        """The single-support steps of eq. (5) (per fragment), for tests and diagnostics."""
        return list(self._dcm.steps)

    @property
    def dcm_trajectory(self) -> PiecewiseDcm:
        return self._dcm

    def is_starting(self, t: float) -> bool:
        """True in the initial double support of a start from standing (no step begun yet): a goal
        merged now restarts that double support from t (see ``_merge_time``)."""
        self._check()
        return any(w0 - 1e-12 <= t < w1 for w0, w1 in self._start_windows)

    @property
    def t_now(self) -> float:
        return self._t_now

    @property
    def t_standing(self) -> float:
        """Time from which the current plan stands for good (inf-like while walking on)."""
        return self._t_standing if self._stopped else math.inf

    @property
    def t_walk_cover(self) -> float:
        return self._t_walk_cover

    @property
    def is_stopping(self) -> bool:
        return self._stopped
