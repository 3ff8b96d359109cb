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
        # the speed this architecture walks: its 20 random goal timelines at 0.40 (2026-12-24, 688f867 and
        # b10dc88; Table I 0.575 over seeds 0 1 2 on b10dc88); faster goals are saturated with a warning.
        # benchmark.py table1 lifts it (params/table1.yaml)
        max_forward_speed: 0.40
