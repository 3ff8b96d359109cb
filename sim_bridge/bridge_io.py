"""sim_bridge's parameters (params/dcm_walking.yaml, section `sim_bridge`) and the conversion of
a simulator state into its messages (the node, sim_bridge/node.py, publishes them)."""
from __future__ import annotations

from dataclasses import dataclass

from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState

from dcm_walking.messages.common import NS, Params, StatusRate, read_posture, set_quat_xyzw, set_stamp, set_vec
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
    startup_timeout: float
    realtime_factor: float
    tf_every: int
    diag_every: int
    status_every: int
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
    StatusRate(rest['status_every'], rest['diag_every'])    # ValueError on a bad value
    if not 0.0 < rest['command_deadline'] < dt_ns / NS:
        raise ValueError('sim_bridge: realtime_command_deadline_s must be in (0, control_period), got %r'
                         % rest['command_deadline'])
    if not (rest['command_latency'] >= 0.0 and rest['command_latency_jitter'] >= 0.0
            and rest['command_latency'] + rest['command_latency_jitter'] < dt_ns / NS):
        raise ValueError('sim_bridge: command_latency_s and command_latency_jitter_s must be >= 0 with a sum '
                         'below control_period, got %r and %r'
                         % (rest['command_latency'], rest['command_latency_jitter']))
    return BridgeConfig(dt_ns=dt_ns, lockstep=lockstep, mode=mode, sim=sim, **rest)


def state_messages(st, t_ns: int):
    """(Clock, JointState, {'l', 'r': WrenchStamped}, Imu, Odometry) of a SimState at t_ns."""
    clk = Clock()
    set_stamp(clk.clock, t_ns)
    js = JointState()
    set_stamp(js.header.stamp, t_ns)
    js.name = list(st.joint_names)
    js.position = st.joint_positions.tolist()
    js.velocity = st.joint_velocities.tolist()
    js.effort = st.joint_efforts.tolist()
    ft = {}
    for side in 'lr':
        w = ft[side] = WrenchStamped()
        set_stamp(w.header.stamp, t_ns)
        w.header.frame_id = st.ft_frames[side]
        set_vec(w.wrench.force, st.ft_wrench[side][:3])
        set_vec(w.wrench.torque, st.ft_wrench[side][3:])
    imu = Imu()
    set_stamp(imu.header.stamp, t_ns)
    imu.header.frame_id = icub.IMU
    set_quat_xyzw(imu.orientation, st.imu_quat_xyzw)
    set_vec(imu.angular_velocity, st.imu_gyro)
    set_vec(imu.linear_acceleration, st.imu_acc)
    od = Odometry()
    set_stamp(od.header.stamp, t_ns)
    od.header.frame_id = 'odom'
    od.child_frame_id = icub.BASE
    set_vec(od.pose.pose.position, st.base_pose[:3])
    set_quat_xyzw(od.pose.pose.orientation, st.base_pose[3:])
    set_vec(od.twist.twist.linear, st.base_twist_local[:3])
    set_vec(od.twist.twist.angular, st.base_twist_local[3:])
    return clk, js, ft, imu, od
