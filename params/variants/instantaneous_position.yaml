# Architecture variant: instantaneous DCM law, position-controlled robot (paper Table I row instantaneous/position).
# Applied after params/dcm_walking.yaml; only what differs between the four variants lives here.
/**:
  ros__parameters:
    mode: position
dcm_controller:
  ros__parameters:
    controller: instantaneous
    estimation:
      com_filter:
        # the one variant without the LIPM CoM filter: Table I over seeds 0 1 2 (2026-12-21) walked 0.45 m/s
        # without it (ad3f540) and 0.40 with it (0.425 fell on seed 2; 43405ff); the three others gain with it
        enabled: false
planner:
  ros__parameters:
    plan:
      footsteps:
        max_forward_speed: 0.45     # [m/s] the speed this architecture walks: its 20 random goal timelines at 0.45
                                    # (2026-12-24, 96455e3 + this limit; 0.50 fell in timeline 6 at 7.3 s, a turn
                                    # then 0.5 m/s straight; Table I 0.575 over seeds 0 1 2 on b10dc88); faster goals
                                    # are saturated with a warning. benchmark.py table1 lifts it (params/table1.yaml)
    goal_ramp:
      # the one variant without the ramp's hold in a start: Table I over seeds 0 1 2 (2026-12-21, a760f64)
      # walked 0.40 m/s with it (0.425 and 0.45 fell on seed 2 at 9.6 and 13.8 s, in steady walking) and 0.45
      # without it (5a7c280; on a760f64 seed 2 walked 0.425 and 0.45 without it); the three others are unchanged by it
      hold_in_start: false
