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


def test_at_forces_tries_each_cell_once_at_its_directions_force_and_refuses_bad_forces():
    import argparse
    from dcm_walking.tools.benchmark_push import add_parser, check_args, markdown, measure_cell
    ap = argparse.ArgumentParser()
    ps = add_parser(ap.add_subparsers(dest='cmd'), lambda p: None)
    a = ps.parse_args(['--at-forces', '60', '80', '70'])
    check_args(ps, a)
    tried = []

    def survives(f):
        tried.append(f)
        return f < 75.0
    assert measure_cell(survives, a, 'lateral') == (60.0, None)
    assert measure_cell(survives, a, 'forward') == (None, 80.0)
    assert measure_cell(survives, a, 'backward') == (70.0, None)
    assert tried == [60.0, 80.0, 70.0]                 # one trial each, no bisection
    rows = [{'architecture': 'predictive/velocity', 'step_adjustment': 'on', 'direction': d, 'phase': 'ds',
             'max_survived_n': b, 'min_toppled_n': w} for d, (b, w) in
            (('lateral', (60.0, None)), ('forward', (None, 80.0)))]
    md = markdown({'push_duration_s': 0.2, 'speed_mps': 0.3, 'seed': 0, 'observe_s': 3.0, 'date': 'd',
                   'commit': 'c', 'rows': rows, 'at_forces_n': [60.0, 80.0, 70.0]})
    assert '| 60+ |' in md and '| <80 |' in md and '1 of 2 cells survived' in md
    assert 'Slower than' not in md and 'steady speed' not in md       # no baselines recorded
    base = [{'architecture': 'predictive/velocity', 'step_adjustment': sa, 'fell': False, 'steady_speed_mps': v,
             'distance_m': 2.0} for sa, v in (('off', 0.301), ('on', 0.115))]
    md = markdown({'push_duration_s': 0.2, 'speed_mps': 0.3, 'seed': 0, 'observe_s': 3.0, 'date': 'd',
                   'commit': 'c', 'rows': rows, 'baselines': base, 'at_forces_n': [60.0, 80.0, 70.0]})
    assert 'predictive/velocity step adjustment off 0.30; predictive/velocity step adjustment on 0.12' in md
    assert 'Slower than 90 % of the goal (these pushes met a slower gait): predictive/velocity with step ' \
           'adjustment on.' in md                 # the walk at 0.115 of 0.3 m/s is flagged, 0.301 is not
    for bad in (['nan', '80', '80'], ['60', '-1', '80'], ['60', 'inf', '80']):
        with pytest.raises(SystemExit):
            check_args(ps, ps.parse_args(['--at-forces'] + bad))
    b = ps.parse_args([])
    assert b.at_forces is None
    assert measure_cell(lambda f: f <= 57.0, b, 'lateral') == (50.0, 60.0)   # the bisection
