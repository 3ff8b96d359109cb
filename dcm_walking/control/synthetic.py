"""Synthetic straight-walk DCM references for the controller tests and the benchmark.

Not the planner (that is dcm_walking/planning): a fixed footstep sequence with the DCM of
eq. (4)-(6) (ZMP at the centre of each stance foot rectangle, end-of-step DCM by the backward
recursion (5)), and the cubic double-support blend of Sec. III-A around each foot switch
(position and velocity continuous). ZMP reference r = xi - xidot / omega; CoM reference from
the stable dynamics xdot = omega (xi - x), integrated exactly for xi linear within a sample.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dcm_walking.control.lipm import lipm_omega
from dcm_walking.control.pipeline import DcmReference
from dcm_walking.robot.icub import FOOT_X_MAX, FOOT_X_MIN

FOOT_CENTER_X = 0.5 * (FOOT_X_MIN + FOOT_X_MAX)   #: rectangle centre in the sole frame


@dataclass
class SyntheticWalk:
    dt: float
    omega: float
    t: np.ndarray             #: (M,)
    xi: np.ndarray            #: (M, 2)
    xi_dot: np.ndarray
    zmp: np.ndarray
    com: np.ndarray
    com_dot: np.ndarray
    left_contact: np.ndarray  #: (M,) bool
    right_contact: np.ndarray
    pose_world_lsole: np.ndarray     #: (M, 3) sole (x, y, yaw)
    pose_world_rsole: np.ndarray

    def reference(self, start: int = 0, length: int = None) -> DcmReference:
        """DcmReference window of samples [start, start + length) (to the end by default)."""
        sl = slice(start, None if length is None else start + length)
        return DcmReference(t0=float(self.t[start]), dt=self.dt, xi=self.xi[sl],
                            xi_dot=self.xi_dot[sl], com=self.com[sl], com_dot=self.com_dot[sl],
                            left_contact=self.left_contact[sl],
                            right_contact=self.right_contact[sl],
                            pose_world_lsole=self.pose_world_lsole[sl], pose_world_rsole=self.pose_world_rsole[sl])


def straight_walk(n_steps: int, step_length: float, step_width: float, step_time: float,
                  ds_time: float, dt: float, com_height: float, gravity: float,
                  t_start: float, t_end: float, x0: float = 0.0) -> SyntheticWalk:
    """Stand t_start, take n_steps (right foot first; the last one brings the feet together),
    stand t_end. Feet start at (x0, +-step_width/2)."""
    w = lipm_omega(com_height, gravity)
    if ds_time >= step_time:
        raise ValueError('ds_time must be < step_time')
    feet = {'left': [np.array([x0, step_width / 2])], 'right': [np.array([x0, -step_width / 2])]}
    # phases: (duration, zmp, stance) ; stance None = both feet
    phases = [(t_start, None, None)]
    swing = 'right'
    for i in range(n_steps):
        stance = 'left' if swing == 'right' else 'right'
        other_x = feet[stance][-1][0]
        new_x = other_x if i == n_steps - 1 else other_x + step_length
        feet[swing].append(np.array([new_x, feet[swing][-1][1]]))
        phases.append((step_time, stance, swing))
        swing = stance
    phases.append((t_end, None, None))
    # foot positions per phase (pose at the start of the phase; the swing foot lands at its end)
    idx = {'left': 0, 'right': 0}
    start_pose, zmps = [], []
    for dur, stance, sw in phases:
        start_pose.append((feet['left'][idx['left']].copy(), feet['right'][idx['right']].copy()))
        if stance is None:
            pl, pr = start_pose[-1]
            zmps.append(0.5 * (pl + pr) + np.array([FOOT_CENTER_X, 0.0]))
        else:
            zmps.append(feet[stance][idx[stance]] + np.array([FOOT_CENTER_X, 0.0]))
            idx[sw] += 1
    n_ph = len(phases)
    T = np.array([p[0] for p in phases])
    t_end_ph = np.cumsum(T)
    r = np.array(zmps)
    xi_eos = np.zeros((n_ph, 2))
    xi_eos[-1] = r[-1]
    for i in range(n_ph - 1, 0, -1):  # eq. (5)
        xi_eos[i - 1] = r[i] + np.exp(-w * T[i]) * (xi_eos[i] - r[i])

    def xi_exp(t):
        i = min(int(np.searchsorted(t_end_ph, t, side='right')), n_ph - 1)
        e = np.exp(w * (t - t_end_ph[i]))
        return r[i] + e * (xi_eos[i] - r[i]), w * e * (xi_eos[i] - r[i]), i   # eq. (6)

    M = int(round(t_end_ph[-1] / dt)) + 1
    t = np.arange(M) * dt
    xi = np.zeros((M, 2))
    xid = np.zeros((M, 2))
    h = 0.5 * ds_time
    for k, tk in enumerate(t):
        a, ad, i = xi_exp(tk)
        for bnd in t_end_ph[:-1]:  # double-support cubic blend around each boundary
            if h > 0 and bnd - h <= tk <= bnd + h:
                p0, v0, _ = xi_exp(bnd - h)
                p1, v1, _ = xi_exp(bnd + h)
                s = (tk - (bnd - h)) / ds_time
                h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
                h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
                d00, d10 = (6 * s**2 - 6 * s), (3 * s**2 - 4 * s + 1)
                d01, d11 = (-6 * s**2 + 6 * s), (3 * s**2 - 2 * s)
                a = h00 * p0 + h10 * ds_time * v0 + h01 * p1 + h11 * ds_time * v1
                ad = (d00 * p0 + d10 * ds_time * v0 + d01 * p1 + d11 * ds_time * v1) / ds_time
                break
        xi[k], xid[k] = a, ad
    # feet: each swing lifts h after its phase starts and lands h before it ends
    contact = {'left': np.ones(M, dtype=bool), 'right': np.ones(M, dtype=bool)}
    pose = {'left': np.zeros((M, 3)), 'right': np.zeros((M, 3))}
    for side in ('left', 'right'):
        pose[side][:, :2] = feet[side][0]
        n_sw = 0
        for i, (dur, stance, sw) in enumerate(phases):
            if sw != side:
                continue
            lift, land = t_end_ph[i] - dur + h, t_end_ph[i] - h
            p_old, p_new = feet[side][n_sw], feet[side][n_sw + 1]
            n_sw += 1
            swinging = (t > lift) & (t < land)
            contact[side][swinging] = False
            sfrac = np.clip((t - lift) / (land - lift), 0.0, 1.0)
            after = t > lift
            pose[side][after, :2] = (p_old[None, :] * (1 - sfrac[after, None])
                                     + p_new[None, :] * sfrac[after, None])
    lc, rc, lf, rf = contact['left'], contact['right'], pose['left'], pose['right']
    zmp = xi - xid / w
    com = np.zeros((M, 2))
    comd = np.zeros((M, 2))
    com[0] = xi[0]
    for k in range(M - 1):
        a = xi[k]
        bb = (xi[k + 1] - xi[k]) / dt
        e = np.exp(-w * dt)
        com[k + 1] = a + bb * dt - bb / w + (com[k] - a + bb / w) * e
    comd = w * (xi - com)
    return SyntheticWalk(dt=dt, omega=w, t=t, xi=xi, xi_dot=xid, zmp=zmp, com=com,
                         com_dot=comd, left_contact=lc, right_contact=rc, pose_world_lsole=lf,
                         pose_world_rsole=rf)
