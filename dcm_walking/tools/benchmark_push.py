"""Push benchmark through the node graph: the largest push on the pelvis that each architecture
survives while walking straight.

    benchmark.py push [--only predictive/velocity ...] [--directions lateral forward backward]
                      [--phases ss_start ss_mid ds] [--step-adjustment off on] [--out DIR]

For each architecture, a walk at --speed (default 0.3 m/s, from t = 1 s) without a push gives the
gait timing (from its bag: the swing intervals of the planned soles in /walking/measured). The
push goes at one of three phases of the first swing that starts after --after (default 4 s, steady
walking): ss_start (0.02 s after lift-off), ss_mid (mid swing), ds (mid double support after
that swing's impact). A push is a force on root_link (the pelvis) for --push-duration
(0.2 s) along world +y (lateral, towards the robot's left), +x (forward) or -x (backward). A
trial survives when the robot has not fallen --observe seconds (3) after the push. The force is
found by doubling from --start-force (40 N) up to --max-force (400 N), or halving when that
topples, then bisecting down to --resolution (10 N); with --at-forces LATERAL FORWARD BACKWARD,
one trial per cell at that force instead (survived or fell). With --step-adjustment off on, each cell is measured without and with the
planner's DCM step adjustment (params/step_adjustment.yaml). Every trial is a walk.py run whose
bag stays in the output folder; push.json lists them all, push.md is the table. Both give each
walk without a push's steady speed, and push.md flags one under 90 % of --speed (its pushes met a
slower gait than the one asked: the push profile of 2026-12-25 before 887a930 walked 0.07-0.23 m/s
at a 0.3 m/s goal).
"""
from __future__ import annotations

import datetime
import json
import os
import time
from typing import Callable, List, Optional, Tuple

import numpy as np

from dcm_walking.tools import report

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.normpath(os.path.join(HERE, '..', '..'))
ARCHS = ['predictive/velocity', 'predictive/position', 'instantaneous/velocity', 'instantaneous/position']
DIRECTIONS = {'lateral': (0.0, 1.0, 0.0), 'forward': (1.0, 0.0, 0.0), 'backward': (-1.0, 0.0, 0.0)}
PHASES = ('ss_start', 'ss_mid', 'ds')


def swing_intervals(t: np.ndarray, z_left: np.ndarray, z_right: np.ndarray, eps: float = 1e-5
                    ) -> List[Tuple[str, float, float]]:
    """(foot, lift-off, impact) of every swing of the planned soles (sole reference z above eps),
    in time order; t, z_* per tick."""
    out = []
    for foot, z in (('left', z_left), ('right', z_right)):
        up = np.concatenate([[False], np.asarray(z) > eps, [False]])
        starts = np.flatnonzero(~up[:-1] & up[1:])
        ends = np.flatnonzero(up[:-1] & ~up[1:])
        for a, b in zip(starts, ends):
            # the sole leaves the ground right after the tick before its first raised tick, and
            # lands at the tick after its last raised one
            out.append((foot, float(t[max(a - 1, 0)]), float(t[min(b, len(t) - 1)])))
    return sorted(out, key=lambda s: s[1])


def phase_times(swings, after: float) -> Tuple[dict, str]:
    """{phase: push time} for the first swing lifting off at or after `after`, and its foot."""
    for i, (foot, lift, impact) in enumerate(swings):
        if lift >= after and i + 1 < len(swings):
            nxt = swings[i + 1][1]
            return {'ss_start': round(lift + 0.02, 2), 'ss_mid': round(0.5 * (lift + impact), 2),
                    'ds': round(0.5 * (impact + nxt), 2)}, foot
    raise ValueError('no swing starts after %.2f s (and has a next one) in the baseline walk' % after)


