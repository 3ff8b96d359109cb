#!/usr/bin/env python3
"""benchmark.py SUBCOMMAND -- dcm_walking benchmarks.

  table1   the paper's Table I (max straight speed of the four architectures) through the graph
  push     largest push on the pelvis survived while walking (with / without step adjustment)
  timing   per node/stage compute time, real-time factor, real-time-mode deadlines
  graph    rclpy transport latency (JointState, 3 s reference) between two processes
  planner  time to plan 10 s of walking / to replan
  control  DCM laws, MPC (horizon / knots), ZMP-CoM, estimation per tick
  ik       whole-body QP IK per tick, both modes, with pin-pink as yardstick
  sim      real-time factor of the MuJoCo bridge alone (1 ms and 2 ms physics)
  readers  CPU per message of a batch reader (take_all) against the executors' callbacks
Each has --help. Speeds are medians / ratios measured in one run (the machine is shared).
"""
import os
import runpy
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, '..'))
COMPONENT = {'graph': 'benchmark_graph.py', 'planner': 'benchmark_planner.py',
             'control': 'benchmark_control.py', 'ik': 'benchmark_ik.py', 'sim': 'benchmark_sim.py',
             'readers': 'benchmark_readers.py'}


def main() -> int:
    if len(sys.argv) < 2 or sys.argv[1] in ('-h', '--help'):
        print(__doc__)
        return 0 if len(sys.argv) >= 2 else 2
    cmd = sys.argv[1]
    if cmd in COMPONENT:
        sys.argv = [COMPONENT[cmd]] + sys.argv[2:]
        runpy.run_path(os.path.join(HERE, COMPONENT[cmd]), run_name='__main__')
        return 0
    from dcm_walking.tools.benchmark_walk import main as walk_main
    return walk_main(sys.argv[1:])


if __name__ == '__main__':
    sys.exit(main())
