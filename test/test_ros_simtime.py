"""use_sim_time: now() follows /clock; timers fire once per period crossed, in order."""
import time

import pytest

from dcm_walking import ros
from dcm_walking.ros.msg import Clock

pytestmark = pytest.mark.skipif(ros.BACKEND != 'dds', reason='DDS backend only (rclpy skips missed periods)')


@pytest.fixture
def graph(monkeypatch):
    monkeypatch.setenv('ROS_DOMAIN_ID', str(ros.pick_domain_id()))
    ros.init(['prog', '--ros-args', '-p', 'sim:use_sim_time:=true'])
    ex = ros.SingleThreadedExecutor()
    bridge = ros.Node('bridge')
    sim = ros.Node('sim')
    ex.add_node(bridge)
    ex.add_node(sim)
    pub = bridge.create_publisher(Clock, '/clock', ros.qos_from_contract('/clock'))
    end = time.time() + 5
    while pub.get_subscription_count() == 0 and time.time() < end:
        time.sleep(0.005)

    def tick(t_ns):
        m = Clock()
        m.clock.sec, m.clock.nanosec = divmod(t_ns, 1_000_000_000)
        pub.publish(m)
        assert ex.spin_until(lambda: sim.get_clock().now().nanoseconds == t_ns, 5.0)
        while ex._queue:  # run the timer callbacks made due by this tick
            ex.spin_once(0)
    yield sim, bridge, tick
    ros.shutdown()


MS = 1_000_000


def test_now_follows_clock_and_timers_fire_per_crossing(graph):
    sim, bridge, tick = graph
    assert sim.get_clock().ros_time_is_active and not bridge.get_clock().ros_time_is_active
    assert sim.get_clock().now().nanoseconds == 0  # no /clock yet
    assert abs(bridge.get_clock().now().nanoseconds - time.time_ns()) < 1e9  # wall clock
    fired = []
    sim.create_timer(0.010, lambda: fired.append(('a', sim.get_clock().now().nanoseconds)))
    tick(1000 * MS)  # first clock: the timer starts counting here, no call
    assert fired == []
    tick(1005 * MS)
    assert fired == []
    tick(1010 * MS)
    assert fired == [('a', 1010 * MS)]
    fired.clear()
    sim.create_timer(0.015, lambda: fired.append(('b', sim.get_clock().now().nanoseconds)))  # next: 1025
    tick(1045 * MS)  # a: 1020, 1030, 1040; b: 1025, 1040 -> in time order
    assert [f[0] for f in fired] == ['a', 'b', 'a', 'a', 'b']
    assert all(f[1] == 1045 * MS for f in fired)
    assert sim.get_clock().now().to_msg().sec == 1 and sim.get_clock().now().to_msg().nanosec == 45 * MS


def test_clock_backwards_resets_timers(graph):
    sim, _, tick = graph
    fired = []
    tick(5000 * MS)
    sim.create_timer(0.010, lambda: fired.append(sim.get_clock().now().nanoseconds))
    tick(5020 * MS)
    assert len(fired) == 2
    tick(1000 * MS)  # replay restarted: no burst, timer re-armed from the new time
    assert len(fired) == 2
    tick(1010 * MS)
    assert fired[-1] == 1010 * MS and len(fired) == 3


def test_wall_timer(monkeypatch):
    monkeypatch.setenv('ROS_DOMAIN_ID', str(ros.pick_domain_id()))
    ros.init([])
    try:
        n = ros.Node('wall')
        ex = ros.SingleThreadedExecutor()
        ex.add_node(n)
        calls = []
        n.create_timer(0.01, lambda: calls.append(time.monotonic()))
        t0 = time.monotonic()
        assert ex.spin_until(lambda: len(calls) >= 5, 3.0)
        assert time.monotonic() - t0 >= 0.045
    finally:
        ros.shutdown()
