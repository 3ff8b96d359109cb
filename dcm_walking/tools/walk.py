"""walk.py -- run the dcm_walking node graph on the simulated iCub and summarize the run.

Starts sim_bridge, planner, dcm_controller, wbc and recorder, each as its own process, on a fresh
ROS domain id with loopback-only DDS discovery and sim time; sends the scenario (velocity goals
and pushes, stamped with the sim time at which they apply); shows progress; stops the graph at the
end (or when the robot falls, or when a node dies); writes RUN/summary.json; prints the run folder
as its last line.

Exit codes: 0 run completed (fell or not: see summary.json), 1 a node died (named, with its exit
code; the other nodes are stopped within 2 s and the bag is finalized), 2 bad arguments or a bad
parameter file (nothing started), 130 interrupted by Ctrl-C, 143 by SIGTERM (graph stopped, bag finalized; on Linux the
nodes also die with the orchestrator if it is SIGKILLed).
"""
from __future__ import annotations

import argparse
import datetime
import json
import math
import signal
import os
import sys
import time

from dcm_walking.paths import params_dir

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.normpath(os.path.join(HERE, '..', '..'))

#: node name -> python module (order = start order; sim_bridge last, it is the clock)
NODES = {'recorder': 'dcm_walking.nodes.recorder', 'planner': 'dcm_walking.nodes.planner',
         'dcm_controller': 'dcm_walking.nodes.dcm_controller', 'wbc': 'dcm_walking.nodes.wbc',
         'sim_bridge': 'sim_bridge.node'}
#: stop order: the bridge first (no tick after it), the three controllers together (their last tick is done:
# walk.py waited for its /diagnostics; one after the other took 0.3 s each), the recorder last
STOP_ORDER = ['composed', 'sim_bridge', ('wbc', 'dcm_controller', 'controllers', 'planner'), 'recorder']
#: --composed GROUP: {group: (process name, the nodes it holds)}. all: every node but the recorder in
#: one process; controllers: dcm_controller and wbc in one (planner, sim_bridge, recorder separate,
#: as the simulator or robot is on a real system), so the control path has one process hop less
COMPOSED = {'all': ('composed', ('planner', 'dcm_controller', 'wbc', 'sim_bridge')),
            'controllers': ('controllers', ('dcm_controller', 'wbc'))}


