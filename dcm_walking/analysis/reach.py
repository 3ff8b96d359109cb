"""Kinematic reach of a gait: the planner's references tracked by the whole-body IK alone.

No physics, no DCM feedback: the trajectory optimization layer (footsteps, DCM / CoM plan, swing
feet) feeds the IK of eq. (19) in position mode, integrated at the control period. What comes
out is whether the gait fits iCub's joint ranges: the smallest distance of each leg joint to its
limits over the walk, the IK's tracking errors and the ticks where the hard tasks could not be
met. A gait that drives a joint onto its stop here cannot do better on the robot (measured: the
0.85 s / 0.20 m paper gait at 0.51 m CoM height has the ankle pitch on its stop at 0.2 m/s, and
every architecture fell from about 0.22 m/s).
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
import pinocchio as pin

from dcm_walking.planning import WalkingPlanner
from dcm_walking.planning.walking_planner import InitialState, SolePose
from dcm_walking.robot.icub import IcubModel, R_world_torso_upright, standing_posture
from dcm_walking.wbc import WbcReferences, WholeBodyIK

#: leg joints watched by default (left leg; the gait is symmetric)
DEFAULT_JOINTS = ('l_hip_pitch', 'l_hip_roll', 'l_knee', 'l_ankle_pitch', 'l_ankle_roll')


@dataclass
class ReachResult:
    speed: float                    #: forward speed goal [m/s]
    duration: float                 #: walked (sim) time [s]
    com_distance: float             #: planned CoM x at the end [m]
    margins: dict = field(default_factory=dict)   #: joint -> (to lower limit, to upper limit) [rad], minima
    worst_time: dict = field(default_factory=dict)  #: joint -> time of its smallest margin [s]
    max_foot_error: float = 0.0     #: IK foot position error after the first second [m]
    max_com_error: float = 0.0      #: IK CoM error after the first second [m]
    relaxed_ticks: int = 0          #: ticks the hard tasks were infeasible (relaxed / held)

    def min_margin(self, joint: str) -> float:
        return float(min(self.margins[joint]))


def _rz(yaw: float) -> np.ndarray:
    return pin.utils.rpyToMatrix(0.0, 0.0, yaw)


def kinematic_walk(robot: IcubModel, wbc_cfg, posture, planner_cfg, foot_width: float,
                   com_x_offset: float, speed: float, duration: float = 8.0,
                   start: float = 1.0, joints=DEFAULT_JOINTS) -> ReachResult:
    """Walk straight at `speed` (goal applied at `start`) for `duration` s, kinematically (the IK
    integrates its own command: position mode, whatever mode wbc_cfg is for)."""
    ik = WholeBodyIK(robot, replace(wbc_cfg, mode='position'))
    q0 = standing_posture(robot, posture)
    ik.reset(q0)
    planner = WalkingPlanner(planner_cfg)
    planner.initialize(InitialState(0.0, SolePose(0.0, foot_width / 2, 0.0, 0.0),
                                    SolePose(0.0, -foot_width / 2, 0.0, 0.0), (com_x_offset, 0.0)))
    R_torso_upright = R_world_torso_upright(robot, wbc_cfg.frame_torso)
    R_base0 = pin.XYZQUATToSE3(q0[:7]).rotation
    idx = [robot.joint_index(j) for j in joints]
    lo, hi = robot.lower[idx], robot.upper[idx]
    res = ReachResult(speed=speed, duration=duration, com_distance=0.0,
                      margins={j: [np.inf, np.inf] for j in joints},
                      worst_time={j: 0.0 for j in joints})
    dt = wbc_cfg.dt
    goal_set = False
    p = None
    for k in range(int(round(duration / dt))):
        t = k * dt
        if not goal_set and t >= start - 1e-9:
            planner.set_goal(forward=speed, yaw_rate=0.0, lateral=0.0, t_apply=1.0)
            goal_set = True
        planner.advance(t)
        planner.ensure_horizon(t)
        p = planner.state_at(t)
        q_t = p.quat_world_torso
        ref = WbcReferences(
            np.r_[p.p_world_com[:2], posture.com_height], np.asarray(p.v_world_com, float),
            pin.SE3(_rz(p.yaw_world_lsole), np.asarray(p.p_world_lsole, float)),
            np.r_[p.v_world_lsole, 0.0, 0.0, p.yaw_rate_world_lsole],
            pin.SE3(_rz(p.yaw_world_rsole), np.asarray(p.p_world_rsole, float)),
            np.r_[p.v_world_rsole, 0.0, 0.0, p.yaw_rate_world_rsole],
            pin.Quaternion(q_t[3], q_t[0], q_t[1], q_t[2]).matrix() @ R_torso_upright,
            _rz(p.yaw_world_torso) @ R_base0)
        reason = ik.set_input(ref)
        if reason:
            raise RuntimeError('IK refused the planner reference at t=%.2f: %s' % (t, reason))
        ik.advance()
        o = ik.output()
        if o.status != 'solved':
            res.relaxed_ticks += 1
        if t >= start:
            e = o.tracking_errors
            res.max_foot_error = max(res.max_foot_error, e['l_foot_pos'], e['r_foot_pos'])
            res.max_com_error = max(res.max_com_error, e['com'])
        s = o.s_command[idx]
        for j, sj, l, h in zip(joints, s, lo, hi):
            m = res.margins[j]
            if min(sj - l, h - sj) < min(m):
                res.worst_time[j] = t
            m[0], m[1] = min(m[0], sj - l), min(m[1], h - sj)
    res.margins = {j: (float(a), float(b)) for j, (a, b) in res.margins.items()}
    res.com_distance = float(p.p_world_com[0]) if p is not None else 0.0
    return res
