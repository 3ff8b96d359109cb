"""Walking benchmarks through the real node graph: Table I (max straight speed) and timing.

    benchmark.py table1 [--seeds 0 1 2] [--sensors ideal|realistic] [--distance 5] [--out DIR]
    benchmark.py timing [--speed 0.3] [--duration 10] [--out DIR]

table1: for each of the paper's four architectures, the maximum commanded straight forward speed
at which iCub walks --distance metres without falling, found by a coarse grid of speeds, then a
bisection between the last success and the first failure down to --resolution. A speed passes
only when it passes with every sensor-noise seed of --seeds (default 0 1 2). A trial succeeds
when the robot did not fall, walked at least --distance forward, and its steady speed (forward
speed over the walking phase without its first 2 s, the start from standing) reached
--speed-tolerance of the commanded one (so a goal the planner saturates does not count as
reached). A trial walks for --distance / (--speed-tolerance x speed) seconds: long enough for the
distance at the slowest accepted speed. Every trial adds params/table1.yaml (the position variants'
forward-speed limit, what they are known to walk, lifted to the gait's reach). Every trial is a `walk.py` run whose bag stays in the output folder;
table1.json lists them all, with the MPC's infeasible / fallback / slack tick counts per trial and
per row.
"""
from __future__ import annotations

import argparse
import datetime
import json
import math
import os
import statistics
import sys
import time

from dcm_walking.tools import report

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.normpath(os.path.join(HERE, '..', '..'))
TABLE1_PARAMS = os.path.join(REPO, 'params', 'table1.yaml')
COMBOS = [('predictive', 'velocity', 0.19), ('predictive', 'position', 0.20),
          ('instantaneous', 'velocity', 0.22), ('instantaneous', 'position', 0.41)]


def run_trial(controller, mode, speed, a, out_dir, name, extra=(), seed=None) -> dict:
    """One walk.py run; returns its summary (plus the trial's verdict)."""
    walk_s = a.distance / (a.speed_tolerance * speed)
    duration = a.start + walk_s + a.settle
    args = ['--controller', controller, '--mode', mode, '--speed', '%.4f' % speed,
            '--duration', '%.2f' % duration, '--start', '%.2f' % a.start,
            '--stop-before-end', '%.2f' % (a.settle - 1.0)]
    if a.sensors:
        args += ['--sensors', a.sensors]
    if seed is not None:
        args += ['--seed', str(seed)]
    # Table I measures every architecture up to the gait's reach (the position variants' own
    # forward-speed limit lifted, params/table1.yaml), then the user's files
    args += ['--params', TABLE1_PARAMS] + list(a.params)
    args += list(extra)
    t0 = time.monotonic()
    code, s, err = report.run_walk(args, out_dir, name)
    wall = time.monotonic() - t0
    ok_run = code == 0
    dist = s.get('distance_m') or 0.0
    mean_v = s.get('mean_speed_mps') or 0.0
    steady_v = s.get('steady_speed_mps') or 0.0
    fell = bool(s.get('fell', True)) if ok_run else True
    success = ok_run and not fell and dist >= a.distance and steady_v >= a.speed_tolerance * speed
    return {'controller': controller, 'mode': mode, 'speed_cmd': speed, 'success': success,
            'fell': fell, 'fall_time_s': s.get('fall_time_s'), 'distance_m': dist,
            'mean_speed_mps': mean_v, 'steady_speed_mps': steady_v, 'rms_dcm_m': s.get('rms_dcm_m'), 'rms_com_m': s.get('rms_com_m'),
            'rms_zmp_m': s.get('rms_zmp_m'), 'max_foot_position_error_m': s.get('max_foot_position_error_m'),
            'steps_taken': s.get('steps_taken'), 'seed': seed, 'mpc': s.get('mpc'),
            'walk_exit_code': code, 'wall_time_s': wall,
            'run_dir': os.path.join(out_dir, name), 'bag': s.get('bag'), 'error': err}


