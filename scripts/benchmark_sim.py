#!/usr/bin/env python3
"""Real-time factor of the MuJoCo iCub simulator alone (sim seconds per wall second).

Runs IcubSim standing with a constant position command, control period --control-period,
for each physics timestep, and reports the median over --repeats runs of --duration s.
Also reports the cost of state() per tick. No ROS.

    python scripts/benchmark_sim.py --timesteps 0.001 0.002 --repeats 5
"""
import argparse
import os
import statistics
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..'))

from sim_bridge.sim import IcubSim, default_sim_config  # noqa: E402


def run(timestep, control_period, duration, sensors, actuation, with_state):
    cfg = default_sim_config(sensors, timestep=timestep, actuation=actuation)
    sim = IcubSim(cfg)
    st = sim.state()
    cmd = st.joint_positions if actuation == 'position' else st.joint_positions * 0
    names = st.joint_names
    n = int(round(duration / control_period))
    t0 = time.perf_counter()
    for _ in range(n):
        sim.set_command(names, cmd)
        sim.step_control(control_period)
        if with_state:
            sim.state()
    wall = time.perf_counter() - t0
    return duration / wall, sim.state().fallen


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--timesteps', type=float, nargs='+', default=[0.001, 0.002],
                    help='physics timesteps [s] (default: 0.001 0.002)')
    ap.add_argument('--control-period', type=float, default=0.01, help='[s] (default 0.01)')
    ap.add_argument('--duration', type=float, default=5.0, help='sim seconds per run (5)')
    ap.add_argument('--repeats', type=int, default=5, help='runs per timestep (5)')
    ap.add_argument('--sensors', choices=['ideal', 'realistic'], default='realistic')
    ap.add_argument('--actuation', choices=['position', 'velocity'], default='position')
    ap.add_argument('--no-state', action='store_true', help='do not call state() each tick')
    args = ap.parse_args(argv)
    print('control period %.3f s, %.1f s per run, %d repeats, sensors %s, %s mode%s'
          % (args.control_period, args.duration, args.repeats, args.sensors, args.actuation,
             '' if args.no_state else ', state() every tick'))
    for ts in args.timesteps:
        rtf = []
        for _ in range(args.repeats):
            r, fallen = run(ts, args.control_period, args.duration, args.sensors,
                            args.actuation, not args.no_state)
            rtf.append(r)
        print('timestep %.4f s: real-time factor median %.1f (min %.1f, max %.1f)%s'
              % (ts, statistics.median(rtf), min(rtf), max(rtf), '  [FELL]' if fallen else ''))


if __name__ == '__main__':
    main()
