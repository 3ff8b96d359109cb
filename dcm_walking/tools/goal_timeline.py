"""Random goal timelines within the planner's limits (issue 14: goal changes), as scenarios.

timeline(seed, limits) -> a scenario document (dcm_walking/tools/scenario.py format): goals that
switch at random times (every 1.5-3.5 s) between forward, backward, sideways, turning, a stop
from top speed and a reversal, then a final stop. Fixed seed, fixed timeline.

    python -m dcm_walking.tools.goal_timeline SEED [--controller C --mode M] [--out FILE]

The goals stay within the limits that walk.py's run of that architecture has (the position
variants walk slower: params/variants/).
"""
from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass

import numpy as np
import yaml

from dcm_walking.contract import safe_load

from dcm_walking.errors import ConfigError

KINDS = ('forward', 'backward', 'sideways', 'turning', 'stop_from_top', 'reverse', 'stop')


@dataclass(frozen=True)
class GoalLimits:
    max_forward_speed: float   #: [m/s]
    max_backward_speed: float  #: [m/s] (positive)
    max_lateral_speed: float   #: [m/s]
    max_yaw_rate: float        #: [rad/s]

    @classmethod
    def from_params(cls, *paths: str) -> 'GoalLimits':
        """The planner's limits (plan.footsteps.*) of parameter files applied in order (a later
        file's key wins), e.g. params/dcm_walking.yaml and an architecture's variant."""
        keys = ('max_forward_speed', 'max_backward_speed', 'max_lateral_speed', 'max_yaw_rate')
        got = {}
        for path in paths:
            with open(path) as f:
                d = safe_load(f) or {}
            fs = (((d.get('planner') or {}).get('ros__parameters') or {}).get('plan') or {}).get('footsteps') or {}
            got.update({k: float(fs[k]) for k in keys if k in fs})
        missing = [k for k in keys if k not in got]
        if missing:
            raise ValueError('planner.plan.footsteps.%s not in %s' % (', '.join(missing), ', '.join(paths)))
        return cls(*(got[k] for k in keys))

    @classmethod
    def for_architecture(cls, controller: str, mode: str, *extra: str) -> 'GoalLimits':
        """The limits a walk.py run of this architecture has: params/dcm_walking.yaml, the
        architecture's variant (the position variants lower the forward speed), then `extra`."""
        return cls.from_params(*architecture_files(controller, mode), *extra)


def architecture_files(controller: str, mode: str) -> list:
    """params/dcm_walking.yaml and the architecture's variant, as walk.py layers them
    (control.presets.params_files; ConfigError for an unknown architecture)."""
    from dcm_walking.control.presets import params_files
    return params_files('%s_%s' % (controller, mode))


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
    ap = argparse.ArgumentParser(prog='python -m dcm_walking.tools.goal_timeline',
                                 description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('seed', type=int, help='timeline seed (>= 0)')
    ap.add_argument('--out', help='write the scenario YAML here (default: print it)')
    ap.add_argument('--segments', type=int, default=5, help='random goals before the final stop (default 5)')
    ap.add_argument('--controller', choices=('instantaneous', 'predictive'), default='instantaneous',
                    help='architecture whose planner limits bound the goals (default: %(default)s)')
    ap.add_argument('--mode', choices=('position', 'velocity'), default='position',
                    help='(with --controller) default: %(default)s')
    ap.add_argument('--params', nargs='+', default=[], metavar='FILE',
                    help='extra parameter files after the architecture\'s, as walk.py --params')
    a = ap.parse_args(argv)
    if a.seed < 0 or a.segments < 1:
        ap.error('seed must be >= 0 and --segments >= 1')
    try:
        limits = GoalLimits.for_architecture(a.controller, a.mode, *a.params)
    except (OSError, ValueError, ConfigError, yaml.YAMLError) as e:
        print('error: %s' % e, file=sys.stderr)
        return 2
    doc = timeline(a.seed, limits, a.segments)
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