def table1(a) -> int:
    out = os.path.abspath(a.out)
    os.makedirs(out, exist_ok=True)
    combos = [c for c in COMBOS if not a.only or '%s/%s' % c[:2] in a.only]
    results = {'date': datetime.date.today().isoformat(), 'commit': report.commit(),
               'sensors': a.sensors or 'params (realistic)', 'distance_m': a.distance,
               'grid': a.grid, 'resolution': a.resolution, 'seeds': a.seeds,
               'params': [os.path.relpath(TABLE1_PARAMS, REPO)] + list(a.params), 'rows': [],
               'trials': []}
    progress = report.log
    for controller, mode, paper in combos:
        tag = '%s_%s' % (controller, mode)
        trials = []

        def trial(v):
            # a speed passes only when every seed passes it; the first failing seed ends it
            for seed in a.seeds:
                name = '%s_v%.3f_s%d' % (tag, v, seed)
                if os.path.exists(os.path.join(out, name)):
                    name += '_%d' % int(time.time())
                r = run_trial(controller, mode, v, a, out, name, seed=seed)
                trials.append(r)
                results['trials'].append(r)
                mpc = r['mpc'] or {}
                progress('%s/%s v=%.3f seed %d -> %s (dist %.2f m, steady %.3f m/s%s%s)'
                         % (controller, mode, v, seed, 'ok' if r['success'] else 'FAIL',
                            r['distance_m'], r['steady_speed_mps'],
                            ', fell at %.1f s' % r['fall_time_s'] if r['fall_time_s'] else '',
                            ', MPC infeasible %s fallback %s slack %s' % (
                                mpc.get('infeasible'), mpc.get('fallback'), mpc.get('slack'))
                            if mpc else ''))
                report.save_json(out, 'table1.json', results)
                if not r['success']:
                    return False
            return True

        best, worst = None, None
        for v in a.grid:
            if trial(v):
                best = v
            else:
                worst = v
                break
        if best is not None and worst is not None:
            # bisection between the last success and the first failure (none below the grid:
            # 5 m at a few cm/s takes minutes of sim time per trial)
            lo, hi = best, worst
            while hi - lo > a.resolution + 1e-9:
                mid = round((lo + hi) / 2, 3)
                if trial(mid):
                    lo = mid
                else:
                    hi = mid
            best = lo
        fails = [t for t in trials if not t['success']]
        mpc = [t['mpc'] for t in trials if t.get('mpc')]
        results['rows'].append({'controller': controller, 'mode': mode, 'paper_mps': paper,
                                'ours_mps': best, 'first_failure_mps': min((t['speed_cmd'] for t in fails), default=None),
                                'first_failure_seed': min(fails, key=lambda t: t['speed_cmd'])['seed'] if fails else None,
                                'grid_exhausted': worst is None, 'trials': len(trials),
                                # summed over the row's trials (predictive rows only)
                                'mpc_infeasible_ticks': sum(m.get('infeasible', 0) for m in mpc) if mpc else None,
                                'mpc_fallback_ticks': sum(m.get('fallback', 0) for m in mpc) if mpc else None,
                                'mpc_slack_ticks': sum(m.get('slack', 0) for m in mpc) if mpc else None})
        report.save_json(out, 'table1.json', results)
    return report.finish(out, 'table1', markdown(results))


def markdown(results) -> str:
    lines = ['Table I: maximum straight walking speed (%s sensors, %.1f m without falling, seeds %s; '
             'date %s, commit %s)'
             % (results['sensors'], results['distance_m'],
                ' '.join(str(s) for s in results.get('seeds') or []) or 'params file',
                results['date'], results['commit']), '',
             '| Simplified model control | Whole-body QP control | Paper (m/s) | Ours (m/s) | first failure (m/s) '
             '| MPC infeasible / fallback / slack ticks |',
             '|---|---|---|---|---|---|']
    for r in results['rows']:
        ours = 'none (fails at %.3f)' % r['first_failure_mps'] if r['ours_mps'] is None else (
            '%.3f%s' % (r['ours_mps'], '+ (grid exhausted)' if r['grid_exhausted'] else ''))
        ff = '-' if r['first_failure_mps'] is None else '%.3f (seed %s)' % (
            r['first_failure_mps'], r.get('first_failure_seed'))
        mpc = ('-' if r.get('mpc_infeasible_ticks') is None else '%d / %d / %d' % (
            r['mpc_infeasible_ticks'], r['mpc_fallback_ticks'], r['mpc_slack_ticks']))
        lines.append('| %s | %s | %.2f | %s | %s | %s |' % (
            r['controller'].capitalize(), r['mode'].capitalize(), r['paper_mps'], ours, ff, mpc))
    return '\n'.join(lines) + '\n'


