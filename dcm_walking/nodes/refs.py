"""Decode /walking/reference and /walking/com_command into numpy arrays, and the tick gate.

`TickGate` is how lockstep stays deterministic: a consumer computes tick t_k only when it holds
every input stamped t_k and the reference that the planner publishes for it (stamped with the
last replan tick <= t_k). In real-time mode it uses the newest reference it has.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from dcm_walking.nodes.common import NS, stamp_to_ns


@dataclass
class Reference:
    """A /walking/reference message as arrays: t0_ns + k * dt_ns, per joint name."""
    t0_ns: int
    dt_ns: int
    names: list
    pos: dict      # name -> (N, 3)
    quat: dict     # name -> (N, 4) xyzw
    lin: dict      # name -> (N, 3) linear velocity
    ang: dict      # name -> (N, 3) angular velocity
    acc: dict      # name -> (N, 3) linear acceleration

    @property
    def n(self) -> int:
        return next(iter(self.pos.values())).shape[0]

    def index(self, t_ns: int) -> int:
        """Sample index of time t (clamped to the last sample)."""
        k = (t_ns - self.t0_ns) // self.dt_ns
        return int(min(max(k, 0), self.n - 1))

    def end_ns(self) -> int:
        return self.t0_ns + (self.n - 1) * self.dt_ns


def decode_reference(msg) -> Reference:
    names = list(msg.joint_names)
    n = len(msg.points)
    m = len(names)
    pos = np.empty((n, m, 3))
    quat = np.empty((n, m, 4))
    lin = np.empty((n, m, 3))
    ang = np.empty((n, m, 3))
    acc = np.zeros((n, m, 3))
    for i, pt in enumerate(msg.points):
        for j, tr in enumerate(pt.transforms):
            a, r = tr.translation, tr.rotation
            pos[i, j] = (a.x, a.y, a.z)
            quat[i, j] = (r.x, r.y, r.z, r.w)
        for j, tw in enumerate(pt.velocities):
            lin[i, j] = (tw.linear.x, tw.linear.y, tw.linear.z)
            ang[i, j] = (tw.angular.x, tw.angular.y, tw.angular.z)
        for j, tw in enumerate(pt.accelerations):
            acc[i, j] = (tw.linear.x, tw.linear.y, tw.linear.z)
    dt_ns = 0
    if n > 1:
        t1 = msg.points[1].time_from_start
        dt_ns = int(t1.sec) * NS + int(t1.nanosec)
    return Reference(t0_ns=stamp_to_ns(msg.header.stamp), dt_ns=max(dt_ns, 1), names=names,
                     pos={k: pos[:, j] for j, k in enumerate(names)},
                     quat={k: quat[:, j] for j, k in enumerate(names)},
                     lin={k: lin[:, j] for j, k in enumerate(names)},
                     ang={k: ang[:, j] for j, k in enumerate(names)},
                     acc={k: acc[:, j] for j, k in enumerate(names)})


def reference_is_finite(ref: Reference) -> bool:
    return all(np.all(np.isfinite(d[k])) for d in (ref.pos, ref.quat, ref.lin, ref.ang, ref.acc)
               for k in ref.names)


class TickGate:
    """Holds the inputs of pending ticks; `ready()` yields ticks that can be computed, in order."""

    def __init__(self, required: tuple, replan_ns: int, lockstep: bool, wait_timeout_s: float,
                 uses_reference: bool = True):
        self.required = tuple(required)
        self.replan_ns = replan_ns
        self.lockstep = lockstep
        self.wait_timeout_s = wait_timeout_s
        self.uses_reference = uses_reference
        self.pending: dict = {}
        self.refs: list = []          # newest last
        self.last_done = -1
        self._waiting_since = None
        self.reference_timeouts = 0

    def put(self, key: str, t_ns: int, value) -> None:
        if t_ns <= self.last_done:
            return
        self.pending.setdefault(t_ns, {})[key] = value

    def put_reference(self, ref: Reference) -> None:
        self.refs = [r for r in self.refs if r.t0_ns < ref.t0_ns][-1:] + [ref]

    def reference_for(self, t_ns: int):
        """The reference to use at t (None if none), and whether it is the scheduled one."""
        cands = [r for r in self.refs if r.t0_ns <= t_ns]
        if not cands:
            return None, False
        r = cands[-1]
        scheduled = (t_ns // self.replan_ns) * self.replan_ns
        return r, r.t0_ns == scheduled

    def ready(self):
        """Ticks whose inputs are complete (and whose reference is there, in lockstep)."""
        out = []
        order = sorted(self.pending, reverse=not self.lockstep)  # real-time: newest first
        for t in order:
            inputs = self.pending[t]
            if not all(k in inputs for k in self.required):
                continue
            ref, scheduled = self.reference_for(t) if self.uses_reference else (None, True)
            if self.uses_reference and self.lockstep and not scheduled:
                now = time.monotonic()
                if self._waiting_since is None:
                    self._waiting_since = now
                if now - self._waiting_since < self.wait_timeout_s:
                    break   # wait for the planner's reference of this tick
                self.reference_timeouts += 1
            self._waiting_since = None
            out.append((t, inputs, ref))
            self.last_done = t
            for old in [k for k in self.pending if k <= t]:
                del self.pending[old]
            if not self.lockstep:
                break
        return out
