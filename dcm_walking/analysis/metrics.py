"""Run metrics recomputed from a bag (or a bag cut short): distance, speed, fall, tracking errors.

ROS-free: messages are decoded with rosbags' Jazzy typestore from the raw CDR the recorder wrote.
The same function fills summary.json (walk.py) and metrics.json (scripts/analyze.py), so the two
cannot disagree.
"""
from __future__ import annotations

import math
import struct
from dataclasses import dataclass, field

import numpy as np

from dcm_walking import contract


def _typestore():
    from rosbags.typesys import Stores, get_typestore
    return get_typestore(Stores.ROS2_JAZZY)


def _t(stamp) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


def _yaw(q) -> float:
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


@dataclass
class RunData:
    """Decoded time series of one run (numpy arrays, time in sim seconds)."""
    truncated: bool = False
    odom_t: np.ndarray = None
    odom_p: np.ndarray = None       # (N,3) base position
    odom_yaw: np.ndarray = None
    meas_t: np.ndarray = None
    meas: dict = field(default_factory=dict)   # name -> (N,3) translation
    meas_yaw: dict = field(default_factory=dict)
    goals: list = field(default_factory=list)  # (t_apply, vx, vy, wz)
    footsteps: list = field(default_factory=list)  # (foot, t_impact, x, y, yaw)
    diagnostics: dict = field(default_factory=dict)  # node -> list of (t, {key: value})
    counts: dict = field(default_factory=dict)
    sim_time_end: float = 0.0
    log_ns: dict = field(default_factory=dict)   # topic -> {header stamp ns: recorder receive ns}
    goal_poses: list = field(default_factory=list)   # (t_apply, x, y, yaw) from /walking/goal_pose
    states: list = field(default_factory=list)       # (stamp_s, record) from /walking/state
    tf_grid: dict = field(default_factory=dict)      # whole-second stamp ns -> raw /tf (ground truth)


STAMP_ONLY = ('/joint_states', '/joint_command')
TF_GRID_NS = 1_000_000_000    # /tf kept every second of sim time (for the goal-pose errors)