def _number(lo=None, hi=None, lo_open=False):
    """argparse type: a finite float within [lo, hi] (or (lo, hi] with lo_open); otherwise the
    parser exits 2 with the reason (a NaN speed used to run with status ok and do nothing)."""
    def parse(text):
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError('%r is not a number' % text) from None
        if not math.isfinite(v):
            raise argparse.ArgumentTypeError('%r is not finite' % text)
        if lo is not None and (v <= lo if lo_open else v < lo):
            raise argparse.ArgumentTypeError('%g must be %s %g' % (v, '>' if lo_open else '>=', lo))
        if hi is not None and v > hi:
            raise argparse.ArgumentTypeError('%g must be <= %g' % (v, hi))
        return v
    return parse


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog='walk.py', formatter_class=argparse.RawDescriptionHelpFormatter,
        description='Walk the simulated iCub with one of the four DCM architectures of Romualdi et '
                    'al. 2018 (instantaneous|predictive DCM law x position|velocity whole-body QP), '
                    'through the real multi-process ROS 2 node graph.',
        epilog='examples:\n'
               '  walk.py                                   # 0.3 m/s straight, instantaneous/position\n'
               '  walk.py --controller predictive --mode velocity --speed 0.2 --duration 15\n'
               '  walk.py --scenario scripts/scenarios/curve.yaml --video\n'
               '  walk.py --params my_gains.yaml            # later files override earlier ones\n'
               'outputs: OUT/<run>/bag (rosbag2 MCAP), summary.json, logs/<node>.log, video.mp4')
    ap.add_argument('--controller', choices=('instantaneous', 'predictive'), default='instantaneous',
                    help='simplified-model DCM law: eq. (7) or the MPC eq. (9)-(12) (default: %(default)s)')
    ap.add_argument('--mode', choices=('position', 'velocity'), default='position',
                    help='whole-body QP output / robot actuation (default: %(default)s)')
    ap.add_argument('--speed', type=_number(-2.0, 2.0), default=0.3, metavar='M_PER_S',
                    help='forward speed goal of the default scenario (default: %(default)s)')
    ap.add_argument('--yaw-rate', type=_number(-3.0, 3.0), default=0.0, metavar='RAD_PER_S',
                    help='yaw rate goal of the default scenario (default: %(default)s)')
    ap.add_argument('--duration', type=_number(0.0, 3600.0, lo_open=True), default=None, metavar='S',
                    help='sim seconds to run (default: the scenario\'s, or 20 for the default one)')
    ap.add_argument('--start', type=_number(0.0, 3600.0), default=1.0, metavar='S',
                    help='default scenario: sim time at which walking starts (default: %(default)s)')
    ap.add_argument('--stop-before-end', type=_number(0.0, 3600.0), default=4.0, metavar='S',
                    help='default scenario: send the stop goal this long before the end (default: %(default)s)')
    ap.add_argument('--scenario', metavar='FILE', help='scenario YAML (timeline of goals and pushes)')
    ap.add_argument('--params', metavar='FILE', nargs='+', default=[],
                    help='extra ROS 2 parameter files, applied after the defaults and the variant')
    ap.add_argument('--sensors', choices=('ideal', 'realistic'), default=None,
                    help='sensor profile of the simulator (default: params file, realistic)')
    ap.add_argument('--out', metavar='DIR', default='runs', help='output folder (default: %(default)s)')
    ap.add_argument('--name', metavar='RUN', default=None, help='run folder name (default: timestamped)')
    ap.add_argument('--realtime', action='store_true',
                    help='pace physics to the wall clock (default: lockstep, deterministic)')
    ap.add_argument('--realtime-factor', type=_number(0.0, 1.0, lo_open=True), default=None, metavar='F',
                    help='with --realtime: sim seconds per wall second (default: the params file, 1.0); '
                         'below 1 for a machine that cannot keep up with the wall clock')
    ap.add_argument('--rt-priority', type=parse_rt_priority, default='auto', metavar='auto|0-99',
                    help='with --realtime: SCHED_FIFO priority of the control path (sim_bridge, '
                         'dcm_controller, wbc; with --composed its process), as a robot\'s control '
                         'loop runs, and of the planner 10 below it; 0: the normal scheduler; auto '
                         '(default): 50 where this user may (root, CAP_SYS_NICE or an rtprio limit), '
                         'else 0 with a note')
    ap.add_argument('--cpu-dma-latency', type=parse_cpu_latency, default='auto', metavar='auto|off|US',
                    help='hold the kernel CPU latency request /dev/cpu_dma_latency at US microseconds '
                         'for the run, so idle CPUs stay out of deep idle states and a node woken by a '
                         'message starts at once (as cyclictest does). auto (default): 0 where the file '
                         'is writable (root), else a note; off: the kernel\'s setting. Here it cut the '
                         'CPU per tick by 12-27 %% and raised the lockstep RTF by 5-25 %% '
                         '(docs/performance.md); the cost: idle CPUs spin')
    ap.add_argument('--video', action='store_true', help='render RUN/video.mp4 from the bag afterwards')
    ap.add_argument('--seed', type=int, default=None, help='sensor noise seed (default: params file)')
    ap.add_argument('--stop-on-fall', type=_number(0.0, 3600.0), default=0.5, metavar='S',
                    help='end the run this many sim seconds after a fall (default: %(default)s)')
    ap.add_argument('--wall-timeout', type=_number(0.0, None, lo_open=True), default=None, metavar='S',
                    help='abort if the run takes longer than this (default: 60 + 30 x duration)')
    ap.add_argument('--launch', choices=('fork', 'exec'), default='fork',
                    help='fork: every node process is forked from walk.py, which has imported their '
                         'modules for its preflight (the graph is up about 1.5 s sooner on 2 cores; '
                         '`ps -e` and `pgrep NODE` show the node names, their command lines read as '
                         'walk.py\'s); exec: each node its own interpreter, `python -P -m MODULE ...` '
                         'in its command line. A node behind --node-prefix is always exec\'d '
                         '(default: %(default)s)')
    ap.add_argument('--quiet', action='store_true', help='no progress bar')
    ap.add_argument('--composed', nargs='?', const='all', default=None, choices=sorted(COMPOSED),
                    metavar='|'.join(sorted(COMPOSED)),
                    help='run nodes as rclpy nodes in one process on one executor, with the same '
                         'topics, parameters and metrics: all (the default of a bare --composed): '
                         'planner, dcm_controller, wbc and sim_bridge in process "composed" (the '
                         'recorder stays in its own); controllers: dcm_controller and wbc in process '
                         '"controllers", the planner, sim_bridge and the recorder in their own '
                         '(docs/performance.md)')
    ap.add_argument('--node-prefix', nargs=2, action='append', default=[], metavar=('NODE', 'PREFIX'),
                    help='start NODE behind the command PREFIX (split as a shell would), which must '
                         'exec the node with this environment: e.g. --node-prefix sim_bridge '
                         '"ip netns exec robot" (the two-host test), "taskset -c 1", "nice -n 5". '
                         'Nodes: %s. Repeatable' % ', '.join(NODES))
    return ap


