"""sim_bridge's parameters (params/dcm_walking.yaml, section `sim_bridge`) and the conversion of
a simulator state into its messages' bytes (the node, sim_bridge/node.py, publishes them)."""
from __future__ import annotations

from dataclasses import dataclass

from dcm_walking.messages.cdr_write import (JointStateEncoder, clock_template, imu_template, odometry_template,
                                            wrench_stamped_template)
from dcm_walking.messages.common import NS, Params, StatusRate, read_posture
from dcm_walking.robot import icub

from .model import CONES, GroupGains, ModelConfig
from .sim import SensorConfig, SimConfig


def _gains(P: Params, prefix: str) -> GroupGains:
    return GroupGains(legs=P.float(prefix + '.legs'), torso=P.float(prefix + '.torso'),
                      arms=P.float(prefix + '.arms'), head=P.float(prefix + '.head'))


@dataclass(frozen=True)
class BridgeConfig:
    dt_ns: int
    lockstep: bool
    mode: str
    lockstep_timeout: float
    startup_subscribers: int
    startup_imu_subscribers: int
    startup_diag_subscribers: int
    startup_wrench_subscribers: int
    startup_odom_subscribers: int
    startup_timeout: float
    realtime_factor: float
    tf_every: int
    diag_every: int
    status_every: int
    status: StatusRate           #: when the bridge publishes its /diagnostics status
    max_sim_time: float
    velocity_ff: bool
    command_deadline: float
    command_latency: float
    command_latency_jitter: float
    sim: SimConfig


def read_config(P: Params) -> BridgeConfig:
    """All sim_bridge parameters (params/dcm_walking.yaml, section sim_bridge)."""
    dt_ns = int(round(P.float('control_period') * NS))
    lockstep = P.bool('lockstep')
    mode = P.choice('mode', ('position', 'velocity'))
    rest = dict(lockstep_timeout=P.float('lockstep_timeout_s'),
                startup_subscribers=P.int('startup_wait_subscribers'),
                startup_imu_subscribers=P.int('startup_wait_imu_subscribers'),
                startup_diag_subscribers=P.int('startup_wait_diagnostics_subscribers'),
                startup_wrench_subscribers=P.int('startup_wait_wrench_subscribers'),
                startup_odom_subscribers=P.int('startup_wait_odom_subscribers'),
                startup_timeout=P.float('startup_timeout_s'),
                realtime_factor=P.float('realtime_factor'), tf_every=P.int('tf_every_ticks'),
                diag_every=P.int('diagnostics_every_ticks'),
                status_every=P.int('status_every_ticks'), max_sim_time=P.float('max_sim_time'),
                velocity_ff=P.bool('position_velocity_feedforward'),
                command_deadline=P.float('realtime_command_deadline_s'),
                command_latency=P.float('command_latency_s'),
                command_latency_jitter=P.float('command_latency_jitter_s'))
    model_cfg = ModelConfig(
        robot_name=P.str('robot_name'), timestep=P.float('physics_timestep'),
        integrator=P.str('integrator'), actuation=mode,
        position_kp=_gains(P, 'position_kp'), position_kv=_gains(P, 'position_kv'),
        velocity_kv=_gains(P, 'velocity_kv'), armature=P.float('armature'),
        damping=P.float('damping'), frictionloss=P.float('frictionloss'),
        contact_friction=tuple(P.floats('contact_friction')),
        contact_solref=tuple(P.floats('contact_solref')), foot_condim=P.int('foot_condim'),
        friction_cone=P.choice('friction_cone', tuple(CONES)),
        impratio=P.float('impratio'),
        foot_box_size=tuple(P.floats('foot_box_size')), foot_box_x_min=icub.FOOT_X_MIN,
        body_floor_collision=P.bool('body_floor_collision'), cache_dir=P.str('cache_dir'))
    sensors = SensorConfig(
        profile=P.choice('sensors', ('ideal', 'realistic')), seed=P.int('seed'),
        delay_ticks=P.int('noise.delay_ticks'),
        ft_force_noise=P.float('noise.ft_force'), ft_torque_noise=P.float('noise.ft_torque'),
        ft_force_bias=P.float('noise.ft_force_bias'),
        ft_torque_bias=P.float('noise.ft_torque_bias'),
        ft_bias_time_constant=P.float('noise.ft_bias_time_constant'),
        encoder_resolution=P.float('noise.encoder_resolution'),
        gyro_noise=P.float('noise.gyro'), acc_noise=P.float('noise.acc'),
        orientation_noise=P.float('noise.orientation'))
    sim = SimConfig(model=model_cfg, sensors=sensors, posture=read_posture(P),
                    fall_base_height=P.float('fall_base_height'))
    P.done()
    if dt_ns % int(round(model_cfg.timestep * NS)):
        raise ValueError('sim_bridge: control_period must be a multiple of physics_timestep')
    rest['status'] = StatusRate(rest['status_every'], rest['diag_every'])    # ValueError on a bad value
    if not 0.0 < rest['command_deadline'] < dt_ns / NS:
        raise ValueError('sim_bridge: realtime_command_deadline_s must be in (0, control_period), got %r'
                         % rest['command_deadline'])
    if not (rest['command_latency'] >= 0.0 and rest['command_latency_jitter'] >= 0.0
            and rest['command_latency'] + rest['command_latency_jitter'] < dt_ns / NS):
        raise ValueError('sim_bridge: command_latency_s and command_latency_jitter_s must be >= 0 with a sum '
                         'below control_period, got %r and %r'
                         % (rest['command_latency'], rest['command_latency_jitter']))
    return BridgeConfig(dt_ns=dt_ns, lockstep=lockstep, mode=mode, sim=sim, **rest)


class StateEncoder:
    """The state messages of a SimState at t_ns as CDR bytes, written without rclpy's message
    objects (dcm_walking/messages/cdr_write.py; 0.2-0.3 ms of CPU per tick less for the bridge):
    (Clock, JointState, {'l', 'r': WrenchStamped}, Imu, Odometry). The layouts are made from the
    first state's joint names and sensor frames, and again if they change."""

    def __init__(self):
        self._key = None

    def _layouts(self, st):
        key = (tuple(st.joint_names), st.ft_frames['l'], st.ft_frames['r'])
        if key != self._key:
            self._key = key
            self._clock = clock_template()
            self._js = JointStateEncoder(key[0])
            self._ft = {side: wrench_stamped_template(st.ft_frames[side]) for side in 'lr'}
            self._imu = imu_template(icub.IMU)
            self._odom = odometry_template('odom', icub.BASE)

    def encode(self, st, t_ns: int):
        self._layouts(st)
        ft = {side: self._ft[side].encode(t_ns, st.ft_wrench[side]) for side in 'lr'}
        pose, twist = st.base_pose, st.base_twist_local
        return (self._clock.encode(t_ns),
                self._js.encode(t_ns, st.joint_positions, st.joint_velocities, st.joint_efforts),
                ft,
                self._imu.encode(t_ns, st.imu_quat_xyzw, None, st.imu_gyro, None, st.imu_acc),
                self._odom.encode(t_ns, pose[:3], pose[3:], None, twist[:3], twist[3:]))
