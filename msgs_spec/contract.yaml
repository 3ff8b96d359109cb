# dcm_walking topic contract -- the single source of truth for topic names, types and QoS.
# Code reads this file through dcm_walking.contract; test/test_contract.py checks every
# publisher/subscriber created by the nodes against it.
#
# qos profiles: default (reliable, volatile, keep-last 10), sensor_data (best effort,
# volatile, keep-last 5), transient_local (reliable, transient-local, keep-last depth),
# clock (best effort, volatile, keep-last 1, as rclpy's /clock subscriber).
# A topic entry: type (ROS 2 interface name), qos, depth (optional, overrides the profile's),
# publishers / subscribers (node names), rate_hz (nominal, 0 = on event), frame, units,
# fields (what each field means when a standard type carries our data).
# A subscriber may keep a deeper reader history than the depth given here (same policies):
# the recorder and the planner's /imu/data reader must not lose a sample when they fall behind.
version: 1
qos_profiles:
  default:         {reliability: reliable,    durability: volatile,        history: keep_last, depth: 10}
  sensor_data:     {reliability: best_effort, durability: volatile,        history: keep_last, depth: 5}
  # Lockstep needs every state message delivered: sensor topics are reliable here (a real robot
  # driver would use sensor_data; a subscriber with sensor_data still matches a reliable writer).
  sensor_reliable: {reliability: reliable,    durability: volatile,        history: keep_last, depth: 5}
  transient_local: {reliability: reliable,    durability: transient_local, history: keep_last, depth: 1}
  clock:           {reliability: best_effort, durability: volatile,        history: keep_last, depth: 1}
