"""StageTimers: wall time per stage and, for solver stages, the thread's CPU time."""
import time

from dcm_walking.timing import StageTimers


def test_cpu_stage_separates_waiting_from_computing():
    t = StageTimers()
    for _ in range(3):
        with t.stage('wait', cpu=True):
            time.sleep(0.05)                       # the core is free for others: wall, no CPU
        with t.stage('work', cpu=True):
            c_end = time.thread_time() + 0.03
            while time.thread_time() < c_end:      # computing 30 ms of CPU (however loaded the machine)
                pass
        with t.stage('plain'):
            pass
    s = t.summary()
    assert s['wait']['count'] == s['wait_cpu']['count'] == 3
    assert s['wait']['median'] >= 50.0 and s['wait_cpu']['max'] < 10.0
    assert 29.9 <= s['work_cpu']['median'] < 40.0 and s['work_cpu']['max'] <= s['work']['max'] + 1.0
    assert 'plain_cpu' not in s
    keys = dict(t.key_values())
    assert float(keys['wait_cpu.median_ms']) < 10.0 and 'process.cpu_s' in keys


def test_stage_statistics_match_the_exact_order_statistics_within_half_a_percent():
    """Median and p99 from the log histogram against numpy's on the exact samples; count, mean
    and max exact; the state does not grow with the number of samples."""
    import numpy as np
    import pytest
    from dcm_walking.timing import StageStats
    rng = np.random.default_rng(3)
    for x in (rng.exponential(1e-3, 5000), rng.lognormal(-7.0, 1.0, 20000), 0.05 + rng.random(7),
              np.full(100, 2.5e-3)):
        s = StageStats()
        for v in x:
            s.add(v)
        got = s.summary_ms()
        ms = x * 1e3
        assert got['count'] == len(x)
        assert got['mean'] == pytest.approx(ms.mean(), rel=1e-9)
        assert got['max'] == ms.max() and s.last == x[-1]
        # numpy's default percentile (linear between the two order statistics around the rank)
        for key, q in (('median', 0.5), ('p99', 0.99)):
            exact = np.percentile(ms, 100 * q)
            assert got[key] == pytest.approx(exact, rel=0.005), (key, got[key], exact)
            assert ms.min() <= got[key] <= ms.max()
    # few samples (a replan's stage): p99 sits next to the max, as numpy's
    s = StageStats()
    for v in (1e-3, 2e-3, 3e-3, 9e-3):
        s.add(v)
    assert s.quantile(0.99) == pytest.approx(np.percentile([1e-3, 2e-3, 3e-3, 9e-3], 99), rel=0.005)
    assert len(s._hist) == StageStats.NBINS       # fixed size: an hour costs what a second does
    # below 1 us, and far beyond the last bin
    s = StageStats()
    for v in (0.0, 2e-7, 5e3):
        s.add(v)
    assert s.summary_ms()['max'] == 5e6 and s.quantile(0.0) == 0.0 and s.quantile(1.0) == 5e3
    assert StageStats().summary_ms()['median'] is None