def timing(a) -> int:
    """Every architecture, lockstep then real time, a.repeats times (interleaved, so the
    machine's drift hits every architecture alike), and after each real-time run a lockstep run
    at its loop delay: the bridge's command_latency_s set to that run's median control path as
    the bridge saw it, so the command acts as late after t_k as it did in real time (rounded up
    to the physics step, as there). timing.json has every run, timing.md the medians over the
    repeats."""
    out = os.path.abspath(a.out)
    os.makedirs(out, exist_ok=True)
    rows = []
    for rep in range(a.repeats):
        for controller, mode, _ in COMBOS:
            delay_s = None
            for kind in ('lockstep', 'realtime', 'lockstep_delay'):
                rt = kind == 'realtime'
                if kind == 'lockstep_delay' and delay_s is None:
                    print('%s/%s: no control path measured in real time; no lockstep run at its delay'
                          % (controller, mode), flush=True)
                    continue
                name = '%s_%s_%s%s' % (controller, mode, kind, '_%d' % rep if a.repeats > 1 else '')
                if os.path.exists(os.path.join(out, name)):
                    name += '_%d' % int(time.time())
                extra = list(a.params)
                if kind == 'lockstep_delay':
                    extra.append(_latency_params(out, name, delay_s))
                args = ['--controller', controller, '--mode', mode, '--speed', str(a.speed),
                        '--duration', str(a.duration)] + (['--realtime'] if rt else []) + \
                       (['--params'] + extra if extra else []) + \
                       (['--sensors', a.sensors] if a.sensors else []) + \
                       (['--composed', a.composed] if a.composed else []) + \
                       (['--realtime-factor', str(a.realtime_factor)] if rt and a.realtime_factor else []) + \
                       (['--rt-priority', str(a.rt_priority)] if rt else []) + \
                       ['--cpu-dma-latency', str(a.cpu_dma_latency)]
                st0 = steal_s()
                code, s, _ = report.run_walk(args, out, name)
                st1 = steal_s()
                compute = s.get('compute_ms') or {}
                rows.append({'controller': controller, 'mode': mode, 'realtime': rt, 'repeat': rep,
                             'loop_delay_s': delay_s if kind == 'lockstep_delay' else None,
                             'steal_s': None if st0 is None or st1 is None else round(st1 - st0, 3),
                             'exit': code, 'rtf': s.get('rtf'), 'fell': s.get('fell'),
                             'sim_time_s': s.get('sim_time_s'), 'graph_up_s': s.get('graph_up_s'),
                             'stop_s': s.get('stop_s'), 'wall_time_s': s.get('wall_time_s'),
                             'rt_priority': s.get('rt_priority'), 'cpu_dma_latency_us': s.get('cpu_dma_latency_us'),
                             'missed_ticks': s.get('missed_ticks'), 'deadline_misses': s.get('deadline_misses'),
                             'stale_commands': s.get('stale_commands'), 'distance_m': s.get('distance_m'),
                             'rms_dcm_m': s.get('rms_dcm_m'), 'compute_ms': compute})
                if rt:
                    path = (compute.get('sim_bridge') or {}).get('control_path') or {}
                    delay_s = None if path.get('median') is None else round(path['median'] / 1e3, 6)
                print('%s/%s %s (repeat %d): rtf %s, fell %s' % (
                    controller, mode, kind.replace('_delay', ' at the real-time loop delay'), rep,
                    s.get('rtf'), s.get('fell')), flush=True)
    with open(os.path.join(out, 'timing.json'), 'w') as f:
        json.dump({'date': datetime.date.today().isoformat(), 'commit': report.commit(), 'speed': a.speed,
                   'duration_s': a.duration, 'composed': a.composed, 'realtime_factor': a.realtime_factor,
                   'repeats': a.repeats, 'machine': _machine(), 'rows': rows}, f, indent=1)
    md = timing_markdown(rows, a)
    with open(os.path.join(out, 'timing.md'), 'w') as f:
        f.write(md)
    print(md)
    return 0


def _latency_params(out, name, delay_s) -> str:
    """A parameter file that delays every command by delay_s in the bridge (command_latency_s)."""
    path = os.path.join(out, name + '.latency.yaml')
    with open(path, 'w') as f:
        f.write('# benchmark.py timing: the lockstep run at the real-time run\'s loop delay\n'
                'sim_bridge:\n  ros__parameters:\n    command_latency_s: %r\n' % delay_s)
    return path


def _median(values):
    v = [x for x in values if x is not None]
    return statistics.median(v) if v else None