def load_run(bag_path: str, with_diag_series: bool = True) -> RunData:
    from dcm_walking.bag import inspect, read_messages
    ts = _typestore()
    rd = RunData()
    rd.truncated = bool(inspect(bag_path).truncated)
    odom_t, odom_p, odom_yaw = [], [], []
    meas_names = contract.reference_joint_names('/walking/measured')
    meas_t, meas = [], {n: [] for n in meas_names}
    meas_yaw = {n: [] for n in meas_names}
    want = ['/ground_truth/odom', '/walking/measured', '/walking/cmd_vel', '/walking/footsteps',
            '/diagnostics', '/clock', '/walking/goal_pose', '/walking/state', '/tf'] + list(STAMP_ONLY)
    steps_by_key = {}
    for topic, typ, log_ns, data in read_messages(bag_path, topics=want):
        rd.counts[topic] = rd.counts.get(topic, 0) + 1
        if topic in STAMP_ONLY:      # header.stamp only, read from the bytes (no deserialization)
            sec, nsec = struct.unpack_from('<iI', data, 4)
            rd.log_ns.setdefault(topic, {}).setdefault(sec * 1_000_000_000 + nsec, log_ns)
            continue
        if topic == '/tf':           # the first transform's stamp; kept on the whole-second grid
            if len(data) >= 16:
                sec, nsec = struct.unpack_from('<iI', data, 8)
                t_ns = sec * 1_000_000_000 + nsec
                if t_ns % TF_GRID_NS == 0:
                    rd.tf_grid[t_ns] = bytes(data)
            continue
        if topic == '/walking/state':
            import json
            m = ts.deserialize_cdr(data, typ)
            try:
                rec = json.loads(m.data)
                rd.states.append((float(rec.get('stamp_s', 0.0)), rec))
            except (ValueError, TypeError):
                pass
            continue
        if topic == '/clock':
            m = ts.deserialize_cdr(data, typ)
            rd.sim_time_end = max(rd.sim_time_end, _t(m.clock))
            continue
        m = ts.deserialize_cdr(data, typ)
        if topic == '/ground_truth/odom':
            odom_t.append(_t(m.header.stamp))
            p = m.pose.pose.position
            odom_p.append((p.x, p.y, p.z))
            odom_yaw.append(_yaw(m.pose.pose.orientation))
        elif topic == '/walking/measured':
            if not m.points:
                continue
            meas_t.append(_t(m.header.stamp))
            pt = m.points[0]
            idx = {n: i for i, n in enumerate(m.joint_names)}
            for n in meas_names:
                if n in idx:
                    tr = pt.transforms[idx[n]]
                    meas[n].append((tr.translation.x, tr.translation.y, tr.translation.z))
                    meas_yaw[n].append(_yaw(tr.rotation))
                else:
                    meas[n].append((np.nan,) * 3)
                    meas_yaw[n].append(np.nan)
        elif topic == '/walking/cmd_vel':
            rd.goals.append((_t(m.header.stamp), m.twist.linear.x, m.twist.linear.y, m.twist.angular.z))
        elif topic == '/walking/goal_pose':
            rd.goal_poses.append((_t(m.header.stamp), m.pose.position.x, m.pose.position.y,
                                  _yaw(m.pose.orientation)))
        elif topic == '/walking/footsteps':
            # each message is the current plan from its first kept step on (past steps are
            # dropped on replanning): it replaces the stored steps from its first impact time on
            if m.poses:
                t_first = min(_t(ps.header.stamp) for ps in m.poses)
                for key in [k for k, f in steps_by_key.items() if f[1] >= t_first - 1e-6]:
                    del steps_by_key[key]
            for ps in m.poses:
                t_imp = _t(ps.header.stamp)
                steps_by_key[(ps.header.frame_id, round(t_imp, 3))] = (
                    ps.header.frame_id, t_imp, ps.pose.position.x, ps.pose.position.y,
                    _yaw(ps.pose.orientation))
        elif topic == '/diagnostics':
            for st in m.status:
                kv = {k.key: k.value for k in st.values}
                t = _t(m.header.stamp)
                if with_diag_series or 'state' in kv:
                    rd.diagnostics.setdefault(st.name, []).append((t, kv))
                else:
                    rd.diagnostics[st.name] = [(t, kv)]
    rd.footsteps = sorted(steps_by_key.values(), key=lambda f: f[1])
    rd.odom_t = np.array(odom_t)
    rd.odom_p = np.array(odom_p).reshape(-1, 3)
    rd.odom_yaw = np.unwrap(np.array(odom_yaw)) if odom_yaw else np.zeros(0)
    rd.meas_t = np.array(meas_t)
    rd.meas = {k: np.array(v).reshape(-1, 3) for k, v in meas.items()}
    rd.meas_yaw = {k: np.array(v) for k, v in meas_yaw.items()}
    if rd.odom_t.size:
        rd.sim_time_end = max(rd.sim_time_end, float(rd.odom_t[-1]))
    return rd


def _last_kv(rd: RunData, node: str) -> dict:
    series = rd.diagnostics.get(node) or []
    return series[-1][1] if series else {}


def _rms(a: np.ndarray):
    a = a[np.all(np.isfinite(a), axis=1)] if a.ndim == 2 else a[np.isfinite(a)]
    if a.size == 0:
        return None
    return float(np.sqrt(np.mean(np.sum(a * a, axis=1)))) if a.ndim == 2 else float(np.sqrt(np.mean(a * a)))


FALL_MARGIN_S = 1.0  #: [s] distance / speed of a run that fell are taken this long before the fall
#: [s] steady_speed_mps skips this much of the walking window: the start from standing (initial
#: double support 0.6 s, then the first steps accelerate the CoM) is not walking at speed
STEADY_SKIP_S = 2.0


def walking_window(rd: RunData):
    """(t_start, t_end): from the first non-zero goal to the zero goal after it (or the run end)."""
    t0 = t1 = None
    for t, vx, vy, wz in sorted(rd.goals):
        moving = abs(vx) > 1e-9 or abs(vy) > 1e-9 or abs(wz) > 1e-9
        if moving and t0 is None:
            t0 = t
        elif not moving and t0 is not None and t1 is None:
            t1 = t
    end = rd.sim_time_end
    if t0 is None:
        return None, None
    return t0, (t1 if t1 is not None and t1 < end else end)


