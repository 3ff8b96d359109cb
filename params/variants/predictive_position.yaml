# Architecture variant: predictive DCM law, position-controlled robot (paper Table I row predictive/position).
# Applied after params/dcm_walking.yaml; only what differs between the four variants lives here.
/**:
  ros__parameters:
    mode: position
dcm_controller:
  ros__parameters:
    controller: predictive
planner:
  ros__parameters:
    plan:
      footsteps:
        max_forward_speed: 0.45     # [m/s] the speed this architecture walks: its 20 random goal timelines at 0.45
                                    # (2026-12-24, 96455e3 + this limit; 0.50 fell in timeline 6 at 7.3 s, a turn
                                    # then 0.5 m/s straight; Table I 0.575 over seeds 0 1 2 on b10dc88); faster goals
                                    # are saturated with a warning. benchmark.py table1 lifts it (params/table1.yaml)
