"""The wbc node's tick, without ROS: "prepare robot" (a min-jerk joint move to the walking
posture), then the whole-body QP IK of eq. (14)-(19) on the planner's feet / torso references
and the dcm_controller's CoM command (dcm_walking/nodes/wbc.py only converts messages).

Per tick: advance(t_ns, s, sdot, com, base, ref) -> WbcTickOutput; `phase` is waiting ->
preparing -> walking. Mode position: joint positions (+ velocity feed-forward); mode velocity:
joint velocities (while preparing: the min-jerk velocity plus a P law on the posture error).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import List, Optional

import numpy as np
import pinocchio as pin

from dcm_walking.planning.geometry import quat_xyzw_to_yaw
from dcm_walking.robot.icub import R_world_torso_upright, standing_posture
from dcm_walking.wbc import (MinJerkJointInterpolator, PrepareRobotConfig, WbcReferences,
                             WholeBodyIK)


@dataclass(frozen=True)
class WbcTickConfig:
    control_period: float          #: [s]
    prepare_duration: float        #: [s] of the min-jerk move to the walking posture
    velocity_posture_gain: float   #: [1/s] P law on the posture error while preparing (velocity)


@dataclass
class WbcTickOutput:
    command: Optional[np.ndarray]      #: controlled joints: positions (position) / velocities
    feed_forward: Optional[np.ndarray]  #: position mode: joint velocities, else None
    warnings: List[tuple]              #: (key, text) to log, rate-limited


def se3(p, q_xyzw) -> pin.SE3:
    q = pin.Quaternion(float(q_xyzw[3]), float(q_xyzw[0]), float(q_xyzw[1]), float(q_xyzw[2]))
    q.normalize()
    return pin.SE3(q.matrix(), np.asarray(p, float))


class WbcTick:
    def __init__(self, robot, wbc_config, posture, config: WbcTickConfig):
        self.robot, self.c = robot, config
        self.ik = WholeBodyIK(robot, wbc_config)   # raises naming an unknown joint / frame
        self.mode = wbc_config.mode
        q_walk = standing_posture(robot, posture)
        self.s_walk = q_walk[7:].copy()
        # planner torso references are world rotations (yaw, pitch) of the upright chest
        self.R_torso_upright = R_world_torso_upright(robot, wbc_config.frame_torso)
        # root_link orientation of the walking posture (facing +x); rotated by the heading yaw
        self.R_base_walk = pin.XYZQUATToSE3(q_walk[:7]).rotation
        self.ctrl_idx = robot.joint_indices(list(wbc_config.controlled_joints))
        self.prepare = MinJerkJointInterpolator(PrepareRobotConfig(config.prepare_duration))
        self.phase = 'waiting'
        self.t_prepare0 = None
        self.last_command = None
        self._memo = None        # (reference, sample, task references) of _task_references
        self.out = None                 # the IK's last output
        # velocity mode with a command delay: the references of the tick the command acts at
        # (the IK evaluates the state predicted for it, qp_ik.WbcConfig.command_delay_ticks)
        d = wbc_config.command_delay_ticks if self.mode == 'velocity' else 0
        self.lead_s = d * config.control_period
        self.lead_ns = int(round(self.lead_s * 1e9))

    def _q_measured(self, s, base_p, base_q):
        return self.robot.make_q(base_p, se3(base_p, base_q).rotation, s)

    def advance(self, t_ns, s, sd, com_p, com_v, base_p, base_q, ref, timers) -> WbcTickOutput:
        if self.phase == 'waiting':
            self.prepare.set_input(s, self.s_walk)
            self.phase, self.t_prepare0 = 'preparing', t_ns
        if self.phase == 'preparing':
            with timers.stage('prepare'):
                if t_ns > self.t_prepare0:
                    self.prepare.advance(self.c.control_period)
                o = self.prepare.output()
            ff = None
            if self.mode == 'position':
                cmd, ff = o.s[self.ctrl_idx], o.sdot[self.ctrl_idx]
            else:
                cmd = (o.sdot + self.c.velocity_posture_gain * (o.s - s))[self.ctrl_idx]
            if o.done and ref is not None:
                q0 = self._q_measured(s, base_p, base_q)
                q0[7:] = o.s if self.mode == 'position' else s
                self.ik.reset(q0)
                self.phase = 'walking'
            return self._out(cmd, ff, [])
        if ref is None:
            return self._out(self.last_command, None,
                             [('noref', 'wbc: no reference yet; last command held')])
        refs = WbcReferences(
            p_world_com=np.asarray(com_p, float) + self.lead_s * np.asarray(com_v, float), v_world_com=com_v,
            **self._task_references(ref, t_ns))
        with timers.stage('ik', cpu=True):
            reason = self.ik.set_input(refs, self._q_measured(s, base_p, base_q))
            self.ik.advance()
            out = self.out = self.ik.output()
        warnings = []
        if reason:
            warnings.append((None, 'wbc: input rejected (%s); last command held' % reason))
        elif out.status == 'relaxed':
            warnings.append(('relaxed', 'wbc: %s' % out.reason))
        ff = None
        if self.mode == 'position':
            cmd, ff = out.s_command[self.ctrl_idx], out.sdot_command[self.ctrl_idx]
        else:
            cmd = out.sdot_command[self.ctrl_idx]
        if not np.isfinite(cmd).all() or (ff is not None and not np.isfinite(ff).all()):
            warnings.append(('nan', 'wbc: non-finite command; last command held'))
            cmd, ff = self.last_command, None
        return self._out(cmd, ff, warnings)

    def _task_references(self, ref, t_ns) -> dict:
        """The feet, torso and base references of the planner's reference at t_ns (the same
        objects for the same reference and sample, so that a look-ahead's checks hold)."""
        k = ref.index(t_ns + self.lead_ns)
        memo = self._memo
        if memo is not None and memo[0] is ref and memo[1] == k:
            return memo[2]
        yaw = float(quat_xyzw_to_yaw(ref.quat['torso'][k]))
        parts = dict(
            T_world_lsole=se3(ref.pos['l_sole'][k], ref.quat['l_sole'][k]),
            v_world_lsole=np.concatenate([ref.lin['l_sole'][k], ref.ang['l_sole'][k]]),
            T_world_rsole=se3(ref.pos['r_sole'][k], ref.quat['r_sole'][k]),
            v_world_rsole=np.concatenate([ref.lin['r_sole'][k], ref.ang['r_sole'][k]]),
            R_world_torso=se3((0, 0, 0), ref.quat['torso'][k]).rotation @ self.R_torso_upright,
            R_world_base=pin.utils.rpyToMatrix(0.0, 0.0, yaw) @ self.R_base_walk)
        self._memo = (ref, k, parts)
        return parts

    def look_ahead(self, t_ns: int, ref) -> Optional[str]:
        """Ahead of the walking tick at t_ns (after the previous command is out), the part of
        the IK that does not need that tick's CoM command nor its measured state
        (WholeBodyIK.look_ahead); that tick then only completes it. Returns a refusal reason
        or None; nothing is done before walking or without a reference."""
        if self.phase != 'walking' or ref is None:
            return None
        return self.ik.look_ahead(WbcReferences(p_world_com=None, v_world_com=None,
                                                **self._task_references(ref, t_ns)))

    def prepare_measured(self, s) -> Optional[str]:
        """Velocity mode, walking: the IK's part that needs only the joint positions s of the
        next tick (WholeBodyIK.prepare_measured), when its joint state arrives, before its base
        estimate and CoM command; that tick then only completes it. Returns a refusal reason or
        None; nothing is done in position mode (its look_ahead does more) or before walking."""
        if self.phase != 'walking' or self.mode != 'velocity':
            return None
        return self.ik.prepare_measured(s)

    def _out(self, cmd, ff, warnings) -> WbcTickOutput:
        if cmd is not None:
            self.last_command = np.asarray(cmd, float)
        return WbcTickOutput(command=self.last_command if cmd is not None else None,
                             feed_forward=ff, warnings=warnings)
