name: curve
duration: 20.0
events:
  - {t: 1.0,  cmd_vel: {vx: 0.3, wz: 0.2}}
  - {t: 16.0, cmd_vel: {vx: 0.0, wz: 0.0}}
