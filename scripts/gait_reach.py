#!/usr/bin/env python3
"""gait_reach.py -- does a gait fit iCub's joint ranges? (kinematic, no physics, seconds per speed)

    gait_reach.py [--params FILE ...] [--speeds 0.2 0.3 0.4] [--duration 8] [--json OUT]

The planner's references (footsteps, CoM, swing feet, torso) of a straight walk at each speed are
tracked by the whole-body IK alone, integrated at the control period (dcm_walking/analysis/
reach.py). Prints, per speed, the smallest distance of the left leg's joints to their limits
(the IK keeps joint_limit_margin = 0.01 rad, so 0.010 means "on the stop"), the IK's largest
foot / CoM error and the ticks where its hard tasks were infeasible. Use it before a closed-loop
run when changing com_height, com_x_offset, torso_pitch or the step bounds: a gait whose ankle
or knee margin is ~0.01 here falls in closed loop.
"""
import argparse
import json
import os
import sys

REPO = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..')
sys.path.insert(0, REPO)
DEFAULT_PARAMS = os.path.join(REPO, 'params', 'dcm_walking.yaml')


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog='gait_reach.py', description=__doc__.split('\n\n')[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split('\n\n', 1)[1])
    ap.add_argument('--params', nargs='+', default=[], metavar='FILE',
                    help='parameter files applied after params/dcm_walking.yaml')
    ap.add_argument('--speeds', nargs='+', type=float, default=[0.2, 0.3, 0.4], metavar='M_PER_S',
                    help='forward speed goals (default: 0.2 0.3 0.4)')
    ap.add_argument('--duration', type=float, default=8.0, help='sim seconds per speed (default 8)')
    ap.add_argument('--json', default=None, metavar='OUT', help='also write the results as JSON')
    a = ap.parse_args(argv)
    if a.duration <= 1.5:
        ap.error('--duration must be above 1.5 s (the walk starts at 1 s)')
    for v in a.speeds:
        if not (0.0 < v < 2.0):
            ap.error('speeds must be in (0, 2) m/s, not %g' % v)
    from dcm_walking.analysis.reach import DEFAULT_JOINTS, kinematic_walk
    from dcm_walking.nodes.preflight import read_node_config
    from dcm_walking.robot.icub import IcubModel
    from dcm_walking.ros._params import ParameterError
    argv_ros = ['gait_reach', '--ros-args', '--params-file', DEFAULT_PARAMS]
    for f in a.params:
        if not os.path.isfile(f):
            print('error: parameter file %s not found' % f, file=sys.stderr)
            return 2
        argv_ros += ['--params-file', f]
    try:
        cw = read_node_config('dcm_walking.nodes.wbc', argv_ros)
        cp = read_node_config('dcm_walking.nodes.planner', argv_ros)
    except (ParameterError, ValueError) as e:   # they name file, node and key
        print('error: %s' % e, file=sys.stderr)
        return 2
    robot = IcubModel(cw['robot_name'])
    v_max = cp['planner'].footsteps.max_forward_speed
    for v in a.speeds:
        if v > v_max + 1e-12:
            print('warning: %.2f m/s is above planner plan.footsteps.max_forward_speed = %.2f m/s; '
                  'the planner saturates that goal, so the row shows %.2f m/s' % (v, v_max, v_max),
                  file=sys.stderr)
    results = []
    print('| speed (m/s) | %s | max foot err (m) | max CoM err (m) | infeasible ticks |'
          % ' | '.join('%s low/up (rad)' % j[2:] for j in DEFAULT_JOINTS))
    print('|---' * (len(DEFAULT_JOINTS) + 4) + '|')
    for v in a.speeds:
        r = kinematic_walk(robot, cw['wbc'], cw['posture'], cp['planner'], cp['foot_width'],
                           cp['com_x_offset'], v, a.duration)
        results.append(r.__dict__)
        cells = ['%.3f / %.3f' % r.margins[j] for j in r.margins]
        print('| %.2f | %s | %.4f | %.4f | %d |' % (v, ' | '.join(cells), r.max_foot_error,
                                                   r.max_com_error, r.relaxed_ticks), flush=True)
    if a.json:
        with open(a.json, 'w') as f:
            json.dump({'params': [DEFAULT_PARAMS] + a.params, 'results': results}, f, indent=1)
    return 0


if __name__ == '__main__':
    sys.exit(main())