def bisect_force(survives: Callable[[float], bool], start: float, max_force: float,
                 resolution: float) -> Tuple[Optional[float], Optional[float]]:
    """(largest force survived, smallest force that toppled): doubling from `start` while it is
    survived, or halving while it topples, then bisecting down to `resolution`; (max_force, None)
    when max_force is survived, (None, f) when even f <= resolution topples."""
    lo, hi, f = None, None, start
    if survives(f):
        lo = f
        while lo < max_force:
            f = min(2.0 * lo, max_force)
            if not survives(f):
                hi = f
                break
            lo = f
        if hi is None:
            return lo, None
    else:
        hi = f
        while lo is None:
            f = round(0.5 * hi, 1)
            if f < resolution:
                return None, hi
            if survives(f):
                lo = f
            else:
                hi = f
    while hi - lo > resolution + 1e-9:
        mid = round(0.5 * (lo + hi), 1)
        if survives(mid):
            lo = mid
        else:
            hi = mid
    return lo, hi


def _walk(arch, a, out, name, scenario_events, duration, extra_params) -> dict:
    controller, mode = arch.split('/')
    scen = os.path.join(out, name + '.yaml')
    with open(scen, 'w') as f:
        json.dump({'name': name, 'duration': duration, 'events': scenario_events}, f)   # JSON is YAML
    args = ['--controller', controller, '--mode', mode, '--scenario', scen, '--seed', str(a.seed)]
    params = list(extra_params) + list(a.params)    # the user's files last: they override the profile
    if params:
        args += ['--params'] + params
    if a.sensors:
        args += ['--sensors', a.sensors]
    code, s, err = report.run_walk(args, out, name)
    return {'exit': code, 'fell': bool(s.get('fell', True)) if code == 0 else True,
            'fall_time_s': s.get('fall_time_s'), 'distance_m': s.get('distance_m'),
            'steady_speed_mps': s.get('steady_speed_mps'), 'run_dir': os.path.join(out, name), 'error': err}


def baseline_phases(run_dir: str, after: float):
    """{phase: push time} and the swinging foot of a walk's bag (phase_times of its planned soles
    in /walking/measured): the times benchmark.py push puts its pushes at."""
    from dcm_walking.bag.reader import read_messages
    from dcm_walking.messages.reference import decode_reference_cdr
    t, zl, zr = [], [], []
    for _topic, _typ, _tl, data in read_messages(os.path.join(run_dir, 'bag'), ['/walking/measured']):
        m = decode_reference_cdr(data)
        t.append(m.t0_ns / 1e9)
        zl.append(m.pos['l_sole_ref'][0][2])
        zr.append(m.pos['r_sole_ref'][0][2])
    order = np.argsort(t)
    return phase_times(swing_intervals(np.array(t)[order], np.array(zl)[order], np.array(zr)[order]), after)


