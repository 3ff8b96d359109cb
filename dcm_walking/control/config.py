"""The control layer's configuration read from a parameter section (params/dcm_walking.yaml,
section `dcm_controller`): one mapping from parameter names to PipelineConfig, used by the
dcm_controller node (its ROS parameters) and by control/presets.py (the YAML files directly).

`P` is any reader of one node's parameters with typed getters, `float`, `floats`, `int`, `bool`
and `choice(name, options)`, that raise when a parameter is missing or of the wrong type (no
defaults): messages/common.Params (ROS parameters) or presets.YamlSection. ROS-free.
"""
from __future__ import annotations

from dcm_walking.control.dcm_instantaneous import DcmInstantaneousConfig
from dcm_walking.control.dcm_mpc import DcmMpcConfig
from dcm_walking.control.lipm import lipm_omega
from dcm_walking.control.pipeline import PipelineConfig
from dcm_walking.control.zmp_com import ZmpComConfig
from dcm_walking.estimation.com_filter import LipmComFilterConfig
from dcm_walking.estimation.legged_odometry import LeggedOdometryConfig
from dcm_walking.estimation.tilt_dcm import TiltDcmConfig
from dcm_walking.estimation.state_estimator import StateEstimatorConfig
from dcm_walking.estimation.zmp import ZmpEstimatorConfig


def pair_value(name, v) -> tuple:
    """(x, y) gains from a list of two numbers; ValueError naming `name` otherwise."""
    if len(v) != 2:
        raise ValueError('%s must have 2 values (x, y), got %d' % (name, len(v)))
    return tuple(float(x) for x in v)


def _pair(P, name):
    return pair_value(name, P.floats(name))


def _com_filter(P, common):
    """LipmComFilterConfig from `estimation.com_filter.*`, or None when it is off."""
    enabled = P.bool('estimation.com_filter.enabled')
    cfg = LipmComFilterConfig(dt=common['dt'],
                              omega=lipm_omega(common['com_height'], common['gravity']),
                              acc_noise=P.float('estimation.com_filter.acc_noise'),
                              pos_noise=P.float('estimation.com_filter.pos_noise'),
                              vel_noise=P.float('estimation.com_filter.vel_noise'))
    return cfg if enabled else None


def pipeline_config(P, lockstep: bool) -> PipelineConfig:
    """PipelineConfig (DCM law eq. (7) or (9)-(12), ZMP-CoM eq. (13), estimation) from the
    parameters of section `dcm_controller`. lockstep: the MPC gets no wall-clock time limit
    (time_limit 0, max_iter only), so lockstep runs stay deterministic."""
    dt = P.float('control_period')
    h = P.float('com_height')
    g = P.float('gravity')
    common = dict(dt=dt, com_height=h, gravity=g)
    mpc_time_limit = P.float('mpc.time_limit')
    inst = DcmInstantaneousConfig(kp=_pair(P, 'instantaneous.kp'), ki=_pair(P, 'instantaneous.ki'),
                                  integral_limit=_pair(P, 'instantaneous.integral_limit'),
                                  saturate_zmp=P.bool('instantaneous.saturate_zmp'), **common)
    mpc = DcmMpcConfig(horizon=P.float('mpc.horizon'), knot_dt=P.float('mpc.knot_dt'),
                       q=_pair(P, 'mpc.q'), r=_pair(P, 'mpc.r'), q_terminal=_pair(P, 'mpc.q_terminal'),
                       max_polygon_edges=P.int('mpc.max_polygon_edges'), max_iter=P.int('mpc.max_iter'),
                       check_termination=P.int('mpc.check_termination'),
                       # lockstep runs must not depend on the wall clock: only max_iter limits OSQP
                       time_limit=0.0 if lockstep else mpc_time_limit,
                       eps_abs=P.float('mpc.eps_abs'),
                       eps_rel=P.float('mpc.eps_rel'), polishing=P.bool('mpc.polishing'),
                       warm_starting=P.bool('mpc.warm_starting'),
                       accept_inaccurate=P.bool('mpc.accept_inaccurate'),
                       slack_weight=P.float('mpc.slack_weight'),
                       slack_linear_weight=P.float('mpc.slack_linear_weight'), **common)
    zc = ZmpComConfig(walking_k_zmp=_pair(P, 'zmp_com.walking_k_zmp'),
                      walking_k_com=_pair(P, 'zmp_com.walking_k_com'),
                      standing_k_zmp=_pair(P, 'zmp_com.standing_k_zmp'),
                      standing_k_com=_pair(P, 'zmp_com.standing_k_com'),
                      gain_transition_duration=P.float('zmp_com.gain_transition_duration'),
                      slow_walking_k_zmp=_pair(P, 'zmp_com.slow_walking_k_zmp'),
                      k_zmp_speed_range=_pair(P, 'zmp_com.k_zmp_speed_range'),
                      k_zmp_speed_window=P.float('zmp_com.k_zmp_speed_window'),
                      k_zmp_rate_limits=_pair(P, 'zmp_com.k_zmp_rate_limits'), **common)
    est = StateEstimatorConfig(
        odometry=LeggedOdometryConfig(
            base_source=P.choice('estimation.base_source', ('legged_odometry', 'ground_truth')),
            stance_source=P.choice('estimation.stance_source', ('force', 'schedule')),
            stance_switch_hysteresis=P.float('estimation.stance_switch_hysteresis'),
            use_imu_roll_pitch=P.bool('estimation.use_imu_roll_pitch'),
            use_imu_gyro=P.bool('estimation.use_imu_gyro'),
            flat_ground_reprojection=P.bool('estimation.flat_ground_reprojection')),
        zmp=ZmpEstimatorConfig(gravity=g,
                               contact_force_threshold=P.float('estimation.contact_force_threshold'),
                               support_margin=P.float('estimation.zmp_support_margin'),
                               frozen_ticks=P.int('estimation.frozen_ticks'),
                               compensate_foot_mass=P.bool('estimation.compensate_foot_mass')),
        filter_joint_velocities=P.bool('estimation.filter_joint_velocities'),
        joint_velocity_cutoff_hz=P.float('estimation.joint_velocity_cutoff_hz'),
        com_filter=_com_filter(P, common),
        tilt_dcm=TiltDcmConfig(enabled=P.bool('estimation.step_dcm_tilt.enabled'),
                               dead_zone=P.float('estimation.step_dcm_tilt.dead_zone'),
                               rate_time_constant=P.float('estimation.step_dcm_tilt.rate_time_constant'),
                               min_stance_share=P.float('estimation.step_dcm_tilt.min_stance_share'),
                               dt=dt, omega=lipm_omega(h, g)), **common)
    return PipelineConfig(dcm_controller=P.choice('controller', ('instantaneous', 'predictive')),
                           instantaneous=inst, mpc=mpc, zmp_com=zc, estimator=est,
                           com_reference_source=P.choice('com_reference_source',
                                                         ('planner', 'stable_dcm_model')),
                           support_margin=P.float('support_margin'),
                           reference_timeout=P.float('reference_timeout'),
                           walking_dcm_velocity_threshold=P.float('walking_dcm_velocity_threshold'),
                           feedback_frame=P.choice('feedback_frame', ('odometry', 'plan_stance_foot')),
                           **common)

