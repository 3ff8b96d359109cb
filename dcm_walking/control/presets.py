"""Paper presets (Humanoids 2018, walking-controllers branch Humanoids2018; docs/design.md, Paper presets) as
ready-made configs, for tests, the benchmark and as the suggested params YAML values.
Nodes should build their configs from ROS parameters, not from here.
"""
from __future__ import annotations

import dataclasses

from dcm_walking.control.dcm_instantaneous import DcmInstantaneousConfig
from dcm_walking.control.dcm_mpc import DcmMpcConfig
from dcm_walking.control.pipeline import PipelineConfig
from dcm_walking.control.zmp_com import ZmpComConfig
from dcm_walking.estimation.legged_odometry import LeggedOdometryConfig
from dcm_walking.estimation.state_estimator import StateEstimatorConfig
from dcm_walking.estimation.zmp import ZmpEstimatorConfig

DT = 0.01            #: 100 Hz
COM_HEIGHT = 0.53
GRAVITY = 9.81


def instantaneous(**overrides) -> DcmInstantaneousConfig:
    d = dict(dt=DT, com_height=COM_HEIGHT, gravity=GRAVITY, kp=(1.1, 1.1), ki=(0.042, 0.042),
             integral_limit=(0.1, 0.1), saturate_zmp=False)
    d.update(overrides)
    return DcmInstantaneousConfig(**d)


def mpc(**overrides) -> DcmMpcConfig:
    d = dict(dt=DT, com_height=COM_HEIGHT, gravity=GRAVITY, horizon=2.0, knot_dt=0.05,
             q=(10.0, 10.0), r=(0.02, 0.02), q_terminal=(100.0, 100.0), max_polygon_edges=8,
             max_iter=4000, time_limit=0.005, eps_abs=1e-5, eps_rel=1e-5, polishing=True,
             warm_starting=True, accept_inaccurate=False, slack_weight=1e3,
             slack_linear_weight=10.0)
    d.update(overrides)
    return DcmMpcConfig(**d)


def zmp_com(**overrides) -> ZmpComConfig:
    d = dict(dt=DT, com_height=COM_HEIGHT, gravity=GRAVITY, walking_k_zmp=(1.0, 1.0),
             walking_k_com=(5.0, 5.0), standing_k_zmp=(0.5, 0.5), standing_k_com=(4.5, 4.5),
             gain_transition_duration=1.0, slow_walking_k_zmp=(1.0, 1.0),
             k_zmp_speed_range=(0.22, 0.28), k_zmp_speed_window=2.0,
             k_zmp_rate_limits=(50.0, 0.25))
    d.update(overrides)
    return ZmpComConfig(**d)


def estimator(**overrides) -> StateEstimatorConfig:
    d = dict(dt=DT, com_height=COM_HEIGHT, gravity=GRAVITY,
             odometry=LeggedOdometryConfig(base_source='legged_odometry', stance_source='force',
                                           stance_switch_hysteresis=20.0,
                                           use_imu_roll_pitch=False,
                                           flat_ground_reprojection=True),
             zmp=ZmpEstimatorConfig(gravity=GRAVITY, contact_force_threshold=20.0,
                                    support_margin=0.01, frozen_ticks=50,
                                    compensate_foot_mass=True),
             filter_joint_velocities=False, joint_velocity_cutoff_hz=10.0)
    d.update(overrides)
    return StateEstimatorConfig(**d)


def pipeline(**overrides) -> PipelineConfig:
    d = dict(dt=DT, com_height=COM_HEIGHT, gravity=GRAVITY, dcm_controller='instantaneous',
             instantaneous=instantaneous(), mpc=mpc(), zmp_com=zmp_com(),
             estimator=estimator(), com_reference_source='planner', feedback_frame='odometry', support_margin=0.01,
             reference_timeout=0.1, walking_dcm_velocity_threshold=0.001)
    d.update(overrides)
    return PipelineConfig(**d)


replace = dataclasses.replace
