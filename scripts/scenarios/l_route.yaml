# An L-shaped route through two goal poses (/walking/goal_pose, odom frame): 1.5 m ahead,
# then turn left and 1.0 m along +y, facing +y; the robot stands at each corner before going on.
name: l_route
duration: 40.0
events:
  - {t: 1.0,  goal_pose: {x: 1.5, y: 0.0, yaw: 0.0}}
  - {t: 16.0, goal_pose: {x: 1.5, y: 1.0, yaw: 1.5708}}
