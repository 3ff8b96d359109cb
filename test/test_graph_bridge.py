"""sim_bridge as a process on a real DDS graph, in lockstep with ideal sensors: the bridge, a
recorder node, and this test process as the commander (it answers every /joint_states(t_k) with a
/joint_command stamped t_k, like the wbc does).

One scripted run (T_END s of sim time), recorded, checked from several sides:
  0 .. 10 s       command = the initial posture (the first /joint_states): iCub must stand;
                  the ZMP from the two published foot wrenches must match the CoM projection;
  10 .. 11 s      four kinds of bad commands, 25 ticks each (unknown joint, wrong-size array,
                  NaN, position outside the joint limits); their valid part moves the elbows, so
                  the robot would visibly move if any of it were applied: all rejected, counted,
                  warned about, the last valid command held;
  11 .. 11.2 s    a 50 N lateral push on root_link (/sim/push, sent before the start, stamped);
  11.8 s ..       positive control: the elbow move is sent as a valid command and does happen.
The same run is made twice: /joint_states must be bit-identical.
"""
import math
import os
import time
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin
import pytest

from helpers_graph import (GRAPH_NODES, NS, NodeProc, bag_is_complete, graph_env, read_bag,
                           ros_domain, set_stamp, spin_until, stamp_ns, typestore)

from dcm_walking import ros

pytestmark = [pytest.mark.graph]

DT_NS = 10_000_000
T_STAND = 10.0
BAD_KINDS = ['unknown_joint', 'wrong_size', 'nan', 'out_of_limits']
BAD_T0, BAD_TICKS = 10.0, 25                  # each kind for 25 ticks, back to back
PUSH_T, PUSH_D, PUSH_F = 11.0, 0.2, 50.0      # [s], [s], [N] along +y (world)
CONTROL_T = 11.8                              # valid elbow move from here
T_END = 12.3
ELBOWS = ('l_elbow', 'r_elbow')
ELBOW_MOVE = 0.3                              # [rad]


def k_of(t_s: float) -> int:
    return int(round(t_s * NS / DT_NS))


@dataclass
class BridgeRun:
    js_raw: list = field(default_factory=list)        # raw CDR of /joint_states, arrival order
    js: dict = field(default_factory=dict)            # k -> (names, positions, velocities)
    duplicates: list = field(default_factory=list)    # stamps received more than once
    wrench: dict = field(default_factory=dict)        # (side, k) -> 6-vector
    odom: dict = field(default_factory=dict)          # k -> (p, quat xyzw, twist 6)
    diag: dict = field(default_factory=dict)          # k -> {key: value} of sim_bridge
    bag: str = ''
    bridge_log: str = ''
    bridge_rc: int = None
    recorder_rc: int = None
    wall_s: float = 0.0


