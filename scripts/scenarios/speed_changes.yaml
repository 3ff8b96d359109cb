name: speed_changes
duration: 24.0
events:
  - {t: 1.0,  cmd_vel: {vx: 0.1}}
  - {t: 6.0,  cmd_vel: {vx: 0.3}}
  - {t: 11.0, cmd_vel: {vx: 0.3, wz: 0.1}}
  - {t: 16.0, cmd_vel: {vx: 0.2}}
  - {t: 20.0, cmd_vel: {vx: 0.0}}
