"""Per-stage compute-time statistics (mean, p99, max), measured on every tick.

Nodes wrap each stage in `with timers.stage('mpc'):` and publish `timers.summary()` on
/diagnostics; the orchestrator copies the last one into summary.json. Stages are wall time; the
solver stages (the DCM law, the IK) also record their thread's CPU time as `<stage>_cpu`.
"""
from __future__ import annotations

import time
from contextlib import contextmanager

import numpy as np


class StageStats:
    """All samples of one stage (seconds), kept in a growing float array."""

    def __init__(self):
        self._buf = np.empty(1024)
        self._n = 0

    def add(self, seconds: float) -> None:
        if self._n == self._buf.size:
            self._buf = np.concatenate([self._buf, np.empty(self._buf.size)])
        self._buf[self._n] = seconds
        self._n += 1

    @property
    def count(self) -> int:
        return self._n

    def samples(self) -> np.ndarray:
        return self._buf[:self._n]

    def summary_ms(self) -> dict:
        if self._n == 0:
            return {'count': 0, 'mean': None, 'median': None, 'p99': None, 'max': None}
        s = self.samples() * 1e3
        return {'count': int(self._n), 'mean': float(s.mean()), 'median': float(np.median(s)),
                'p99': float(np.percentile(s, 99)), 'max': float(s.max())}


class StageTimers:
    def __init__(self):
        self.stats: dict[str, StageStats] = {}

    @contextmanager
    def stage(self, name: str, cpu: bool = False):
        """Wall time of the block as `name`; with cpu, also its thread's CPU time as `name`_cpu
        (on a loaded machine the wall time includes the time other processes held the core)."""
        t0 = time.perf_counter()
        c0 = time.thread_time() if cpu else 0.0
        try:
            yield
        finally:
            self.add(name, time.perf_counter() - t0)
            if cpu:
                self.add(name + '_cpu', time.thread_time() - c0)

    def add(self, name: str, seconds: float) -> None:
        st = self.stats.get(name)
        if st is None:
            st = self.stats[name] = StageStats()
        st.add(seconds)

    def summary(self) -> dict:
        return {k: v.summary_ms() for k, v in self.stats.items()}

    def key_values(self) -> list:
        """Flattened (key, value-string) pairs for diagnostic_msgs/KeyValue."""
        out = []
        for name, s in self.summary().items():
            for k in ('count', 'mean', 'median', 'p99', 'max'):
                v = s[k]
                out.append(('%s.%s%s' % (name, k, '' if k == 'count' else '_ms'),
                            'nan' if v is None else ('%d' % v if k == 'count' else '%.4f' % v)))
        # the process's CPU time (every thread: DDS included), for CPU per tick between two reports
        out.append(('process.cpu_s', '%.4f' % time.process_time()))
        return out
