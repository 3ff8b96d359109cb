# Overlay for `benchmark.py table1` (added to every trial): Table I measures each architecture up to
# the gait's reach, so the forward-speed limit of the position variants (the speed they are known to
# walk, params/variants/) is lifted back to the step bounds' 0.60 m/s of params/dcm_walking.yaml.
planner:
  ros__parameters:
    plan:
      footsteps:
        max_forward_speed: 0.60     # [m/s] = params/dcm_walking.yaml (test_contract checks they agree)