def push(a) -> int:
    out = os.path.abspath(a.out)
    os.makedirs(out, exist_ok=True)
    res = {'date': datetime.date.today().isoformat(), 'commit': report.commit(), 'speed_mps': a.speed,
           'push_duration_s': a.push_duration, 'observe_s': a.observe, 'seed': a.seed,
           'resolution_n': a.resolution, 'max_force_n': a.max_force, 'at_forces_n': a.at_forces,
           'rows': [], 'baselines': [], 'trials': []}
    sa_file = os.path.join(REPO, 'params', 'step_adjustment.yaml')
    walk_ev = [{'t': 1.0, 'cmd_vel': {'vx': a.speed}}]
    for arch in a.only or ARCHS:
        for sa in a.step_adjustment:
            extra = [sa_file] if sa == 'on' else []
            tag = '%s_sa%s' % (arch.replace('/', '_'), sa)
            base = _walk(arch, a, out, tag + '_baseline', walk_ev, a.after + 2.0 + a.observe, extra)
            why = ('walk.py exited %d: %s' % (base['exit'], base['error']) if base['exit']
                   else 'fell' if base['fell'] else None)
            speed = base['steady_speed_mps']
            report.log('%s step adjustment %s: baseline %s' % (arch, sa, why or 'ok, steady %s m/s' % (
                'unknown' if speed is None else '%.3f' % speed)))
            res['baselines'].append({'architecture': arch, 'step_adjustment': sa, 'fell': base['fell'],
                                     'steady_speed_mps': base['steady_speed_mps'],
                                     'distance_m': base['distance_m']})
            if why:
                res['rows'].append({'architecture': arch, 'step_adjustment': sa,
                                    'error': 'the walk without a push ' + ('did not run (%s)' % why
                                                                             if base['exit'] else 'fell')})
                report.save_json(out, 'push.json', res)
                continue
            phases, foot = baseline_phases(base['run_dir'], a.after)
            for direction in a.directions:
                for phase in a.phases:
                    t_push = phases[phase]
                    trials = []

                    def survives(force, direction=direction, phase=phase, t_push=t_push, trials=trials):
                        f = [round(force * c, 3) for c in DIRECTIONS[direction]]
                        name = '%s_%s_%s_%.0fN' % (tag, direction, phase, force)
                        if os.path.exists(os.path.join(out, name)):
                            name += '_%d' % int(time.time())
                        ev = walk_ev + [{'t': t_push, 'push': {'body': 'root_link', 'force': f, 'torque': [0.0, 0.0, 0.0],
                                                               'duration': a.push_duration}}]
                        r = _walk(arch, a, out, name, ev, round(t_push + a.push_duration + a.observe, 2), extra)
                        r.update(architecture=arch, step_adjustment=sa, direction=direction, phase=phase,
                                 t_push_s=t_push, force_n=force, survived=not r['fell'] and r['exit'] == 0)
                        trials.append(r)
                        res['trials'].append(r)
                        report.log('%s sa %s %s %s (t=%.2f s) %.0f N -> %s' % (arch, sa, direction, phase, t_push, force,
                                                                        'survived' if r['survived'] else 'FELL'))
                        report.save_json(out, 'push.json', res)
                        return r['survived']

                    best, worst = measure_cell(survives, a, direction)
                    res['rows'].append({'architecture': arch, 'step_adjustment': sa, 'direction': direction,
                                        'phase': phase, 'swing_foot': foot, 't_push_s': t_push,
                                        'max_survived_n': best, 'min_toppled_n': worst, 'trials': len(trials)})
                    report.save_json(out, 'push.json', res)
    return report.finish(out, 'push', markdown(res))


def measure_cell(survives: Callable[[float], bool], a, direction: str
                 ) -> Tuple[Optional[float], Optional[float]]:
    """(largest force survived, smallest that toppled) of one cell: bisect_force, or with
    --at-forces one trial at that direction's force ((f, None) survived, (None, f) fell)."""
    if a.at_forces:
        f = float(dict(zip(DIRECTIONS, a.at_forces))[direction])
        return (f, None) if survives(f) else (None, f)
    return bisect_force(survives, a.start_force, a.max_force, a.resolution)


SLOW_SHARE = 0.9    # a walk without a push slower than this share of the goal is flagged in push.md