def compute_metrics(rd: RunData) -> dict:
    out: dict = {'truncated': rd.truncated, 'sim_time_s': rd.sim_time_end, 'message_counts': rd.counts}
    # -- fall --------------------------------------------------------------------------------------
    bridge = _last_kv(rd, 'sim_bridge')
    fall_t = None
    for t, kv in rd.diagnostics.get('sim_bridge', []):
        if kv.get('state') == 'fallen':
            fall_t = float(kv.get('fall_time_s', t))
            break
    # -- distance, speed, yaw ---------------------------------------------------------------------
    # After a fall only what was walked counts: distance and mean speed are taken FALL_MARGIN_S
    # before the fall was detected (base below fall_base_height), not from the slide to the floor.
    if rd.odom_t.size:
        from dcm_walking.robot.icub import BASE_YAW_OFFSET
        p0, yaw0 = rd.odom_p[0], rd.odom_yaw[0]
        # heading of the robot (root_link's x axis points backward on iCub)
        yaw0 = yaw0 + BASE_YAW_OFFSET
        heading = np.array([math.cos(yaw0), math.sin(yaw0)])
        d = rd.odom_p[:, :2] - p0[:2]
        fwd = d @ heading
        i_end = rd.odom_t.size - 1
        if fall_t is not None:
            i_end = max(0, min(i_end, int(np.searchsorted(rd.odom_t, fall_t - FALL_MARGIN_S))))
        out['distance_m'] = float(fwd[i_end])
        out['path_length_m'] = float(np.sum(np.linalg.norm(np.diff(rd.odom_p[:, :2], axis=0), axis=1)))
        yaw_u = np.unwrap(rd.odom_yaw)  # a turn through +-pi must not wrap
        out['yaw_turned_rad'] = float(yaw_u[i_end] - yaw_u[0])
        t0, t1 = walking_window(rd)
        if t0 is not None and fall_t is not None:
            t1 = min(t1, fall_t - FALL_MARGIN_S)
        if t0 is not None and t1 > t0:
            i0 = int(np.searchsorted(rd.odom_t, t0))
            i1 = min(int(np.searchsorted(rd.odom_t, t1)), rd.odom_t.size - 1)
            def speed(ia):   # forward speed between samples ia and i1
                return float((fwd[i1] - fwd[ia]) / (rd.odom_t[i1] - rd.odom_t[ia]))
            if i1 > i0:
                out['mean_speed_mps'] = speed(i0)
                out['walking_window_s'] = [float(rd.odom_t[i0]), float(rd.odom_t[i1])]
            i2 = int(np.searchsorted(rd.odom_t, t0 + STEADY_SKIP_S))
            if i1 > i2:
                out['steady_speed_mps'] = speed(i2)
        out.setdefault('mean_speed_mps', None)
        out.setdefault('steady_speed_mps', None)
        out['base_height_min_m'] = float(rd.odom_p[:, 2].min())
    else:
        out.update(distance_m=None, mean_speed_mps=None, steady_speed_mps=None, yaw_turned_rad=None)
    out['fell'] = fall_t is not None
    out['fall_time_s'] = fall_t
    out['missed_ticks'] = int(bridge['missed_ticks']) if 'missed_ticks' in bridge else None
    for key in ('deadline_misses', 'stale_commands', 'rejected_commands'):
        out[key] = int(bridge[key]) if key in bridge else None
    ctrl = _last_kv(rd, 'dcm_controller')
    # MPC health: infeasible = OSQP said (primal/dual) infeasible, always false since the ZMP
    # constraints are softened; fallback = eq. (7) used instead; slack = the softened (10) active;
    # equality_solves = ticks solved by the equality KKT map, no ZMP constraint active
    out['mpc'] = ({k: int(ctrl['mpc_' + k + '_count']) for k in ('infeasible', 'fallback', 'slack')
                   if 'mpc_' + k + '_count' in ctrl}
                  if ctrl.get('controller') == 'predictive' else None)
    if out['mpc'] is not None and 'mpc_equality_solves' in ctrl:
        out['mpc']['equality_solves'] = int(ctrl['mpc_equality_solves'])   # ticks without OSQP
    # landings moved by the DCM step adjustment (planning/step_adjustment.py), None when it is off
    plan = _last_kv(rd, 'planner')
    out['step_adjustments'] = int(plan['step_adjustments']) if 'step_adjustments' in plan else None
    # -- steps -------------------------------------------------------------------------------------
    if rd.footsteps:
        t_end = fall_t if fall_t is not None else rd.sim_time_end
        t_walk0 = walking_window(rd)[0]
        out['steps_taken'] = (int(sum(1 for f in rd.footsteps if t_walk0 < f[1] <= t_end))
                              if t_walk0 is not None else 0)
    else:
        out['steps_taken'] = None
    # -- tracking ----------------------------------------------------------------------------------
    if rd.meas_t.size:
        m = rd.meas
        sel = np.ones(rd.meas_t.size, dtype=bool)
        if fall_t is not None:
            sel = rd.meas_t < fall_t
        err = lambda a, b: (m[a][sel, :2] - m[b][sel, :2])  # noqa: E731
        out['rms_dcm_m'] = _rms(err('dcm', 'dcm_ref'))
        out['rms_com_m'] = _rms(err('com', 'com_ref'))
        zvalid = sel & (m['zmp'][:, 2] > 0.5)
        zerr = m['zmp'][zvalid, :2] - m['zmp_des'][zvalid, :2]
        out['rms_zmp_m'] = _rms(zerr)
        out['max_dcm_err_m'] = float(np.nanmax(np.linalg.norm(err('dcm', 'dcm_ref'), axis=1))) if sel.any() else None
        feet = {}
        for foot in ('l_sole', 'r_sole'):
            e = m[foot][sel] - m[foot + '_ref'][sel]
            e = e[np.all(np.isfinite(e), axis=1)]
            if e.size:
                feet[foot] = {'max_abs_m': [float(x) for x in np.abs(e).max(axis=0)],
                              'rms_m': [float(x) for x in np.sqrt((e ** 2).mean(axis=0))]}
        out['foot_position_error'] = feet
        out['max_foot_position_error_m'] = (max(float(np.max(v['max_abs_m'])) for v in feet.values())
                                            if feet else None)
    else:
        out.update(rms_dcm_m=None, rms_com_m=None, rms_zmp_m=None, foot_position_error={},
                   max_foot_position_error_m=None)
    out['goal_poses'] = goal_pose_errors(rd)
    # -- compute times (cumulative stats from each node's last diagnostics) -----------------------
    out['compute_ms'] = compute_times(rd)
    return out


