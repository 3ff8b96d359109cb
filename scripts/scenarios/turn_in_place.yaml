name: turn_in_place
duration: 16.0
events:
  - {t: 1.0,  cmd_vel: {vx: 0.0, wz: 0.3}}
  - {t: 12.0, cmd_vel: {vx: 0.0, wz: 0.0}}
