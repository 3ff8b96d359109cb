"""The wbc node's tick without ROS (wbc/wbc_tick.py): "prepare robot" moves the joints on a
min-jerk path from the measured posture to the walking posture over prepare_duration (position
mode: positions and their velocity feed-forward; velocity mode: the path's velocity plus a P law
on the posture error), holds until a reference exists, then hands over to the IK."""
import numpy as np
import pytest

from dcm_walking.robot.icub import IcubModel, StandingPostureConfig, standing_posture
from dcm_walking.timing import StageTimers
from dcm_walking.wbc.wbc_tick import WbcTick, WbcTickConfig
from test_wbc_qp_ik import CONTROLLED, SEED, make_cfg

MS = 1_000_000
POSTURE = StandingPostureConfig(com_height=0.50, foot_width=0.14, com_x_offset=0.0, torso_pitch=0.1,
                                s_seed=SEED)


@pytest.fixture(scope='module')
def robot():
    return IcubModel()


def run_prepare(robot, mode, ticks):
    tick = WbcTick(robot, make_cfg(mode), POSTURE, WbcTickConfig(0.01, 0.5, 2.0))
    s0 = np.zeros(robot.nj)
    out = []
    for k in range(ticks):
        o = tick.advance(10 * MS * k, s0, np.zeros(robot.nj), np.zeros(3), np.zeros(3),
                         np.array([0.0, 0.0, 0.6]), np.array([0.0, 0.0, 0.0, 1.0]), None, StageTimers())
        out.append(o)
    return tick, out


def test_position_mode_prepares_on_a_min_jerk_path_and_waits_for_a_reference(robot):
    tick, out = run_prepare(robot, 'position', 80)
    idx = robot.joint_indices(list(CONTROLLED))
    s_walk = standing_posture(robot, POSTURE)[7:][idx]
    np.testing.assert_allclose(out[0].command, 0.0, atol=1e-12)          # starts where it is
    np.testing.assert_allclose(out[50].command, s_walk, atol=1e-9)       # there at 0.5 s
    np.testing.assert_allclose(out[25].command, 0.5 * s_walk, atol=1e-9)  # min jerk: half way at T/2
    np.testing.assert_allclose(out[50].feed_forward, 0.0, atol=1e-9)     # arrives at rest
    i = int(np.argmax(np.abs(s_walk)))
    v_peak = max(abs(o.feed_forward[i]) for o in out[:51])
    assert v_peak == pytest.approx(1.875 * abs(s_walk[i]) / 0.5, rel=1e-3)   # min-jerk peak rate
    assert tick.phase == 'preparing'                                     # no reference yet: holds
    np.testing.assert_allclose(out[-1].command, s_walk, atol=1e-9)


def test_velocity_mode_adds_the_posture_p_law(robot):
    tick, out = run_prepare(robot, 'velocity', 60)
    idx = robot.joint_indices(list(CONTROLLED))
    s_walk = standing_posture(robot, POSTURE)[7:][idx]
    # the measured joints stay at 0 here: at the end the command is gain x posture error
    np.testing.assert_allclose(out[55].command, 2.0 * s_walk, atol=1e-9)
    assert out[55].feed_forward is None