def parse_cpu_latency(text: str):
    from dcm_walking.tools import pm_qos
    try:
        return pm_qos.parse(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def parse_rt_priority(text: str):
    if text == 'auto':
        return text
    try:
        v = int(text)
    except ValueError:
        v = -1
    if not 0 <= v <= 99:
        raise argparse.ArgumentTypeError('%r is not auto or an integer in 0-99' % text)
    return v


def rt_priority(requested, realtime: bool):
    """The SCHED_FIFO priority the control path gets (0: none), or raise ValueError when an
    explicit priority is not allowed here. Lockstep: 0 (the bridge waits; nothing to gain)."""
    from dcm_walking.tools.supervisor import fifo_allowed
    if not realtime or requested == 0:
        return 0
    prio = 50 if requested == 'auto' else requested
    if fifo_allowed(prio):
        return prio
    if requested == 'auto':
        print('note: --rt-priority auto: SCHED_FIFO not allowed for this user; the control path runs '
              'on the normal scheduler (more late commands on a loaded machine)', file=sys.stderr)
        return 0
    raise ValueError('--rt-priority %d: SCHED_FIFO is not allowed for this user (needs root, CAP_SYS_NICE '
                     'or an rtprio limit in /etc/security/limits.conf); --rt-priority 0 runs without' % prio)


def process_names(composed=None) -> list:
    """The processes walk.py starts: one per node, or with --composed GROUP the group's process
    and the nodes outside it."""
    if not composed:
        return list(NODES)
    proc, held = COMPOSED[composed]
    out = [n for n in NODES if n not in held and n != 'sim_bridge'] + [proc]
    return out + (['sim_bridge'] if 'sim_bridge' not in held else [])   # in start order: the clock last


def node_prefixes(pairs, composed=None) -> dict:
    """{process: [prefix argv]} from --node-prefix pairs; ValueError names a bad one. With
    --composed GROUP the processes are process_names(GROUP)."""
    import shlex
    out = {}
    procs = process_names(composed)
    for node, prefix in pairs:
        if node not in procs:
            raise ValueError('--node-prefix: unknown %s %r (%s: %s)'
                             % ('process' if composed else 'node', node,
                                'with --composed %s the processes are' % composed if composed else 'nodes',
                                ', '.join(procs)))
        if node in out:
            raise ValueError('--node-prefix: %s given twice' % node)
        try:
            argv = shlex.split(prefix)
        except ValueError as e:
            raise ValueError('--node-prefix %s: %s' % (node, e)) from None
        if not argv:
            raise ValueError('--node-prefix %s: empty prefix' % node)
        out[node] = argv
    return out


def _scenario(a):
    from dcm_walking.tools import scenario as sc
    if a.scenario:
        s = sc.load(a.scenario)
        if a.duration is not None:
            s.duration = a.duration
        return s
    duration = a.duration if a.duration is not None else 20.0
    return sc.straight(a.speed, a.yaw_rate, duration, a.start, a.stop_before_end)


def _variant_file(controller, mode) -> str:
    return os.path.join(params_dir(), 'variants', '%s_%s.yaml' % (controller, mode))


def processes(files, ov, composed=None) -> dict:
    """{process name: argv}: one process per node, or (--composed GROUP) one process holding the
    group's nodes, each with the ROS arguments its own process would get, and one per node outside
    it (in NODES order, the bridge last: it is the clock)."""
    if not composed:
        return {n: node_argv(n, files, ov[n]) for n in NODES}
    proc, held = COMPOSED[composed]
    argv = [sys.executable, '-P', '-m', 'dcm_walking.nodes.composed']
    for n in held:
        a = node_argv(n, files, ov[n])
        argv += [n] + a[a.index('--ros-args'):] + ['--']
    return {n: argv if n == proc else node_argv(n, files, ov[n]) for n in process_names(composed)}


def node_argv(name, files, overrides):
    from dcm_walking.tools.supervisor import python_node_argv
    return python_node_argv(NODES[name], files, overrides, target=name)


def run(a) -> int:
    from dcm_walking.tools import pm_qos
    from dcm_walking.tools import scenario as scmod

    try:
        scen = _scenario(a)
        prefixes = node_prefixes(a.node_prefix, a.composed)
        prio = rt_priority(a.rt_priority, a.realtime)
    except (scmod.ScenarioError, ValueError) as e:
        print('error: %s' % e, file=sys.stderr)
        return 2
    try:
        cpu_latency, cpu_latency_line = pm_qos.hold(a.cpu_dma_latency)
    except ValueError as e:
        print('error: %s' % e, file=sys.stderr)
        return 2
    try:
        return _run(a, scen, prefixes, prio, cpu_latency_line,
                    cpu_latency.us if cpu_latency is not None else None)
    finally:
        if cpu_latency is not None:
            cpu_latency.close()


def _run(a, scen, prefixes, prio, cpu_latency_line, cpu_latency_us) -> int:
    """The run itself, with the checked scenario, node prefixes, FIFO priority and CPU latency
    request (held by run() until this returns)."""
    from dcm_walking import ros
    from dcm_walking.nodes.preflight import check_sections
    from dcm_walking.tools import scenario as scmod
    from dcm_walking.tools.supervisor import Supervisor, rt_priority_of
    files = [os.path.join(params_dir(), 'dcm_walking.yaml'), _variant_file(a.controller, a.mode)]
    for f in files[1:2] + a.params:
        if not os.path.isfile(f):
            print('error: parameter file %s does not exist' % f, file=sys.stderr)
            return 2
    files += [os.path.abspath(f) for f in a.params]
    stamp = datetime.datetime.now().strftime('%Y%m%d-%H%M%S')
    name = a.name or '%s_%s_%s_v%.2f' % (stamp, a.controller, a.mode, a.speed if not a.scenario else 0)
    run_dir = os.path.abspath(os.path.join(a.out, name))
    if os.path.exists(run_dir):
        print('error: run folder %s exists already' % run_dir, file=sys.stderr)
        return 2
    bag = os.path.join(run_dir, 'bag')
    lock = not a.realtime
    ov = {n: {} for n in NODES}
    for n in ('sim_bridge', 'planner', 'dcm_controller', 'wbc'):
        ov[n]['lockstep'] = lock
    # start barrier: every /joint_states reader of the contract (planner, dcm_controller, wbc,
    # recorder) and walk.py; one fewer and a node may miss the state of tick 0 (missed tick)
    from dcm_walking import contract
    ov['sim_bridge']['startup_wait_subscribers'] = len(contract.topic('/joint_states').subscribers) + 1
    # every node's first /diagnostics status waits for the recorder's reader on the writer's side
    for n in ('sim_bridge', 'planner', 'dcm_controller', 'wbc'):
        ov[n]['startup_wait_diagnostics_subscribers'] = len(contract.topic('/diagnostics').subscribers)
    # the bridge holds at the end of the scenario (no tick past it), so the run ends on a tick
    # that does not depend on wall-clock timing (lockstep runs are reproducible to the last tick)
    ov['sim_bridge']['max_sim_time'] = float(scen.duration)
    if a.sensors:
        ov['sim_bridge']['sensors'] = a.sensors
    if a.realtime_factor is not None:
        if not a.realtime:
            print('error: --realtime-factor needs --realtime', file=sys.stderr)
            return 2
        ov['sim_bridge']['realtime_factor'] = a.realtime_factor
    if a.seed is not None:
        ov['sim_bridge']['seed'] = a.seed
    ov['recorder']['bag_path'] = bag
    # -- preflight: every node's parameters, before anything starts ---------------------------
    configs, errors = node_configs(files, ov)
    if 'sim_bridge' in configs:
        # the end on the tick grid (a duration between two ticks, 7.680000000000001 s, is never
        # reached: the bridge holds at the last tick before it)
        dt_ns = configs['sim_bridge'].dt_ns
        scen.duration = math.ceil(round(scen.duration * 1e9 / dt_ns, 6)) * dt_ns / 1e9
        ov['sim_bridge']['max_sim_time'] = float(scen.duration)
    errors += check_sections(files, list(NODES))
    if errors:
        for e in errors:
            print('error: %s' % e, file=sys.stderr)
        print('error: nothing started (fix the parameter files above)', file=sys.stderr)
        return 2
    ov['sim_bridge'].update(sensor_readers(configs))
    os.makedirs(run_dir)
    with open(os.path.join(run_dir, 'command.json'), 'w') as f:
        json.dump({'argv': sys.argv, 'params_files': files, 'overrides': ov, 'node_prefixes': prefixes},
                  f, indent=1)
    domain = ros.pick_domain_id()
    env = dict(os.environ)
    env['ROS_DOMAIN_ID'] = str(domain)
    env['PYTHONPATH'] = REPO + os.pathsep + env.get('PYTHONPATH', '')
    # no node renders (--video renders the bag here, after the run, with walk.py's own env): the
    # bridge's mujoco then skips its GL context's glfw import, 0.09 s of its start-up
    env.setdefault('MUJOCO_GL', 'disable')
    os.environ['ROS_DOMAIN_ID'] = str(domain)
    # Jazzy: discovery stays on this host unless the user chose otherwise (e.g. SUBNET for a
    # robot on another machine; see README "Two hosts")
    for e in (env, os.environ):
        ros.local_discovery_default(e)
    ros.fast_acks_default(os.environ)   # walk.py's goal writers only (3 s -> 20 ms at the start)
    print('run %s: domain id %d (send goals with: scripts/send_goal.py --domain %d ...)'
          % (name, domain, domain), flush=True)
    print(scmod.describe(scen), flush=True)
    if cpu_latency_line:
        print(cpu_latency_line, file=sys.stderr if cpu_latency_line.startswith('note') else sys.stdout,
              flush=True)
    if prio:
        path = {None: 'sim_bridge, dcm_controller, wbc', 'all': 'the composed process',
                'controllers': 'sim_bridge, the controllers process'}[a.composed]
        print('real time: %s on SCHED_FIFO priority %d' % (path, prio)
              + ('' if a.composed == 'all' else ', the planner %d' % rt_priority_of('planner', prio)), flush=True)
    sup = Supervisor(env=env, log_dir=os.path.join(run_dir, 'logs'), launch=a.launch)
    wall0 = time.monotonic()
    rc = 0
    died = None
    interrupted = False
    monitor = None
    stop = []

    def _on_signal(signum, frame):
        # SIGINT (Ctrl-C) / SIGTERM: stop the graph, bag finalized; exit 130 / 143. Only a request
        # (rclpy's own handler, installed by ros.init after this one, chains to it)
        stop.append(signum)
        ros.request_shutdown()
    signal.signal(signal.SIGTERM, _on_signal)
    if signal.getsignal(signal.SIGINT) is not signal.SIG_IGN:
        signal.signal(signal.SIGINT, _on_signal)
    try:
        for n, argv in processes(files, ov, a.composed).items():
            sup.start(n, prefixes.get(n, []) + argv, rt_priority=rt_priority_of(n, prio))
        ros.init(args=['walk'])
        from dcm_walking.tools.monitor import RunMonitor
        monitor = RunMonitor(scen, quiet=a.quiet)
        if not monitor.send_scenario(sup, timeout_s=60.0) and not stop:
            died = sup.dead()
            if died is None:
                print('error: the graph did not come up within 60 s (see %s/logs)' % run_dir,
                      file=sys.stderr)
                rc = 1
        wall_timeout = a.wall_timeout or (60.0 + 30.0 * scen.duration)
        while died is None and rc == 0 and not stop:
            monitor.spin(0.05)
            died = sup.dead()
            if monitor.sim_time >= scen.duration:
                # the controllers' outputs of the last tick in the bag before the stop
                monitor.finish_tick(monitor.sim_time, last_tick_nodes(configs, scen.duration), timeout_s=10.0)
                break
            if monitor.fall_time is not None and monitor.sim_time >= monitor.fall_time + a.stop_on_fall:
                break
            if time.monotonic() - wall0 > wall_timeout:
                print('error: wall timeout (%.0f s) reached at sim time %.2f s'
                      % (wall_timeout, monitor.sim_time), file=sys.stderr)
                rc = 1
                break
    except KeyboardInterrupt:   # a Ctrl-C before the handler above was installed
        interrupted = True
    finally:
        t_stop = time.monotonic()
        codes = sup.stop(order=STOP_ORDER, timeout_s=1.5)
        phases = {'stop_s': time.monotonic() - t_stop, 'rt_priority': prio, 'cpu_dma_latency_us': cpu_latency_us}
        if monitor is not None and monitor.started_at is not None:
            phases['graph_up_s'] = monitor.started_at - wall0
        if monitor is not None:
            monitor.close()
        try:
            ros.shutdown()
        except Exception:  # noqa: BLE001
            pass
    wall = time.monotonic() - wall0
    interrupted = interrupted or bool(stop)
    if died is not None:
        dn, drc = died
        print('error: node %s died with exit code %s; graph stopped. Last lines of its log:\n%s'
              % (dn, drc, sup.tail(dn)), file=sys.stderr)
        rc = 1
    if interrupted:
        status = 'interrupted'
    elif died is not None:
        status = 'failed: node %s died (exit code %s)' % died
    elif rc != 0:
        status = 'failed: see the error above'
    else:
        status = 'ok'
    summary = summarize(a, scen, bag, wall, monitor, codes, run_dir, status, phases)
    if a.video and os.path.isdir(bag):
        try:
            from sim_bridge.video import render_bag
            render_bag(bag, os.path.join(run_dir, 'video.mp4'), png_path=os.path.join(run_dir, 'frame.png'),
                       png_time=min(scen.duration, 3.0))
            summary['video'] = os.path.join(run_dir, 'video.mp4')
            _write_summary(run_dir, summary)
        except Exception as e:  # noqa: BLE001 - a video failure must not hide the run
            print('warning: video not rendered: %s' % e, file=sys.stderr)
    print_summary(summary)
    print(run_dir)
    if interrupted:
        return 143 if signal.SIGTERM in stop else 130
    return rc


def _write_summary(run_dir, summary):
    with open(os.path.join(run_dir, 'summary.json'), 'w') as f:
        json.dump(summary, f, indent=1, sort_keys=False)


def summarize(a, scen, bag, wall, monitor, codes, run_dir, status='ok', phases=None) -> dict:
    """summary.json. `phases`: wall seconds from the launch to the first tick (graph_up_s: the
    nodes' start-up, discovery, the scenario sent) and of the stop (stop_s), and the control
    path's SCHED_FIFO priority (rt_priority)."""
    from dcm_walking.analysis.metrics import compute_metrics, load_run
    s = {'status': status, 'controller': a.controller, 'mode': a.mode, 'scenario': scen.name,
         'speed_cmd': a.speed if not a.scenario else None,
         'yaw_rate_cmd': a.yaw_rate if not a.scenario else None,
         'duration_s': scen.duration, 'realtime': bool(a.realtime),
         'rt_priority': 0, 'cpu_dma_latency_us': None, 'sensors': a.sensors or 'params',
         'wall_time_s': wall, 'exit_codes': codes, 'bag': bag}
    s.update(phases or {})
    try:
        m = compute_metrics(load_run(bag))
    except Exception as e:  # noqa: BLE001 - the bag may be missing if the recorder never started
        m = {'analysis_error': str(e)}
    s.update(m)
    st = s.get('sim_time_s')
    s['rtf'] = (st / wall) if st else None
    if monitor is not None and monitor.estimation_source:
        s['estimation'] = monitor.estimation_source
    _write_summary(run_dir, s)
    return s


def print_summary(s: dict):
    def f(v, fmt='%.3f'):
        return 'null' if v is None else (fmt % v if isinstance(v, float) else str(v))
    rows = [('status', str(s.get('status'))),
            ('architecture', '%s / %s' % (s['controller'], s['mode'])),
            ('sim time / wall time', '%s s / %s s (rtf %s)' % (f(s.get('sim_time_s'), '%.2f'),
                                                             f(s.get('wall_time_s'), '%.1f'),
                                                             f(s.get('rtf'), '%.2f'))),
            ('distance (forward)', '%s m' % f(s.get('distance_m'))),
            ('mean speed (walking)', '%s m/s (goal %s)' % (f(s.get('mean_speed_mps')), f(s.get('speed_cmd')))),
            ('steady speed', '%s m/s (walking without its first 2 s)' % f(s.get('steady_speed_mps'))),
            ('fell', '%s%s' % (s.get('fell'), '' if not s.get('fell') else ' at %s s' % f(s.get('fall_time_s'), '%.2f'))),
            ('steps taken', f(s.get('steps_taken'))),
            ('RMS error DCM / CoM / ZMP', '%s / %s / %s m' % (f(s.get('rms_dcm_m'), '%.4f'),
                                                             f(s.get('rms_com_m'), '%.4f'),
                                                             f(s.get('rms_zmp_m'), '%.4f'))),
            ('max foot position error', '%s m' % f(s.get('max_foot_position_error_m'), '%.4f')),
            ('missed ticks', f(s.get('missed_ticks')))]
    width = max(len(r[0]) for r in rows)
    print('-' * 60)
    for k, v in rows:
        print('%-*s  %s' % (width, k, v))
    for node, stages in sorted((s.get('compute_ms') or {}).items()):
        for stage, v in sorted(stages.items()):
            if stage == 'rtf_steady':
                print('%-*s  %s (from t = 1 s, start-up excluded)' % (width, 'rtf steady', f(v.get('mean'), '%.2f')))
                continue
            if stage == 'cpu_per_tick':
                print('%-*s  %s ms of CPU per 10 ms tick' % (width, 'cpu %s' % node, f(v.get('mean'))))
                continue
            print('%-*s  mean %s  p99 %s  max %s ms' % (width, 'compute %s/%s' % (node, stage),
                                                        f(v.get('mean')), f(v.get('p99')), f(v.get('max'))))
    print('-' * 60)


def node_configs(files, ov):
    """({node: its config}, [one-line errors]): every node's parameters read as the node will
    read them (preflight, before anything starts)."""
    from dcm_walking.nodes.preflight import node_config
    from dcm_walking.nodes.preflight import shared_key_errors
    configs, errors, declared = {}, [], {}
    for n, mod in NODES.items():
        declared[n] = set()
        cfg, err = node_config(mod, ['x'] + node_argv(n, files, ov[n])[3:], declared[n])
        if err:
            errors.append(err)
        else:
            configs[n] = cfg
    return configs, errors + shared_key_errors(files, declared)


def last_tick_nodes(configs, t_end: float) -> tuple:
    """The nodes whose /diagnostics of the last tick (t_end) the run waits for before it stops
    the graph: sim_bridge, whose last status goes out once the command of that tick is in (so
    after dcm_controller's and wbc's outputs), and every other node that publishes a status on
    that tick (status_every_ticks, diagnostics_every_ticks; its last one would otherwise race
    the stop)."""
    nodes = ('sim_bridge',)
    for n in ('dcm_controller', 'wbc', 'planner'):
        c = configs.get(n)
        if c is None:
            continue
        k = int(round(t_end * 1e9 / c['dt_ns']))
        if any(k % c[e] == 0 for e in ('status_every', 'diag_every') if e in c):
            nodes += (n,)
    return nodes


def sensor_readers(configs) -> dict:
    """The bridge's start-barrier counts that depend on the nodes' parameters (configs from
    node_configs()): the readers of /imu/data (the planner: heading hold and fall detection,
    always; the dcm_controller with IMU roll/pitch or the step adjustment's tilt DCM), of each
    foot's wrench (the dcm_controller, always) and of /ground_truth/odom (the dcm_controller with
    base_source ground_truth), each plus the recorder if it records the topic. A walk starting
    at t = 0 waits for all their samples of tick 0. One count serves both wrenches: the recorder
    is counted only if it records both (never a reader that does not exist)."""
    est = configs['dcm_controller']['pipeline'].estimator
    recorded = configs['recorder'][1]
    both_wrenches = {'/ft/l_foot/wrench', '/ft/r_foot/wrench'} <= set(recorded)
    return {'startup_wait_imu_subscribers': 1 + int(est.needs_imu) + int('/imu/data' in recorded),
            'startup_wait_wrench_subscribers': 1 + int(both_wrenches),
            'startup_wait_odom_subscribers': int(est.needs_ground_truth) + int('/ground_truth/odom' in recorded)}


def main(argv=None) -> int:
    a = build_parser().parse_args(argv)
    return run(a)


if __name__ == '__main__':
    sys.exit(main())
