"""/walking/markers, ROS-free part: rolling paths on the sample grid, MarkerArrays on the period
grid, footprints drawn as the sole rectangles, the CDR decoded by rclpy."""
import numpy as np
import pytest

from dcm_walking.control.polygon import foot_rectangle
from dcm_walking.viz.markers import (LINE_LIST, LINE_STRIP, MEASURED_NAMES, MarkersConfig,
                                     PlannedStep, WalkingMarkers, marker_array_cdr)

MS = 1_000_000


def cfg(**kw):
    return MarkersConfig(**{**dict(period_s=0.5, history_s=1.0, sample_period_s=0.02,
                                   line_width=0.005), **kw})


def sample(k):
    v = {n: (0.001 * k + i, -0.002 * k, 0.5) for i, n in enumerate(MEASURED_NAMES)}
    v['zmp'] = (v['zmp'][0], v['zmp'][1], 0.0 if k % 10 == 3 else 1.0)   # invalid every 10th
    return v


def test_paths_keep_the_last_history_on_the_sample_grid_in_time_order():
    w = WalkingMarkers(cfg())
    for k in range(300):                     # 3 s of 10 ms ticks
        w.add(10 * MS * k, sample(k))
    m = {(x.ns, x.id): x for x in w.markers()}
    dcm = m[('dcm', 1)].points               # measured DCM
    kept = np.arange(300)[::2][-51:]         # every 20 ms, the last 1 s (51 points)
    np.testing.assert_allclose(dcm[:, 0], [0.001 * k + MEASURED_NAMES.index('dcm') for k in kept])
    np.testing.assert_allclose(dcm[:, 2], 0.0)            # DCM and desired ZMP on the ground
    np.testing.assert_allclose(m[('com', 1)].points[:, 2], 0.5)   # the CoM at its height
    zmp = m[('zmp', 1)].points
    assert len(zmp) == len(kept) - sum(1 for k in kept if k % 10 == 3)   # invalid: left out
    assert all(x.type == LINE_STRIP for k, x in m.items() if k[0] != 'footsteps')


def test_marker_arrays_are_due_once_per_period_on_the_grid():
    w = WalkingMarkers(cfg(period_s=0.5))
    due = [k for k in range(0, 260) if w.due(10 * MS * k + 3 * MS)]
    assert due == [0, 50, 100, 150, 200, 250]


def test_footprints_are_the_sole_rectangles_of_each_foot():
    w = WalkingMarkers(cfg())
    steps = [PlannedStep('left', 0.0, 0.0, 0.08, 0.0, 0.0), PlannedStep('right', 0.0, 0.0, -0.08, 0.0, 0.0),
             PlannedStep('left', 1.0, 0.2, 0.1, 0.01, 0.3)]
    w.set_footsteps(steps)
    m = {(x.ns, x.id): x for x in w.markers()}
    left, right = m[('footsteps', 0)], m[('footsteps', 1)]
    assert left.type == LINE_LIST and len(left.points) == 16 and len(right.points) == 8
    c = foot_rectangle(0.2, 0.1, 0.3, 0.0)
    np.testing.assert_allclose(left.points[8:16:2, :2], c)        # segment starts: the corners
    np.testing.assert_allclose(left.points[9:16:2, :2], np.roll(c, -1, axis=0))   # closed
    np.testing.assert_allclose(left.points[8:, 2], 0.01)


def test_bad_config_is_refused():
    with pytest.raises(ValueError, match='history_s'):
        cfg(history_s=0.0)
    with pytest.raises(ValueError, match='sample_period_s'):
        cfg(sample_period_s=2.0)


def test_cdr_decodes_with_rclpy():
    from dcm_walking.ros import deserialize_message
    from visualization_msgs.msg import MarkerArray
    w = WalkingMarkers(cfg())
    w.set_footsteps([PlannedStep('left', 0.0, 0.0, 0.08, 0.0, 0.0)])
    for k in range(20):
        w.add(10 * MS * k, sample(k))
    ms = w.markers()
    msg = deserialize_message(marker_array_cdr(1_500_000_000, ms, 0.005), MarkerArray)
    assert [(x.ns, x.id, x.type) for x in msg.markers] == [(x.ns, x.id, x.type) for x in ms]
    for got, want in zip(msg.markers, ms):
        assert got.header.frame_id == 'odom' and got.header.stamp.sec == 1
        assert got.header.stamp.nanosec == 500_000_000 and got.scale.x == 0.005
        np.testing.assert_allclose(np.reshape([[p.x, p.y, p.z] for p in got.points], (-1, 3)),
                                   want.points)


def test_fast_cdr_is_byte_identical_to_rosbags():
    from dcm_walking.viz.markers import marker_array_cdr_reference
    w = WalkingMarkers(cfg())
    w.set_footsteps([PlannedStep('left', 0.0, 0.0, 0.08, 0.0, 0.0),
                     PlannedStep('left', 0.5, 0.1, 0.08, 0.0, 0.2)])
    for k in range(150):
        w.add(10 * MS * k, sample(k))
    ms = w.markers()
    assert any(len(m.points) == 0 for m in ms)         # an empty marker too (no right footprint)
    for t_ns in (0, 1_500_000_000, 123_456_789_012):
        assert marker_array_cdr(t_ns, ms, 0.005) == marker_array_cdr_reference(t_ns, ms, 0.005)
    assert marker_array_cdr(0, [], 0.01) == marker_array_cdr_reference(0, [], 0.01)
