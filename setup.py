"""ament_python package for dcm_walking (also installs with pip into a plain venv)."""
from glob import glob

from setuptools import find_packages, setup

package_name = 'dcm_walking'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(include=['dcm_walking', 'dcm_walking.*', 'sim_bridge', 'sim_bridge.*']),
    package_data={'dcm_walking.ros': ['fastdds_graph.xml', 'fastdds_tools.xml']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/params', glob('params/*.yaml')),
        ('share/' + package_name + '/params/variants', glob('params/variants/*.yaml')),
        ('share/' + package_name + '/msgs_spec', glob('msgs_spec/*')),
        ('share/' + package_name + '/scenarios', glob('scripts/scenarios/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='dcm_walking developers',
    maintainer_email='dcm-walking@example.org',
    description='DCM-based walking architectures for humanoid robots (Romualdi et al. 2018)',
    license='BSD-3-Clause',
    python_requires='>=3.10',
    entry_points={
        'console_scripts': [
            'sim_bridge = sim_bridge.node:main',
            'planner = dcm_walking.nodes.planner:main',
            'dcm_controller = dcm_walking.nodes.dcm_controller:main',
            'wbc = dcm_walking.nodes.wbc:main',
            'recorder = dcm_walking.nodes.recorder:main',
            'walk = dcm_walking.tools.walk:main',
            'send_goal = dcm_walking.tools.send_goal:main',
        ],
    },
)
