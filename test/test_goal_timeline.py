"""Random goal timelines (tools/goal_timeline.py): within the planner's limits of the shipped
params, reproducible per seed, every kind of change drawn over 20 seeds, valid scenarios."""
import os

import pytest

from dcm_walking.tools.goal_timeline import KINDS, GoalLimits, architecture_files, timeline
from dcm_walking.tools.scenario import parse
from helpers_graph import ROOT

LIMITS = GoalLimits.from_params(os.path.join(ROOT, 'params', 'dcm_walking.yaml'))


def test_timelines_stay_within_the_planner_limits_and_are_reproducible():
    kinds = set()
    for seed in range(20):
        doc = timeline(seed, LIMITS)
        assert doc == timeline(seed, LIMITS)
        kinds |= set(doc['kinds'])
        ts = [e['t'] for e in doc['events']]
        assert ts == sorted(ts) and ts[0] == 1.0 and doc['duration'] >= ts[-1] + 3.0
        assert doc['events'][-1]['cmd_vel'] == {'vx': 0.0, 'vy': 0.0, 'wz': 0.0}
        for e in doc['events']:
            c = e['cmd_vel']
            assert -LIMITS.max_backward_speed - 1e-9 <= c['vx'] <= LIMITS.max_forward_speed + 1e-9
            assert abs(c['vy']) <= LIMITS.max_lateral_speed + 1e-9
            assert abs(c['wz']) <= LIMITS.max_yaw_rate + 1e-9
        d = dict(doc)
        d.pop('kinds')
        parse(d, 'timeline %d' % seed)           # a valid scenario for walk.py --scenario
    assert kinds == set(KINDS)
    assert timeline(0, LIMITS) != timeline(1, LIMITS)


def test_architecture_limits_layer_the_variant_over_the_base_file():
    """walk.py layers params/variants/<c>_<m>.yaml over params/dcm_walking.yaml; the variants set
    the forward speed to what they walk (their goal timelines: lower for the position rows, higher
    for instantaneous/velocity's longer steps), and a timeline follows them."""
    assert GoalLimits.for_architecture('predictive', 'velocity') == LIMITS
    for c, m, lower in (('instantaneous', 'position', True), ('predictive', 'position', True),
                        ('instantaneous', 'velocity', False)):
        lim = GoalLimits.for_architecture(c, m)
        assert (lim.max_forward_speed < LIMITS.max_forward_speed) == lower
        assert (lim.max_backward_speed, lim.max_lateral_speed, lim.max_yaw_rate) == (
            LIMITS.max_backward_speed, LIMITS.max_lateral_speed, LIMITS.max_yaw_rate)
        for seed in range(20):
            assert max(e['cmd_vel']['vx'] for e in timeline(seed, lim)['events']) <= lim.max_forward_speed + 1e-9
    from dcm_walking.errors import ConfigError
    with pytest.raises(ConfigError, match="'instantaneous_torque' is not one of"):
        GoalLimits.for_architecture('instantaneous', 'torque')


def test_table1_overlay_lifts_the_forward_limit_to_the_gait_reach():
    """benchmark.py table1 adds params/table1.yaml: every row is measured up to the reach of the
    base file's step bounds (max_step_length / min_step_duration), above every variant's limit."""
    import yaml
    with open(os.path.join(ROOT, 'params', 'dcm_walking.yaml')) as f:
        fs = yaml.safe_load(f)['planner']['ros__parameters']['plan']['footsteps']
    reach = fs['max_step_length'] / fs['min_step_duration']
    table1 = os.path.join(ROOT, 'params', 'table1.yaml')
    for c in ('instantaneous', 'predictive'):
        for m in ('position', 'velocity'):
            lim = GoalLimits.from_params(*architecture_files(c, m), table1)
            assert reach - 0.01 <= lim.max_forward_speed <= reach
            assert lim.max_forward_speed > GoalLimits.for_architecture(c, m).max_forward_speed
            assert (lim.max_backward_speed, lim.max_lateral_speed, lim.max_yaw_rate) == (
                LIMITS.max_backward_speed, LIMITS.max_lateral_speed, LIMITS.max_yaw_rate)