def compute_times(rd: RunData) -> dict:
    """{node: {stage: {mean, p99, max}}} from each node's last /diagnostics carrying statistics.

    Wall-clock dependent: kept out of metrics.json (which must be identical for two lockstep runs).
    """
    compute = {}
    for node, series in rd.diagnostics.items():
        kv = {}
        for _, item in reversed(series):
            if any(k.endswith('.mean_ms') for k in item):
                kv = item
                break
        stages = {}
        for k, v in kv.items():
            if k.endswith(('.mean_ms', '.median_ms', '.p99_ms', '.max_ms')):
                stage, stat = k.rsplit('.', 1)
                try:
                    stages.setdefault(stage, {})[stat[:-3]] = float(v)
                except ValueError:
                    stages.setdefault(stage, {})[stat[:-3]] = None
        if stages:
            compute[node] = stages
    for node, cpu in cpu_per_tick(rd).items():
        compute.setdefault(node, {})['cpu_per_tick'] = {'mean': cpu}
    path = control_path_ms(rd)
    if path:
        compute['graph'] = {'control_path': path}
        rtf = steady_rtf(rd)
        if rtf is not None:
            compute['graph']['rtf_steady'] = {'mean': rtf}
    return compute


def steady_rtf(rd: RunData, t_from: float = 1.0):
    """Sim seconds per wall second from t_from to the end of the run, by the recorder's receive
    times of /joint_states (start-up, imports and discovery excluded, unlike summary's rtf)."""
    js = rd.log_ns.get('/joint_states', {})
    ts = sorted(t for t in js if t >= t_from * 1e9 - 1)
    if len(ts) < 2 or js[ts[-1]] <= js[ts[0]]:
        return None
    return (ts[-1] - ts[0]) / (js[ts[-1]] - js[ts[0]])


def _mid_feet(tf_raw: bytes):
    """(x, y, yaw) of the mid-feet point (the unicycle point) from a /tf message: the soles'
    ground-truth poses (the recorder builds /tf from the simulator's state)."""
    m = _typestore().deserialize_cdr(tf_raw, 'tf2_msgs/msg/TFMessage')
    soles = {t.child_frame_id: t.transform for t in m.transforms if t.child_frame_id in ('l_sole', 'r_sole')}
    if len(soles) != 2:
        return None
    l, r = soles['l_sole'], soles['r_sole']
    yl, yr = _yaw(l.rotation), _yaw(r.rotation)
    yaw = yl + 0.5 * math.atan2(math.sin(yr - yl), math.cos(yr - yl))
    return 0.5 * (l.translation.x + r.translation.x), 0.5 * (l.translation.y + r.translation.y), yaw


