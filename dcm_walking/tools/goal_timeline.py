"""Random goal timelines within the planner's limits (issue 14: goal changes), as scenarios.

timeline(seed, limits) -> a scenario document (dcm_walking/tools/scenario.py format): goals that
switch at random times (every 1.5-3.5 s) between forward, backward, sideways, turning, a stop
from top speed and a reversal, then a final stop. Fixed seed, fixed timeline.

    python -m dcm_walking.tools.goal_timeline SEED [--out FILE]   # print / write one
"""
from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass

import numpy as np
import yaml

KINDS = ('forward', 'backward', 'sideways', 'turning', 'stop_from_top', 'reverse', 'stop')


@dataclass(frozen=True)
class GoalLimits:
    max_forward_speed: float   #: [m/s]
    max_backward_speed: float  #: [m/s] (positive)
    max_lateral_speed: float   #: [m/s]
    max_yaw_rate: float        #: [rad/s]

    @classmethod
    def from_params(cls, path: str) -> 'GoalLimits':
        """The planner's limits (plan.footsteps.*) of a params file."""
        with open(path) as f:
            d = yaml.safe_load(f)['planner']['ros__parameters']['plan']['footsteps']
        return cls(d['max_forward_speed'], d['max_backward_speed'], d['max_lateral_speed'],
                   d['max_yaw_rate'])


def timeline(seed: int, limits: GoalLimits, segments: int = 5, t0: float = 1.0,
             final_stop_s: float = 3.0) -> dict:
    """A scenario of `segments` random goals starting at t0, then a stop held final_stop_s."""
    rng = np.random.default_rng(seed)
    L = limits
    events, t = [], t0

    def goal(vx=0.0, vy=0.0, wz=0.0):
        events.append({'t': round(t, 2), 'cmd_vel': {'vx': round(float(vx), 3), 'vy': round(float(vy), 3),
                                                       'wz': round(float(wz), 3)}})
    kinds = []
    for _ in range(segments):
        kind = KINDS[int(rng.integers(len(KINDS)))]
        kinds.append(kind)
        if kind == 'forward':
            goal(vx=rng.uniform(0.1, L.max_forward_speed))
        elif kind == 'backward':
            goal(vx=-rng.uniform(0.3, 1.0) * L.max_backward_speed)
        elif kind == 'sideways':
            goal(vy=rng.choice([-1, 1]) * rng.uniform(0.4, 1.0) * L.max_lateral_speed)
        elif kind == 'turning':
            goal(vx=rng.uniform(0.0, 0.7) * L.max_forward_speed,
                 wz=rng.choice([-1, 1]) * rng.uniform(0.3, 1.0) * L.max_yaw_rate)
        elif kind == 'stop_from_top':
            goal(vx=L.max_forward_speed)
            t += float(rng.uniform(2.0, 3.0))
            goal()
        elif kind == 'reverse':
            goal(vx=rng.uniform(0.2, 0.5) * L.max_forward_speed)
            t += float(rng.uniform(1.5, 2.5))
            goal(vx=-L.max_backward_speed)
        else:
            goal()
        t += float(rng.uniform(1.5, 3.5))
    goal()
    return {'name': 'goal_timeline_%d' % seed, 'duration': round(t + final_stop_s, 2),
            'kinds': kinds, 'events': events}


def main(argv=None) -> int:
    import os
    ap = argparse.ArgumentParser(prog='python -m dcm_walking.tools.goal_timeline',
                                 description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('seed', type=int, help='timeline seed (>= 0)')
    ap.add_argument('--out', help='write the scenario YAML here (default: print it)')
    ap.add_argument('--segments', type=int, default=5, help='random goals before the final stop (default 5)')
    ap.add_argument('--params', default=os.path.join(os.path.dirname(__file__), '..', '..', 'params',
                                                     'dcm_walking.yaml'),
                    help="params file whose planner limits bound the goals")
    a = ap.parse_args(argv)
    if a.seed < 0 or a.segments < 1:
        ap.error('seed must be >= 0 and --segments >= 1')
    doc = timeline(a.seed, GoalLimits.from_params(a.params), a.segments)
    doc.pop('kinds')
    text = yaml.safe_dump(doc, sort_keys=False)
    if a.out:
        with open(a.out, 'w') as f:
            f.write(text)
    else:
        sys.stdout.write(text)
    return 0


if __name__ == '__main__':
    sys.exit(main())
