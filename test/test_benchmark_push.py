"""benchmark.py push's pure parts: swing intervals from the planned sole heights, the push
times of the three phases, and the doubling-then-bisection on the force."""
import numpy as np
import pytest

from dcm_walking.tools.benchmark_push import bisect_force, phase_times, swing_intervals


def test_swing_intervals_and_phase_times():
    t = np.round(np.arange(0, 6.0, 0.01), 2)
    zl = np.where((t > 4.0) & (t < 4.36), 0.01, 0.0)      # left swing 4.00 -> 4.36
    zr = np.where(((t > 3.55) & (t < 3.91)) | ((t > 4.45) & (t < 4.81)), 0.01, 0.0)
    sw = swing_intervals(t, zl, zr)
    assert [s[0] for s in sw] == ['right', 'left', 'right']
    assert sw[1][1:] == pytest.approx((4.0, 4.36))
    times, foot = phase_times(sw, after=3.9)
    assert foot == 'left'
    assert times == {'ss_start': 4.02, 'ss_mid': 4.18, 'ds': pytest.approx(4.405, abs=0.006)}
    with pytest.raises(ValueError):
        phase_times(sw, after=4.3)      # the last swing has no next one: no double support


@pytest.mark.parametrize('limit', [0.0, 7.0, 12.0, 35.0, 57.0, 130.0, 1000.0])
def test_bisect_force_finds_the_limit_within_the_resolution(limit):
    tried = []

    def survives(f):
        tried.append(f)
        return f <= limit
    best, worst = bisect_force(survives, 40.0, 400.0, 10.0)
    if limit < 10.0:
        assert best is None and worst <= 20.0 and worst > limit
    elif limit >= 400.0:
        assert (best, worst) == (400.0, None)
    else:
        assert best <= limit < worst and worst - best <= 10.0
    assert len(tried) <= 9
