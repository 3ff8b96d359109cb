"""The planner node's tick logic, without ROS: goal queue, replan schedule, heading hold, fall
detection and walking state (dcm_walking/nodes/planner.py only converts messages).

Timing (deterministic in lockstep): replans happen on replan ticks t = m * replan_period of sim
time, taken from the /joint_states stamps. Each replan applies every queued goal whose apply time
is <= t, extends the plan and hands a sample of reference_duration to the sink. With the heading
hold in lockstep, a replan whose goal walks waits for the IMU sample of its own stamp; standing
or stopping replans do not wait (the heading is not used).

Step adjustment (planning/step_adjustment.py, when enabled): reference ticks come every
reference_ns (a divisor of the replan period). At each, the plan's swing landing may move with
the measured DCM of the tick before (/walking/measured; in lockstep every reference tick after
t = 0 waits for it, and so reads the forces, soles and ZMP of that tick too); a reference tick
that is not a replan tick hands on the new reference if the plan moved, else 'unchanged' (the
consumers keep theirs: they wait for one or the other).

Per input: queue_velocity / queue_pose (goals, stamped), imu(t, q), measured(t, xi), tick(t).
Outputs go to a sink, at the moments they happen (so the order of messages is the node's):
    sink.replan(t_ns, sample, footsteps)   a new reference
    sink.unchanged(t_ns)                   the reference of t_ns is the last one
    sink.state(t_ns)                       the walking state may have changed (publish it)
    sink.warn(text, key)                   a rate-limited warning
"""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from typing import List, Optional, Tuple

import numpy as np

from dcm_walking import validation
from dcm_walking.planning.footsteps import VelocityGoal
from dcm_walking.planning.geometry import rot2
from dcm_walking.planning.heading import GoalSender, HeadingFeedback
from dcm_walking.planning.step_adjustment import StepAdjustmentConfig
from dcm_walking.planning.walking_state import Goal, WalkingStateTracker, check_goal_pose

NS = 1_000_000_000
MAX_HELD_HEADINGS = 10_000   #: IMU headings held for the next reference tick, at most


@dataclass(frozen=True)
class PlannerTickConfig:
    dt_ns: int                  #: control period [ns]
    replan_ns: int              #: replan period [ns], a multiple of dt_ns
    lockstep: bool              #: lockstep: missed replan ticks are replanned, not skipped
    n_ref: int                  #: samples per reference
    heading_enabled: bool       #: heading hold from the IMU
    fall_tilt: float            #: [rad] pelvis tilt at which the state turns 'fallen'
    prepare_duration: float     #: [s] 'preparing' before this
    goal_pose_max_distance: float  #: [m]
    goal_ramp: bool = False     #: move the velocity goal towards the user's at bounded rates
    goal_max_acceleration: Tuple[float, float, float] = (0.4, 0.1, 0.5)
    #: [m/s^2, m/s^2, rad/s^2] per axis (forward, lateral, yaw rate), with goal_ramp
    goal_max_deceleration: Tuple[float, float, float] = (0.4, 0.1, 0.5)
    #: the same, while the goal's magnitude on that axis decreases (towards a stop)
    goal_hold_in_start: bool = False
    #: with goal_ramp: no acceleration while the plan is in the initial double support of a start
    #: from standing, so that the first steps are taken at the goal the start began with
    history_s: float = 5.0      #: the plan is forgotten this far behind each replan [s]
    reference_ns: Optional[int] = None   #: reference ticks [ns] (None: = replan_ns), divides replan_ns
    step_adjustment: Optional[StepAdjustmentConfig] = None   #: None or disabled: off
    measured_max_age_ns: int = 50_000_000  #: an older /walking/measured DCM is not used [ns]


