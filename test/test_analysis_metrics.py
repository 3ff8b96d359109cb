"""Speed metrics of analysis/metrics.py on synthetic runs (no bag, no ROS)."""
import math

import numpy as np
import pytest

from dcm_walking.analysis.metrics import FALL_MARGIN_S, STEADY_SKIP_S, RunData, compute_metrics
from dcm_walking.robot.icub import BASE_YAW_OFFSET


def _run(v=0.3, t_start=1.0, t_stop=15.0, t_end=18.0, ramp=1.5, fall_t=None):
    """Base walking +x: standing until t_start, accelerating over `ramp` s, at v until t_stop."""
    t = np.arange(0.0, t_end + 1e-9, 0.01)
    vel = np.clip((t - t_start) / ramp, 0.0, 1.0) * v * (t < t_stop)
    x = np.concatenate([[0.0], np.cumsum(vel[1:] * np.diff(t))])
    rd = RunData()
    rd.odom_t = t
    rd.odom_p = np.stack([x, np.zeros_like(x), np.full_like(x, 0.6)], axis=1)
    rd.odom_yaw = np.full_like(t, -BASE_YAW_OFFSET)      # the robot faces +x
    rd.goals = [(t_start, v, 0.0, 0.0), (t_stop, 0.0, 0.0, 0.0)]
    rd.sim_time_end = float(t[-1])
    rd.meas_t = np.zeros(0)
    if fall_t is not None:
        rd.diagnostics = {'sim_bridge': [(fall_t, {'state': 'fallen', 'fall_time_s': str(fall_t)})]}
    return rd


def test_steady_speed_skips_the_start_from_standing():
    m = compute_metrics(_run(v=0.3, ramp=1.5))
    # the mean over the walking window pays for the acceleration: 0.75 s lost of 14 s
    assert m['mean_speed_mps'] == pytest.approx(0.3 * (14.0 - 0.75) / 14.0, rel=1e-3)
    assert m['steady_speed_mps'] == pytest.approx(0.3, rel=1e-3)
    assert STEADY_SKIP_S > 1.5


def test_steady_speed_of_a_fall_stops_before_it():
    m = compute_metrics(_run(v=0.3, ramp=0.5, fall_t=9.0))
    assert m['fell'] and m['fall_time_s'] == pytest.approx(9.0)
    assert m['steady_speed_mps'] == pytest.approx(0.3, rel=1e-3)
    assert m['distance_m'] == pytest.approx(0.3 * (9.0 - FALL_MARGIN_S - 1.0 - 0.25), rel=1e-2)


def test_no_steady_speed_when_the_walk_is_shorter_than_the_skip():
    m = compute_metrics(_run(v=0.3, t_stop=1.0 + STEADY_SKIP_S - 0.5, t_end=4.0))
    assert m['steady_speed_mps'] is None
    assert m['mean_speed_mps'] is not None and not math.isnan(m['mean_speed_mps'])
