"""Helpers of the test_ros_* tests (not a test module)."""
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TEST_DIR = os.path.join(ROOT, 'test')
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)


def subprocess_env(domain_id: int) -> dict:
    """Environment for a peer process: its own ROS_DOMAIN_ID, the DDS backend, repo importable."""
    env = dict(os.environ)
    env['ROS_DOMAIN_ID'] = str(domain_id)
    env['DCM_WALKING_BACKEND'] = 'dds'
    env['PYTHONPATH'] = os.pathsep.join([ROOT, TEST_DIR] + ([env['PYTHONPATH']] if env.get('PYTHONPATH') else []))
    env.pop('CYCLONEDDS_URI', None)
    env.pop('DCM_WALKING_DDS_ALLOW_NETWORK', None)
    return env
