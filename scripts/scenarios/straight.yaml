name: straight
duration: 20.0
events:
  - {t: 1.0,  cmd_vel: {vx: 0.3}}
  - {t: 16.0, cmd_vel: {vx: 0.0}}
