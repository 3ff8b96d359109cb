# Architecture variant: instantaneous DCM law, velocity-controlled robot (paper Table I row instantaneous/velocity).
# Applied after params/dcm_walking.yaml; only what differs between the four variants lives here.
/**:
  ros__parameters:
    mode: velocity
dcm_controller:
  ros__parameters:
    controller: instantaneous
planner:
  ros__parameters:
    plan:
      footsteps:
        max_step_length: 0.18       # [m] 0.16 in the base file: longer steps for this row's top speed (0.18 m at
                                    # 0.206 s reach 0.874 m/s). With the slower ramp below, Table I at 0.75 m/s walks
                                    # on seeds 0 1 2 (5 m and 8 m trials, cruising at 0.75-0.79 m/s by ground truth);
                                    # 0.16 m steps with that ramp fell at 6.4 s (seed 0), 0.18 m steps with the base
                                    # ramp at 4.5 s (seed 1) (2026-12-24, docs/results.md). Below 0.36 m/s the steps
                                    # are the same
        max_forward_speed: 0.75     # [m/s] the speed this architecture walks: its 20 random goal timelines at 0.75
                                    # (2026-12-24, 007e7eb + this limit; stops and reversals from top speed; Table I
                                    # 0.77+ over seeds 0 1 2); faster goals are saturated with a warning.
                                    # benchmark.py table1 lifts it (params/table1.yaml)
    goal_ramp:
      max_acceleration: [0.25, 0.1, 0.5]  # [m/s^2, m/s^2, rad/s^2] forward 0.25 (0.4 in the base file): the 0.75 m/s
                                          # goal is reached over 3 s instead of 1.9
