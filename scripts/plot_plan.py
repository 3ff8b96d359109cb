#!/usr/bin/env python3
"""Plot a walking plan like the paper's Fig. 3: footsteps, DCM (single support segments in
orange, double support in light blue), CoM and ZMP, top-down, plus a time plot."""
from __future__ import annotations

import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from dcm_walking.planning import (PAPER_PRESET, InitialState, PlannerConfig, SolePose,  # noqa: E402
                                  WalkingPlanner)
from dcm_walking.planning.dcm import KIND_DS, KIND_SS  # noqa: E402
from dcm_walking.planning.geometry import foot_corners  # noqa: E402


def build(args) -> WalkingPlanner:
    p = WalkingPlanner(PlannerConfig.from_dict(PAPER_PRESET))
    w = PAPER_PRESET["footsteps"]["nominal_step_width"] / 2
    p.initialize(InitialState(0.0, SolePose(0.0, w, 0.0, 0.0), SolePose(0.0, -w, 0.0, 0.0), (0.0, 0.0)))
    p.set_goal(forward=args.forward, yaw_rate=args.yaw_rate, lateral=args.lateral, t_apply=args.t_start)
    if args.forward2 is not None:
        p.set_goal(forward=args.forward2, yaw_rate=args.yaw_rate2, lateral=0.0, t_apply=args.t_change)
    p.stop(args.t_stop)
    for t in np.arange(0.0, args.t_stop + 10.0, 0.01):
        p.advance(float(t))
    return p


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default="docs/img/plan_topdown.png", help="output PNG")
    ap.add_argument("--forward", type=float, default=0.2, help="forward speed goal [m/s]")
    ap.add_argument("--yaw-rate", type=float, default=0.0, help="yaw rate goal [rad/s]")
    ap.add_argument("--lateral", type=float, default=0.0, help="lateral speed goal [m/s]")
    ap.add_argument("--t-start", type=float, default=0.5, help="goal time [s]")
    ap.add_argument("--forward2", type=float, default=0.15, help="second goal forward speed (replan)")
    ap.add_argument("--yaw-rate2", type=float, default=0.25, help="second goal yaw rate (replan)")
    ap.add_argument("--t-change", type=float, default=4.0, help="second goal time [s]")
    ap.add_argument("--t-stop", type=float, default=8.0, help="stop goal time [s]")
    ap.add_argument("--dpi", type=int, default=130)
    args = ap.parse_args(argv)

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon

    p = build(args)
    t_end = p.t_standing + 0.5
    s = p.sample(0.0, int(t_end / 0.005), 0.005)
    kind = p.dcm_trajectory.evaluate(s.t)["kind"]
    cfg = p.config

    fig = plt.figure(figsize=(12, 8.5))
    gs = fig.add_gridspec(2, 2, height_ratios=[1.6, 1])
    ax = fig.add_subplot(gs[0, :])
    for f in p.footsteps():
        c = foot_corners(f.x, f.y, f.yaw, cfg.foot)
        col = "tab:blue" if f.foot == "left" else "tab:red"
        ax.add_patch(Polygon(c, closed=True, fill=True, fc=col, alpha=0.08, ec=col, lw=1.0))
    xi = s.xi_ref[:, :2]
    # DCM coloured by phase, as in Fig. 3
    brk = np.flatnonzero(np.diff(kind) != 0) + 1
    for a, b in zip(np.r_[0, brk], np.r_[brk, len(kind)]):
        k = kind[a]
        col = {KIND_SS: "darkorange", KIND_DS: "lightskyblue"}.get(k, "gray")
        ax.plot(xi[a:min(b + 1, len(kind)), 0], xi[a:min(b + 1, len(kind)), 1], color=col, lw=2.5,
                solid_capstyle="butt")
    ax.plot(s.p_world_com[:, 0], s.p_world_com[:, 1], color="k", lw=1.0, label="CoM")
    ax.plot(s.p_world_zmp[:, 0], s.p_world_zmp[:, 1], color="green", lw=0.9, ls="--", label="ZMP ref")
    ax.plot([], [], color="darkorange", lw=2.5, label="DCM, single support (eq. 6)")
    ax.plot([], [], color="lightskyblue", lw=2.5, label="DCM, double support (cubic)")
    for tm in p.merge_times[1:]:
        x = p.state_at(tm).xi_ref
        ax.plot(x[0], x[1], "m^", ms=5)
    ax.plot([], [], "m^", ms=5, label="merge points (replans)")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"Plan: {args.forward} m/s, then ({args.forward2} m/s, {args.yaw_rate2} rad/s) at "
                 f"{args.t_change} s, stop at {args.t_stop} s  (left feet blue, right red)")
    ax.legend(loc="upper left", fontsize=8)
    ax.grid(alpha=0.3)

    ax2 = fig.add_subplot(gs[1, 0])
    for j, (name, col) in enumerate((("x", "tab:blue"), ("y", "tab:red"))):
        ax2.plot(s.t, s.xi_ref[:, j], color=col, lw=1.5, label=f"DCM {name}")
        ax2.plot(s.t, s.p_world_com[:, j], color=col, lw=0.8, ls=":", label=f"CoM {name}")
        ax2.plot(s.t, s.p_world_zmp[:, j], color=col, lw=0.8, ls="--", label=f"ZMP {name}")
    ds = s.contact_left & s.contact_right
    ax2.fill_between(s.t, 0, 1, where=ds, transform=ax2.get_xaxis_transform(), color="lightskyblue",
                     alpha=0.25, lw=0)
    ax2.set_xlabel("t [s]")
    ax2.set_ylabel("[m]")
    ax2.set_title("DCM / CoM / ZMP (shaded: double support)")
    ax2.legend(fontsize=7, ncol=2)
    ax2.grid(alpha=0.3)

    ax3 = fig.add_subplot(gs[1, 1])
    ax3.plot(s.t, s.p_world_lsole[:, 2] * 100, color="tab:blue", label="l_sole z")
    ax3.plot(s.t, s.p_world_rsole[:, 2] * 100, color="tab:red", label="r_sole z")
    ax3.plot(s.t, np.degrees(s.yaw_world_torso) / 10, color="k", lw=0.8, label="torso yaw [10 deg]")
    ax3.fill_between(s.t, 0, 1, where=ds, transform=ax3.get_xaxis_transform(), color="lightskyblue",
                     alpha=0.25, lw=0)
    ax3.set_xlabel("t [s]")
    ax3.set_ylabel("[cm]")
    ax3.set_title("swing feet height, torso yaw")
    ax3.legend(fontsize=7)
    ax3.grid(alpha=0.3)

    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    fig.savefig(args.out, dpi=args.dpi)
    print(f"wrote {args.out}: {len(p.footsteps()) - 2} steps, standing at {p.t_standing:.2f} s, "
          f"{len(p.merge_times)} merges")
    return 0


if __name__ == "__main__":
    sys.exit(main())
