# Architecture variant: predictive DCM law, velocity-controlled robot (paper Table I row predictive/velocity).
# Applied after params/dcm_walking.yaml; only what differs between the four variants lives here.
/**:
  ros__parameters:
    mode: velocity
dcm_controller:
  ros__parameters:
    controller: predictive
planner:
  ros__parameters:
    plan:
      footsteps:
        # the speed this architecture walks (Table I with the goal ramp, 2026-12-18: 0.55 m/s over
        # seeds 0 1 2, 0.60 fell on seed 0); faster goals are saturated with a warning.
        # benchmark.py table1 lifts it (params/table1.yaml)
        max_forward_speed: 0.55
