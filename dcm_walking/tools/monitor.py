"""The orchestrator's own node: sends the scenario, follows the run (sim time, fall, distance).

Its node is never spun: spin() empties the two readers in one batch (ros.take_all) and sleeps
until the next batch, about 20 per second. One callback per message (4 /diagnostics and one
/ground_truth/odom every tick) cost it about as much CPU as a controller on this 2-core machine
(docs/performance.md)."""
from __future__ import annotations

import math
import time

from dcm_walking.bag.cdr import SerdeError, deserialize_cdr_lenient
from dcm_walking.messages.common import NS, pub, set_stamp, sub
from dcm_walking.ros import Node, ok, polled, take_all, wait_acked
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, TwistStamped, WrenchStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState


def goal_message(t_apply: float, vx: float, vy: float, wz: float) -> TwistStamped:
    m = TwistStamped()
    set_stamp(m.header.stamp, int(round(t_apply * NS)))
    m.header.frame_id = 'base_unicycle'
    m.twist.linear.x, m.twist.linear.y, m.twist.angular.z = float(vx), float(vy), float(wz)
    return m


def goal_pose_message(t_apply: float, x: float, y: float, yaw: float) -> PoseStamped:
    """/walking/goal_pose: (x, y) and heading yaw in the odom frame, applied at t_apply."""
    import math
    m = PoseStamped()
    set_stamp(m.header.stamp, int(round(t_apply * NS)))
    m.header.frame_id = 'odom'
    m.pose.position.x, m.pose.position.y = float(x), float(y)
    m.pose.orientation.z, m.pose.orientation.w = math.sin(0.5 * yaw), math.cos(0.5 * yaw)
    return m


def push_messages(p) -> list:
    out = []
    for t, scale in ((p.t, 1.0), (p.t + p.duration, 0.0)):
        m = WrenchStamped()
        set_stamp(m.header.stamp, int(round(t * NS)))
        m.header.frame_id = p.body
        m.wrench.force.x, m.wrench.force.y, m.wrench.force.z = (scale * x for x in p.force)
        m.wrench.torque.x, m.wrench.torque.y, m.wrench.torque.z = (scale * x for x in p.torque)
        out.append(m)
    return out


def diag_statuses(raw) -> tuple:
    """(header stamp [ns], [(name, message, {key: value}), ...]) of a DiagnosticArray's CDR bytes
    (any publisher's, any number of statuses). Raises SerdeError on malformed bytes."""
    m = deserialize_cdr_lenient(raw, 'diagnostic_msgs/msg/DiagnosticArray')
    return (m.header.stamp.sec * NS + m.header.stamp.nanosec,
            [(st.name, st.message, {kv.key: kv.value for kv in st.values}) for st in m.status])


def odom_stamp_xy(raw) -> tuple:
    """(header stamp [ns], pose.pose.position.x, .y) of a nav_msgs/Odometry's CDR bytes."""
    m = deserialize_cdr_lenient(raw, 'nav_msgs/msg/Odometry')
    p = m.pose.pose.position
    return m.header.stamp.sec * NS + m.header.stamp.nanosec, p.x, p.y


