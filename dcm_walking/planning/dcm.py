"""Piecewise DCM / CoM reference trajectory (Sec. III-A, eq. (4)-(6) and the DS cubic).

Every segment k on [t0_k, t0_{k+1}) is written in one closed form, with s = t - t0_k::

    xi(t) = c0 + c1 s + c2 s^2 + c3 s^3 + E exp(omega (t - tau))

* single support (eq. (6)):  c0 = r_zmp, c1..c3 = 0, E = xi_eos - r_zmp, tau = end-of-step time;
* double support (paper's cubic): c0..c3 Hermite coefficients matching position and velocity
  of the neighbouring trajectories at both ends (so xi is C1 and r = xi - xidot/omega is C0), E = 0;
* standing: c0 = xi = mid feet ZMP, E = 0.

The CoM reference solves xdot = -omega (x - xi) (eq. (3), first row) *exactly* on each segment:
x(t) = q(s) + (E/2) exp(omega (t - tau)) + K exp(-omega s), with q = p - p'/omega + p''/omega^2
- p'''/omega^3 (p the cubic part of xi) and K fixed by continuity of x.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["DcmStep", "PiecewiseDcm", "dcm_eos_recursion", "hermite_cubic"]

KIND_STANDING, KIND_SS, KIND_DS = 0, 1, 2


@dataclass(frozen=True)
class DcmStep:
    """One single-support step of a DCM recursion (eq. (5)); exposed for tests/diagnostics."""

    fragment: int  # index of the (re)plan that produced it
    t_lift_off: float  # single support start
    t_impact: float  # single support end
    tau_prev: float  # tau_{i-1} (switch time of the previous step; DS midpoint)
    tau: float  # tau_i = t_i^step of eq. (5)-(6): end of the step (DS midpoint after the impact)
    r_zmp: np.ndarray  # (2,) stance ZMP r_i
    xi_ios: np.ndarray  # (2,) xi at tau_prev from eq. (5)
    xi_eos: np.ndarray  # (2,) xi at tau from eq. (5)
    r_next: np.ndarray  # (2,) ZMP of the following step (final mid-feet ZMP for the last one)


def dcm_eos_recursion(r_zmp: np.ndarray, r_final: np.ndarray, tau: np.ndarray, tau0: float,
                      omega: float) -> tuple[np.ndarray, np.ndarray]:
    """Backward recursion eq. (5).

    r_zmp (N, 2): stance ZMPs of steps 1..N; r_final (2,): r_{N+1} (final ZMP, mid feet);
    tau (N,): end-of-step times; tau0: start of step 1. Returns (xi_ios, xi_eos), each (N, 2):
    xi_eos[N-1] = r_final, xi_eos[i-1] = xi_ios[i] = r_i + exp(-omega T_i) (xi_eos[i] - r_i).
    """
    n = len(r_zmp)
    xi_eos = np.empty((n, 2))
    xi_ios = np.empty((n, 2))
    t_prev = np.concatenate([[tau0], tau[:-1]])
    nxt = np.asarray(r_final, float)
    for i in range(n - 1, -1, -1):
        xi_eos[i] = nxt
        xi_ios[i] = r_zmp[i] + np.exp(-omega * (tau[i] - t_prev[i])) * (xi_eos[i] - r_zmp[i])
        nxt = xi_ios[i]
    return xi_ios, xi_eos


def hermite_cubic(xa, va, xb, vb, T: float) -> np.ndarray:
    """Coefficients (4, 2) of the DS cubic a0 + a1 s + a2 s^2 + a3 s^3 on [0, T] with the
    paper's boundary conditions xi(0)=xa, xidot(0)=va, xi(T)=xb, xidot(T)=vb."""
    xa, va, xb, vb = (np.asarray(v, float) for v in (xa, va, xb, vb))
    a2 = (3.0 * (xb - xa) - (2.0 * va + vb) * T) / T**2
    a3 = (2.0 * (xa - xb) + (va + vb) * T) / T**3
    return np.stack([xa, va, a2, a3])


