"""Per-stage compute-time statistics (mean, p99, max), measured on every tick.

Nodes wrap each stage in `with timers.stage('mpc'):` and publish `timers.summary()` on
/diagnostics; the orchestrator copies the last one into summary.json. Stages are wall time; the
solver stages (the DCM law, the IK) also record their thread's CPU time as `<stage>_cpu`.
"""
from __future__ import annotations

import math
import time
from contextlib import contextmanager

import numpy as np


class StageStats:
    """The samples of one stage (seconds) as count, mean, min, max and last, exactly, and a
    histogram of log-spaced bins 1 % wide (1 us to 1000 s) for the median and the p99.

    Adding a sample and making a summary cost the same after an hour as after a second. Before,
    every sample was kept and the summary (every 50 ticks, per stage) sorted all of them: 0.2 ms
    per stage after 20 s, 2.3 ms after 6 min and ~25 ms after an hour, on the control thread.
    The median and p99 interpolate between order statistics as numpy's percentile does; each
    order statistic is the geometric centre of its bin (within 0.5 %), clamped to [min, max]."""

    LOW = 1e-6                      #: [s] the first bin's upper edge (bin 0: below 1 us)
    RATIO = 1.01                    #: each bin 1 % wider than the previous one
    NBINS = int(math.ceil(math.log(1e9) / math.log(RATIO))) + 2   #: up to 1000 s, then the last bin
    _INV_LOG = 1.0 / math.log(RATIO)

    def __init__(self):
        self._hist = np.zeros(self.NBINS, dtype=np.int64)
        self._n = 0
        self._sum = 0.0
        self._min = math.inf
        self._max = -math.inf
        self.last: float | None = None   #: the latest sample (s)

    def add(self, seconds: float) -> None:
        x = float(seconds)
        self._n += 1
        self._sum += x
        if x < self._min:
            self._min = x
        if x > self._max:
            self._max = x
        self.last = x
        i = 0 if not x >= self.LOW else min(int(math.log(x / self.LOW) * self._INV_LOG) + 1, self.NBINS - 1)
        self._hist[i] += 1

    @property
    def count(self) -> int:
        return self._n

    def quantile(self, q: float, _cumulative=None) -> float | None:
        """The q-quantile (s, 0 <= q <= 1) as numpy's default (linear between the two order
        statistics around rank q (n - 1)), each within its bin (0.5 %); min and max exact."""
        if self._n == 0:
            return None
        c = np.cumsum(self._hist) if _cumulative is None else _cumulative
        r = q * (self._n - 1)
        r0 = int(math.floor(r))
        v0 = self._order_statistic(r0, c)
        if r0 + 1 >= self._n or r == r0:
            return v0
        return v0 + (r - r0) * (self._order_statistic(r0 + 1, c) - v0)

    def _order_statistic(self, rank: int, c) -> float:
        if rank <= 0:
            return self._min
        if rank >= self._n - 1:
            return self._max
        i = int(np.searchsorted(c, rank, side='right'))     # the bin holding that sample
        if i == 0:
            v = self._min                    # below 1 us
        elif i >= self.NBINS - 1:
            v = self._max                    # beyond the last edge
        else:
            v = self.LOW * self.RATIO ** (i - 0.5)
        return min(max(v, self._min), self._max)

    def summary_ms(self) -> dict:
        if self._n == 0:
            return {'count': 0, 'mean': None, 'median': None, 'p99': None, 'max': None}
        c = np.cumsum(self._hist)
        return {'count': int(self._n), 'mean': self._sum / self._n * 1e3,
                'median': self.quantile(0.5, c) * 1e3, 'p99': self.quantile(0.99, c) * 1e3,
                'max': self._max * 1e3}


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
