# dcm_walking parameters (ROS 2 parameter file: node_name: {ros__parameters: {...}}).
# Every parameter a node declares must be set here (or by -p); unknown keys and wrong types stop
# the start with an error naming file, node and key. Values shared by several nodes (control
# period, mode, posture) are repeated in each section; test/test_params.py checks they agree.
# The architecture variants (params/variants/*.yaml) override the controller / mode specific
# values; see params/README.md for every key with units and reasons.

sim_bridge:
  ros__parameters:
    use_sim_time: false             # the bridge is the clock
    robot_name: iCubGazeboV2_7      # icub-models robot
    control_period: 0.01            # [s] 100 Hz, as the paper
    lockstep: true                  # true: wait for /joint_command stamped t_k before stepping
    lockstep_timeout_s: 10.0        # [s wall] then hold the last command, count a missed tick
    startup_wait_subscribers: 3     # /joint_states readers to wait for (dcm_controller, wbc, recorder)
    startup_timeout_s: 20.0         # [s wall]
    realtime_factor: 1.0            # real-time mode: sim seconds per wall second
    tf_every_ticks: 2               # publish /tf every N ticks (50 Hz)
    diagnostics_every_ticks: 50     # full timing statistics every N ticks (0.5 s)
    max_sim_time: 0.0               # [s] stop stepping after this (0 = no limit; walk.py ends runs)
    mode: position                  # position | velocity actuators (must match wbc.mode)
    physics_timestep: 0.002         # [s] MuJoCo step (DESIGN §6: 2 ms implicitfast stands)
    integrator: implicitfast
    position_kp: {legs: 1000.0, torso: 100.0, arms: 100.0, head: 100.0}   # [N m/rad] stiff joint position control
    position_kv: {legs: 20.0, torso: 5.0, arms: 5.0, head: 5.0}           # [N m s/rad]
    velocity_kv: {legs: 50.0, torso: 50.0, arms: 20.0, head: 20.0}        # [N m s/rad] velocity actuators
    armature: 0.02                  # [kg m^2] reflected rotor inertia
    damping: 0.0                    # [N m s/rad]
    frictionloss: 0.0               # [N m]
    contact_friction: [1.0, 0.005, 0.0001]   # sliding, torsional, rolling
    foot_box_size: [0.19, 0.09, 0.01]        # [m] iCub sole 19 x 9 cm (paper Sec. IV)
    body_floor_collision: true      # link meshes touch the floor (fall detection)
    cache_dir: ''                   # compiled model cache; '' = ~/.cache/dcm_walking
    fall_base_height: 0.35          # [m] root_link below this = fallen
    sensors: realistic              # ideal | realistic
    seed: 0                         # noise seed (realistic profile)
    noise:
      delay_ticks: 0                # 0 or 1 control tick of sensor delay
      ft_force: 0.25                # [N] white noise sigma (iCub F/T effective resolution)
      ft_torque: 0.005              # [N m]
      ft_force_bias: 1.0            # [N] stationary sigma of the drifting bias
      ft_torque_bias: 0.02          # [N m]
      ft_bias_time_constant: 60.0   # [s]
      encoder_resolution: 0.0015339807878856412   # [rad] 2 pi / 4096 (12-bit AEA encoders)
      gyro: 0.005                   # [rad/s]
      acc: 0.02                     # [m/s^2]
      orientation: 0.003490658503988659          # [rad] 0.2 deg
    posture:
      com_height: 0.51              # [m] initial / walking CoM height
      foot_width: 0.14              # [m] distance between the sole frames
      com_x_offset: 0.0             # [m] CoM ahead of the sole midpoint
      torso_pitch: 0.0              # [rad]
      seed_joints: [l_hip_pitch, r_hip_pitch, l_knee, r_knee, l_ankle_pitch, r_ankle_pitch, l_shoulder_pitch, r_shoulder_pitch, l_shoulder_roll, r_shoulder_roll, l_elbow, r_elbow]
      seed_values: [0.54, 0.54, -1.04, -1.04, -0.5, -0.5, -0.16, -0.16, 0.35, 0.35, 0.5, 0.5]

recorder:
  ros__parameters:
    use_sim_time: true
    bag_path: bag                   # set by walk.py to <run>/bag
    topics: ['*']                   # '*' = every topic of msgs_spec/contract.yaml
    flush_period_s: 1.0             # [s] at most this much is lost on a SIGKILL
    compression: zstd               # zstd | none (per chunk)