class PiecewiseDcm:
    """DCM + CoM reference as closed-form segments; splice-able for online replanning."""

    def __init__(self, omega: float) -> None:
        self.omega = float(omega)
        self.t0 = np.empty(0)
        self.kind = np.empty(0, dtype=int)
        self.c = np.empty((0, 4, 2))
        self.E = np.empty((0, 2))
        self.tau = np.empty(0)
        self.q = np.empty((0, 4, 2))
        self.K = np.empty((0, 2))
        self.steps: list[DcmStep] = []

    # ---- evaluation --------------------------------------------------------------------
    def evaluate(self, t) -> dict:
        """Vectorized: xi, xi_dot, xi_ddot, com, com_dot, com_ddot (each (n, 2)) at times t.
        Times before the first segment are clamped to its start."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        t = np.maximum(t, self.t0[0])
        i = np.searchsorted(self.t0, t, side="right") - 1
        w = self.omega
        s = (t - self.t0[i])[:, None]
        c = self.c[i]
        q = self.q[i]
        ex = np.exp(w * (t - self.tau[i]))[:, None]
        em = np.exp(-w * s)
        E = self.E[i]
        K = self.K[i]
        xi = c[:, 0] + s * (c[:, 1] + s * (c[:, 2] + s * c[:, 3])) + E * ex
        xid = c[:, 1] + s * (2.0 * c[:, 2] + 3.0 * s * c[:, 3]) + w * E * ex
        xidd = 2.0 * c[:, 2] + 6.0 * s * c[:, 3] + w * w * E * ex
        x = q[:, 0] + s * (q[:, 1] + s * (q[:, 2] + s * q[:, 3])) + 0.5 * E * ex + K * em
        xd = q[:, 1] + s * (2.0 * q[:, 2] + 3.0 * s * q[:, 3]) + 0.5 * w * E * ex - w * K * em
        xdd = 2.0 * q[:, 2] + 6.0 * s * q[:, 3] + 0.5 * w * w * E * ex + w * w * K * em
        return {"xi": xi, "xi_dot": xid, "xi_ddot": xidd, "com": x, "com_dot": xd, "com_ddot": xdd,
                "kind": self.kind[i]}

    def evaluate_segment(self, i: int, t) -> dict:
        """Evaluate segment i's closed form at t (also outside its interval: used by tests
        to check C1 continuity exactly at the boundaries)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        saved = self.t0
        idx = np.full(t.shape, i)
        w = self.omega
        s = (t - saved[idx])[:, None]
        c, q, E, K = self.c[idx], self.q[idx], self.E[idx], self.K[idx]
        ex = np.exp(w * (t - self.tau[idx]))[:, None]
        em = np.exp(-w * s)
        return {
            "xi": c[:, 0] + s * (c[:, 1] + s * (c[:, 2] + s * c[:, 3])) + E * ex,
            "xi_dot": c[:, 1] + s * (2.0 * c[:, 2] + 3.0 * s * c[:, 3]) + w * E * ex,
            "com": q[:, 0] + s * (q[:, 1] + s * (q[:, 2] + s * q[:, 3])) + 0.5 * E * ex + K * em,
            "com_dot": q[:, 1] + s * (2.0 * q[:, 2] + 3.0 * s * q[:, 3]) + 0.5 * w * E * ex - w * K * em,
        }

    def state(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(xi, xi_dot, com) at time t."""
        e = self.evaluate(t)
        return e["xi"][0], e["xi_dot"][0], e["com"][0]

    # ---- construction ------------------------------------------------------------------
    def _com_coeffs(self, c: np.ndarray, E: np.ndarray, tau: float, t0: float, x0: np.ndarray):
        w = self.omega
        q = np.stack([
            c[0] - c[1] / w + 2.0 * c[2] / w**2 - 6.0 * c[3] / w**3,
            c[1] - 2.0 * c[2] / w + 6.0 * c[3] / w**2,
            c[2] - 3.0 * c[3] / w,
            c[3],
        ])
        K = x0 - q[0] - 0.5 * E * np.exp(w * (t0 - tau))
        return q, K

    def _com_end(self, q, E, tau, K, t0, t1) -> np.ndarray:
        w = self.omega
        s = t1 - t0
        return (q[0] + s * (q[1] + s * (q[2] + s * q[3])) + 0.5 * E * np.exp(w * (t1 - tau))
                + K * np.exp(-w * s))

    def forget_before(self, t: float) -> None:
        """Drop the segments that end before t (the segment containing t becomes the first)."""
        i = max(int(np.searchsorted(self.t0, t, side="right")) - 1, 0)
        for name in ("t0", "kind", "c", "E", "tau", "q", "K"):
            setattr(self, name, getattr(self, name)[i:])
        self.steps = [s for s in self.steps if s.t_impact >= t]

    def splice(self, t_merge: float, segments: list[tuple], com_at_merge: np.ndarray,
               steps: list[DcmStep]) -> None:
        """Drop the segments starting at or after ``t_merge`` and append ``segments``
        (list of (kind, t0, c (4,2), E (2,), tau)); the first must start at ``t_merge``.
        The CoM is integrated exactly from ``com_at_merge``."""
        keep = self.t0 < t_merge - 1e-12
        t0s = [seg[1] for seg in segments]
        new_c = np.array([seg[2] for seg in segments], dtype=float).reshape(-1, 4, 2)
        new_E = np.array([seg[3] for seg in segments], dtype=float).reshape(-1, 2)
        new_tau = np.array([seg[4] for seg in segments], dtype=float)
        qs, Ks = [], []
        x = np.asarray(com_at_merge, float)[:2]
        for k in range(len(segments)):
            q, K = self._com_coeffs(new_c[k], new_E[k], new_tau[k], t0s[k], x)
            qs.append(q)
            Ks.append(K)
            if k + 1 < len(segments):
                x = self._com_end(q, new_E[k], new_tau[k], K, t0s[k], t0s[k + 1])
        self.t0 = np.concatenate([self.t0[keep], t0s])
        self.kind = np.concatenate([self.kind[keep], [seg[0] for seg in segments]]).astype(int)
        self.c = np.concatenate([self.c[keep], new_c])
        self.E = np.concatenate([self.E[keep], new_E])
        self.tau = np.concatenate([self.tau[keep], new_tau])
        self.q = np.concatenate([self.q[keep], np.array(qs).reshape(-1, 4, 2)])
        self.K = np.concatenate([self.K[keep], np.array(Ks).reshape(-1, 2)])
        self.steps = [s for s in self.steps if s.t_lift_off < t_merge - 1e-12] + list(steps)

    @staticmethod
    def fragment_segments(omega: float, t_merge: float, xi_m: np.ndarray, xi_dot_m: np.ndarray,
                          r_zmp: np.ndarray, t_lift: np.ndarray, t_impact: np.ndarray,
                          r_final: np.ndarray, final_ds: float, fragment: int):
        """Segments of a new plan starting at ``t_merge`` in double support from the DCM state
        (xi_m, xi_dot_m), with N single supports (stance ZMP r_zmp[i] on [t_lift[i], t_impact[i]])
        and a final DS of ``final_ds`` to the standing state (r_final, 0).

        Step switch times tau_i are the DS midpoints (tau_N = t_impact[N-1] + final_ds/2), eq. (5)
        gives xi_eos, eq. (6) the SS segments, the paper's cubic the DS segments.
        """
        n = len(r_zmp)
        r_final = np.asarray(r_final, float)
        segs: list[tuple] = []
        steps: list[DcmStep] = []
        if n == 0:
            t_end = t_merge + final_ds
            segs.append((KIND_DS, t_merge, hermite_cubic(xi_m, xi_dot_m, r_final, np.zeros(2), final_ds),
                         np.zeros(2), t_merge))
            segs.append((KIND_STANDING, t_end, np.stack([r_final, np.zeros(2), np.zeros(2), np.zeros(2)]),
                         np.zeros(2), t_end))
            return segs, steps, t_end
        tau = np.empty(n)
        tau[:-1] = 0.5 * (t_impact[:-1] + t_lift[1:])
        tau[-1] = t_impact[-1] + 0.5 * final_ds
        tau0 = 0.5 * (t_merge + t_lift[0])
        xi_ios, xi_eos = dcm_eos_recursion(r_zmp, r_final, tau, tau0, omega)
        E = xi_eos - r_zmp

        def exp_state(i, t):  # eq. (6) and its derivative
            e = np.exp(omega * (t - tau[i]))
            return r_zmp[i] + e * E[i], omega * e * E[i]

        zero = np.zeros(2)
        # initial DS: from the merge state to step 1 at lift-off
        xb, vb = exp_state(0, t_lift[0])
        segs.append((KIND_DS, t_merge, hermite_cubic(xi_m, xi_dot_m, xb, vb, t_lift[0] - t_merge), zero, t_merge))
        for i in range(n):
            segs.append((KIND_SS, t_lift[i], np.stack([r_zmp[i], zero, zero, zero]), E[i], tau[i]))
            xa, va = exp_state(i, t_impact[i])
            if i + 1 < n:
                xb, vb = exp_state(i + 1, t_lift[i + 1])
                T = t_lift[i + 1] - t_impact[i]
            else:
                xb, vb, T = r_final, zero, final_ds
            segs.append((KIND_DS, t_impact[i], hermite_cubic(xa, va, xb, vb, T), zero, t_impact[i]))
            steps.append(DcmStep(fragment, float(t_lift[i]), float(t_impact[i]),
                                 float(tau0 if i == 0 else tau[i - 1]), float(tau[i]),
                                 r_zmp[i].copy(), xi_ios[i].copy(), xi_eos[i].copy(),
                                 (r_zmp[i + 1] if i + 1 < n else r_final).copy()))
        t_end = t_impact[-1] + final_ds
        segs.append((KIND_STANDING, t_end, np.stack([r_final, zero, zero, zero]), zero, t_end))
        return segs, steps, t_end