class RunMonitor:
    def __init__(self, scenario, quiet: bool = False):
        self.scenario = scenario
        self.node = Node('walk', start_parameter_services=False)   # never spun (take_all)
        self.p_goal = pub(self.node, TwistStamped, '/walking/cmd_vel')
        self.p_push = pub(self.node, WrenchStamped, '/sim/push')
        self.p_pose = pub(self.node, PoseStamped, '/walking/goal_pose')
        # raw CDR read with rosbags (13 / 20 us per odometry / diagnostics message against 43 / 25 us
        # for rclpy's rosidl objects; six of them every tick)
        # deep readers: a batch holds up to 50 ms of a fast lockstep run (4 + 1 per tick)
        self._readers = [(sub(self.node, DiagnosticArray, '/diagnostics', polled, raw=True, min_depth=1000),
                          self._on_diag),
                         (sub(self.node, Odometry, '/ground_truth/odom', polled, raw=True, min_depth=200),
                          self._on_odom)]
        self.sim_time = 0.0
        self.fall_time = None
        self.x0 = None
        self.distance = 0.0
        self.estimation_source = None
        self.diag_time = {}          # node -> latest /diagnostics stamp [s]
        self.quiet = quiet
        self._wall0 = time.monotonic()
        self.started_at = None       # time.monotonic() once the scenario is out (the graph is up)
        self._progress = None
        self._last_print = 0.0

    # -- scenario ---------------------------------------------------------------------------
    def send_scenario(self, sup, timeout_s: float) -> bool:
        """Wait for the planner / bridge / recorder to be matched, send every event, then join
        /joint_states (the simulator's start barrier counts this subscriber)."""
        t_end = time.monotonic() + timeout_s
        while time.monotonic() < t_end and ok():
            time.sleep(0.05)
            if sup.dead() is not None:
                return False
            if (self.p_goal.get_subscription_count() >= 2 and self.p_push.get_subscription_count() >= 2
                    and self.p_pose.get_subscription_count() >= 2):
                break
        else:
            return False
        for g in self.scenario.goals:
            self.p_goal.publish(goal_message(g.t, g.vx, g.vy, g.wz))
        for g in self.scenario.poses:
            self.p_pose.publish(goal_pose_message(g.t, g.x, g.y, g.yaw))
        for p in self.scenario.pushes:
            for m in push_messages(p):
                self.p_push.publish(m)
        wait_acked(self.p_goal, 5.0)
        wait_acked(self.p_pose, 5.0)
        wait_acked(self.p_push, 5.0)
        # a start-barrier token (the bridge counts the readers of /joint_states); never read: its
        # keep-last history just holds the latest few
        sub(self.node, JointState, '/joint_states', polled, raw=True)
        self._wall0 = self.started_at = time.monotonic()
        self._start_progress()
        return True

    # -- following the run ------------------------------------------------------------------
    def poll(self) -> int:
        """Every message the readers hold, handed to _on_diag / _on_odom. Returns how many."""
        n = 0
        for reader, handle in self._readers:
            for raw, _t_rx in take_all(reader):
                handle(raw)
                n += 1
        return n

    def _on_diag(self, raw):
        try:
            t_ns, statuses = diag_statuses(raw)
        except SerdeError:
            return                  # not ours to judge (another publisher's); the bag has it
        t = t_ns / NS
        for name, _message, kv in statuses:
            self.diag_time[name] = max(self.diag_time.get(name, t), t)
            if name == 'sim_bridge' and kv.get('state') == 'fallen' and self.fall_time is None:
                self.fall_time = float(kv.get('fall_time_s', self.sim_time))
            if name == 'dcm_controller' and 'base_source' in kv:
                self.estimation_source = kv['base_source']

    def _on_odom(self, raw):
        try:
            t_ns, x, y = odom_stamp_xy(raw)
        except SerdeError:
            return
        self.sim_time = max(self.sim_time, t_ns / NS)
        if self.x0 is None:
            self.x0 = (x, y)
        self.distance = math.hypot(x - self.x0[0], y - self.x0[1])

    def finish_tick(self, t: float, nodes, timeout_s: float, grace_s: float = 0.05) -> bool:
        """Wait until every node of `nodes` published its /diagnostics of tick t (the end of
        its work on that tick), then `grace_s` more, so that the last tick is complete in the bag
        before the graph is stopped. False on timeout.

        The grace is short: rmw_fastrtps publishes synchronously, so a sample this monitor has
        is in the recorder's reader too, and the recorder drains its readers after its stop
        request. 0.3 s before; with 0.05 s, 40 paired 2 s walks (two at once on 2 cores) gave
        bags with the same message count per topic, the last tick complete
        (docs/performance.md)."""
        t_end = time.monotonic() + timeout_s
        done = False
        while time.monotonic() < t_end and ok():
            self.poll()
            if all(self.diag_time.get(n, -1.0) >= t - 1e-9 for n in nodes):
                done = True
                break
            time.sleep(0.02)
        t_grace = time.monotonic() + grace_s
        while time.monotonic() < t_grace and ok():
            self.poll()
            time.sleep(0.05)
        return done

    def spin(self, period_s: float):
        """One batch of messages, then sleep for the rest of period_s."""
        t0 = time.monotonic()
        self.poll()
        self._update_progress()
        time.sleep(max(0.0, period_s - (time.monotonic() - t0)))

    def _start_progress(self):
        if self.quiet:
            return
        try:
            from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
            self._progress = Progress(TextColumn('[bold]sim'), BarColumn(),
                                      TextColumn('{task.completed:.1f}/{task.total:.1f} s'),
                                      TextColumn('rtf {task.fields[rtf]:.2f}'),
                                      TextColumn('dist {task.fields[dist]:.2f} m'),
                                      TextColumn('{task.fields[state]}'), TimeElapsedColumn(),
                                      transient=False)
            self._task = self._progress.add_task('run', total=self.scenario.duration, rtf=0.0,
                                                 dist=0.0, state='')
            self._progress.start()
        except Exception:  # noqa: BLE001 - no rich: plain lines
            self._progress = None

    def _update_progress(self):
        if self.quiet:
            return
        wall = max(time.monotonic() - self._wall0, 1e-6)
        state = 'FALLEN' if self.fall_time is not None else ''
        if self._progress is not None:
            self._progress.update(self._task, completed=min(self.sim_time, self.scenario.duration),
                                  rtf=self.sim_time / wall, dist=self.distance, state=state)
        elif wall - self._last_print > 5.0:
            self._last_print = wall
            print('sim %.1f / %.1f s  rtf %.2f  dist %.2f m %s'
                  % (self.sim_time, self.scenario.duration, self.sim_time / wall, self.distance,
                     state), flush=True)

    def close(self):
        if self._progress is not None:
            self._progress.stop()
            self._progress = None
        try:
            self.node.destroy_node()
        except Exception:  # noqa: BLE001
            pass
