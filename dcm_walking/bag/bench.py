"""Write throughput and chunking overhead of BagWriter.

    python -m dcm_walking.bag.bench [--n 20000] [--dir /tmp]

Throughput: JointState-sized messages (iCub joint list, ~1 KB CDR) written as fast as the caller can,
background flusher, fsync per chunk.  Overhead: file size relative to the raw CDR payload for chunks
of 10 / 100 (= 1 s at 100 Hz, the flush_period_s default) / 1000 messages and 1 MiB size-based chunks.
"""
from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import time

from . import samples as S
from .recover import inspect
from .writer import BagWriter

JS = 'sensor_msgs/msg/JointState'


def _payloads(n, seed=0):
    # n distinct messages like the simulator's: walking-like joint motion + encoder quantization
    import numpy as np
    rng = np.random.default_rng(seed)
    m = S.joint_state(10**9, 0)
    nj = len(m.name)
    phase = rng.uniform(0, 6.28, nj)
    out = []
    for k in range(n):
        t = 10**9 + k * 10**7
        m.header.stamp.sec, m.header.stamp.nanosec = t // 10**9, t % 10**9
        q = 0.3 * np.sin(2 * np.pi * 0.8 * k * 0.01 + phase) + rng.normal(0, 1e-4, nj)
        m.position = np.round(q / 1e-5) * 1e-5
        m.velocity = rng.normal(0, 0.5, nj)
        m.effort = rng.normal(0, 5.0, nj)
        out.append(S.serialize(m, JS))
    return out


def throughput(n=20000, workdir=None, compression='zstd', fsync=True):
    d = tempfile.mkdtemp(dir=workdir)
    try:
        data = _payloads(n)
        path = os.path.join(d, 'tp')
        t0 = time.perf_counter()
        w = BagWriter(path, compression=compression, fsync=fsync)
        w.add_topic('/joint_states', JS, None)
        t = 10**18
        for k, p in enumerate(data):
            w.write('/joint_states', p, t + k * 10_000_000)
        t_write = time.perf_counter() - t0
        w.close()
        dt = time.perf_counter() - t0
        payload = sum(len(p) for p in data)
        return {'messages': n, 'msg_bytes': len(data[0]), 'compression': compression,
                'seconds': dt, 'write_call_seconds': t_write, 'msgs_per_s': n / dt,
                'MB_per_s': payload / dt / 1e6, 'chunks': inspect(path).chunks,
                'file_bytes': os.path.getsize(w.mcap_path)}
    finally:
        shutil.rmtree(d, ignore_errors=True)


def overhead(n=20000, workdir=None):
    d = tempfile.mkdtemp(dir=workdir)
    rows = []
    try:
        data = _payloads(n)
        payload = sum(len(p) for p in data)
        for compression in ('none', 'zstd'):
            for label, per in (('10 msgs (0.1 s)', 10), ('100 msgs (1 s @100 Hz)', 100),
                               ('1000 msgs (10 s)', 1000), ('1 MiB', None)):
                path = os.path.join(d, '%s_%s' % (compression, per))
                w = BagWriter(path, compression=compression, background=False,
                              flush_period_s=3600.0,
                              chunk_size=(1 << 30) if per else (1 << 20), fsync=False)
                w.add_topic('/joint_states', JS, None)
                t0 = time.perf_counter()
                for k, p in enumerate(data):
                    w.write('/joint_states', p, 10**18 + k * 10_000_000)
                    if per and (k + 1) % per == 0:
                        w.flush()
                w.close()
                dt = time.perf_counter() - t0
                size = os.path.getsize(w.mcap_path)
                rows.append({'compression': compression, 'chunk': label,
                             'chunks': inspect(path).chunks,
                             'file_bytes': size, 'payload_bytes': payload,
                             'size_vs_payload': size / payload, 'msgs_per_s': n / dt})
    finally:
        shutil.rmtree(d, ignore_errors=True)
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--n', type=int, default=20000, help='messages per run (default 20000)')
    ap.add_argument('--dir', default=None, help='scratch directory (default: system temp)')
    a = ap.parse_args(argv)
    for comp in ('zstd', 'none'):
        r = throughput(a.n, a.dir, comp)
        print('throughput %-4s: %d x %d B in %.2f s -> %.0f msg/s, %.1f MB/s (payload), %d chunks, '
              'file %.2f MB' % (comp, r['messages'], r['msg_bytes'], r['seconds'], r['msgs_per_s'],
                                r['MB_per_s'], r['chunks'], r['file_bytes'] / 1e6))
    print('%-5s %-24s %7s %12s %9s %10s' % ('comp', 'chunk', 'chunks', 'file bytes', 'x payload',
                                           'msg/s'))
    for r in overhead(a.n, a.dir):
        print('%-5s %-24s %7d %12d %9.3f %10.0f' % (r['compression'], r['chunk'], r['chunks'],
                                                    r['file_bytes'], r['size_vs_payload'],
                                                    r['msgs_per_s']))


if __name__ == '__main__':
    main()
