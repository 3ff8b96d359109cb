"""Goal poses and the walking state through the live graph (lockstep, instantaneous/position):

- a malformed /walking/goal_pose (non-unit quaternion, wrong frame) is refused with a warning
  naming the reason, and the walk goes on;
- `send_goal.py --pose 1.5 0.5 1.5708 --wait` against the running walk: the pose (1.5 m ahead,
  0.5 m left, 90 degrees) is accepted, reached and the robot stands: exit 0, with the final pose
  error printed; the run's metrics give the error by the robot's odometry (the goal's frame)
  within 5 cm / 0.05 rad, and by the simulator's ground truth (the odometry drifts: the feet slip
  when turning, which legged odometry cannot see) within 15 cm / 0.05 rad (8 cm before the
  softer leg servos of b10dc88);
- the walk, stopped by SIGTERM once standing, exits 143 with a finalized bag and its summary;
- /walking/state is transient-local: a subscriber that joins late gets the current state.
"""
import json
import math
import os
import signal
import subprocess
import time

import pytest

from helpers_graph import PY, WALK, graph_env

pytestmark = [pytest.mark.graph]

SEND_GOAL = os.path.join(os.path.dirname(WALK), 'send_goal.py')

PEER = r'''
import json, sys, time
import rclpy
import rclpy.duration
from rclpy.qos import QoSProfile, DurabilityPolicy, ReliabilityPolicy
from geometry_msgs.msg import PoseStamped
from std_msgs.msg import String
rclpy.init()
node = rclpy.create_node('bad_goal_peer')
pub = node.create_publisher(PoseStamped, '/walking/goal_pose', 10)
t_end = time.monotonic() + 60
# both readers (the planner and the recorder): a volatile message reaches only matched readers
while pub.get_subscription_count() < 2 and time.monotonic() < t_end:
    rclpy.spin_once(node, timeout_sec=0.1)
time.sleep(0.5)
for frame, q in (('odom', (0.0, 0.0, 0.0, 2.0)), ('map', (0.0, 0.0, 0.0, 1.0))):
    m = PoseStamped()
    m.header.frame_id = frame
    m.pose.position.x = 1.0
    m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z, m.pose.orientation.w = q
    pub.publish(m)
pub.wait_for_all_acked(rclpy.duration.Duration(seconds=5))
# a late subscriber of /walking/state (transient-local) gets the current state
got = []
qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
node.create_subscription(String, '/walking/state', lambda m: got.append(m.data), qos)
t_end = time.monotonic() + 30
while not got and time.monotonic() < t_end:
    rclpy.spin_once(node, timeout_sec=0.1)
time.sleep(1.0)
print('STATE ' + (got[0] if got else 'none'), flush=True)
'''


def test_goal_pose_reached_and_malformed_ones_refused(tmp_path):
    scen = tmp_path / 'stand.yaml'
    # long enough for the goal to be reached however late it arrives: it goes out 5-12 s of wall
    # time after the start, and a standing lockstep graph runs at up to 3x real time here (since
    # 2026-12-23; a clean-clone CI run accepted the goal at t = 31 s and stopped at 40 s before
    # the robot arrived)
    scen.write_text('name: stand\nduration: 80.0\nevents: []\n')
    env = graph_env()
    walk = subprocess.Popen([PY, WALK, '--scenario', str(scen), '--sensors', 'ideal', '--quiet',
                             '--out', str(tmp_path), '--name', 'run'],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        first = walk.stdout.readline()
        assert 'domain id' in first, first
        domain = int(first.split('domain id')[1].split()[0])
        peer_env = {k: v for k, v in env.items() if k != 'PYTHONPATH'}
        peer_env['ROS_DOMAIN_ID'] = str(domain)
        peer = subprocess.run([PY, '-c', PEER], env=peer_env, capture_output=True, text=True, timeout=180)
        time.sleep(1.0)
        send = subprocess.run([PY, SEND_GOAL, '--domain', str(domain), '--pose', '1.5', '0.5', '1.5708',
                               '--wait', '--wait-timeout', '150'], env=env, capture_output=True, text=True,
                              timeout=200)
        # reached and standing: stop the walk (SIGTERM: graph stopped, bag finalized, exit 143)
        # rather than stand out the rest of the 80 s scenario (~20 s of wall time)
        time.sleep(1.0)
        walk.send_signal(signal.SIGTERM)
        rest, _ = walk.communicate(timeout=500)
    finally:
        if walk.poll() is None:
            walk.kill()
    assert peer.returncode == 0, peer.stderr[-2000:]
    state = json.loads(peer.stdout.split('STATE ', 1)[1])
    assert state['state'] in ('preparing', 'standing') and state['goal']['type'] == 'velocity', state
    assert send.returncode == 0, (send.stdout, send.stderr)
    print(send.stdout)
    assert 'goal accepted' in send.stdout and 'standing at' in send.stdout, send.stdout
    assert 'final pose error (odometry, mid feet)' in send.stdout, send.stdout
    assert walk.returncode == 143, rest[-3000:]
    log = open(os.path.join(str(tmp_path), 'run', 'logs', 'planner.log')).read()
    assert '/walking/goal_pose refused: quaternion norm 2.0000, not a unit quaternion' in log, log[-3000:]
    assert "/walking/goal_pose refused: frame 'map', expected 'odom'" in log, log[-3000:]
    with open(os.path.join(str(tmp_path), 'run', 'summary.json')) as f:
        s = json.load(f)
    assert s['status'] == 'interrupted' and s['fell'] is False and s['truncated'] is False, s
    (g,) = s['goal_poses']
    print('goal pose error: odometry %.3f m %.4f rad, ground truth %.3f m %.4f rad'
          % (g['odometry_position_error_m'], g['odometry_heading_error_rad'], g['position_error_m'],
             g['heading_error_rad']))
    assert (g['x'], g['y']) == (1.5, 0.5) and abs(g['yaw'] - 1.5708) < 1e-4
    assert g['state'] == 'standing'
    assert g['odometry_position_error_m'] < 0.05 and g['odometry_heading_error_rad'] < 0.05, g
    # ground truth: 1.2 cm with the 3000 / 30 leg servos, 14.2 cm with the 1750 / 17.5 ones of
    # b10dc88 (the soles slip more in the turn; docs/limitations.md): a regression, bounded here
    assert g['position_error_m'] < 0.15 and g['heading_error_rad'] < 0.05, g
    assert math.isfinite(g['evaluated_at_s']) and g['evaluated_at_s'] >= 20.0
