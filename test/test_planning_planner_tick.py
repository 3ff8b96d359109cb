"""The planner node's tick logic without ROS (planning/planner_tick.py): replans on the replan
grid, goals applied at the first replan tick at or after their stamp, saturation warned,
lockstep replans that walk wait for their IMU sample, a tilted IMU latches 'fallen'."""
import numpy as np
import yaml

from dcm_walking.planning import PlannerConfig, WalkingPlanner
from dcm_walking.planning.heading import HeadingConfig, HeadingFeedback
from dcm_walking.planning.planner_tick import PlannerTick, PlannerTickConfig
from dcm_walking.planning.walking_planner import InitialState, SolePose
from dcm_walking.timing import StageTimers
from helpers_graph import ROOT

MS = 1_000_000


class Sink:
    def __init__(self):
        self.replans, self.states, self.warnings = [], [], []

    def replan(self, t_ns, sample, footsteps):
        self.replans.append((t_ns, sample, footsteps))

    def replanned(self, t_ns):
        pass

    def state(self, t_ns):
        self.states.append(t_ns)

    def warn(self, text, key):
        self.warnings.append((key, text))


class FlatImu:
    """heading 0; tilt as set (stands in for estimation.imu_heading.ImuHeading)."""
    tilt_rad = 0.0

    def heading(self, q):
        return 0.0

    def tilt(self, q):
        return self.tilt_rad


def make(heading=True, lockstep=True, **tick_kw):
    with open(ROOT + '/params/dcm_walking.yaml') as f:
        d = yaml.safe_load(f)['planner']['ros__parameters']
    p = WalkingPlanner(PlannerConfig.from_dict(d['plan']))
    p.initialize(InitialState(t0=0.0, T_world_lsole=SolePose(0, 0.07, 0, 0),
                              T_world_rsole=SolePose(0, -0.07, 0, 0), p_world_com=(0, 0)))
    h = d['heading']
    hf = HeadingFeedback(HeadingConfig(enabled=heading, gain=h['gain'], max_correction=h['max_correction'],
                                       max_error=h['max_error'], filter_time_constant=h['filter_time_constant']))
    cfg = PlannerTickConfig(dt_ns=10 * MS, replan_ns=500 * MS, lockstep=lockstep, n_ref=261,
                            heading_enabled=heading, fall_tilt=0.6, prepare_duration=0.5,
                            goal_pose_max_distance=20.0, **tick_kw)
    sink, imu = Sink(), FlatImu()
    return PlannerTick(p, hf, imu, cfg, sink, StageTimers()), sink, imu


def test_replans_on_the_grid_and_goals_apply_at_the_first_replan_tick_after_their_stamp():
    tick, sink, _ = make(heading=False)
    assert tick.queue_velocity(720 * MS, 0.2, 0.0, 0.0) is None
    for k in range(0, 151):
        tick.tick(10 * MS * k)
    assert [r[0] for r in sink.replans] == [0, 500 * MS, 1000 * MS, 1500 * MS]
    assert tick.goal == (0.2, 0.0, 0.0) and not tick.goals
    # the reference of the replan at 1.0 s (the first after the 0.72 s stamp) starts walking,
    # the one at 0.5 s does not
    moved = [float(np.ptp(r[1].xi_ref[:, 0])) for r in sink.replans]
    assert moved[1] < 1e-9 < moved[2]
    assert len(sink.replans[0][1].t) == 261
    assert not tick.tick(500 * MS)                       # an old stamp is ignored


def test_bad_and_saturated_goals():
    tick, sink, _ = make(heading=False)
    assert 'non-finite' in tick.queue_velocity(0, float('nan'), 0.0, 0.0)
    assert 'refused' in tick.queue_pose(0, (1e3, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0), 'odom')
    assert tick.queue_velocity(0, 5.0, 0.0, 0.0) is None
    tick.tick(0)
    assert tick.goal[0] < 1.0 and any('saturated' in w for _, w in sink.warnings)


def test_lockstep_replan_that_walks_waits_for_its_imu_sample():
    tick, sink, _ = make(heading=True)
    tick.queue_velocity(0, 0.2, 0.0, 0.0)
    tick.tick(0)
    assert sink.replans == []                            # waits for IMU sample 0
    tick.imu(0, (0.0, 0.0, 0.0, 1.0))
    assert [r[0] for r in sink.replans] == [0]
    for k in range(1, 51):                               # IMU sample 0.5 s lost
        tick.tick(10 * MS * k)
        if k < 50:
            tick.imu(10 * MS * k, (0.0, 0.0, 0.0, 1.0))
    assert [r[0] for r in sink.replans] == [0]
    tick.tick(510 * MS)
    assert [r[0] for r in sink.replans] == [0, 500 * MS]
    assert [k for k, _ in sink.warnings] == ['imu_lost']


def test_tilted_imu_latches_fallen():
    tick, sink, imu = make(heading=False)
    tick.tick(0)
    assert tick.state(0.0) == 'preparing'
    imu.tilt_rad = 0.7
    tick.imu(2000 * MS, (0.0, 0.0, 0.0, 1.0))
    assert tick.state(2.0) == 'fallen' and sink.states == [2000 * MS]
    imu.tilt_rad = 0.0
    tick.imu(2010 * MS, (0.0, 0.0, 0.0, 1.0))
    assert tick.state(2.01) == 'fallen'


def test_goal_ramp_bounds_the_change_of_the_goal_per_replan():
    """goal_ramp: 0 -> 0.6 m/s forward at 0.4 m/s^2 reaches 0.2, 0.4, 0.6 at the next replans;
    a stop from there comes down as fast; yaw rate at its own limit. Off: the goal is a step."""
    tick, sink, _ = make(heading=False, goal_ramp=True, goal_max_acceleration=(0.4, 0.1, 0.5))
    tick.queue_velocity(0, 0.6, 0.0, 0.3)
    sent = []
    for k in range(0, 201):
        tick.tick(10 * MS * k)
        if k % 50 == 0:
            sent.append(tick.sender.sent)
    assert [round(g[0], 9) for g in sent[:5]] == [0.2, 0.4, 0.6, 0.6, 0.6]
    assert [round(g[2], 9) for g in sent[:3]] == [0.25, 0.3, 0.3]
    tick.queue_velocity(2010 * MS, 0.0, 0.0, 0.0)
    for k in range(201, 351):
        tick.tick(10 * MS * k)
    assert round(tick.ramped[0], 9) == 0.0 and tick.goal == (0.0, 0.0, 0.0)
    step, _, _ = make(heading=False)
    step.queue_velocity(0, 0.6, 0.0, 0.0)
    step.tick(0)
    assert step.sender.sent[0] == 0.6
