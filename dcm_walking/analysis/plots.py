"""Plots in the style of the paper's figures, from a decoded run (metrics.RunData)."""
from __future__ import annotations

import os

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from dcm_walking.robot.icub import FOOT_X_MAX, FOOT_X_MIN, FOOT_Y_HALF  # noqa: E402


def _tracking(rd, names, title, path):
    """Fig. 4/5 style: desired vs measured x and y over time."""
    fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    t = rd.meas_t
    meas, ref = names
    for k, ax in enumerate(axes):
        ax.plot(t, rd.meas[ref][:, k], 'k--', lw=1.2, label='desired')
        y = rd.meas[meas][:, k].copy()
        if meas == 'zmp':
            y[rd.meas['zmp'][:, 2] < 0.5] = np.nan
        ax.plot(t, y, 'C0', lw=1.0, label='measured')
        ax.set_ylabel('%s (m)' % 'xy'[k])
        ax.grid(alpha=0.3)
    axes[0].set_title(title)
    axes[0].legend(loc='best', fontsize=8)
    axes[-1].set_xlabel('time (s)')
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _foot(rd, path):
    """Fig. 6 style: left foot desired vs measured, x and z."""
    fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    for ax, k, lab in ((axes[0], 0, 'x'), (axes[1], 2, 'z')):
        ax.plot(rd.meas_t, rd.meas['l_sole_ref'][:, k], 'k--', lw=1.2, label='desired')
        ax.plot(rd.meas_t, rd.meas['l_sole'][:, k], 'C1', lw=1.0, label='measured')
        ax.set_ylabel('left foot %s (m)' % lab)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel('time (s)')
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _foot_rect(ax, x, y, yaw, color):
    c, s = np.cos(yaw), np.sin(yaw)
    loc = np.array([[FOOT_X_MIN, -FOOT_Y_HALF], [FOOT_X_MAX, -FOOT_Y_HALF], [FOOT_X_MAX, FOOT_Y_HALF],
                    [FOOT_X_MIN, FOOT_Y_HALF], [FOOT_X_MIN, -FOOT_Y_HALF]])
    R = np.array([[c, -s], [s, c]])
    w = loc @ R.T + [x, y]
    ax.plot(w[:, 0], w[:, 1], color=color, lw=0.8)


def _topdown(rd, path):
    """Fig. 3 style: footsteps, DCM / CoM / ZMP paths seen from above."""
    fig, ax = plt.subplots(figsize=(9, 4))
    for foot, t, x, y, yaw in rd.footsteps:
        _foot_rect(ax, x, y, yaw, 'C2' if foot.startswith('l') else 'C3')
    if rd.meas_t.size:
        ax.plot(rd.meas['dcm_ref'][:, 0], rd.meas['dcm_ref'][:, 1], 'k--', lw=1, label='DCM desired')
        ax.plot(rd.meas['dcm'][:, 0], rd.meas['dcm'][:, 1], 'C0', lw=0.8, label='DCM measured')
        ax.plot(rd.meas['com'][:, 0], rd.meas['com'][:, 1], 'C1', lw=0.8, label='CoM measured')
        z = rd.meas['zmp'].copy()
        z[z[:, 2] < 0.5] = np.nan
        ax.plot(z[:, 0], z[:, 1], 'C4.', ms=1, label='ZMP measured')
    if rd.odom_t.size:
        ax.plot(rd.odom_p[:, 0], rd.odom_p[:, 1], 'C7', lw=0.6, label='base (truth)')
    ax.set_aspect('equal')
    ax.set_xlabel('x (m)')
    ax.set_ylabel('y (m)')
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc='best')
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _compute_hist(rd, path):
    """Histogram of per-tick compute times (`<stage>.last_ms` published on /diagnostics)."""
    series = {}
    for node, items in rd.diagnostics.items():
        for t, kv in items:
            for k, v in kv.items():
                if k.endswith('.last_ms'):
                    try:
                        series.setdefault('%s/%s' % (node, k[:-8]), []).append(float(v))
                    except ValueError:
                        pass
    if not series:
        return False
    fig, ax = plt.subplots(figsize=(8, 4))
    for name, vals in sorted(series.items()):
        ax.hist(vals, bins=60, histtype='step', label=name, log=True)
    ax.set_xlabel('compute time per tick (ms)')
    ax.set_ylabel('ticks')
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def make_all(rd, out_dir: str) -> list:
    os.makedirs(out_dir, exist_ok=True)
    made = []
    if rd.meas_t is not None and rd.meas_t.size:
        for names, title, fn in ((('dcm', 'dcm_ref'), 'DCM', 'dcm.png'),
                                 (('com', 'com_ref'), 'CoM', 'com.png'),
                                 (('zmp', 'zmp_des'), 'ZMP (desired = DCM-law output)', 'zmp.png')):
            p = os.path.join(out_dir, fn)
            _tracking(rd, names, title, p)
            made.append(p)
        p = os.path.join(out_dir, 'left_foot.png')
        _foot(rd, p)
        made.append(p)
    p = os.path.join(out_dir, 'topdown.png')
    _topdown(rd, p)
    made.append(p)
    p = os.path.join(out_dir, 'compute_hist.png')
    if _compute_hist(rd, p):
        made.append(p)
    return made