topics:
  /clock:
    type: rosgraph_msgs/msg/Clock
    qos: clock
    publishers: [sim_bridge, replay]
    subscribers: [recorder]   # the nodes run on message stamps (use_sim_time false); sim-time tools read it
    rate_hz: 100
    units: s
    fields:
      clock: simulation time of the state about to be published (t_k).
  /joint_states:
    type: sensor_msgs/msg/JointState
    qos: sensor_reliable
    publishers: [sim_bridge]
    subscribers: [planner, dcm_controller, wbc, recorder]
    rate_hz: 100
    units: rad, rad/s, N*m
    fields:
      header.stamp: sim time t_k of the measurement.
      name: iCub joint names (URDF names), every simulated joint.
      position: encoder positions (quantized in the realistic sensor profile).
      velocity: joint velocities (finite differences of quantized positions in the realistic profile).
      effort: actuator torques.
  /ft/l_foot/wrench:
    type: geometry_msgs/msg/WrenchStamped
    qos: sensor_reliable
    publishers: [sim_bridge]
    subscribers: [dcm_controller, recorder]
    rate_hz: 100
    frame: l_foot_ft_sensor
    units: N, N*m
    fields:
      wrench: wrench the upper part of the sensor (leg) applies on the lower part (foot), expressed in the sensor frame (iCub convention).
  /ft/r_foot/wrench:
    type: geometry_msgs/msg/WrenchStamped
    qos: sensor_reliable
    publishers: [sim_bridge]
    subscribers: [dcm_controller, recorder]
    rate_hz: 100
    frame: r_foot_ft_sensor
    units: N, N*m
    fields:
      wrench: as /ft/l_foot/wrench, for the right foot.
  /imu/data:
    type: sensor_msgs/msg/Imu
    qos: sensor_reliable
    publishers: [sim_bridge]
    subscribers: [planner, dcm_controller, recorder]
    rate_hz: 100
    frame: root_link_imu_frame
    units: rad/s, m/s^2
    fields:
      orientation: orientation of the IMU frame in the world (odom) frame.
      angular_velocity: gyro, IMU frame.
      linear_acceleration: accelerometer (specific force), IMU frame.
  /ground_truth/odom:
    type: nav_msgs/msg/Odometry
    qos: sensor_reliable
    publishers: [sim_bridge]
    subscribers: [recorder, dcm_controller]
    rate_hz: 100
    frame: odom -> root_link
    units: m, rad, m/s, rad/s
    fields:
      pose: true pose of root_link in the world (odom) frame. Never used by controllers unless estimation.base_source is ground_truth (diagnosis only).
      twist: true twist of root_link, linear in odom, angular in root_link (ROS convention is child frame for both; we use root_link for both).
  /tf:
    type: tf2_msgs/msg/TFMessage
    qos: default
    publishers: [sim_bridge]
    subscribers: [viewer]
    rate_hz: 50
    fields:
      transforms: odom->every link of the URDF (for RViz/Foxglove). Live only where tf2_msgs is importable (it is not on the package index; a sourced Jazzy has it). The recorder does not subscribe it - it writes /tf into every bag itself, every tf_period_s of sim time, from the /joint_states and /ground_truth/odom of the same stamp.
  /tf_static:
    type: tf2_msgs/msg/TFMessage
    qos: transient_local
    depth: 1
    publishers: [sim_bridge]
    subscribers: [viewer]
    rate_hz: 0
    fields:
      transforms: empty (iCub has no static transform outside its URDF); live only where tf2_msgs is importable, written into every bag by the recorder.
  /robot_description:
    type: std_msgs/msg/String
    qos: transient_local
    depth: 1
    publishers: [sim_bridge]
    subscribers: [recorder]
    rate_hz: 0
    fields:
      data: the URDF text with package:// URIs (as robot_state_publisher publishes it).
  /sim/push:
    type: geometry_msgs/msg/WrenchStamped
    qos: default
    publishers: [scenario, user]
    subscribers: [sim_bridge, recorder]
    rate_hz: 0
    frame: world (applied at the origin of the named body)
    units: N, N*m
    fields:
      header.stamp: sim time from which this external wrench applies (zero = at the next tick). It replaces the previous wrench on the same body; a push of duration d is two messages (wrench at t0, zero wrench at t0+d).
      header.frame_id: name of the MuJoCo body (URDF link) the wrench acts on.
      wrench: force and torque in world axes.
  /walking/cmd_vel:
    type: geometry_msgs/msg/TwistStamped
    qos: default
    publishers: [scenario, user, send_goal]
    subscribers: [planner, recorder]
    rate_hz: 0
    frame: robot heading (unicycle frame)
    units: m/s, rad/s
    fields:
      header.stamp: sim time at which the goal applies (zero = as soon as possible).
      twist.linear.x: forward speed goal.
      twist.linear.y: lateral speed goal (see planning docs).
      twist.angular.z: yaw rate goal.
  /walking/goal_pose:
    type: geometry_msgs/msg/PoseStamped
    qos: default
    publishers: [scenario, user, send_goal]
    subscribers: [planner, recorder]
    rate_hz: 0
    frame: odom
    units: m, quaternion
    fields:
      header.stamp: sim time at which the goal applies (zero = as soon as possible), as /walking/cmd_vel.
      header.frame_id: must be odom.
      pose.position: x, y of the goal for the unicycle point (mid feet); z is ignored.
      pose.orientation: a unit quaternion about the vertical (the final heading); tilted or non-unit ones are refused.
      meaning: walk there within the planner's speed, yaw-rate and step limits, turn to the heading, stop and stand. A later /walking/cmd_vel cancels it, a later pose replaces it.
  /walking/state:
    type: std_msgs/msg/String
    qos: transient_local
    depth: 1
    publishers: [planner]
    subscribers: [send_goal, recorder]
    rate_hz: 0
    units: JSON
    fields:
      data: 'JSON object: state (preparing | standing | walking | stopping | fallen), stamp_s (sim time), goal ({type: velocity, vx, vy, wz, accepted_s} or {type: pose, x, y, yaw, accepted_s}), fallen_at_s once fallen. Published on every change; transient-local, so a late subscriber gets the current one.'
  /walking/footsteps:
    type: nav_msgs/msg/Path
    qos: transient_local
    depth: 1
    publishers: [planner]
    subscribers: [recorder]
    rate_hz: 0
    frame: odom
    fields:
      poses[i].header.stamp: impact (touch-down) time of step i; poses are in time order, the first two are each foot's last footprint (its stance, or the one a swing foot left).
      poses[i].header.frame_id: the foot, l_sole or r_sole.
      poses[i].pose: sole pose in the world (odom) frame.
  /walking/reference:
    type: trajectory_msgs/msg/MultiDOFJointTrajectory
    qos: transient_local
    depth: 1
    publishers: [planner]
    subscribers: [dcm_controller, wbc, recorder]
    rate_hz: 0
    frame: odom
    units: m, m/s, m/s^2
    fields:
      header.stamp: sim time of points[0] (a reference tick, every planner.reference_period); points are sampled every control period (time_from_start = k * dt). A message without joint_names and points means 'unchanged' - the reference of this tick is the last one (between replans, with step adjustment, when the plan did not move).
      joint_names: [dcm, com, zmp, l_sole, r_sole, torso, contact]
      transforms[dcm].translation: DCM reference xi_ref (z = CoM height).
      velocities[dcm].linear: DCM velocity reference.
      transforms[com].translation / velocities[com].linear: CoM reference x_ref, xdot_ref (z = CoM height).
      transforms[zmp].translation: ZMP reference r_ref = xi_ref - xidot_ref/omega (z = 0).
      transforms[l_sole] / transforms[r_sole]: foot sole pose references, velocities = their twists (world axes).
      transforms[torso].rotation: torso (chest) orientation reference.
      transforms[contact].translation: x = 1 if the left foot is in contact, y = 1 if the right foot is (0 otherwise).
  /walking/com_command:
    type: trajectory_msgs/msg/MultiDOFJointTrajectory
    qos: default
    publishers: [dcm_controller]
    subscribers: [wbc, recorder]
    rate_hz: 100
    frame: odom
    fields:
      header.stamp: the tick t_k it answers.
      joint_names: [com, zmp, base]
      points[0].transforms[com].translation / velocities[com].linear: x* (integrated) and xdot* of eq. (13), z = CoM height.
      points[0].transforms[zmp].translation: desired ZMP r_zmp_ref (eq. 7 or 12 output).
      points[0].transforms[base] / velocities[base]: estimated base (root_link) pose and twist (world axes) at t_k, used by the velocity-mode IK.
  /walking/markers:
    type: visualization_msgs/msg/MarkerArray
    qos: default
    publishers: [recorder]
    subscribers: [viewer]
    rate_hz: 2
    frame: odom
    units: m
    fields:
      markers[ns=footsteps]: LINE_LIST, one rectangle per planned footprint (its support polygon, the sole's rectangle); id 0 left (blue), id 1 right (red). From /walking/footsteps.
      markers[ns=dcm|zmp|com]: LINE_STRIP of the last markers.history_s seconds; id 0 desired (DCM reference, the DCM law's desired ZMP, CoM reference), id 1 measured (estimated DCM, measured ZMP with gaps where it is invalid, estimated CoM at its height). From /walking/measured.
      header.stamp: sim time of the /walking/measured sample that completed the period (every markers.period_s).
  /walking/measured:
    type: trajectory_msgs/msg/MultiDOFJointTrajectory
    qos: default
    publishers: [dcm_controller]
    subscribers: [recorder, send_goal, planner]   # planner: with planner.step_adjustment.enabled (the measured DCM)
    rate_hz: 100
    frame: odom
    fields:
      header.stamp: the tick t_k.
      joint_names: [dcm, com, zmp, dcm_ref, com_ref, zmp_ref, zmp_des, base, l_sole, r_sole, l_sole_ref, r_sole_ref, foot_forces, dcm_step]
      points[0].transforms[dcm|com|zmp].translation: measured (estimated) DCM, CoM (z = CoM height), ZMP (z = 1 when the measured ZMP is valid, 0 when not)
      points[0].transforms[*_ref].translation: the planner's references used at that tick.
      points[0].transforms[zmp_des].translation: desired ZMP output of the DCM law (eq. 7 or 12).
      points[0].transforms[base]: estimated base (root_link) pose.
      points[0].transforms[l_sole|r_sole]: estimated sole poses (legged odometry + kinematics); *_ref = planned.
      points[0].transforms[foot_forces].translation: (left, right, 0), the ground's measured normal force on each foot [N] (F/T, foot mass compensated), for the planner's early touchdown.
      points[0].transforms[dcm_step].translation: the DCM the planner's step adjustment uses (z = CoM height), the dcm row corrected for the stance sole's tilt that the odometry does not see (estimation/tilt_dcm.py, dcm_controller.estimation.step_dcm_tilt), or the dcm row when that is off.
  /joint_command:
    type: sensor_msgs/msg/JointState
    qos: default
    publishers: [wbc]
    subscribers: [sim_bridge, recorder]
    rate_hz: 100
    units: rad or rad/s
    fields:
      header.stamp: the tick t_k it answers (in lockstep the bridge waits for this stamp).
      name: controlled joints.
      position: desired joint positions (position mode; empty in velocity mode).
      velocity: desired joint velocities (velocity mode; in position mode the IK's feed-forward).
  /diagnostics:
    type: diagnostic_msgs/msg/DiagnosticArray
    qos: default
    publishers: [sim_bridge, planner, dcm_controller, wbc]
    subscribers: [recorder]
    rate_hz: 1
    fields:
      status[i].name: "node name; values = state, per-stage compute time mean/p99/max in ms, counters."
