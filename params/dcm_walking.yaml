# dcm_walking parameters (ROS 2 parameter file: node_name: {ros__parameters: {...}}).
# Every parameter a node declares must be set here (or by -p); unknown keys and wrong types stop
# the start with an error naming file, node and key. Values shared by several nodes (control
# period, mode, posture, ...) are set once, in the /** section (rcl's wildcard: every node).
# The architecture variants (params/variants/*.yaml) override the controller / mode specific
# values; see params/README.md for every key with units and reasons.

/**:
  ros__parameters:
    # Shared by every node that declares them: set once here (walk.py refuses a node section, in any
    # params file, that sets one of these again).
    use_sim_time: false             # no node reads its ROS clock (every time is a message stamp; the bridge
                                    # is the clock): true would only add a /clock reader per node (~0.5 ms
                                    # of CPU per node and tick)
    robot_name: iCubGazeboV2_7      # icub-models robot (bridge model, IK model, IMU mounting, /tf links)
    control_period: 0.01            # [s] 100 Hz, as the paper
    lockstep: true                  # true: the bridge waits for /joint_command stamped t_k before stepping, and the
                                    # controllers for the references and inputs of t_k (walk.py sets it: --realtime)
    mode: position                  # position | velocity actuators (paper Sec. III-C.1): bridge and wbc
    reference_period: 0.5           # [s] the planner sends a reference (or 'unchanged') every this; the consumers
                                    # wait for it. Divides planner.replan_period; below it only with step adjustment
                                    # (params/step_adjustment.yaml: 0.1)
    startup_wait_diagnostics_subscribers: 0  # /diagnostics readers (the recorder) each node's writer waits for
                                    # before its first status (sim_bridge: in its start barrier), so that tick 0's
                                    # status is in the bag: a reader that matched a writer does not mean the writer
                                    # matched the reader. walk.py sets it from the contract (1, the recorder); 0: no
                                    # wait, for a node started by hand without a recorder (with 1 its first tick
                                    # would block startup_timeout_s)
    prepare_duration: 0.5           # [s] min-jerk move to the walking posture before walking (wbc); /walking/state
                                    # is 'preparing' before this (planner)
    posture:                        # standing posture: the bridge's initial state, the wbc's walking posture,
                                    # the planner's initial stance
      # Gait design for reach (measured, see docs/results.md 'What limits the speed'): iCub's ankle pitch stops at
      # -0.611 rad; at 0.51 m with the CoM over mid-foot the stance shin already sits at -0.51 and the
      # trailing ankle hits the stop once the CoM is 6 cm ahead of it (falls from 0.22 m/s). CoM 1 cm
      # higher, over the ankle, with the chest pitched 0.3 rad forward, stands at -0.26 and leaves
      # 0.056 rad of ankle and 0.32 rad of knee at 0.5 m/s (short fast steps, planner below).
      com_height: 0.52              # [m] initial / walking CoM height
      foot_width: 0.14              # [m] distance between the sole frames
      com_x_offset: 0.0             # [m] CoM ahead of the sole midpoint: over the ankles (= plan.dcm.zmp_offset_x)
      torso_pitch: 0.3              # [rad] chest forward lean (= plan.swing.torso_pitch)
      seed_joints: [l_hip_pitch, r_hip_pitch, l_knee, r_knee, l_ankle_pitch, r_ankle_pitch, l_shoulder_pitch, r_shoulder_pitch, l_shoulder_roll, r_shoulder_roll, l_elbow, r_elbow]
      seed_values: [0.54, 0.54, -1.04, -1.04, -0.5, -0.5, -0.16, -0.16, 0.35, 0.35, 0.5, 0.5]

sim_bridge:
  ros__parameters:
    lockstep_timeout_s: 10.0        # [s wall] then hold the last command, count a missed tick
    startup_wait_subscribers: 4     # /joint_states readers to wait for (planner, dcm_controller, wbc, recorder;
                                    # walk.py sets it from the contract, + 1 for its monitor)
    startup_wait_imu_subscribers: 2 # /imu/data readers to wait for (planner with the heading hold, recorder; walk.py
                                    # sets it from the nodes' parameters)
    startup_wait_wrench_subscribers: 2  # readers of each /ft/*/wrench to wait for (dcm_controller, recorder; walk.py
                                    # sets it from the nodes' parameters). The dcm_controller's tick needs both
                                    # wrenches of its stamp: one lost at tick 0 held the lockstep run for
                                    # startup_timeout_s (1 run in 20, two runs at once on 2 cores)
    startup_wait_odom_subscribers: 1  # /ground_truth/odom readers to wait for (recorder, dcm_controller with
                                    # base_source ground_truth; walk.py sets it from the nodes' parameters)
    startup_timeout_s: 60.0         # [s wall] for the graph to match and for the first /joint_command (tick 0;
                                    # 5 processes importing pinocchio on 2 loaded cores can take 20 s)
    realtime_factor: 1.0            # real-time mode: sim seconds per wall second
    realtime_command_deadline_s: 0.008  # [s wall] real-time mode: the command for t_k acts from the physics step
                                    # it arrives in (a servo takes a command when it comes), up to this long after
                                    # t_k; later it waits for the next tick (a late command). The rest of the period
                                    # is the bridge's: its remaining physics steps and the next state
    command_latency_s: 0.0          # [s] every command acts this much later than it would (lockstep: after t_k;
                                    # real time: after its arrival), rounded up to the physics step: a loop delay
                                    # finer than noise.delay_ticks, for delay-tolerance tests (0: none)
    command_latency_jitter_s: 0.0   # [s] plus a uniform random latency in [0, this) per tick, drawn from `seed`
                                    # (lockstep stays reproducible): the jitter of a real control path (0: none)
    tf_every_ticks: 2               # publish /tf every N ticks (50 Hz)
    diagnostics_every_ticks: 50     # full timing statistics every N ticks (0.5 s)
    status_every_ticks: 10          # /diagnostics status every N ticks (10 Hz), and at once on the tick its state,
                                    # level or a counter changes (a fall, a missed tick): every tick cost the graph
                                    # 0.6-0.8 ms of CPU per tick (docs/performance.md)
    max_sim_time: 0.0               # [s] stop stepping after this (0 = no limit; walk.py ends runs)
    position_velocity_feedforward: true   # position mode: /joint_command.velocity is the PD's velocity reference
    physics_timestep: 0.002         # [s] MuJoCo step (docs/design.md, MuJoCo iCub model facts: 2 ms implicitfast stands)
    integrator: implicitfast
    # Joint position servos of the simulated robot. Measured: legs at 1000 lag 10-20 mrad in swing and
    # the stance ankle yields; the torso at 100 sags under the upper-body weight and swings the CoM.
    # Legs 3000 / 30 (before 2026-12-24) held the position rows of Table I to 0.45 m/s: the stiff legs
    # pass each impact on, the stance sole rocks onto its edge and the MPC asks for slack (91 slack
    # ticks at 0.5 m/s). At 1500 / 15 both position rows walked 0.5 m/s on seeds 0 1 2 with no slack
    # tick, but instantaneous/position fell in goal timeline 0 (slow backward steps after a turn);
    # 1750 / 17.5 walks that timeline (docs/results.md, 2026-12-24). Velocity mode does not use these.
    position_kp: {legs: 1750.0, torso: 2000.0, arms: 300.0, head: 100.0}  # [N m/rad]
    position_kv: {legs: 17.5, torso: 20.0, arms: 5.0, head: 5.0}          # [N m s/rad]
    velocity_kv: {legs: 50.0, torso: 50.0, arms: 20.0, head: 20.0}        # [N m s/rad] velocity actuators
    armature: 0.02                  # [kg m^2] reflected rotor inertia
    damping: 0.0                    # [N m s/rad]
    frictionloss: 0.0               # [N m]
    contact_friction: [1.0, 0.005, 0.0001]   # sliding, torsional, rolling
    contact_solref: [0.005, 1.0]    # foot-floor contact time constant [s] and damping ratio (MuJoCo's 0.02
                                    # default lets the soles sink 3-5 mm and rock: measured ZMP jitters)
    foot_condim: 4                  # 3 sliding friction; 4 adds torsional friction (without it the stance
                                    # foot yaw-slips during single support)
    friction_cone: elliptic         # pyramidal | elliptic. MuJoCo's friction is soft: below the Coulomb limit a loaded
                                    # contact still creeps; with the pyramidal cone (impratio 1) the stance soles turned
                                    # 0.07-0.10 rad in yaw and slid 1 cm back per stance at 0.35 m/s; elliptic +
                                    # impratio 10 (MuJoCo's advice against slip): 0.01 rad. Coulomb limit unchanged
    impratio: 10.0                  # friction-to-normal constraint impedance ratio (>= 1; > 1 needs elliptic)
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

recorder:
  ros__parameters:
    bag_path: bag                   # set by walk.py to <run>/bag
    topics: ['*']                   # '*' = every topic of msgs_spec/contract.yaml
    flush_period_s: 1.0             # [s] at most this much is lost on a SIGKILL
    compression: zstd               # zstd | none (per chunk)
    history_depth: 1000             # reader history per topic (at least the contract's depth): a recorder that
                                    # falls behind on a loaded machine must not lose reliable samples
    poll_period_s: 0.02             # [s] wall time between the batches that empty the readers (no executor: one
                                    # callback per message cost as much CPU as a controller; docs/performance.md)
    tf_period_s: 0.02               # [s] sim time between the /tf messages the recorder writes from the states
    markers:                        # /walking/markers (made and published by the recorder, when recorded)
      period_s: 0.5                 # [s] sim time between MarkerArrays (each ~0.4 ms to build and encode)
      history_s: 5.0                # [s] length of the DCM / ZMP / CoM paths drawn
      sample_period_s: 0.02         # [s] path points this far apart
      line_width: 0.005             # [m]
    startup_wait:                   # before it subscribes /joint_states (which the bridge's start barrier counts),
                                    # the recorder's readers match the contract's writers of these nodes:
                                    # nothing they publish from tick 0 on is lost
      nodes: [sim_bridge, planner, dcm_controller, wbc]
      timeout_s: 60.0               # [s] then it records anyway, with a warning naming the unmatched topics; 0: no wait

planner:
  ros__parameters:
    startup_timeout_s: 60.0         # [s wall] for its first /diagnostics reader (= sim_bridge.startup_timeout_s)
    replan_period: 0.5              # [s] sim time between replans (goals applied, plan extended, heading hold)
    reference_duration: 2.6         # [s] covered by each reference: MPC horizon 2 s + replan period + margin
    diagnostics_every_ticks: 50
    fall_tilt: 0.6                  # [rad] /walking/state turns 'fallen' (latched) when the pelvis tilts more (IMU)
    state_every_ticks: 10           # check the walking state every N ticks (and at every replan); published on change
    goal_ramp:
      # Velocity goals ramped at bounded rates, checked at each replan (planning/planner_tick.py), or
      # applied as steps (false: the paper's behaviour). Without it random goal timelines fell 1-2 s
      # after steps to and from 0.6 m/s; with it they walk (docs/results.md#goal-timelines)
      enabled: true
      max_acceleration: [0.4, 0.1, 0.5]   # [m/s^2, m/s^2, rad/s^2] forward, lateral, yaw rate
      max_deceleration: [0.4, 0.1, 0.5]   # the same while a goal's magnitude decreases. 0.25 forward was tried
                                          # against falls in stops from 0.6 m/s: 5 of 40 velocity-row timelines
                                          # fell instead of 2 (docs/results.md#goal-timelines)
      hold_in_start: true           # no acceleration in the initial double support of a start from standing: the first
                                    # steps at the goal the start began with (false: each replan restarted that double
                                    # support, and a 0.75 m/s start left the ground only at the full goal)
    step_adjustment:
      # DCM step adjustment (planning/step_adjustment.py; beyond the paper): at each reference tick in a
      # swing, the landing (and every later footstep) moves by the DCM error predicted at the end of the
      # step, from /walking/measured. Off: the paper's planner (what Table I measured)
      enabled: false
      deadband: 0.0                 # [m] sideways: smaller DCM errors are left to the DCM law, larger ones are stepped out
                                    # beyond it. 0: every error is stepped out from the first reference tick of a push. With
                                    # 0.06 (until 2026-12-24) a 60 N push left the filtered error under it until the
                                    # swing was too late to move; at the issue's forces 20 of 36 push cells were walked
                                    # out with 0, 12 with 0.015 and 12 with 0.03 (docs/results.md#pushes)
      forward_deadband: 0.06        # [m] the deadband along the stance sole's +x (deadband: lateral). A
                                    # forward push stepped out at once lengthens the next stride beyond what the trailing
                                    # leg lifts through (it scuffs and touches down 0.2-0.3 s early); the DCM law walks out
                                    # more of it on the long sole. Probes at the issue's forces: 22 of 36 cells walked out,
                                    # 20 with 0 (docs/results.md#pushes)
      backward_deadband: 0.0        # [m] ... and along its -x. 0: every backward error is stepped out, also the walk's
                                    # own lag behind the plan after each impact (2-4 cm; see params/step_adjustment.yaml)
      filter_time_constant: 0.05    # [s] low-pass of the DCM error (the measured DCM jumps +-5 cm tick to tick)
      ankle_share: 0.0              # share of the stance sole's room around the planned ZMP left to the DCM law: each
                                    # axis's deadband grows by ankle_share x room x (1 - exp(-omega T)), the error
                                    # that ZMP could still absorb in the T left to the end of the step (0: none)
      min_remaining_swing: 0.1      # [s] the landing is not moved later than this before the impact
      touchdown_force: 0.0          # [N] early touchdown (step timing): a swing foot whose measured normal force is
                                    # above this lands where it is, at once, and the plan goes on from there (every
                                    # later step earlier by the time saved); 0: off, the paper's fixed timing
      touchdown_margin: 0.05        # [s] ... only further than this from the swing's lift-off and its planned impact
      liftoff_force: 30.0           # [N] ... and only once the swing foot has carried at most this (at most
                                    # touchdown_force; swing forces are within +-15 N) ...
      liftoff_time: 0.03            # [s] ... for this long since its lift-off. A foot unloading at the end of a double
                                    # support bounced: under 100 N for 0.04 s, under 10 N for 0.01 s twice, and back
                                    # (predictive/position, forward push, 2026-12-25): an in-place touchdown 0.3 s early
      touchdown_at_measured: false  # true: the landed footprint is the swing sole's measured pose relative to the stance
                                    # sole (joint kinematics) put on the plan's stance footprint; false: the swing
                                    # reference's pose at the reference tick (up to reference_period after the contact,
                                    # so a foot loaded short of its reference is dragged on to it)
      hold_force: 0.0               # [N] late touchdown (step timing): at the last reference tick before a lift-off, a
                                    # foot landed without carrying more than this since its impact holds the double
                                    # support (the other foot stays down; a robot rolled onto its stance sole's edge
                                    # keeps the landing foot above the floor); 0: off
      max_hold: 0.3                 # [s] ... up to this long after the planned impact
      hold_edge: 0.01               # [m] ... and only while the measured ZMP is within this of the stance sole's outer
                                    # edge (at every hold of the lateral push cells: 0.00-0.003; after a backward push
                                    # in a double support the landing foot loads late with the ZMP on the inner edge)
      max_time_cut: 0.0             # [s] step timing (SA-3): when the step limits clip the landing, its impact may come up
                                    # to this much earlier (a shorter step lets the DCM error grow less); 0: the planned timing
      time_cut_cost: 0.05           # [m/s] ... a cut of c only if it leaves at least this x c less DCM error unstepped
      max_forward: 0.25             # [m] landing ahead of the stance sole, at most (plan: max_step_length 0.16)
      max_backward: 0.15            # [m] landing behind the stance sole, at most
      min_width: 0.12               # [m] landing beside the stance sole, at least (= plan.footsteps.min_step_width)
      max_width: 0.30               # [m] ... and at most
    goal_pose:
      max_distance: 20.0            # [m] a /walking/goal_pose farther than this from the robot is refused (unreachable)
    heading:
      # Heading hold from the IMU (planning/heading.py; our addition, the paper's planner is open loop in
      # yaw): the odometry cannot see a stance foot turning on the floor, so the plan turns with it.
      enabled: true                 # false = the paper's planner, open loop in yaw
      gain: 0.5                     # [1/s] yaw-rate correction per rad of heading error; the loop delay (filter,
                                    # replan period, next touch-down) is 1-1.5 s, stable below ~1 /s
      max_correction: 0.15          # [rad/s] (the planner's max_yaw_rate is 0.35)
      max_error: 0.3                # [rad] anti-windup: the heading reference stays this close to the measured one
      filter_time_constant: 0.5     # [s] low-pass of the IMU heading (the pelvis sways in yaw with every step)
    plan:
      horizon: 3.0                  # [s] the plan always covers t + horizon (2 s MPC + one step)
      goal_pose_tolerance: 0.02     # [m] goal-pose mode: the plan stops this close (then turns to the heading)
      goal_pose_speed: 0.25         # [m/s] goal-pose mode: cruise speed (a standing start at the 0.6 m/s
                                    # limit while turning fell after 2 s)
      goal_pose_yaw_rate: 0.3       # [rad/s] goal-pose mode: largest turn rate
      foot: {foot_front: 0.126, foot_back: 0.064, foot_width: 0.09}   # [m] iCub sole in the sole frame
      footsteps:
        # Short fast steps (the paper preset was 0.85 s / 0.20 m): the CoM gets less far ahead of the
        # trailing ankle for the same speed (0.16 m in 0.263 s = 0.6 m/s keeps 0.048 rad of ankle
        # pitch and 0.39 rad of knee, kinematically: scripts/gait_reach.py). Longer steps (0.18 m)
        # fell at 0.45 m/s in position mode; a CoM at 0.53 m (knee nearly straight) within 5 s.
        nominal_step_duration: 0.45 # [s] impact-to-impact
        min_step_duration: 0.206    # with duration_candidates 27 the grid is the 0.32-0.7 s grid of 21 (19 ms
                                    # apart) plus six faster values (0.206-0.301 s): below 0.5 m/s the steps stay
                                    # the same, and up to 0.6 m/s they are the ones of the 0.263 s grid before;
                                    # 0.206 s steps reach 0.777 m/s (instantaneous/velocity walks 0.70 in Table I
                                    # with them, 0.65 with 0.263 s: docs/results.md)
        max_step_duration: 0.7
        double_support_ratio: 0.2   # DS share of each step (0.3 -> 0.2: slower swing in the same step time; at
                                    # 0.3 m/s, 3 seeds each, instantaneous/position 0.265 -> 0.275 m/s mean speed)
        initial_double_support_duration: 0.6
        final_double_support_duration: 0.8
        max_step_length: 0.16       # [m]
        nominal_step_width: 0.14    # [m] = posture.foot_width
        min_step_width: 0.12        # [m] feet never collide (foot 9 cm wide)
        max_step_width: 0.22
        max_yaw_change: 0.31        # [rad]
        first_step_side: auto       # left | right | auto (turn side, else lateral side, else left)
        max_forward_speed: 0.65     # [m/s] goals beyond are saturated (warning). The step bounds above reach
                                    # max_step_length / min_step_duration = 0.777 m/s (what Table I measures:
                                    # params/table1.yaml); 0.65 is the speed predictive/velocity's random goal
                                    # timelines walked (stops and reversals from top speed; 2026-12-24, 688f867;
                                    # Table I 0.70). The other variants set what they walk (params/variants/)
        max_backward_speed: 0.10
        max_lateral_speed: 0.05
        max_yaw_rate: 0.35          # [rad/s]
        duration_candidates: 27     # impact-time grid over [min, max]_step_duration (see min_step_duration)
      dcm:
        com_height: 0.52            # [m] = posture.com_height
        gravity: 9.81
        zmp_offset_x: 0.0           # [m] ZMP reference under the ankle (sole frame; = posture.com_x_offset)
        zmp_offset_y: -0.02         # [m] ZMP reference 2 cm inward of the sole centre (left sole +y, mirrored):
                                    # in single support the measured ZMP sits 4 cm outward of the reference and the
                                    # stance foot rolls on its outer edge; inward ZMP keeps margin (20 s falls -> 5 m walks at 0.2 m/s)
      swing:
        step_height: 0.02           # [m] paper preset
        apex_time_ratio: 0.5
        interpolation: cubic        # cubic (paper) | quintic
        torso_pitch: 0.3            # [rad] = posture.torso_pitch

wbc:
  ros__parameters:
    reference_wait_timeout_s: 5.0   # [s wall] lockstep: proceed without the scheduled reference after this
    diagnostics_every_ticks: 50
    status_every_ticks: 10          # /diagnostics status every N ticks, and at once on a change of phase, QP status or
                                    # a counter (fallback, rejected, failed tasks, reference timeouts)
    startup_wait_subscribers: 2     # /joint_command readers before the first command (sim_bridge, recorder)
    startup_timeout_s: 60.0         # [s wall] (= sim_bridge.startup_timeout_s)
    velocity_posture_gain: 10.0     # [1/s] velocity mode: posture feedback during prepare only
    controlled_joints: [l_hip_pitch, l_hip_roll, l_hip_yaw, l_knee, l_ankle_pitch, l_ankle_roll, r_hip_pitch, r_hip_roll, r_hip_yaw, r_knee, r_ankle_pitch, r_ankle_roll, torso_pitch, torso_roll, torso_yaw, l_shoulder_pitch, l_shoulder_roll, l_shoulder_yaw, l_elbow, r_shoulder_pitch, r_shoulder_roll, r_shoulder_yaw, r_elbow]
    frame_l_sole: l_sole
    frame_r_sole: r_sole
    frame_torso: chest
    com_kp: [50.0, 50.0, 50.0]      # [1/s] K_C^p of v_C* (eq. 16)
    com_ki: [100.0, 100.0, 100.0]   # [1/s^2] K_C^i
    foot_kp: [50.0, 50.0, 50.0]     # [1/s] eq. (17) position gain (50: < 1 mm kinematic tracking)
    foot_ki: [100.0, 100.0, 100.0]
    foot_k_rot: [50.0, 50.0, 50.0]  # [1/s] eq. (17) orientation gain
    torso_k_rot: [10.0, 10.0, 10.0] # [1/s] K_wT (eq. 14)
    torso_weight: [100.0, 100.0, 100.0]   # K_T; velocity mode: the same on the 3 axes (its QP is in the base frame)
    base_k_rot: [10.0, 10.0, 10.0]  # [1/s] soft root_link (pelvis) orientation task (our addition, see params/README)
    base_weight: [100.0, 100.0, 100.0]    # without it the IK rolls/pitches the pelvis by +-0.2 rad while walking; velocity mode: the same on the 3 axes
    postural_gain: 5.0              # [1/s] K_s (eq. 15)
    # Lambda (eq. 14), one per controlled joint: legs 1, torso 10, arms 100. Heavier torso/arm weights
    # keep the upper body still, so the CoM task is met with the legs (arms swinging to move the
    # CoM shift the ZMP the LIPM does not model).
    postural_weights: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 10.0, 10.0, 10.0, 100.0, 100.0, 100.0, 100.0, 100.0, 100.0, 100.0, 100.0]
    base_regularization: 1.0e-6
    joint_velocity_limit: 10.0      # [rad/s] (the URDF says 50000 for upper-body joints)
    joint_limit_margin: 0.01        # [rad]
    integral_limit: 0.02            # [m s]
    relaxed_hard_weight: 10000.0
    residual_tolerance: 0.001
    # velocity mode, real time only (lockstep: 0, the bridge waits for each command): ticks (a
    # fraction allowed) from the measured state to the moment the command solved on it acts. The
    # bridge applies a command from the physics step it arrives in (sim_bridge
    # realtime_command_deadline_s). The QP is evaluated on the measured state moved that far by
    # the commands in flight (docs/design.md, real time: a command acts from its arrival). 0: with
    # the control path at 1.5-3 ms (2026-12-23) no compensation tracks best: 20 s real-time walks,
    # 2 each, DCM RMS predictive/velocity 0.0125 (0), 0.014 (0.2), 0.017 (0.4), 0.019 and a fall (0.6)
    realtime_command_delay_ticks: 0.0
    osqp:
      eps_abs: 1.0e-5
      eps_rel: 1.0e-5
      max_iter: 4000
      polishing: false