def _accepted_goals(rd: RunData):
    """([(t, x, y, yaw)] of the goal poses the planner accepted, [start time of every accepted
    goal]) from /walking/state (refused poses never appear there); without /walking/state in the
    bag, every /walking/goal_pose and /walking/cmd_vel message."""
    if not rd.states:
        return list(rd.goal_poses), sorted([g[0] for g in rd.goals] + [g[0] for g in rd.goal_poses])
    seen, poses, starts = set(), [], []
    for _, rec in rd.states:
        g = rec.get('goal') or {}
        key = (g.get('type'), g.get('accepted_s'))
        if g.get('accepted_s') is None or key in seen:
            continue
        seen.add(key)
        starts.append(float(g['accepted_s']))
        if g.get('type') == 'pose':
            poses.append((float(g['accepted_s']), float(g['x']), float(g['y']), float(g['yaw'])))
    return poses, sorted(starts)


def goal_pose_errors(rd: RunData) -> list:
    """Per /walking/goal_pose: where the robot's mid feet ended, at the last whole second
    before the next goal (pose or velocity) or the end of the run, and the walking state then:
    [{t, x, y, yaw, evaluated_at_s, position_error_m, heading_error_rad, state,
    odometry_position_error_m, odometry_heading_error_rad}]. position/heading: ground truth (the
    simulator's soles, /tf); odometry_*: the robot's own estimate (/walking/measured l_sole,
    r_sole), in whose odom frame the goal is given -- their difference is the odometry's drift."""
    out = []
    poses, starts = _accepted_goals(rd)
    for t, x, y, yaw in poses:
        later = [s for s in starts if s > t + 1e-9]
        t_end = min(later) if later else rd.sim_time_end
        grid = [k for k in rd.tf_grid if k <= t_end * 1e9 + 1]
        rec = {'t': t, 'x': x, 'y': y, 'yaw': yaw, 'evaluated_at_s': None, 'position_error_m': None,
               'heading_error_rad': None, 'state': None, 'odometry_position_error_m': None,
               'odometry_heading_error_rad': None}
        if grid:
            k = max(grid)
            mid = _mid_feet(rd.tf_grid[k])
            if mid is not None:
                dyaw = mid[2] - yaw
                rec.update(evaluated_at_s=k / 1e9, position_error_m=math.hypot(mid[0] - x, mid[1] - y),
                           heading_error_rad=abs(math.atan2(math.sin(dyaw), math.cos(dyaw))))
            st = [r for ts, r in rd.states if ts <= k / 1e9 + 1e-9]
            rec['state'] = st[-1]['state'] if st else None
            i = int(np.searchsorted(rd.meas_t, k / 1e9 + 1e-9)) - 1 if rd.meas_t.size else -1
            if i >= 0 and 'l_sole' in rd.meas and 'r_sole' in rd.meas:
                pl, pr = rd.meas['l_sole'][i], rd.meas['r_sole'][i]
                yl, yr = rd.meas_yaw['l_sole'][i], rd.meas_yaw['r_sole'][i]
                ym = yl + 0.5 * math.atan2(math.sin(yr - yl), math.cos(yr - yl)) - yaw
                if np.isfinite([pl[0], pl[1], pr[0], pr[1], ym]).all():
                    rec.update(odometry_position_error_m=float(math.hypot(0.5 * (pl[0] + pr[0]) - x,
                                                                           0.5 * (pl[1] + pr[1]) - y)),
                               odometry_heading_error_rad=float(abs(math.atan2(math.sin(ym), math.cos(ym)))))
        out.append(rec)
    return out


def cpu_per_tick(rd: RunData, t_from: float = 1.0, period_s: float = 0.01) -> dict:
    """{node: CPU ms per control tick} between the node's first statistics report at or after
    t_from (start-up excluded) and its last one, from `process.cpu_s` (every thread)."""
    out = {}
    for node, series in rd.diagnostics.items():
        pts = [(t, float(kv['process.cpu_s'])) for t, kv in series
               if 'process.cpu_s' in kv and t >= t_from - 1e-9]
        if len(pts) >= 2 and pts[-1][0] > pts[0][0]:
            out[node] = 1e3 * (pts[-1][1] - pts[0][1]) / ((pts[-1][0] - pts[0][0]) / period_s)
    return out


def control_path_ms(rd: RunData) -> dict:
    """Control path: from the recorder's receipt of /joint_states stamped t_k to its receipt of
    /joint_command stamped t_k (bridge -> dcm_controller -> wbc -> bridge, as one more reader
    sees it), over every tick with both: {mean, median, p99, max} in ms."""
    js, jc = rd.log_ns.get('/joint_states', {}), rd.log_ns.get('/joint_command', {})
    d = np.array([(jc[t] - js[t]) / 1e6 for t in js if t in jc])
    if d.size == 0:
        return {}
    return {'mean': float(d.mean()), 'median': float(np.median(d)), 'p99': float(np.percentile(d, 99)),
            'max': float(d.max())}
