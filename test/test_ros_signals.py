"""Stop signals (SIGTERM, SIGINT) only request the stop; they never raise in the middle of code.

Why: Python runs a signal handler between bytecodes, also inside Python code that C calls (an
rclpy callback, a solver, a bag write). A KeyboardInterrupt raised there can leave a half-written
chunk or, in C code that does not expect it, crash (the old homemade DDS backend's take did: exit -11 in
CI). rclpy's own handlers are off (dcm_walking.ros.init); ours set a flag that ok() reports and
spin() sees within 0.1 s.
"""
import os
import signal
import subprocess
import sys
import time

import pytest

from helpers_ros import subprocess_env

from dcm_walking import ros



def test_stop_request_makes_spin_return_and_holds_until_shutdown():
    prev = {s: signal.getsignal(s) for s in (signal.SIGTERM, signal.SIGINT)}
    try:
        ros.install_stop_signals()
        ros.request_shutdown()              # before init (a signal during start-up): holds
        ros.init(args=[])
        assert not ros.ok()
        node = ros.Node('stop_probe')       # the context is still valid: the node can be made
        t0 = time.monotonic()
        ros.spin(node)                      # returns at once
        assert time.monotonic() - t0 < 1.0
        ros.shutdown()
        ros.init(args=[])                   # a new context starts clean
        assert ros.ok()
        node = ros.Node('stop_probe2')
        node.create_timer(10.0, lambda: None)
        t0 = time.monotonic()
        os.kill(os.getpid(), signal.SIGTERM)   # our handler: no exception, only the request
        ros.spin(node)                      # idle node (a 10 s timer): returns within a slice
        assert not ros.ok() and time.monotonic() - t0 < 1.0
    finally:
        ros.shutdown()
        for s, h in prev.items():
            signal.signal(s, h)
    assert not ros._state['stop']


BOMBARD = r'''
import os, signal, subprocess, sys, time
from dcm_walking import ros
from sensor_msgs.msg import JointState
ros.install_stop_signals()
ros.init(args=[])
node = ros.Node('bombarded')
pub = node.create_publisher(JointState, '/bombard', 10)
m = JointState(); m.name = ['a'] * 8; m.position = [0.0] * 8
bomb = subprocess.Popen([sys.executable, '-c', 'import os, signal, time\nwhile True:\n'
                         '    os.kill(%d, signal.SIGINT); time.sleep(0.0002)' % os.getpid()])
got = []
sub = node.create_subscription(JointState, '/bombard', got.append, 10)
ex = ros.SingleThreadedExecutor()
ex.add_node(node)
t_end = time.time() + float(sys.argv[1])
try:
    while time.time() < t_end:          # callbacks on, whatever ok() says
        for _ in range(5):
            pub.publish(m)
        for _ in range(5):
            ex.spin_once(timeout_sec=0.01)
finally:
    bomb.kill()
print(len(got), int(ros.ok()))
ros.shutdown()
'''


def test_signals_during_callbacks_do_not_crash():
    p = subprocess.run([sys.executable, '-c', BOMBARD, '3'], env=subprocess_env(ros.pick_domain_id()),
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, (p.returncode, p.stderr[-2000:])
    taken, still_ok = (int(x) for x in p.stdout.split())
    assert taken > 1000 and still_ok == 0


NODE = r'''
import sys, time
from dcm_walking import ros
from dcm_walking.messages.common import run_main
class Slow:
    def __init__(self):
        print('making', flush=True)
        time.sleep(1.5)
        self.node = ros.Node('slow_start')
    def close(self):
        print('closed', flush=True)
sys.exit(run_main(Slow, lambda n: ros.spin(n.node)))
'''


@pytest.mark.parametrize('sig', [signal.SIGTERM, signal.SIGINT])
def test_node_stopped_during_start_up_exits_0_after_close(sig):
    """A stop during make() (models loading) is not a crash: the node finishes making, run()
    returns at once, close() runs, exit code 0."""
    p = subprocess.Popen([sys.executable, '-c', NODE], env=subprocess_env(ros.pick_domain_id()),
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    assert p.stdout.readline().strip() == 'making'
    p.send_signal(sig)
    out, err = p.communicate(timeout=60)
    assert p.returncode == 0, (p.returncode, err[-2000:])
    assert out.split() == ['closed']
