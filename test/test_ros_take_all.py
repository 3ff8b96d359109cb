"""ros.take_all: a reader on a node that is never spun gets every message its history holds, in
order of arrival, with the middleware's receive time (what the recorder writes as log time)."""
import time

from std_msgs.msg import String

from dcm_walking import ros
from dcm_walking.ros import Node, take_all
from dcm_walking.ros._common import QoSProfile


def test_take_all_returns_every_held_message_in_order_with_receive_times():
    ros.init(args=['test_take_all'])
    try:
        qos = QoSProfile(depth=100, reliability='reliable', durability='volatile', history='keep_last')
        node = Node('test_take_all', start_parameter_services=False)
        pub = node.create_publisher(String, '/test/take_all', qos)
        seen = []
        reader = node.create_subscription(String, '/test/take_all', seen.append, qos, raw=True)
        t_end = time.monotonic() + 10.0
        while pub.get_subscription_count() < 1 and time.monotonic() < t_end:
            time.sleep(0.01)
        assert take_all(reader) == []
        t0 = time.time_ns()
        for i in range(50):
            pub.publish(String(data='m%02d' % i))
        got = []
        while len(got) < 50 and time.monotonic() < t_end:
            got += take_all(reader)
            time.sleep(0.01)
        t1 = time.time_ns()
        assert seen == []              # the callback is not called: nothing spins the node
        assert [ros.deserialize(raw, 'std_msgs/msg/String').data for raw, _ in got] == \
            ['m%02d' % i for i in range(50)]
        stamps = [t for _, t in got]
        assert stamps == sorted(stamps) and t0 <= stamps[0] and stamps[-1] <= t1
        assert take_all(reader) == []
        node.destroy_node()
    finally:
        ros.shutdown()
