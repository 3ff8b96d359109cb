#!/usr/bin/env python3
"""CPU per message of a reader that needs no low latency (the recorder, walk.py's monitor), by
how it takes its messages: rclpy's SingleThreadedExecutor (spin_once per message), its
EventsExecutor (what every dcm_walking node spins; one callback per message), or
dcm_walking.ros.take_all in batches (the recorder and the monitor, docs/performance.md).

One process: a publisher thread sends --n DiagnosticArrays (20 key/values) --period-ms apart;
the main thread reads them. Reported: the reading thread's CPU time per message (time.thread_time),
median of --repeats runs of each method.

Example:  python scripts/benchmark.py readers --n 3000 --repeats 3
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import threading
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

METHODS = ('single_threaded', 'events', 'take_all')


def run(method: str, n: int, period_s: float, batch_s: float) -> float:
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from dcm_walking import ros
    from dcm_walking.ros._common import QoSProfile
    ros.init(args=['benchmark_readers'])
    try:
        qos = QoSProfile(depth=max(1000, n), reliability='reliable', durability='volatile',
                         history='keep_last')
        pn = ros.Node('bench_readers_pub', start_parameter_services=False)
        sn = ros.Node('bench_readers_sub', start_parameter_services=False)
        pub = pn.create_publisher(DiagnosticArray, '/bench/readers', qos)
        got = [0]

        def cb(_m):
            got[0] += 1
        s = sn.create_subscription(DiagnosticArray, '/bench/readers', cb, qos, raw=True)
        t_end = time.monotonic() + 5.0
        while pub.get_subscription_count() < 1 and time.monotonic() < t_end:
            time.sleep(0.01)
        m = DiagnosticArray(status=[DiagnosticStatus(
            name='bench', values=[KeyValue(key='k%d' % i, value='%.4f' % i) for i in range(20)])])

        def produce():
            for _ in range(n):
                pub.publish(m)
                time.sleep(period_s)
        ex = {'single_threaded': ros.SingleThreadedExecutor, 'events': ros.EventsExecutor,
              'take_all': None}[method]
        if ex is not None:
            ex = ex()
            ex.add_node(sn)
        th = threading.Thread(target=produce, daemon=True)
        c0 = time.thread_time()
        th.start()
        t_end = time.monotonic() + 60.0 + 2 * n * period_s
        while got[0] < n and time.monotonic() < t_end:
            if ex is not None:
                ex.spin_once(timeout_sec=0.1)
            else:
                for raw, _t_rx in ros.take_all(s):
                    cb(raw)
                time.sleep(batch_s)
        c1 = time.thread_time()
        th.join()
        if got[0] < n:
            raise RuntimeError('%s: %d of %d messages arrived' % (method, got[0], n))
        if ex is not None:
            ex.shutdown()
        return (c1 - c0) / n
    finally:
        ros.shutdown()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--n', type=int, default=3000, help='messages per run (default 3000)')
    ap.add_argument('--period-ms', type=float, default=0.5, help='publisher period (default 0.5 ms)')
    ap.add_argument('--batch-ms', type=float, default=20.0, help='take_all batch period (default 20 ms)')
    ap.add_argument('--repeats', type=int, default=3, help='runs per method (default 3)')
    ap.add_argument('--methods', nargs='+', choices=METHODS, default=list(METHODS))
    a = ap.parse_args(argv)
    if a.n < 1 or a.repeats < 1 or not (a.period_ms > 0 and a.batch_ms > 0):
        ap.error('--n and --repeats must be >= 1, --period-ms and --batch-ms > 0')
    for method in a.methods:
        us = [run(method, a.n, a.period_ms / 1e3, a.batch_ms / 1e3) * 1e6 for _ in range(a.repeats)]
        print('%-16s CPU per message: median %.1f us (runs: %s)'
              % (method, statistics.median(us), ', '.join('%.1f' % u for u in us)), flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
