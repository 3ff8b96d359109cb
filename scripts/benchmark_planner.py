#!/usr/bin/env python3
"""Benchmark the trajectory optimization layer: time to plan 10 s of walking, time to replan
(a new goal merged mid-walk), a control tick's advance() and sampling 300 points (3 s at 100 Hz).
Prints median and p99 over repeats (wall clock, perf_counter)."""
from __future__ import annotations

import argparse
import copy
import json
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from dcm_walking.planning import (PAPER_PRESET, InitialState, PlannerConfig, SolePose,  # noqa: E402
                                  WalkingPlanner)


def fresh(cfg: PlannerConfig) -> WalkingPlanner:
    p = WalkingPlanner(cfg)
    p.initialize(InitialState(0.0, SolePose(0.0, 0.08, 0.0, 0.0), SolePose(0.0, -0.08, 0.0, 0.0), (0.0, 0.0)))
    return p


def stats(samples: list[float]) -> dict:
    a = np.array(samples) * 1e3
    return {"median_ms": float(np.median(a)), "p99_ms": float(np.percentile(a, 99)), "max_ms": float(a.max()),
            "n": len(a)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeats", type=int, default=200)
    ap.add_argument("--json", action="store_true", help="print JSON only")
    args = ap.parse_args(argv)

    base = PlannerConfig.from_dict(PAPER_PRESET)
    d10 = copy.deepcopy(PAPER_PRESET)
    d10["horizon"] = 10.0
    cfg10 = PlannerConfig.from_dict(d10)
    res = {}

    # 1) plan 10 s of walking from standing in one go (goal -> footsteps, DCM, CoM, feet)
    ts, n_steps = [], 0
    for k in range(args.repeats):
        p = fresh(cfg10)
        t0 = time.perf_counter()
        p.set_goal(forward=0.2, yaw_rate=0.3 * np.sin(k), lateral=0.0, t_apply=0.0)
        ts.append(time.perf_counter() - t0)
        n_steps = len(p.footsteps()) - 2
    res["plan_10s"] = stats(ts) | {"steps": n_steps}

    # 2) replan mid-walk: merge a new goal at the next DS start (default 3 s horizon)
    ts = []
    for k in range(args.repeats):
        p = fresh(base)
        p.set_goal(forward=0.2, yaw_rate=0.0, lateral=0.0, t_apply=0.0)
        for t in np.arange(0.0, 4.0, 0.1):
            p.advance(float(t))
        t0 = time.perf_counter()
        p.set_goal(forward=0.15, yaw_rate=0.25 * (1 if k % 2 else -1), lateral=0.0, t_apply=p.t_now)
        ts.append(time.perf_counter() - t0)
    res["replan"] = stats(ts)

    # 3) per-tick advance at 100 Hz over 20 s of walking (includes the horizon extensions)
    p = fresh(base)
    p.set_goal(forward=0.2, yaw_rate=0.1, lateral=0.0, t_apply=0.0)
    ts = []
    for k in range(2000):
        t0 = time.perf_counter()
        p.advance(k * 0.01)
        ts.append(time.perf_counter() - t0)
    res["advance_tick"] = stats(ts) | {"replans": len(p.merge_times)}

    # 4) sampling 300 points (MPC horizon 2 s + margin at 100 Hz)
    ts = []
    for k in range(args.repeats * 5):
        t0 = time.perf_counter()
        p.sample(5.0 + 0.01 * (k % 100), 300, 0.01)
        ts.append(time.perf_counter() - t0)
    res["sample_300"] = stats(ts)

    if args.json:
        print(json.dumps(res, indent=2))
    else:
        for k, v in res.items():
            extra = ", ".join(f"{a}={b}" for a, b in v.items() if not a.endswith("_ms"))
            print(f"{k:14s} median {v['median_ms']:7.3f} ms   p99 {v['p99_ms']:7.3f} ms   "
                  f"max {v['max_ms']:7.3f} ms   ({extra})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