def _stat(runs, node, stage, key):
    return _median([((r['compute_ms'].get(node) or {}).get(stage) or {}).get(key) for r in runs])


def timing_markdown(rows, a) -> str:
    period_ms = 10.0
    reps = max((r.get('repeat', 0) for r in rows), default=0) + 1
    med = ', medians over %d repeats' % reps if reps > 1 else ''
    prios = sorted({r.get('rt_priority') or 0 for r in rows if r.get('realtime')})
    fifo = '' if not prios else '; real-time runs with SCHED_FIFO %s' % '/'.join(
        'off' if p == 0 else str(p) for p in prios)
    lat = sorted({str(r.get('cpu_dma_latency_us')) for r in rows})
    fifo += '; /dev/cpu_dma_latency %s' % '/'.join('the kernel\'s' if v == 'None' else v + ' us' for v in lat)
    out = ['Timing per tick (ms) at %.2f m/s, %.0f s, lockstep runs%s%s%s; budget = share of the %.0f ms '
           'control period (date %s, commit %s, %s)'
           % (a.speed, a.duration, ', composed %s' % a.composed if a.composed else '', med, fifo, period_ms,
              datetime.date.today().isoformat(), report.commit(), _machine()), '',
           '| architecture | node/stage | median | p99 | max | budget (median) |', '|---|---|---|---|---|---|']
    by = {}
    for r in rows:
        kind = 'delay' if r.get('loop_delay_s') is not None else r['realtime']
        by.setdefault((r['controller'], r['mode']), {}).setdefault(kind, []).append(r)
    for (c, m), d in by.items():
        ls = d.get(False, [])
        stages = sorted({(n, st) for r in ls for n, sts in r['compute_ms'].items() for st in sts
                         if st not in ('cpu_per_tick', 'rtf_steady')})
        for node, st in stages:
            md = _stat(ls, node, st, 'median')
            out.append('| %s/%s | %s/%s | %s | %s | %s | %s |' % (
                c, m, node, st, _f(md), _f(_stat(ls, node, st, 'p99')), _f(_stat(ls, node, st, 'max')),
                '-' if md is None else '%.1f%%' % (100 * md / period_ms)))
    out += ['', 'Per architecture%s: lockstep RTF (recorder on; the whole run, its steady part from t = 1 s, '
            'and the launch-to-first-tick time); the control path (the recorder\'s receipt of '
            '/joint_states(t_k) to that of /joint_command(t_k)), ms median / p99 / max; CPU ms per 10 ms tick '
            '(every thread of the process); the real-time runs: falls, late commands (the ticks whose '
            '/joint_command came after the bridge\'s realtime_command_deadline_s: the controllers\' deadline '
            'misses), the bridge\'s own overruns (a tick\'s step done after its period), distance and DCM RMS '
            'against the lockstep run. The real-time control path twice: as the recorder receives the two '
            'messages (a third, unprioritized reader: its receipt waits for a free core) and as the bridge '
            'sees it (from its publish of /joint_states(t_k) to its receipt of /joint_command(t_k): what the '
            'robot waits). Last, the lockstep run at the real-time loop delay (the bridge\'s command_latency_s '
            'set to the real-time run\'s bridge control path median, so the command acts as late as it did '
            'there): the delay, its distance and DCM RMS, and the real-time DCM RMS against both lockstep runs.'
            % med, '',
            '| architecture | lockstep RTF (steady) | graph up s | control path ms | CPU/tick ms: bridge, planner, '
            'dcm_controller, wbc | real-time RTF | real-time control path ms (recorder) | real-time control '
            'path ms (bridge) | real-time falls | late commands | '
            'bridge overruns | distance m: lockstep / real-time | DCM RMS m: lockstep / real-time | '
            'lockstep at the loop delay: ms, distance m, DCM RMS m | real-time DCM RMS vs lockstep: '
            'plain / at the loop delay |',
            '|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|']
    for (c, m), d in by.items():
        ls, rt, ld = d.get(False, []), d.get(True, []), d.get('delay', [])
        cpu = ', '.join(_f(_stat(ls, n, 'cpu_per_tick', 'mean'), '%.1f')
                        for n in ('sim_bridge', 'planner', 'dcm_controller', 'wbc'))
        falls = '%d of %d' % (sum(1 for r in rt if r.get('fell')), len(rt))
        out.append('| %s/%s | %s (%s) | %s | %s / %s / %s | %s | %s | %s / %s / %s | %s / %s / %s | %s | %s | %s | %s / %s | %s / %s |' % (
            c, m, _f(_median([r.get('rtf') for r in ls]), '%.2f'), _f(_stat(ls, 'graph', 'rtf_steady', 'mean'), '%.2f'),
            _f(_median([r.get('graph_up_s') for r in ls]), '%.1f'),
            _f(_stat(ls, 'graph', 'control_path', 'median'), '%.1f'), _f(_stat(ls, 'graph', 'control_path', 'p99'), '%.1f'),
            _f(_stat(ls, 'graph', 'control_path', 'max'), '%.1f'), cpu,
            _f(_median([r.get('rtf') for r in rt]), '%.2f'),
            _f(_stat(rt, 'graph', 'control_path', 'median'), '%.1f'), _f(_stat(rt, 'graph', 'control_path', 'p99'), '%.1f'),
            _f(_stat(rt, 'graph', 'control_path', 'max'), '%.1f'),
            _f(_stat(rt, 'sim_bridge', 'control_path', 'median'), '%.1f'),
            _f(_stat(rt, 'sim_bridge', 'control_path', 'p99'), '%.1f'),
            _f(_stat(rt, 'sim_bridge', 'control_path', 'max'), '%.1f'), falls, _share(rt, 'stale_commands'),
            _share(rt, 'deadline_misses'),
            _f(_median([r.get('distance_m') for r in ls]), '%.2f'), _f(_median([r.get('distance_m') for r in rt]), '%.2f'),
            _f(_median([r.get('rms_dcm_m') for r in ls]), '%.4f'), _f(_median([r.get('rms_dcm_m') for r in rt]), '%.4f'))
            + ' %s, %s, %s | %s / %s |' % (
                _f(_median([1e3 * r['loop_delay_s'] for r in ld]), '%.2f'),
                _f(_median([r.get('distance_m') for r in ld]), '%.2f'),
                _f(_median([r.get('rms_dcm_m') for r in ld]), '%.4f'),
                _change(rt, ls, 'rms_dcm_m'), _change(rt, ld, 'rms_dcm_m')))
    return '\n'.join(out) + '\n'