class Commander:
    """Answers /joint_states(t_k) with /joint_command(t_k) per the scripted timeline."""

    def __init__(self, r, robot, run: BridgeRun):
        from dcm_walking.messages.common import pub, sub
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import WrenchStamped
        from nav_msgs.msg import Odometry
        from sensor_msgs.msg import JointState
        self.r, self.robot, self.run = r, robot, run
        self.JointState = JointState
        self.node = r.Node('test_commander')
        self.p_cmd = pub(self.node, JointState, '/joint_command')
        self.p_push = pub(self.node, WrenchStamped, '/sim/push')
        self.WrenchStamped = WrenchStamped
        sub(self.node, WrenchStamped, '/ft/l_foot/wrench', lambda m: self._on_wrench('l', m))
        sub(self.node, WrenchStamped, '/ft/r_foot/wrench', lambda m: self._on_wrench('r', m))
        sub(self.node, Odometry, '/ground_truth/odom', self._on_odom)
        sub(self.node, DiagnosticArray, '/diagnostics', self._on_diag)
        self._sub = sub
        self.names = None
        self.posture = None
        self.last_k = -1

    # -- inputs --------------------------------------------------------------------------
    def start(self, readers=2, timeout_s=60.0):
        """Once the bridge (and the recorder) read /sim/push and /joint_command: send the push,
        then join /joint_states (the bridge's start barrier counts this reader)."""
        assert spin_until(self.node, lambda: self.p_push.get_subscription_count() >= readers and
                          self.p_cmd.get_subscription_count() >= readers, timeout_s), 'graph did not come up'
        for t, f in ((PUSH_T, PUSH_F), (PUSH_T + PUSH_D, 0.0)):
            m = self.WrenchStamped()
            set_stamp(m.header.stamp, k_of(t) * DT_NS)
            m.header.frame_id = 'root_link'
            m.wrench.force.y = f
            self.p_push.publish(m)
        assert ros.wait_acked(self.p_push, 10.0)
        self._sub(self.node, self.JointState, '/joint_states', self._on_js, raw=True)

    def _on_wrench(self, side, m):
        w = m.wrench
        self.run.wrench[(side, stamp_ns(m.header.stamp) // DT_NS)] = np.array(
            [w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z])

    def _on_odom(self, m):
        p, q, tw = m.pose.pose.position, m.pose.pose.orientation, m.twist.twist
        self.run.odom[stamp_ns(m.header.stamp) // DT_NS] = (
            np.array([p.x, p.y, p.z]), np.array([q.x, q.y, q.z, q.w]),
            np.array([tw.linear.x, tw.linear.y, tw.linear.z, tw.angular.x, tw.angular.y, tw.angular.z]))

    def _on_diag(self, m):
        for st in m.status:
            if st.name == 'sim_bridge':
                self.run.diag[stamp_ns(m.header.stamp) // DT_NS] = {kv.key: kv.value for kv in st.values}

    def _on_js(self, data):
        raw = bytes(data)
        m = self.r.deserialize(raw, 'sensor_msgs/msg/JointState')
        t = stamp_ns(m.header.stamp)
        k = t // DT_NS
        if k in self.run.js:
            self.run.duplicates.append(t)
            return
        self.run.js_raw.append(raw)
        self.run.js[k] = (list(m.name), np.array(m.position), np.array(m.velocity))
        if self.posture is None:
            self.names, self.posture = list(m.name), np.array(m.position)
            lo, hi = self.robot.lower, self.robot.upper
            idx = self.robot.joint_indices(self.names)
            self.lo, self.hi = lo[idx], hi[idx]
            self.target = self.posture.copy()
            for j in ELBOWS:
                i = self.names.index(j)
                x = self.posture[i]
                self.target[i] = x + (ELBOW_MOVE if hi[idx][i] - x > x - lo[idx][i] else -ELBOW_MOVE)
        self.last_k = k
        self.p_cmd.publish(self.command(k, t))

    # -- the timeline ----------------------------------------------------------------------
    def command(self, k, t_ns):
        c = self.JointState()
        set_stamp(c.header.stamp, t_ns)
        names, pos = list(self.names), self.posture.copy()
        kind = bad_kind(k)
        if kind is not None:
            pos = self.target.copy()   # the valid part of every bad command moves the elbows
            if kind == 'unknown_joint':
                names, pos = names + ['no_such_joint'], np.append(pos, 0.0)
            elif kind == 'wrong_size':
                pos = pos[:-1]
            elif kind == 'nan':
                pos[names.index('l_knee')] = float('nan')
            elif kind == 'out_of_limits':
                i = names.index('l_knee')
                pos[i] = self.hi[i] + 0.5
        elif k >= k_of(CONTROL_T):
            pos = self.target.copy()
        c.name = names
        c.position = [float(x) for x in pos]
        return c


def bad_kind(k):
    i = (k - k_of(BAD_T0)) // BAD_TICKS
    if k >= k_of(BAD_T0) and 0 <= i < len(BAD_KINDS):
        return BAD_KINDS[i]
    return None


def run_bridge(tmp_dir, robot, record=True) -> BridgeRun:
    """One scripted run; with record=False no recorder (it is not an input of the run)."""
    run = BridgeRun()
    domain = ros.pick_domain_id()
    env = graph_env(domain)
    run.bag = os.path.join(tmp_dir, 'bag')
    logs = os.path.join(tmp_dir, 'logs')
    rec = None
    if record:
        rec = NodeProc('recorder', GRAPH_NODES['recorder'], env, os.path.join(logs, 'recorder.log'),
                       overrides={'bag_path': run.bag, 'startup_wait.nodes': '[sim_bridge]'})
    bridge = NodeProc('sim_bridge', GRAPH_NODES['sim_bridge'], env, os.path.join(logs, 'sim_bridge.log'),
                      overrides={'lockstep': True, 'sensors': 'ideal',
                                 'startup_wait_subscribers': 2 if record else 1,
                                 'startup_wait_imu_subscribers': 1 if record else 0,
                                 'startup_wait_diagnostics_subscribers': 1 if record else 0,
                                 'startup_wait_wrench_subscribers': 1 if record else 0,
                                 'startup_wait_odom_subscribers': 1 if record else 0,
                                 'max_sim_time': T_END, 'lockstep_timeout_s': 5.0,
                                 'status_every_ticks': 1})    # the counters are checked tick by tick
    t0 = time.monotonic()
    try:
        with ros_domain(domain, 'bridge_test') as r:
            cmd = Commander(r, robot, run)
            cmd.start(readers=2 if record else 1)
            k_end = k_of(T_END)
            # every tick answered, then everything of the last tick received
            ok = spin_until(cmd.node, lambda: cmd.last_k >= k_end and k_end in run.diag and
                            k_end in run.odom and ('r', k_end) in run.wrench, 240.0)
            assert ok, 'bridge run stalled at tick %d\n%s' % (cmd.last_k, bridge.log()[-3000:])
            # the bridge holds at max_sim_time: nothing more may come (no tick republished)
            spin_until(cmd.node, lambda: False, 0.6)
            assert bridge.alive(), bridge.log()
            cmd.node.destroy_node()
        run.bridge_rc = bridge.interrupt(20)
        if rec is not None:
            time.sleep(0.3)
            run.recorder_rc = rec.interrupt(20)
    finally:
        bridge.close()
        if rec is not None:
            rec.close()
    run.wall_s = time.monotonic() - t0
    run.bridge_log = bridge.log()
    print('bridge run: %d ticks in %.1f s wall' % (len(run.js), run.wall_s))
    return run


@pytest.fixture(scope='module')
def robot():
    from dcm_walking.robot.icub import IcubModel
    return IcubModel('iCubGazeboV2_7')


@pytest.fixture(scope='module')
def run_a(tmp_path_factory, robot):
    return run_bridge(str(tmp_path_factory.mktemp('bridge_a')), robot)


@pytest.fixture(scope='module')
def run_b(tmp_path_factory, robot, run_a):
    return run_bridge(str(tmp_path_factory.mktemp('bridge_b')), robot, record=False)


# ------------------------------------------------------------------------------ helpers
def q_of(run, robot, k):
    names, s_meas, _ = run.js[k]
    s = np.zeros(robot.nj)
    s[robot.joint_indices(names)] = s_meas
    p, quat, _ = run.odom[k]
    return np.concatenate([p, quat, s])


def tilt_deg(qa, qb):
    Ra = pin.Quaternion(np.asarray(qa)).normalized().toRotationMatrix()
    Rb = pin.Quaternion(np.asarray(qb)).normalized().toRotationMatrix()
    return math.degrees(math.acos(float(np.clip(Ra[:, 2] @ Rb[:, 2], -1.0, 1.0))))


def soles(robot, q):
    from dcm_walking.robot import icub
    robot.forward(q)
    return {s: robot.T_world(f).translation.copy() for s, f in (('l', icub.L_SOLE), ('r', icub.R_SOLE))}


def state_at(run, k):
    return run.diag[k]['state']


# ------------------------------------------------------------------------------ tests
def test_every_tick_published_once_and_recorded(run_a):
    k_end = k_of(T_END)
    assert run_a.bridge_rc == 0 and run_a.recorder_rc == 0, run_a.bridge_log[-2000:]
    assert sorted(run_a.js) == list(range(k_end + 1))
    assert run_a.duplicates == [], 'ticks published more than once: %s' % run_a.duplicates[:5]
    assert run_a.diag[k_end]['missed_ticks'] == '0'
    # every tick's command timed from its state (the control path as the bridge waits for it)
    assert int(run_a.diag[k_end]['control_path.count']) == k_end + 1
    assert 0 < float(run_a.diag[k_end]['control_path.median_ms']) < 1000
    rep = bag_is_complete(run_a.bag)
    ts = typestore()
    stamps = [stamp_ns(ts.deserialize_cdr(d, typ).header.stamp) // DT_NS
              for _, typ, _, d in read_bag(run_a.bag, '/joint_states')]
    assert stamps == list(range(k_end + 1)), 'bag /joint_states: %d messages' % len(stamps)
    assert rep.topics['/joint_command'] == k_end + 1
    assert rep.topics['/robot_description'] == 1


def test_bridge_alone_keeps_icub_standing_10s(run_a, robot):
    k10 = k_of(T_STAND)
    q0, q10 = q_of(run_a, robot, 0), q_of(run_a, robot, k10)
    tilt = max(tilt_deg(run_a.odom[0][1], run_a.odom[k][1]) for k in range(k10 + 1))
    s0, s10 = soles(robot, q0), soles(robot, q10)
    slip = max(np.linalg.norm(s10[s][:2] - s0[s][:2]) for s in 'lr')
    print('standing 10 s: max tilt %.3f deg, feet slip %.3f mm, base z %.4f -> %.4f m'
          % (tilt, slip * 1e3, q0[2], q10[2]))
    assert tilt < 2.0
    assert slip < 1e-3
    assert all(state_at(run_a, k) == 'running' for k in range(k10 + 1)), 'fell while standing'
    assert min(run_a.odom[k][0][2] for k in range(k10 + 1)) > q0[2] - 0.01
    assert abs(q10[2] - q0[2]) < 5e-3


def test_standing_zmp_from_foot_wrenches_is_under_the_com(run_a, robot):
    from dcm_walking.estimation.zmp import ZmpEstimator, ZmpEstimatorConfig, ZmpValidity
    from dcm_walking.robot import icub
    est = ZmpEstimator(ZmpEstimatorConfig(gravity=9.81, contact_force_threshold=20.0,
                                          support_margin=0.01, frozen_ticks=0,
                                          compensate_foot_mass=True),
                       robot.model, icub.L_FOOT_FT, icub.R_FOOT_FT)
    errs = []
    for k in range(k_of(1.0), k_of(T_STAND) + 1, 5):
        q = q_of(run_a, robot, k)
        robot.forward(q)
        com = robot.data.com[0].copy()
        T = [pin.SE3(robot.T_world(f)) for f in (icub.L_FOOT_FT, icub.R_FOOT_FT, icub.L_SOLE, icub.R_SOLE)]
        est.set_input(run_a.wrench[('l', k)], run_a.wrench[('r', k)], *T)
        est.advance()
        z = est.output()
        assert z.validity == ZmpValidity.OK and z.contact_left and z.contact_right, (k, z)
        # iCub convention: the foot pushes the leg up along the sensor's z, which points down
        assert run_a.wrench[('l', k)][2] < -100 and run_a.wrench[('r', k)][2] < -100
        errs.append(np.linalg.norm(z.p_world_zmp - com[:2]))
    print('ZMP - CoM projection: max %.2f mm, mean %.2f mm over %d ticks'
          % (max(errs) * 1e3, np.mean(errs) * 1e3, len(errs)))
    assert max(errs) < 5e-3


def test_bad_commands_rejected_counted_and_last_command_held(run_a, robot):
    kb0 = k_of(BAD_T0)
    kb1 = kb0 + BAD_TICKS * len(BAD_KINDS)
    # counter (diagnostics at t_k are published before the command for t_k is read)
    for k in range(0, kb0 + 1):
        assert run_a.diag[k]['rejected_commands'] == '0', k
    for k in range(kb0 + 1, kb1 + 1):
        assert int(run_a.diag[k]['rejected_commands']) == k - kb0, k
    assert run_a.diag[k_of(T_END)]['rejected_commands'] == str(BAD_TICKS * len(BAD_KINDS))
    # one warning per kind, naming the problem
    warns = [ln for ln in run_a.bridge_log.splitlines() if ln.startswith('[WARN]')]
    n = len(run_a.js[0][0])
    for needle in ("unknown joint 'no_such_joint'", 'position has %d entries, expected %d' % (n - 1, n),
                   'non-finite value', 'outside the joint limits: l_knee'):
        assert any(needle in ln for ln in warns), (needle, warns)
    # the last valid command (the posture) was held: nothing moved, although the valid part of
    # every bad command moves the elbows by 0.3 rad
    names = run_a.js[kb0][0]
    ref = run_a.js[kb0][1]
    drift = max(np.max(np.abs(run_a.js[k][1] - ref)) for k in range(kb0, kb1 + 1))  # push after kb1
    print('joint drift while bad commands came: %.2e rad' % drift)
    assert drift < 1e-4
    q0, q1 = q_of(run_a, robot, 0), q_of(run_a, robot, kb1)
    assert tilt_deg(q0[3:7], q1[3:7]) < 2.0
    assert all(state_at(run_a, k) == 'running' for k in range(kb1 + 1))
    # positive control: the same elbow move as a valid command does move the elbows
    ie = [names.index(j) for j in ELBOWS]
    moved = np.abs(run_a.js[k_of(T_END)][1][ie] - ref[ie])
    assert np.all(moved > 0.5 * ELBOW_MOVE), moved


def test_push_moves_the_base_and_is_recorded(run_a):
    kp = k_of(PUSH_T)
    y = lambda k: run_a.odom[k][0][1]   # noqa: E731
    quiet = max(abs(y(k) - y(k_of(BAD_T0))) for k in range(k_of(BAD_T0), kp + 1))
    peak = max(y(k) - y(kp) for k in range(kp, k_of(CONTROL_T)))
    print('base y: quiet drift %.3f mm before the push, +%.2f mm after' % (quiet * 1e3, peak * 1e3))
    assert quiet < 2e-4
    assert y(kp + 1) - y(kp) > 0 and peak > 3e-3, peak
    # recorded: two stamped wrenches on /sim/push, root_link, +50 N then 0
    ts = typestore()
    pushes = [ts.deserialize_cdr(d, typ) for _, typ, _, d in read_bag(run_a.bag, '/sim/push')]
    assert [(stamp_ns(m.header.stamp), m.header.frame_id, m.wrench.force.y) for m in pushes] == [
        (k_of(PUSH_T) * DT_NS, 'root_link', PUSH_F), (k_of(PUSH_T + PUSH_D) * DT_NS, 'root_link', 0.0)]


def test_two_lockstep_runs_give_bit_identical_joint_states(run_a, run_b):
    assert len(run_a.js_raw) == len(run_b.js_raw) == k_of(T_END) + 1
    first_diff = next((i for i, (a, b) in enumerate(zip(run_a.js_raw, run_b.js_raw)) if a != b), None)
    assert first_diff is None, 'runs differ from tick %d' % first_diff
    # and the runs really are not trivial: the robot moved (push, elbows)
    assert run_a.js_raw[0] != run_a.js_raw[-1]


def test_start_barrier_waits_for_the_wrench_readers_and_names_the_missing_ones(tmp_path):
    """The bridge's start barrier counts each foot's wrench readers (the dcm_controller's tick
    waits for both wrenches of a stamp: one lost at tick 0 held a lockstep run 60 s). With one
    expected and none there, it waits startup_timeout_s and names the two topics, and only them."""
    domain = ros.pick_domain_id()
    bridge = NodeProc('sim_bridge', GRAPH_NODES['sim_bridge'], graph_env(domain),
                      str(tmp_path / 'sim_bridge.log'),
                      overrides={'lockstep': True, 'sensors': 'ideal', 'startup_wait_subscribers': 0,
                                 'startup_wait_imu_subscribers': 0, 'startup_wait_diagnostics_subscribers': 0,
                                 'startup_wait_wrench_subscribers': 1, 'startup_wait_odom_subscribers': 0,
                                 'startup_timeout_s': 2.0, 'max_sim_time': 0.1})
    try:
        assert bridge.wait_log('startup: after 2.0 s, subscribers of', 90.0), bridge.log()
        line = [ln for ln in bridge.log().splitlines() if 'startup: after' in ln][0]
        assert line.endswith('subscribers of /ft/l_foot/wrench 0 of 1, /ft/r_foot/wrench 0 of 1'), line
    finally:
        bridge.close()