def markdown(res) -> str:
    lines = ['Push benchmark: largest push on the pelvis survived (N, %.1f s long, %.2f m/s straight walk, '
             'seed %d; no fall %.0f s after; date %s, commit %s). "a / b": step adjustment off / on.'
             % (res['push_duration_s'], res['speed_mps'], res['seed'], res['observe_s'], res['date'], res['commit']), '',
             '| architecture | direction | ss_start | ss_mid | ds |', '|---|---|---|---|---|']
    cells = {}
    for r in res['rows']:
        if 'error' in r:
            continue
        cells.setdefault((r['architecture'], r['direction']), {}).setdefault(r['phase'], {})[r['step_adjustment']] = r

    def v(r):
        if r is None:
            return '-'
        if r['max_survived_n'] is None:
            return '<%g' % r['min_toppled_n']
        return '%g%s' % (r['max_survived_n'], '+' if r['min_toppled_n'] is None else '')
    for (arch, direction), ph in cells.items():
        row = ['%s' % arch, direction]
        for p in PHASES:
            d = ph.get(p, {})
            row.append(' / '.join(v(d.get(s)) for s in ('off', 'on') if s in d) or '-')
        lines.append('| ' + ' | '.join(row) + ' |')
    for r in res['rows']:
        if 'error' in r:
            lines.append('\n%s, step adjustment %s: %s' % (r['architecture'], r['step_adjustment'], r['error']))
    base = [b for b in res.get('baselines', []) if b.get('steady_speed_mps') is not None]
    if base:
        lines.append('\nThe walk without a push, steady speed (m/s, goal %.2f): %s.' % (res['speed_mps'], '; '.join(
            '%s step adjustment %s %.2f' % (b['architecture'], b['step_adjustment'], b['steady_speed_mps'])
            for b in base)))
        slow = [b for b in base if b['steady_speed_mps'] < SLOW_SHARE * res['speed_mps']]
        if slow:
            lines.append('Slower than %.0f %% of the goal (these pushes met a slower gait): %s.' % (
                100 * SLOW_SHARE, ', '.join('%s with step adjustment %s' % (b['architecture'], b['step_adjustment'])
                                             for b in slow)))
    if res.get('at_forces_n'):
        done = [r for r in res['rows'] if 'error' not in r]
        lines.append('\nOne trial per cell at %s N (lateral, forward, backward): %d of %d cells survived '
                     '("F+": survived F, "<F": fell).' % (' / '.join('%g' % f for f in res['at_forces_n']),
                                                          sum(r['min_toppled_n'] is None for r in done), len(done)))
    return '\n'.join(lines) + '\n'


def add_parser(sub, add_common):
    ps = sub.add_parser('push', help='largest push survived while walking, per architecture',
                        description=__doc__, formatter_class=__import__('argparse').RawDescriptionHelpFormatter)
    add_common(ps)
    ps.add_argument('--only', nargs='+', choices=ARCHS, default=None, metavar='CONTROLLER/MODE',
                    help='architectures (default: all four)')
    ps.add_argument('--directions', nargs='+', choices=list(DIRECTIONS), default=list(DIRECTIONS))
    ps.add_argument('--phases', nargs='+', choices=PHASES, default=list(PHASES))
    ps.add_argument('--step-adjustment', nargs='+', choices=('off', 'on'), default=['off', 'on'],
                    help='measure without and/or with the planner\'s step adjustment (default: off on)')
    ps.add_argument('--speed', type=float, default=0.3, help='forward speed goal (m/s, default 0.3)')
    ps.add_argument('--seed', type=int, default=0, help='sensor noise seed (default 0)')
    ps.add_argument('--after', type=float, default=4.0, help='push in the first swing after this (s, default 4)')
    ps.add_argument('--push-duration', type=float, default=0.2, help='s (default 0.2)')
    ps.add_argument('--observe', type=float, default=3.0, help='s without a fall after the push (default 3)')
    ps.add_argument('--start-force', type=float, default=40.0, help='N (default 40)')
    ps.add_argument('--max-force', type=float, default=400.0, help='N (default 400)')
    ps.add_argument('--resolution', type=float, default=10.0, help='N (default 10)')
    ps.add_argument('--at-forces', nargs=3, type=float, default=None, metavar=('LATERAL', 'FORWARD', 'BACKWARD'),
                    help='one trial per cell at these forces (N) instead of the bisection: survived or '
                         'fell (issue 14 asks 60 80 80; 36 trials instead of about 170)')
    return ps


def check_args(ap, a) -> None:
    for name in ('speed', 'after', 'push_duration', 'observe', 'start_force', 'max_force', 'resolution'):
        v = getattr(a, name)
        if not np.isfinite(v) or v <= 0:
            ap.error('--%s must be a finite number > 0, not %r' % (name.replace('_', '-'), v))
    if a.start_force > a.max_force:
        ap.error('--start-force must be <= --max-force')
    if a.at_forces is not None and not all(np.isfinite(f) and f > 0 for f in a.at_forces):
        ap.error('--at-forces must be three finite numbers > 0 (N), not %s' % ' '.join(map(repr, a.at_forces)))
    if a.after < 2.0:
        ap.error('--after must be >= 2 s (the walk starts at 1 s and needs a few steps)')