def _change(runs, base, key) -> str:
    """Median of `key` over runs against its median over base, as a signed percentage."""
    a, b = _median([r.get(key) for r in runs]), _median([r.get(key) for r in base])
    return '-' if a is None or not b else '%+.0f%%' % (100.0 * (a - b) / b)


def _share(runs, key) -> str:
    """Median (range) over the runs of `key` as a share of their ticks."""
    shares = [100.0 * r[key] / max((r.get('sim_time_s') or 0.0) / 0.01, 1.0)
              for r in runs if r.get(key) is not None]
    return '-' if not shares else '%.1f%%' % _median(shares) + (
        ' (%.1f-%.1f%%)' % (min(shares), max(shares)) if len(shares) > 1 else '')


def steal_s(path: str = '/proc/stat'):
    """CPU time the hypervisor took from this (virtual) machine since boot, all CPUs [s] (the
    8th value of /proc/stat's cpu line), or None where it is not readable."""
    try:
        with open(path) as f:
            fields = f.readline().split()
        return int(fields[8]) / os.sysconf('SC_CLK_TCK') if fields[0] == 'cpu' else None
    except (OSError, IndexError, ValueError):
        return None


def _machine() -> str:
    import platform
    return '%d cpus, %s, python %s' % (os.cpu_count() or 0, platform.machine(), platform.python_version())


def _f(v, fmt='%.3f'):
    return '-' if v is None else fmt % v


