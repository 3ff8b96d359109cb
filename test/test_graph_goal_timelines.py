"""Random goal timelines through the live graph (issue 14, goal changes): any timeline of goals
within the planner's limits of an architecture (dcm_walking/tools/goal_timeline.py: forward,
backward, sideways, turning, stops from top speed, reversals, switched every 1.5-3.5 s) is walked
to its end without a fall; lockstep, realistic sensors, fixed seeds.

The default suite runs 2 timelines; `pytest -m slow` runs the other 78 of 20 seeds x 4
architectures (about 40 s of wall time each on 2 cores). With step adjustment on for goal changes
(params/step_adjustment.yaml + params/step_adjustment_goals.yaml) one timeline in the default
suite (instantaneous/position's seed 0, which falls with the push profile alone) and 7 slow.
"""
import json
import os

import pytest
import yaml

from helpers_graph import ROOT, run_walk

from dcm_walking.tools.goal_timeline import GoalLimits, timeline

pytestmark = [pytest.mark.graph]

ARCHS = [('instantaneous', 'position'), ('instantaneous', 'velocity'),
         ('predictive', 'position'), ('predictive', 'velocity')]
SEEDS = range(20)
DEFAULT = {('instantaneous', 'position', 0), ('predictive', 'velocity', 1)}
SA_GOALS = [os.path.join(ROOT, 'params', f) for f in ('step_adjustment.yaml', 'step_adjustment_goals.yaml')]
SA_DEFAULT = {('instantaneous', 'position', 0)}


def _cases(seeds=SEEDS, default=DEFAULT):
    for c, m in ARCHS:
        for seed in seeds:
            marks = [] if (c, m, seed) in default else [pytest.mark.slow]
            yield pytest.param(c, m, seed, marks=marks, id='%s_%s_t%d' % (c, m, seed))


@pytest.mark.timeout(600)
@pytest.mark.parametrize('controller,mode,seed', list(_cases()))
def test_goal_timeline_is_walked_without_a_fall(tmp_path, controller, mode, seed):
    _walk_timeline(tmp_path, controller, mode, seed, [])


@pytest.mark.timeout(600)
@pytest.mark.parametrize('controller,mode,seed', list(_cases(range(2), SA_DEFAULT)))
def test_goal_timeline_is_walked_with_step_adjustment_for_goal_changes(tmp_path, controller, mode, seed):
    s = _walk_timeline(tmp_path, controller, mode, seed, ['--params'] + SA_GOALS)
    assert s['step_adjustments'] is not None          # it was on


def _walk_timeline(tmp_path, controller, mode, seed, extra):
    limits = GoalLimits.for_architecture(controller, mode)
    doc = timeline(seed, limits)
    kinds = doc.pop('kinds')
    scen = tmp_path / 'timeline.yaml'
    scen.write_text(yaml.safe_dump(doc, sort_keys=False))
    rc, w = run_walk(tmp_path, 'run', ['--controller', controller, '--mode', mode, '--scenario', str(scen)]
                     + extra, timeout_s=560)
    assert rc == 0, (rc, w.stdout[-2000:], w.stderr[-3000:])
    s = w.summary()
    why = '%s/%s timeline %d (%s): %s' % (controller, mode, seed, ', '.join(kinds),
                                         json.dumps({k: s.get(k) for k in ('fell', 'fall_time_s', 'distance_m')}))
    assert s['status'] == 'ok' and s['fell'] is False, why
    assert abs(s['sim_time_s'] - doc['duration']) < 0.011, why           # walked to the end
    assert s['missed_ticks'] == 0, why
    assert s['steps_taken'] >= 10, why                                   # it did walk the goals
    return s
