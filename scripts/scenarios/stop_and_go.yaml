name: stop_and_go
duration: 24.0
events:
  - {t: 1.0,  cmd_vel: {vx: 0.3}}
  - {t: 7.0,  cmd_vel: {vx: 0.0}}
  - {t: 12.0, cmd_vel: {vx: 0.3}}
  - {t: 19.0, cmd_vel: {vx: 0.0}}