class PlannerTick:
    def __init__(self, planner, heading: HeadingFeedback, imu_heading, config: PlannerTickConfig,
                 sink, timers):
        self.planner, self.heading, self.imu_heading = planner, heading, imu_heading
        self.c, self.sink, self.timers = config, sink, timers
        self.sender = GoalSender(planner, heading)
        self.goals: List[tuple] = []   # (t_apply_ns, seq, kind, a, b, c) not yet applied:
        #                               kind 'velocity' (vx, vy, wz) or 'pose' (x, y, yaw)
        self._seq = 0
        self.last_tick_ns = -1
        self.next_replan_ns = 0
        self.goal: Tuple[float, float, float] = (0.0, 0.0, 0.0)   # velocity goal (saturated)
        self.ramped: Tuple[float, float, float] = (0.0, 0.0, 0.0)  # goal handed on (goal_ramp)
        self.pose_goal: Optional[Tuple[float, float, float]] = None
        self.tracker = WalkingStateTracker(config.prepare_duration)
        self.tracker.set_goal(Goal('velocity', self.goal, 0.0))
        self.imu_ns = -1               # stamp of the last IMU sample taken in
        self.headings: deque = deque()  # (t_ns, heading) not yet in the heading hold
        self.meas_ns, self.error = -1, None   # last /walking/measured stamp, filtered DCM error
        self.adjustments = 0
        self.last_shift = None
        self.forces = None             # the feet's measured normal forces {'left', 'right'} [N]
        self.soles = None              # the soles' estimated poses {'left', 'right'}: (x, y, yaw)
        self.touchdowns = 0            # early touchdowns (StepAdjustmentConfig.touchdown_force)
        self.airborne = None           # (foot, lift-off) of the last swing measured off the ground
        self.unloaded = None           # (foot, lift-off, since [s]): that swing's foot unloaded since
        self.last_touchdown = None     # (t, how much earlier than planned) [s]
        self.loaded_at = {'left': -np.inf, 'right': -np.inf}   # last time above hold_force [s]
        self.zmp = None                # the measured ZMP (x, y) of the last /walking/measured, if valid
        self.holds = 0                 # reference ticks that held a landing (late touchdown)
        self.time_cuts = 0             # adjustments that also cut the step's time (SA-3)
        self.last_time_cut = None      # (t, cut) [s] of the last step time cut
        sa = config.step_adjustment
        self.sa = sa if sa is not None and sa.enabled else None
        self.ref_ns = config.reference_ns or config.replan_ns
        if config.replan_ns % self.ref_ns:
            raise ValueError('PlannerTickConfig: reference_ns must divide replan_ns')
        self.deferred: List[int] = []  # replan ticks waiting for their IMU sample (lockstep)

    # -- goals ------------------------------------------------------------------------------
    def queue_velocity(self, t_ns: int, vx: float, vy: float, wz: float) -> Optional[str]:
        """A /walking/cmd_vel goal applied at the first replan tick >= t_ns (0: the next one);
        the reason when refused (non-finite), else None."""
        reason = validation.finite((vx, vy, wz), '/walking/cmd_vel', 'twist')
        if reason is not None:
            return reason + '; previous goal kept'
        self._queue(t_ns, ('velocity', vx, vy, wz))
        return None

    def queue_pose(self, t_ns: int, position, q_xyzw, frame_id: str, frame: str = 'odom'
                   ) -> Optional[str]:
        """A /walking/goal_pose: walk the unicycle (mid feet) to it, then stand; the reason when
        refused (malformed or unreachable; the current goal is kept), else None."""
        here = self.planner.state_at(max(self.last_tick_ns, 0) / NS)
        mid = 0.5 * (np.asarray(here.p_world_lsole)[:2] + np.asarray(here.p_world_rsole)[:2])
        goal, reason = check_goal_pose(*position, q_xyzw, frame_id, frame, mid,
                                       self.c.goal_pose_max_distance)
        if reason is not None:
            return '/walking/goal_pose refused: %s; current goal kept' % reason
        self._queue(t_ns, ('pose',) + tuple(goal))
        return None

    def _queue(self, t_ns, goal):
        if t_ns == 0:
            t_ns = max(self.last_tick_ns, 0)
        self._seq += 1
        self.goals.append((t_ns, self._seq) + goal)
        self.goals.sort()

    # -- sensors and ticks ------------------------------------------------------------------
    def imu(self, t_ns: int, q_xyzw) -> None:
        """An IMU orientation sample: heading hold, fall detection, then the replans it held."""
        if t_ns <= self.imu_ns:
            return
        self.imu_ns = t_ns
        try:
            if self.c.heading_enabled:
                # held back until the reference tick they precede (_take_headings)
                psi = float(self.imu_heading.heading(q_xyzw))
                if not np.isfinite(psi):
                    raise ValueError('non-finite heading')
                self.headings.append((t_ns, psi))
                if len(self.headings) > MAX_HELD_HEADINGS:    # no reference ticks (no /joint_states)
                    self._take_headings(self.headings[0][0])
            if self.tracker.fallen_at is None and self.imu_heading.tilt(q_xyzw) > self.c.fall_tilt:
                self.tracker.set_fallen(t_ns / NS)
                self.sink.warn('fallen: the pelvis is tilted more than %.2f rad (t=%.3f s)'
                               % (self.c.fall_tilt, t_ns / NS), 'fallen')
                self.sink.state(t_ns)
        except ValueError as e:
            self.sink.warn('/imu/data: %s; sample skipped (heading held)' % e, 'imu')
        self._run_deferred()

    def measured(self, t_ns: int, xi_xy, foot_forces=None, soles=None, zmp_xy=None) -> None:
        """The measured DCM (x, y) of tick t_ns (/walking/measured), for step adjustment: its
        error to the plan, low-passed (filter_time_constant); foot_forces (left, right) [N], the
        feet's measured normal forces, for early and late touchdown (None: not measured); soles
        {'left': (x, y, yaw), 'right': ...}, the soles' estimated poses, for touchdown_at_measured
        and hold_edge; zmp_xy, the measured ZMP (None: not valid), for hold_edge."""
        if t_ns <= self.meas_ns or not all(np.isfinite(xi_xy)):
            return
        self.forces = None
        self.soles = None
        self.zmp = None
        if zmp_xy is not None and len(zmp_xy) == 2 and all(np.isfinite(zmp_xy)):
            self.zmp = np.asarray(zmp_xy, float)
        if self.sa is not None and soles is not None:
            lr = np.asarray([soles.get('left', ()), soles.get('right', ())], float)
            if lr.shape == (2, 3) and np.all(np.isfinite(lr)):
                self.soles = {'left': lr[0], 'right': lr[1]}
        if (self.sa is not None and (self.sa.touchdown_force > 0.0 or self.sa.hold_force > 0.0)
                and foot_forces is not None and len(foot_forces) == 2 and all(np.isfinite(foot_forces))):
            self.forces = {'left': float(foot_forces[0]), 'right': float(foot_forces[1])}
            for foot, fz in self.forces.items():
                if fz > self.sa.hold_force:
                    self.loaded_at[foot] = t_ns / NS
            if self.sa.touchdown_force > 0.0:
                self._track_liftoff(t_ns / NS, self.planner.swing_at(t_ns / NS))
        e = np.asarray(xi_xy[:2], float) - self.planner.dcm_trajectory.state(t_ns / NS)[0]
        tc = self.sa.filter_time_constant if self.sa is not None else 0.0
        if self.error is None or tc <= 0.0:
            self.error = e
        else:
            dt = (t_ns - self.meas_ns) / NS
            self.error = self.error + dt / (tc + dt) * (e - self.error)
        self.meas_ns = t_ns
        self._run_deferred()

    def tick(self, t_ns: int) -> bool:
        """A /joint_states stamp: the reference ticks up to it. False for an old stamp (ignored)."""
        if t_ns <= self.last_tick_ns:
            return False
        self.last_tick_ns = t_ns
        while self.next_replan_ns <= t_ns:
            tr = self.next_replan_ns
            self.next_replan_ns += self.ref_ns
            if tr < t_ns and not self.c.lockstep:
                continue  # real-time mode: a missed reference tick is simply skipped
            self.deferred.append(tr)
        if self.c.lockstep:
            # a tick that waits for an input, once a later tick came: that input was lost
            for tr in self.deferred:
                if tr >= t_ns:
                    break
                if not self._imu_in(tr):
                    self.sink.warn('/imu/data: no sample stamped %.3f s by the next /joint_states; '
                                   'replanning with the heading measured so far' % (tr / NS), 'imu_lost')
                if not self._measured_in(tr):
                    self.sink.warn('/walking/measured: no DCM stamped %.3f s by the next /joint_states; '
                                   'no step adjustment at %.3f s' % ((tr - self.c.dt_ns) / NS, tr / NS),
                                   'measured_lost')
        self._run_deferred()
        return True

    def _imu_in(self, tr: int) -> bool:
        """In lockstep with the heading hold, a reference tick that walks waits for its IMU
        sample; standing or stopping ones do not (the heading is not used; so a run whose walk
        starts after t = 0 never waits for IMU sample 0)."""
        return (not (self.c.heading_enabled and self.c.lockstep) or tr <= self.imu_ns
                or not HeadingFeedback.is_walking_goal(*self._goal_at(tr)))

    def _measured_in(self, tr: int) -> bool:
        """In lockstep with step adjustment, every reference tick after t = 0 waits for the
        measured state of the tick before. The dcm_controller computes tick tr only after this
        reference, so the tick then reads exactly the measurements up to tr - dt (the DCM error,
        the feet's forces, the soles, the ZMP), whatever the arrival timing. Only the ticks in a
        swing waited before: the late touchdown's tick in double support, and the touchdown
        near an impact, read whatever had arrived, and one .ci/run walk on 2026-12-25 lifted a
        foot 0.16 s later than the same command otherwise does."""
        return (self.sa is None or not self.c.lockstep or tr < self.c.dt_ns
                or self.meas_ns >= tr - self.c.dt_ns)

    def _run_deferred(self):
        """Run the deferred reference ticks in order while their inputs are in (or lost: a
        later /joint_states came)."""
        while self.deferred:
            tr = self.deferred[0]
            if tr >= self.last_tick_ns and not (self._imu_in(tr) and self._measured_in(tr)):
                break
            self._reference_tick(self.deferred.pop(0))

    def _goal_at(self, t_ns: int):
        """The user's goal in force at replan tick t_ns (before saturation)."""
        due = [g for g in self.goals if g[0] <= t_ns]
        if due and due[-1][2] == 'pose':
            return (1.0, 0.0, 0.0)     # walking to a pose: a walking goal
        return due[-1][3:] if due else (self.goal if self.pose_goal is None else (1.0, 0.0, 0.0))

    def _apply_due_goals(self, t_ns: int) -> None:
        t = t_ns / NS
        while self.goals and self.goals[0][0] <= t_ns:
            _, _, kind, a, b, c = self.goals.pop(0)
            if kind == 'pose':
                # the library's goal-pose mode (its speed, yaw-rate and step limits apply); a
                # later velocity goal cancels it, a later pose replaces it
                self.pose_goal = (a, b, c)
                self.planner.set_goal_pose(a, b, c, t)
                self.sender.sent = self.sender.sent_user = None
                self.tracker.set_goal(Goal('pose', self.pose_goal, t))
                continue
            g, _ = self.planner.footstep_planner.saturate(VelocityGoal(forward=a, yaw_rate=c, lateral=b))
            applied = (g.forward, g.lateral, g.yaw_rate)
            if any(abs(x - y) > 1e-12 for x, y in zip(applied, (a, b, c))):
                self.sink.warn('/walking/cmd_vel: goal (vx=%.3f, vy=%.3f, wz=%.3f) outside the '
                               'limits; saturated to (%.3f, %.3f, %.3f)' % ((a, b, c) + applied),
                               None)
            self.goal, self.pose_goal = applied, None
            self.tracker.set_goal(Goal('velocity', applied, t))

    def _take_headings(self, t_ns: int) -> None:
        """The heading hold takes in exactly the IMU samples stamped up to t_ns, however many
        later ones have arrived by the time the reference tick t_ns runs (which depends on message
        timing: e.g. a tick waiting for its measured DCM while the IMU runs ahead). Feeding them on
        arrival made the lockstep replans differ in their last digits, about one run in five."""
        while self.headings and self.headings[0][0] <= t_ns:
            t_s, psi = self.headings.popleft()
            self.heading.add_measurement(t_s / NS, psi)

    def _reference_tick(self, t_ns: int) -> None:
        """A replan at replan ticks, else a new reference if step adjustment moved the plan, else
        'unchanged' (the consumers keep theirs)."""
        self._take_headings(t_ns)
        adjusted = self._hold(t_ns) or self._touch_down(t_ns) or self._adjust(t_ns)
        if t_ns % self.c.replan_ns == 0:
            self._replan(t_ns)
        elif adjusted:
            self._publish(t_ns)
        else:
            self.sink.unchanged(t_ns)

    def _track_liftoff(self, t: float, f) -> None:
        """The swing f's foot has left the ground (self.airborne) once its measured normal force has
        stayed at most liftoff_force (touchdown_force if None) for liftoff_time: a contact bouncing
        for a tick or two as the foot unloads is not a lift-off."""
        sa = self.sa
        lift = sa.touchdown_force if sa.liftoff_force is None else sa.liftoff_force
        if f is None or self.forces[f.foot] > lift:
            self.unloaded = None
            return
        key = (f.foot, f.lift_off_time)
        if self.unloaded is None or self.unloaded[:2] != key:
            self.unloaded = key + (t,)
        if t - self.unloaded[2] >= sa.liftoff_time - 1e-9:
            self.airborne = key      # this swing's foot has left the ground

    def _touch_down(self, t_ns: int) -> bool:
        """Early touchdown (StepAdjustmentConfig.touchdown_force): the foot in swing at t_ns,
        measured off the ground earlier in this swing (at most liftoff_force), is loaded in the last
        measurement, well after its lift-off and well before its planned impact; it lands now
        (WalkingPlanner.touch_down). A foot loaded since its lift-off has not left the ground:
        that is a late lift-off, not a touchdown."""
        sa = self.sa
        if self.forces is None or t_ns - self.meas_ns > self.c.measured_max_age_ns:
            return False     # (forces are kept only with touchdown on)
        t = t_ns / NS
        f = self.planner.swing_at(t)
        if (f is None or self.forces[f.foot] <= sa.touchdown_force
                or self.airborne != (f.foot, f.lift_off_time)     # not yet lifted: a late lift-off
                or min(t - f.lift_off_time, f.impact_time - t) <= sa.touchdown_margin):
            return False
        with self.timers.stage('step_adjustment'):
            landed = self.planner.touch_down(t, self._measured_landing(f.foot, t))
        if landed is None:
            return False
        self.touchdowns += 1       # (the DCM error stands: the plan before t is unchanged)
        self.last_touchdown = (t, f.impact_time - t)
        return True

    def _hold(self, t_ns: int) -> bool:
        """Late touchdown (StepAdjustmentConfig.hold_force): at the last reference tick before a
        lift-off, the foot that landed last has not carried more than hold_force since its
        (first planned) impact, up to max_hold after it, and the measured ZMP is on the stance
        sole's outer edge (hold_edge): the double support restarts now
        (WalkingPlanner.hold_landing), so the loaded foot is not lifted."""
        sa = self.sa
        if (sa is None or sa.hold_force <= 0.0 or self.forces is None
                or t_ns - self.meas_ns > self.c.measured_max_age_ns):
            return False
        t = t_ns / NS
        nl = self.planner.next_lift_off(t)
        if nl is None or nl > t + self.ref_ns / NS + 1e-9 or self.planner.swing_at(t) is not None:
            return False
        g = self.planner.last_landing(t)
        if g is None:
            return False
        first = g.impact_time if g.held_from is None else g.held_from
        if (t - first > sa.max_hold or self.loaded_at[g.foot] >= first - sa.touchdown_margin
                or not self._on_outer_edge(g.foot)):
            return False
        with self.timers.stage('step_adjustment'):
            held = self.planner.hold_landing(t)
        if held is None:
            return False
        self.holds += 1
        return True

    def _on_outer_edge(self, landed: str) -> bool:
        """The measured ZMP is within hold_edge of the stance sole's outer edge (the side away
        from the foot that landed), in that sole's measured frame."""
        stance = 'right' if landed == 'left' else 'left'
        if self.zmp is None or self.soles is None:
            return False
        x, y, yaw = self.soles[stance]
        lateral = float((rot2(-yaw) @ (self.zmp - np.array([x, y])))[1])
        outward = lateral if stance == 'left' else -lateral
        return outward >= 0.5 * self.planner.config.foot.foot_width - self.sa.hold_edge

    def _measured_landing(self, foot: str, t: float):
        """touchdown_at_measured: the swing sole's measured pose relative to the stance sole's
        (the joint kinematics: no odometry drift) put on the plan's stance footprint, (x, y, yaw) in
        the plan's frame; None (the reference's pose) without it or without soles."""
        if self.soles is None or not self.sa.touchdown_at_measured:
            return None
        stance = 'right' if foot == 'left' else 'left'
        g = next((h for h in self.planner.footsteps_after(t) if h.foot == stance), None)
        if g is None:
            return None
        ms, mw = self.soles[stance], self.soles[foot]
        p = np.array([g.x, g.y]) + rot2(g.yaw - ms[2]) @ (mw[:2] - ms[:2])
        dyaw = mw[2] - ms[2]    # wrapped by atan2, as measured (wrap_angle's modulo differs by ~1e-16)
        return float(p[0]), float(p[1]), g.yaw + float(np.arctan2(np.sin(dyaw), np.cos(dyaw)))

    def _adjust(self, t_ns: int) -> bool:
        """Step adjustment from the last measured DCM (planning/step_adjustment.py)."""
        if self.sa is None or self.error is None or t_ns - self.meas_ns > self.c.measured_max_age_ns:
            return False
        with self.timers.stage('step_adjustment'):
            t_m = self.meas_ns / NS
            xi = self.planner.dcm_trajectory.state(t_m)[0] + self.error
            d = self.planner.adjust_step(t_ns / NS, xi, self.sa, t_measured=t_m)
        if d is None:
            return False
        self.error = np.zeros(2)     # the new plan passes through the measured DCM
        self.adjustments += 1
        self.last_shift = (t_ns / NS, float(d[0]), float(d[1]))
        if self.planner.last_cut > 0.0:    # ... and its impact came earlier (SA-3)
            self.time_cuts += 1
            self.last_time_cut = (t_ns / NS, self.planner.last_cut)
        return True

    def _replan(self, t_ns: int) -> None:
        t = t_ns / NS
        with self.timers.stage('replan'):
            self._apply_due_goals(t_ns)
            if self.pose_goal is None:
                # + the heading correction (planning/heading.py)
                self.sender.update(t, self._ramp(t) if self.c.goal_ramp else self.goal)
            self.planner.advance(t)                # also extends the plan to cover t + horizon
        self._publish(t_ns)
        self.planner.forget_before(t - self.c.history_s)

    def _publish(self, t_ns: int) -> None:
        t = t_ns / NS
        with self.timers.stage('sample'):
            sample = self.planner.sample(t, self.c.n_ref, self.c.dt_ns / NS)
            steps = self.planner.footsteps_after(t)
        self.sink.replan(t_ns, sample, steps)
        self.sink.replanned(t_ns)

    def _ramp(self, t: float) -> Tuple[float, float, float]:
        """The goal moved from the last one handed on towards the user's, each axis by at most
        its max acceleration x replan_period, or max deceleration x replan_period while its
        magnitude decreases (the plan changes only at replan ticks); a reversal passes through
        zero at a replan.

        With goal_hold_in_start, an axis does not accelerate while the plan is in the initial
        double support of a start from standing (WalkingPlanner.is_starting): a goal merged there
        restarts that double support, so each replan of the ramp would restart it, and the robot
        left the ground only once the ramp was done, at the full goal (a 0.75 m/s start stood for
        2 s, then fell within 1-5 s in 6 of 6 trials). Slowing down is never held."""
        dt = self.c.replan_ns / NS
        hold = self.c.goal_hold_in_start and self.planner.is_starting(t)
        out = []
        for r, g, acc, dec in zip(self.ramped, self.goal, self.c.goal_max_acceleration,
                                  self.c.goal_max_deceleration):
            if hold and r != 0.0 and (g - r) * r > 0:
                out.append(r)                         # accelerating on this axis: held in the start
                continue
            lim = dec if (g - r) * r < 0 else acc     # slowing down on this axis: the deceleration bound
            step = float(np.clip(g - r, -lim * dt, lim * dt))
            v = r + step
            if (r != 0 and v * r < 0) or abs(v) < 1e-12:
                v = 0.0                               # a reversal stops at zero for this replan
            out.append(v)
        self.ramped = tuple(out)
        return self.ramped

    # -- walking state ----------------------------------------------------------------------
    def plan_state(self, t: float):
        """(standing, moving goal) of the plan at t: standing once the plan stands for good
        (t >= its t_standing); a pose goal moves until the plan reaches it, a velocity goal
        while it is not zero."""
        standing = t >= self.planner.t_standing - 1e-9
        if self.pose_goal is not None:
            moving = not np.isfinite(self.planner.t_standing)   # not reached yet
        else:
            g = self.goal if not self.c.goal_ramp else tuple(
                max(abs(a), abs(b)) for a, b in zip(self.goal, self.ramped))
            moving = abs(g[0]) + abs(g[1]) + abs(g[2]) > 0
        return standing, moving

    def state(self, t: float) -> str:
        return self.tracker.state(t, *self.plan_state(t))

    def state_record(self, t_ns: int) -> Optional[dict]:
        """The /walking/state record when the state changed at t_ns, else None."""
        return self.tracker.update(t_ns / NS, *self.plan_state(t_ns / NS))

    def diag_pairs(self) -> list:
        pairs = [('goal_vx', '%.3f' % self.goal[0]), ('goal_vy', '%.3f' % self.goal[1]),
                 ('goal_wz', '%.3f' % self.goal[2])]
        if self.c.heading_enabled:
            h = self.heading
            pairs += [('heading_rad', '%.4f' % h.heading if h.heading is not None else 'none'),
                      ('heading_error_rad', '%.4f' % h.last_error),
                      ('heading_correction_radps', '%.4f' % h.last_correction)]
        if self.sa is not None:
            pairs.append(('step_adjustments', '%d' % self.adjustments))
            if self.last_shift is not None:     # the last landing moved: when, and by how much (world)
                pairs.append(('last_step_shift', 't %.2f s dx %.4f dy %.4f m' % self.last_shift))
            if self.sa.max_time_cut > 0.0:
                pairs.append(('step_time_cuts', '%d' % self.time_cuts))
                if self.last_time_cut is not None:  # the last one: when, by how much
                    pairs.append(('last_step_time_cut', 't %.2f s cut %.3f s' % self.last_time_cut))
            if self.sa.hold_force > 0.0:
                pairs.append(('landing_holds', '%d' % self.holds))
            if self.sa.touchdown_force > 0.0:
                pairs.append(('early_touchdowns', '%d' % self.touchdowns))
                if self.last_touchdown is not None:   # the last one: when, how much before its plan
                    pairs.append(('last_touchdown', 't %.2f s early %.3f s' % self.last_touchdown))
        st = self.timers.stats.get('replan')
        if st is not None and st.count:
            pairs.append(('replan.last_ms', '%.4f' % (st.last * 1e3)))
        return pairs