dcm_controller:
  ros__parameters:
    reference_wait_timeout_s: 5.0   # [s wall]
    diagnostics_every_ticks: 50
    status_every_ticks: 10          # /diagnostics status every N ticks, and at once on a change of state, level, ZMP
                                    # validity, MPC status or a counter (fallback, infeasible, slack, rejected inputs)
    startup_wait_subscribers: 2     # /walking/com_command readers before the first output (wbc, recorder)
    startup_timeout_s: 60.0         # [s wall] (= sim_bridge.startup_timeout_s)
    com_height: 0.52                # [m] LIPM height z0 (= posture.com_height); omega = sqrt(g / z0)
    gravity: 9.81
    controller: instantaneous       # instantaneous (eq. 7) | predictive (MPC, eq. 9-12); set by the variant
    com_reference_source: planner   # planner (integrated CoM ref) | stable_dcm_model
    feedback_frame: plan_stance_foot  # odometry | plan_stance_foot: the estimate is mapped onto the plan at the
                                    # stance foot (estimation/reanchor.py); with odometry the drift between the
                                    # plan and the estimate looks like a DCM error and iCub falls after 20-45 s
    support_margin: 0.01            # [m] foot rectangle shrink for the MPC ZMP constraints (eq. 10)
    reference_timeout: 0.1          # [s] past the end of the reference window -> safe standing reference
    walking_dcm_velocity_threshold: 0.001   # [m/s] |xidot_ref| above: walking gains of eq. (13)
    instantaneous:
      kp: [1.1, 1.1]                # K_p^xi > 1 (paper preset kDCM)
      ki: [0.042, 0.042]            # K_i^xi > 0 (paper preset kIDCM)
      integral_limit: [0.1, 0.1]    # [m s] anti-windup
      saturate_zmp: false           # clip the ZMP into the support polygon (paper: off)
    mpc:
      horizon: 2.0                  # [s] paper
      knot_dt: 0.05                 # [s] paper: 10 ms knots. 50 ms: the QP has 40 knots instead of 200, the
                                    # solve takes 1.2 ms median instead of 5.5 (synthetic walk), and
                                    # predictive/position walks 20 s at 0.3 m/s (seeds 0, 1) where 10 ms
                                    # knots fell at 7.4 s (2026-12-16; 20 ms fell at 0.5 m/s too)
      q: [10.0, 10.0]               # DCM tracking weight per knot (11a)
      r: [0.02, 0.02]               # ZMP rate weight (11b); 0.1 per 10 ms knot, / 5 for 50 ms knots
      q_terminal: [100.0, 100.0]    # terminal weight (11c)
      max_polygon_edges: 8
      max_iter: 4000
      check_termination: 10         # OSQP tests convergence every N iterations. 25 (OSQP's default) -> 10: the
                                    # solve stops at 20 iterations median instead of 25 (it had converged by then;
                                    # synthetic walk, ZMP within 0.2 mm of the 25 one)
      time_limit: 0.005             # [s] OSQP time limit, real-time mode only (lockstep: max_iter only,
                                    # so runs stay deterministic); then the instantaneous law is used
      eps_abs: 1.0e-5
      eps_rel: 1.0e-5
      polishing: false              # OSQP's polish step cost 30 % of the solve (0.13 ms median of 0.45, synthetic
                                    # walk; in the graph the MPC stage median 0.63 -> 0.49 ms predictive/velocity,
                                    # 0.64 -> 0.36 predictive/position) for a ZMP exact to ~eps_abs (1e-5 m) instead
                                    # of to rounding: 20 s walks at 0.3 m/s moved < 2 cm, DCM RMS within 0.4 mm
      warm_starting: true
      accept_inaccurate: false
      slack_weight: 1.0e+3          # [1/m^2] rho_2: quadratic weight of the ZMP-constraint slack (softened
                                    # eq. 10, dcm_mpc.py). Without the slack OSQP called 3-8 % of the
                                    # walking ticks "primal infeasible" (the hard optimum lets the DCM
                                    # diverge to tens of metres over 2 s). 1e4-1e5 still hit max_iter
      slack_linear_weight: 10.0     # [1/m] rho_1: exact (L1) part, keeps the slack 0 when (10) can hold
    zmp_com:
      walking_k_zmp: [1.5, 1.5]     # 0 < K_zmp < omega (eq. 13). 1.0 -> 1.5: instantaneous/position at 0.43-0.5 m/s
                                    # walks 5 m instead of falling after 5-9 s (it tracks the ZMP the DCM law asks for
                                    # better; 2.0 fell at 0.5 m/s; single runs, docs/results.md 'What limits the speed')
      walking_k_com: [5.0, 5.0]     # K_com > omega (= 4.34 at 0.52 m)
      slow_walking_k_zmp: [1.0, 1.0]  # K_zmp when the plan walks at <= k_zmp_speed_range[0]: 1.5 adds a
                                      # 10-50 Hz ripple to the DCM at 0.2 m/s (RMS 3.0-4.0 cm; 2.2-2.9 cm with 1.0)
      k_zmp_speed_range: [0.22, 0.28] # [m/s] K_zmp goes linearly from slow_walking_k_zmp to walking_k_zmp
                                      # over this planned speed (the paper's Exp. 2: speed needs a high K_zmp,
                                      # a high K_zmp raises the oscillations). A 0.2 m/s plan peaks at 0.21, a
                                      # 0.3 m/s plan walks at >= 0.29; with [0.25, 0.35] predictive/velocity fell
                                      # at 0.35 m/s (K_zmp 1.4-1.5) where 1.5 walked
      k_zmp_speed_window: 2.0         # [s] planned speed = the highest mean DCM-reference speed over this
                                      # window in the plan ahead (zmp_com.planned_speed)
      k_zmp_rate_limits: [50.0, 0.25] # [1/s per s] rise / fall of the walking K_zmp towards its scheduled value.
                                      # Fall 0.25: a stop from 0.55 m/s drops the planned speed to 0.03 at once,
                                      # and with the gain following at once instantaneous/position fell in its last
                                      # steps (noise seed 1), where a constant 1.5 stood. Rise 50 (0.5 per tick, so
                                      # at once): with 1.0 the start changed and instantaneous/position fell at
                                      # 0.475-0.5 m/s (Table I 0.463), where the gain at once walked 0.5 and 0.575
      standing_k_zmp: [0.5, 0.5]
      standing_k_com: [4.5, 4.5]
      gain_transition_duration: 1.0 # [s] min-jerk blend between the gain sets (paper Sec. IV)
    estimation:
      base_source: legged_odometry  # legged_odometry | ground_truth (diagnosis only)
      stance_source: force          # force (F/T normal force, hysteresis) | schedule
      stance_switch_hysteresis: 20.0  # [N]
      use_imu_roll_pitch: false
      use_imu_gyro: false           # base angular velocity from the gyro (needs use_imu_roll_pitch): the stance
                                    # sole may roll on its edge (its origin is held), which a flat-sole twist misses
      flat_ground_reprojection: true  # a new stance sole is put flat on z = 0 (flat floor); stops drift
      contact_force_threshold: 20.0 # [N] a foot is in contact above this normal force
      zmp_support_margin: 0.01      # [m] measured ZMP farther outside the hull = invalid
      frozen_ticks: 50              # identical wrenches this many ticks = frozen sensor (0 = off)
      compensate_foot_mass: true
      filter_joint_velocities: true   # paper: off (delay). Here on: 10 Hz low-pass halves the DCM RMS
                                      # (0.034 -> 0.018 m at 0.15 m/s) - it removes the ringing after impacts
                                      # and the 0.15 rad/s quantization noise of finite-difference velocities
      joint_velocity_cutoff_hz: 10.0
      com_filter:                   # Kalman filter of the planar CoM on the LIPM, eq. (3), with the measured ZMP as
                                    # input (estimation/com_filter.py; beyond the paper): smooths the CoM velocity of
                                    # the DCM without a low-pass's lag. On (2026-12-21): predictive/position walked
                                    # 0.35 m/s on seeds 0 1 2 (fell at 4.3 s on seed 1 without), predictive/velocity
                                    # 0.55 and 0.65 (0.60 fell before), with no MPC slack tick; docs/results.md
        enabled: true
        acc_noise: 1.0              # [m/s^2] std of the CoM acceleration the LIPM does not model
        pos_noise: 0.002            # [m] std of the kinematic CoM position
        vel_noise: 0.05             # [m/s] std of the kinematic CoM velocity
      step_dcm_tilt:                # the DCM the planner's step adjustment reads (/walking/measured dcm_step): the estimated
                                    # DCM turned about the stance sole by the IMU's tilt beyond the odometry's (estimation/
                                    # tilt_dcm.py; beyond the paper). A push that rolls the robot onto a sole edge is
                                    # invisible to the flat-sole odometry (true roll 6.8 deg, estimate 2.0); the balance loop
                                    # keeps the flat estimate it is tuned on (the IMU in the odometry lost 18 of 24 push cells)
        enabled: false              # needs the IMU (the dcm_controller then subscribes /imu/data); params/step_adjustment.yaml
                                    # turns it on: push cells at 60 / 80 / 80 N, seeds 0 / 1: 27 / 22 of 36 against 24 / 19
                                    # without (fb86e52; docs/results.md#pushes)
        dead_zone: 0.0175           # [rad] tilt disagreement left out (1 deg; walking at 0.3 m/s: std 0.3 deg roll, 0.45 pitch,
                                    # p99 0.8 / 2.0). Probes (seed 0, on a patch): 0.5 deg 26 cells, 1 deg 26, 2 deg 25
        rate_time_constant: 0.1     # [s] low-pass of the correction's rate (its CoM velocity / omega is added). Probes
                                    # (seed 0, on a patch): 0.03 s 26 cells, 0.1 s 28, no rate term 25
        min_stance_share: 0.5       # no correction unless the odometry's stance sole carries at least this share of the
                                    # feet's normal force (the turn is about that sole; a stance chattering between the feet at
                                    # a bouncing landing gave 10-36 cm of correction from the swing foot's tilt in the air).
                                    # Seed 0: 0.5 27 cells, 0.8 23, no gate 25
