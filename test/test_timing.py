"""StageTimers: wall time per stage and, for solver stages, the thread's CPU time."""
import time

from dcm_walking.timing import StageTimers


def test_cpu_stage_separates_waiting_from_computing():
    t = StageTimers()
    for _ in range(3):
        with t.stage('wait', cpu=True):
            time.sleep(0.05)                       # the core is free for others: wall, no CPU
        with t.stage('work', cpu=True):
            t_end = time.perf_counter() + 0.03
            while time.perf_counter() < t_end:     # computing: CPU close to wall
                pass
        with t.stage('plain'):
            pass
    s = t.summary()
    assert s['wait']['count'] == s['wait_cpu']['count'] == 3
    assert s['wait']['median'] >= 50.0 and s['wait_cpu']['max'] < 10.0
    assert s['work_cpu']['median'] > 15.0 and s['work_cpu']['max'] <= s['work']['max'] + 1.0
    assert 'plain_cpu' not in s
    keys = dict(t.key_values())
    assert float(keys['wait_cpu.median_ms']) < 10.0 and 'process.cpu_s' in keys