def add_common(ap):
    ap.add_argument('--sensors', choices=('ideal', 'realistic'), default=None,
                    help='sensor profile (default: the params file, realistic)')
    ap.add_argument('--params', nargs='+', default=[], metavar='FILE',
                    help='extra parameter files, applied last (push: after params/step_adjustment.yaml)')
    ap.add_argument('--out', default=None, metavar='DIR', help='output folder')


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog='benchmark.py', description='dcm_walking benchmarks',
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog='component benchmarks (no graph): graph, planner, control, ik, sim '
                                        '(each has its own --help)')
    sub = ap.add_subparsers(dest='cmd', required=True)
    t1 = sub.add_parser('table1', help="paper's Table I through the node graph",
                        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_common(t1)
    t1.add_argument('--distance', type=float, default=5.0, help='metres to walk (default 5)')
    t1.add_argument('--grid', type=float, nargs='+', default=[0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8],
                    help='coarse grid of speeds, increasing (m/s)')
    t1.add_argument('--resolution', type=float, default=0.01, help='bisection resolution (m/s)')
    t1.add_argument('--seeds', type=int, nargs='+', default=[0, 1, 2], metavar='SEED',
                    help='sensor-noise seeds; a speed passes only when every seed passes it '
                         '(default 0 1 2)')
    t1.add_argument('--speed-tolerance', type=float, default=0.9,
                    help='a trial\'s steady speed (walking phase without its first 2 s) must reach this fraction of the commanded speed (default 0.9)')
    t1.add_argument('--start', type=float, default=1.0, help='sim time the walk starts (s)')
    t1.add_argument('--settle', type=float, default=5.0, help='extra sim seconds after the distance (s)')
    t1.add_argument('--only', nargs='+', default=None, metavar='CONTROLLER/MODE',
                    help='run only these rows, e.g. instantaneous/position')
    from dcm_walking.tools import benchmark_push
    pu = benchmark_push.add_parser(sub, add_common)
    tm = sub.add_parser('timing', help='per node/stage compute time and real-time factor')
    add_common(tm)
    tm.add_argument('--speed', type=float, default=0.3, help='forward speed goal (m/s, default 0.3)')
    from dcm_walking.tools.walk import COMPOSED
    tm.add_argument('--composed', nargs='?', const='all', default=None, choices=sorted(COMPOSED),
                    metavar='|'.join(sorted(COMPOSED)),
                    help='walk.py --composed GROUP (bare: all): planner, controllers and bridge in one '
                         'process, or the two controllers in one')
    tm.add_argument('--realtime-factor', type=float, default=None, metavar='F',
                    help='real-time runs at F sim seconds per wall second (default: the params file, 1.0)')
    from dcm_walking.tools.walk import parse_rt_priority
    tm.add_argument('--rt-priority', type=parse_rt_priority, default='auto', metavar='auto|0-99',
                    help='walk.py --rt-priority for the real-time runs: SCHED_FIFO for the control path '
                         '(default auto: 50 where allowed)')
    from dcm_walking.tools.walk import parse_cpu_latency
    tm.add_argument('--cpu-dma-latency', type=parse_cpu_latency, default='auto', metavar='auto|off|US',
                    help='walk.py --cpu-dma-latency for every run (default auto: 0 us where allowed; '
                         'off: the kernel\'s idle states, for an A/B)')
    tm.add_argument('--duration', type=float, default=20.0,
                    help='sim seconds per run (default 20: the real-time goal of issue 13)')
    tm.add_argument('--repeats', type=int, default=1,
                    help='runs per architecture and mode, interleaved; the tables give medians (default 1)')
    a = ap.parse_args(argv)
    for f in getattr(a, 'params', None) or []:     # before any run: each trial would fail on it
        if not os.path.isfile(f):
            ap.error('--params: %s is not a file' % f)
    if a.out is None:
        a.out = os.path.join('runs', 'benchmark_%s_%s' % (a.cmd, datetime.datetime.now().strftime('%Y%m%d-%H%M%S')))
    if a.cmd == 'table1':
        if sorted(a.grid) != list(a.grid) or any(v <= 0 for v in a.grid):
            ap.error('--grid must be positive and increasing')
        if not 0.0 < a.speed_tolerance <= 1.0:
            ap.error('--speed-tolerance must be in (0, 1], not %g' % a.speed_tolerance)
        if len(set(a.seeds)) != len(a.seeds) or any(v < 0 for v in a.seeds):
            ap.error('--seeds must be distinct and >= 0')
        if a.distance <= 0.0 or a.resolution <= 0.0:
            ap.error('--distance and --resolution must be positive')
        return table1(a)
    if a.cmd == 'push':
        benchmark_push.check_args(pu, a)
        return benchmark_push.push(a)
    if not 1 <= a.repeats <= 50:
        ap.error('--repeats must be in [1, 50], not %d' % a.repeats)
    if not (a.duration > 0 and math.isfinite(a.duration)) or not (a.speed >= 0 and math.isfinite(a.speed)):
        ap.error('--duration must be > 0 and --speed >= 0 (finite)')
    return timing(a)


if __name__ == '__main__':
    sys.exit(main())
