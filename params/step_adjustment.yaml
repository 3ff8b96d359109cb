# DCM step adjustment on (planning/step_adjustment.py): walk.py --params params/step_adjustment.yaml
# The planner checks the measured DCM at every reference tick (0.1 s) in a swing and moves the
# landing when the predicted end-of-step DCM error is above the deadband; between replans it sends
# the moved plan, or 'unchanged'. The reference period is shared (/**): the planner and its consumers use the same.
/**:
  ros__parameters:
    reference_period: 0.1
planner:
  ros__parameters:
    step_adjustment:
      enabled: true
