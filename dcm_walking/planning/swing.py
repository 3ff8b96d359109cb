"""Foot (sole) trajectories: stance poses held exactly constant, swing interpolated.

Sec. III-A: "the desired feet trajectory is obtained by cubic spline interpolation".
Planar (x, y, yaw): rest-to-rest cubic 3u^2 - 2u^3 (zero velocity at lift-off and touch-down)
or quintic/minimum-jerk 10u^3 - 15u^4 + 6u^5 (zero velocity and acceleration at the ends).
Height z: two rest-to-rest pieces ground -> ground + step_height (apex at apex_time_ratio of the
swing, zero vertical velocity there) -> ground, with the same basis (cubic: C1, quintic: C2).
Yaw only (flat ground); yaw is interpolated along the shortest arc.
"""
from __future__ import annotations

import numpy as np

from .config import SwingConfig
from .footsteps import Footstep
from .geometry import wrap_angle

__all__ = ["FootTrajectory", "blend"]


def blend(u: np.ndarray, kind: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rest-to-rest basis b(u), b'(u), b''(u) on u in [0, 1]."""
    if kind == "cubic":
        return u * u * (3.0 - 2.0 * u), 6.0 * u * (1.0 - u), 6.0 - 12.0 * u
    u2 = u * u
    return (u2 * u * (10.0 + u * (-15.0 + 6.0 * u)), 30.0 * u2 * (1.0 - u) ** 2,
            60.0 * u * (1.0 - u) * (1.0 - 2.0 * u))


class FootTrajectory:
    """Trajectory of one sole built from its footprints (sorted by impact time)."""

    def __init__(self, cfg: SwingConfig, footprints: list[Footstep]) -> None:
        if not footprints:
            raise ValueError("FootTrajectory needs at least the initial footprint")
        self.cfg = cfg
        n = len(footprints)
        # phases: stance_0, swing_1, stance_1, swing_2, ...; phase start times t0
        t0, t1, p0, p1, swing = [], [], [], [], []
        self.retargets = []   # (phase index, t, (dx, dy)): blended in from t to the impact
        self.warps = []       # (phase index, t, k): a retimed swing runs k times faster from t on
        t1_plan = []          # each phase's end as first planned (a retimed swing: before the retime)
        for j, f in enumerate(footprints):
            if j > 0:
                prev = footprints[j - 1]
                t0.append(f.lift_off_time)
                t1.append(f.impact_time)
                # a held landing (late touchdown): the swing ends at its first impact, the foot
                # then waits at its landing pose (u = 1) until impact_time
                t_end = f.impact_time if f.held_from is None else f.held_from
                t1_plan.append(t_end)
                if f.retime:
                    t_r, t_imp = (float(v) for v in f.retime)
                    t1_plan[-1] = t_imp
                    self.warps.append((len(t0) - 1, t_r, (t_imp - t_r) / (t_end - t_r)))
                a = np.array([prev.x, prev.y, prev.z, prev.yaw])
                # the swing as first planned; each retarget adds its shift from its time on
                dx = sum(r[1] for r in f.retargets)
                dy = sum(r[2] for r in f.retargets)
                self.retargets += [(len(t0) - 1, float(r[0]), np.array([r[1], r[2]])) for r in f.retargets]
                b = np.array([f.x - dx, f.y - dy, f.z, prev.yaw + float(wrap_angle(f.yaw - prev.yaw))])
                p0.append(a)
                p1.append(b)
                swing.append(True)
            t0.append(f.impact_time)
            t1.append(footprints[j + 1].lift_off_time if j + 1 < n else np.inf)
            t1_plan.append(t1[-1])
            pose = np.array([f.x, f.y, f.z, f.yaw])
            p0.append(pose)
            p1.append(pose)
            swing.append(False)
        self.t0 = np.array(t0, float)
        self.t1 = np.array(t1, float)
        self.t1_plan = np.array(t1_plan, float)
        self.p0 = np.array(p0)
        self.p1 = np.array(p1)
        self.swing = np.array(swing, bool)
        if np.any(np.diff(self.t0) < 0):
            raise ValueError("FootTrajectory: footprints are not in time order")

    def evaluate(self, t) -> dict:
        """pos (n,3), yaw (n,), lin_vel (n,3), yaw_rate (n,), lin_acc (n,3), yaw_acc (n,),
        contact (n,) bool (in contact except strictly inside a swing interval)."""
        t = np.atleast_1d(np.asarray(t, float))
        i = np.clip(np.searchsorted(self.t0, t, side="right") - 1, 0, len(self.t0) - 1)
        sw = self.swing[i]
        # a retimed swing: from its retime t_r on, the swing as planned before at the time
        # tw = t_r + k (t - t_r) (position continuous, velocities x k, accelerations x k^2)
        tw, k = t.copy(), np.ones_like(t)
        for j, t_r, kj in self.warps:
            m = (i == j) & (t > t_r)
            tw[m] = t_r + kj * (t[m] - t_r)
            k[m] = kj
        T = np.where(sw, self.t1_plan[i] - self.t0[i], 1.0)
        u = np.where(sw, np.clip((tw - self.t0[i]) / T, 0.0, 1.0), 0.0)
        kind = self.cfg.interpolation
        b, db, ddb = blend(u, kind)
        d = self.p1[i] - self.p0[i]
        pose = self.p0[i] + d * b[:, None]
        T_k, T_k2 = T / k, (T / k) ** 2     # the derivatives in real time
        vel = d * (db / T_k)[:, None]
        acc = d * (ddb / T_k2)[:, None]
        # height profile: rise on [0, a], fall on [a, 1]
        a = self.cfg.apex_time_ratio
        h = self.cfg.step_height
        rise = u <= a
        uz = np.where(rise, u / a, (1.0 - u) / (1.0 - a))
        bz, dbz, ddbz = blend(uz, kind)
        dz_du = np.where(rise, dbz / a, -dbz / (1.0 - a))
        ddz_du = np.where(rise, ddbz / a**2, ddbz / (1.0 - a) ** 2)
        zsw = sw.astype(float) * h
        pose[:, 2] += zsw * bz
        vel[:, 2] += zsw * dz_du / T_k
        acc[:, 2] += zsw * ddz_du / T_k2
        for j, t_r, d in self.retargets:
            # rest-to-rest from the retarget time to the impact: position and velocity continuous
            # (in the swing's planned time tw: a retarget after a retime starts at its tw)
            w = next(((tr, kj) for jj, tr, kj in self.warps if jj == j and t_r > tr), None)
            s_r = t_r if w is None else w[0] + w[1] * (t_r - w[0])
            m = (i == j) & (tw > s_r)
            if np.any(m):
                Tr = self.t1_plan[j] - s_r
                br, dbr, ddbr = blend(np.clip((tw[m] - s_r) / Tr, 0.0, 1.0), kind)
                pose[m, :2] += br[:, None] * d
                vel[m, :2] += (dbr * k[m] / Tr)[:, None] * d
                acc[m, :2] += (ddbr * k[m] ** 2 / Tr**2)[:, None] * d
        contact = ~(sw & (t > self.t0[i]) & (t < self.t1[i]))
        return {"pos": pose[:, :3], "yaw": pose[:, 3], "lin_vel": vel[:, :3], "yaw_rate": vel[:, 3],
                "lin_acc": acc[:, :3], "yaw_acc": acc[:, 3], "contact": contact}
