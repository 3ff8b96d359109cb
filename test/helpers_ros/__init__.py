"""Helpers of the test_ros_* tests (not a test module)."""
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TEST_DIR = os.path.join(ROOT, 'test')
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)


def subprocess_env(domain_id: int) -> dict:
    """Environment for a peer process: its own ROS_DOMAIN_ID, discovery on this host, repo
    importable."""
    env = dict(os.environ)
    env['ROS_DOMAIN_ID'] = str(domain_id)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env['PYTHONPATH'] = os.pathsep.join([ROOT, TEST_DIR] + ([env['PYTHONPATH']] if env.get('PYTHONPATH') else []))
    return env
