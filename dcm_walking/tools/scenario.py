"""Scenario files: a timeline of velocity goals and pushes applied at exact sim times.

Format (YAML)::

    name: straight            # free text
    duration: 20.0            # s of sim time the run lasts
    events:                   # any order; sorted by t
      - {t: 1.0,  cmd_vel: {vx: 0.3, vy: 0.0, wz: 0.0}}   # m/s, m/s, rad/s; vy, wz optional (0)
      - {t: 6.0,  push: {body: root_link, force: [0, 50, 0], torque: [0, 0, 0], duration: 0.2}}
      - {t: 15.0, cmd_vel: {vx: 0.0}}                       # zero goal = stop and stand
      - {t: 16.0, goal_pose: {x: 4.0, y: 1.0, yaw: 1.57}}   # m, m, rad (odom): walk there, stand

Goals go out as geometry_msgs/TwistStamped on /walking/cmd_vel with header.stamp = t, goal poses as
geometry_msgs/PoseStamped on /walking/goal_pose (frame odom, stamp t); pushes as
two geometry_msgs/WrenchStamped on /sim/push (the wrench at t, a zero wrench at t + duration).
All events are sent at the start of the run, so in lockstep mode they take effect at exactly their
stamp regardless of wall-clock timing.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import yaml

from dcm_walking.contract import safe_load


class ScenarioError(ValueError):
    pass


@dataclass(frozen=True)
class GoalEvent:
    t: float
    vx: float
    vy: float
    wz: float


@dataclass(frozen=True)
class PoseEvent:
    t: float
    x: float
    y: float
    yaw: float


@dataclass(frozen=True)
class PushEvent:
    t: float
    body: str
    force: tuple
    torque: tuple
    duration: float


@dataclass
class Scenario:
    name: str
    duration: float
    goals: list = field(default_factory=list)
    pushes: list = field(default_factory=list)
    poses: list = field(default_factory=list)


def _num(v, where):
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)):
        raise ScenarioError('%s: expected a finite number, got %r' % (where, v))
    return float(v)


def _vec3(v, where):
    if not isinstance(v, (list, tuple)) or len(v) != 3:
        raise ScenarioError('%s: expected a list of 3 numbers, got %r' % (where, v))
    return tuple(_num(x, where) for x in v)


def parse(doc: dict, source: str = '<scenario>') -> Scenario:
    if not isinstance(doc, dict):
        raise ScenarioError('%s: top level must be a mapping' % source)
    unknown = set(doc) - {'name', 'duration', 'events'}
    if unknown:
        raise ScenarioError('%s: unknown key(s) %s' % (source, sorted(unknown)))
    if 'duration' not in doc:
        raise ScenarioError('%s: missing key duration' % source)
    duration = _num(doc['duration'], source + ': duration')
    if duration <= 0:
        raise ScenarioError('%s: duration must be > 0' % source)
    sc = Scenario(name=str(doc.get('name', 'scenario')), duration=duration)
    for i, ev in enumerate(doc.get('events') or []):
        where = '%s: events[%d]' % (source, i)
        if not isinstance(ev, dict) or 't' not in ev:
            raise ScenarioError('%s: each event needs t and one of cmd_vel, goal_pose, push' % where)
        t = _num(ev['t'], where + '.t')
        if t < 0 or t > duration:
            raise ScenarioError('%s.t = %g outside [0, duration=%g]' % (where, t, duration))
        kinds = set(ev) - {'t'}
        if kinds == {'cmd_vel'}:
            c = ev['cmd_vel'] or {}
            bad = set(c) - {'vx', 'vy', 'wz'}
            if bad:
                raise ScenarioError('%s.cmd_vel: unknown key(s) %s (use vx, vy, wz)' % (where, sorted(bad)))
            sc.goals.append(GoalEvent(t, _num(c.get('vx', 0.0), where + '.vx'),
                                      _num(c.get('vy', 0.0), where + '.vy'),
                                      _num(c.get('wz', 0.0), where + '.wz')))
        elif kinds == {'goal_pose'}:
            c = ev['goal_pose'] or {}
            bad = set(c) - {'x', 'y', 'yaw'}
            if bad or not {'x', 'y'} <= set(c):
                raise ScenarioError('%s.goal_pose: needs x, y (and yaw, default 0); unknown key(s) %s'
                                    % (where, sorted(bad)))
            sc.poses.append(PoseEvent(t, _num(c['x'], where + '.x'), _num(c['y'], where + '.y'),
                                      _num(c.get('yaw', 0.0), where + '.yaw')))
        elif kinds == {'push'}:
            p = ev['push'] or {}
            bad = set(p) - {'body', 'force', 'torque', 'duration'}
            if bad or 'body' not in p or 'duration' not in p:
                raise ScenarioError('%s.push: needs body, duration, force and/or torque' % where)
            d = _num(p['duration'], where + '.duration')
            if d <= 0:
                raise ScenarioError('%s.push.duration must be > 0' % where)
            sc.pushes.append(PushEvent(t, str(p['body']), _vec3(p.get('force', [0, 0, 0]), where + '.force'),
                                       _vec3(p.get('torque', [0, 0, 0]), where + '.torque'), d))
        else:
            raise ScenarioError('%s: expected exactly one of cmd_vel, goal_pose, push (got %s)'
                                % (where, sorted(kinds)))
    sc.goals.sort(key=lambda g: g.t)
    sc.poses.sort(key=lambda g: g.t)
    sc.pushes.sort(key=lambda p: p.t)
    return sc


def load(path: str) -> Scenario:
    try:
        with open(path) as f:
            doc = safe_load(f)
    except OSError as e:
        raise ScenarioError('cannot read scenario %s: %s' % (path, e.strerror)) from None
    except yaml.YAMLError as e:
        raise ScenarioError('scenario %s is not valid YAML: %s' % (path, e)) from None
    return parse(doc, path)


def straight(speed: float, yaw_rate: float, duration: float, t_start: float, stop_before_end: float) -> Scenario:
    """The default scenario: stand, walk at (speed, yaw_rate) from t_start, stop, stand again."""
    sc = Scenario(name='straight', duration=duration)
    sc.goals.append(GoalEvent(t_start, speed, 0.0, yaw_rate))
    t_stop = duration - stop_before_end
    if t_stop > t_start:
        sc.goals.append(GoalEvent(t_stop, 0.0, 0.0, 0.0))
    return sc


def describe(sc: Scenario, max_goals: int = 6) -> str:
    """One line for the start of a run: what the scenario will ask and when (sim time), e.g.
    'scenario straight, 9.0 s: t=1.0 s 0.30 m/s; t=5.0 s stop'."""
    def goal(g):
        if g.vx == 0.0 and g.vy == 0.0 and g.wz == 0.0:
            return 't=%.1f s stop' % g.t
        parts = ['%.2f m/s' % g.vx] + (['%+.2f m/s lateral' % g.vy] if g.vy else []) + \
                (['%+.2f rad/s' % g.wz] if g.wz else [])
        return 't=%.1f s %s' % (g.t, ' '.join(parts))
    goals = sorted(sc.goals, key=lambda g: g.t)
    items = [goal(g) for g in goals[:max_goals]]
    if len(goals) > max_goals:
        items.append('... %d goals in all' % len(goals))
    items += ['t=%.1f s goal pose (%.2f, %.2f, %.2f rad)' % (p.t, p.x, p.y, p.yaw) for p in sc.poses]
    if sc.pushes:
        items.append('%d push%s from t=%.1f s' % (len(sc.pushes), 'es' if len(sc.pushes) > 1 else '',
                                                  min(p.t for p in sc.pushes)))
    return 'scenario %s, %.1f s: %s' % (sc.name, sc.duration, '; '.join(items) or 'standing only')
