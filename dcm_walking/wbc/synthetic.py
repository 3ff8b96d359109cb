"""A small self-contained synthetic walking reference for the IK tests and the benchmark.

Not the planner (dcm_walking/planning/): just kinematically plausible CoM / feet / torso
trajectories, analytic velocities. Straight walking along +x from a standing posture:
  * t < t_start: stand;
  * step k (k = 0..n_steps-1) lasts step_time; the swing foot (left first) moves during the first
    swing_time of the step with a cubic (smoothstep) in x and a cubic up/down in z; landing at
    x = step_length * (k + 1), the last step lands beside the other foot (feet together);
  * CoM x = mean of the two sole x (so it stays between the feet), CoM y = sinusoidal sway
    toward the stance foot, z constant;
  * soles and torso keep their initial orientation.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .qp_ik import WbcReferences


@dataclass(frozen=True)
class SyntheticWalkConfig:
    t_start: float           #: standing time before the first step [s]
    n_steps: int
    step_time: float         #: [s] (paper nominal 0.85)
    swing_time: float        #: [s] < step_time
    step_length: float       #: [m]
    step_height: float       #: [m]
    sway: float              #: CoM lateral sway amplitude [m]


def _cubic(tau):
    """smoothstep 3 tau^2 - 2 tau^3 and its tau derivative."""
    tau = min(max(tau, 0.0), 1.0)
    return 3 * tau**2 - 2 * tau**3, 6 * tau - 6 * tau**2


class SyntheticWalkingReference:
    def __init__(self, cfg: SyntheticWalkConfig, p_world_com0, T_world_lsole0: pin.SE3,
                 T_world_rsole0: pin.SE3, R_world_torso0):
        if not 0 < cfg.swing_time < cfg.step_time:
            raise ValueError('SyntheticWalkConfig.swing_time must be in (0, step_time)')
        self.cfg = cfg
        self.c0 = np.array(p_world_com0, float)
        self.Tl0, self.Tr0 = pin.SE3(T_world_lsole0), pin.SE3(T_world_rsole0)
        self.Rt0 = np.array(R_world_torso0, float)
        # landing x (relative) of each step
        n = cfg.n_steps
        self.land = [min(cfg.step_length * (k + 1), cfg.step_length * (n - 1)) for k in range(n)]
        self.t_end = cfg.t_start + n * cfg.step_time

    def _foot(self, t, left: bool):
        """relative (x, z) and velocities of one foot."""
        c = self.cfg
        x, z, vx, vz = 0.0, 0.0, 0.0, 0.0
        for k in range(c.n_steps):
            if (k % 2 == 0) != left:
                continue
            t0 = c.t_start + k * c.step_time
            prev = x
            if t < t0:
                break
            tau = (t - t0) / c.swing_time
            if tau >= 1.0:
                x = self.land[k]
                continue
            s, ds = _cubic(tau)
            x = prev + (self.land[k] - prev) * s
            vx = (self.land[k] - prev) * ds / c.swing_time
            if tau < 0.5:
                h, dh = _cubic(2 * tau)
                z, vz = c.step_height * h, c.step_height * dh * 2 / c.swing_time
            else:
                h, dh = _cubic(2 - 2 * tau)
                z, vz = c.step_height * h, -c.step_height * dh * 2 / c.swing_time
            return x, z, vx, vz
        return x, 0.0, 0.0, 0.0

    def sample(self, t: float) -> WbcReferences:
        c = self.cfg
        xl, zl, vxl, vzl = self._foot(t, True)
        xr, zr, vxr, vzr = self._foot(t, False)
        ex = self.Tl0.rotation[:, 0]  # walk along the sole x axis
        ex = np.array([ex[0], ex[1], 0.0]) / np.linalg.norm(ex[:2])
        ez = np.array([0.0, 0.0, 1.0])
        ey = np.cross(ez, ex)
        Tl = pin.SE3(self.Tl0.rotation, self.Tl0.translation + xl * ex + zl * ez)
        Tr = pin.SE3(self.Tr0.rotation, self.Tr0.translation + xr * ex + zr * ez)
        vl = np.concatenate([vxl * ex + vzl * ez, np.zeros(3)])
        vr = np.concatenate([vxr * ex + vzr * ez, np.zeros(3)])
        # CoM: between the feet + sway toward the stance foot (right stance on even steps)
        w = np.pi / c.step_time
        if c.t_start <= t < self.t_end:
            y = -c.sway * np.sin(w * (t - c.t_start))
            vy = -c.sway * w * np.cos(w * (t - c.t_start))
            # ramp the sway amplitude in/out over the first / last step (keeps vy continuous)
            ramp_in = min((t - c.t_start) / c.step_time, 1.0)
            ramp_out = min((self.t_end - t) / c.step_time, 1.0)
            r = min(ramp_in, ramp_out)
            dr = (1.0 / c.step_time if ramp_in < ramp_out else -1.0 / c.step_time) if r < 1 else 0
            vy, y = vy * r + y * dr, y * r
        else:
            y = vy = 0.0
        p_com = self.c0 + 0.5 * (xl + xr) * ex + y * ey
        v_com = 0.5 * (vxl + vxr) * ex + vy * ey
        return WbcReferences(p_world_com=p_com, v_world_com=v_com, T_world_lsole=Tl,
                             v_world_lsole=vl, T_world_rsole=Tr, v_world_rsole=vr,
                             R_world_torso=self.Rt0.copy())
