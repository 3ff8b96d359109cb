"""Render a recorded run to MP4 after the fact: the robot's state comes from the bag.

The bag holds /ground_truth/odom (base pose) and /joint_states at every tick, so the video is
rendered from the recording with MuJoCo's offscreen renderer (MUJOCO_GL=osmesa on CPU) at a fixed
frame rate of sim time. Rendering after the run keeps the run's wall time and its lockstep
determinism untouched (~70 ms per 320x240 frame would otherwise slow every run).

    python -m sim_bridge.video RUN/bag --out RUN/video.mp4 [--fps 25] [--width 320 --height 240]
"""
from __future__ import annotations

import argparse
import sys

import numpy as np


def render_bag(bag_path: str, out_path: str, robot_name: str = 'iCubGazeboV2_7', fps: float = 25.0,
               width: int = 320, height: int = 240, png_path: str = None, png_time: float = None) -> int:
    """Write an MP4 of the run; returns the number of frames. Optionally one frame as PNG."""
    from sim_bridge.render import ensure_gl_backend
    ensure_gl_backend()
    import mujoco

    from dcm_walking.bag import open_reader
    from dcm_walking.robot.icub import IcubModel
    from sim_bridge.mapping import JointMap
    from sim_bridge.model import build_model, default_model_config
    from sim_bridge.render import VideoWriter, save_png

    robot = IcubModel(robot_name)
    model = build_model(default_model_config(robot_name=robot_name))
    data = mujoco.MjData(model)
    jmap = JointMap(model, robot.joint_names)
    jidx = None
    odom, joints = {}, {}
    r = open_reader(bag_path)
    for topic, typ, _, m in r.messages(topics=['/ground_truth/odom', '/joint_states']):
        t = m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
        if topic == '/ground_truth/odom':
            p, q = m.pose.pose.position, m.pose.pose.orientation
            odom[t] = np.array([p.x, p.y, p.z, q.x, q.y, q.z, q.w])
        else:
            if jidx is None:
                jidx = robot.joint_indices(list(m.name))
            s = np.empty(robot.nj)
            s[jidx] = np.asarray(m.position)
            joints[t] = s
    stamps = sorted(set(odom) & set(joints))
    if not stamps:
        raise ValueError('%s: no /ground_truth/odom + /joint_states pairs to render' % bag_path)
    period = int(round(1e9 / fps))
    frames = 0
    next_t = stamps[0]
    png_done = png_path is None
    with VideoWriter(out_path, model, fps=fps, width=width, height=height) as vw:
        for t in stamps:
            if t < next_t:
                continue
            next_t += period
            data.qpos[:] = jmap.q_to_qpos(np.concatenate([odom[t], joints[t]]))
            mujoco.mj_forward(model, data)
            vw.add(data)
            frames += 1
            if not png_done and (png_time is None or t >= png_time * 1e9):
                save_png(png_path, model, data)
                png_done = True
    return frames


def main(argv=None):
    ap = argparse.ArgumentParser(description='Render a recorded dcm_walking run (bag) to MP4.')
    ap.add_argument('bag', help='bag folder (RUN/bag) or .mcap file')
    ap.add_argument('--out', required=True, help='output .mp4 path')
    ap.add_argument('--fps', type=float, default=25.0, help='frames per second of sim time (25)')
    ap.add_argument('--width', type=int, default=320)
    ap.add_argument('--height', type=int, default=240)
    ap.add_argument('--robot', default='iCubGazeboV2_7', help='icub-models robot name')
    ap.add_argument('--png', default=None, help='also save one frame as PNG')
    ap.add_argument('--png-time', type=float, default=None, help='sim time of that frame [s]')
    a = ap.parse_args(argv)
    n = render_bag(a.bag, a.out, a.robot, a.fps, a.width, a.height, a.png, a.png_time)
    print('%d frames -> %s' % (n, a.out))
    return 0


if __name__ == '__main__':
    sys.exit(main())
