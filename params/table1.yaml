# Overlay for `benchmark.py table1` (added to every trial): Table I measures each architecture up to
# the gait's reach, so the forward-speed limit of every variant (the speed it is known to walk through
# random goal changes, params/dcm_walking.yaml and params/variants/) is lifted to what the step bounds
# of params/dcm_walking.yaml can walk: max_step_length / min_step_duration = 0.16 / 0.206 = 0.777 m/s.
planner:
  ros__parameters:
    plan:
      footsteps:
        max_forward_speed: 0.77     # [m/s] <= max_step_length / min_step_duration of params/dcm_walking.yaml
                                    # (test_goal_timeline checks it)
