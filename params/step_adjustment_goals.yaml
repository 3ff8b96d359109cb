# Step adjustment that walks goal changes too, on top of the push profile:
#   walk.py --params params/step_adjustment.yaml params/step_adjustment_goals.yaml
# ankle_share 0.5 (planning/step_adjustment.py, SA-2): an error that half of the stance sole's room
# around the planned ZMP can still absorb by the end of the step is left to the DCM law. With the
# push profile alone every tracking error moves the landing (18-80 landings moved per goal
# timeline, 6 of 8 fell); with this overlay 0-2 move and 24 of 24 timelines walked (seeds 0-5, four
# architectures, 2026-12-24, with the push profile's tilt DCM too), but fewer pushes are stepped
# out: 23 of 36 push cells at 60 N lateral / 80 N against the push profile's 27 (seed 0, fb86e52;
# 15 without the tilt DCM, 11 without step adjustment); docs/results.md#pushes.
planner:
  ros__parameters:
    step_adjustment:
      ankle_share: 0.5
      # no early touchdown (the push profile's touchdown_force): with 60 N 7 of 8 timelines walked (seeds 0 1;
      # predictive/velocity's seed 0 landed a swing 0.31 s early at 13.4 s and fell at 15.5 s), with 100 N 8 of 8
      # but 12 of the 36 push cells (15 without)
      touchdown_force: 0.0
      # ... and the push profile's step timing as it was when this overlay was measured (3f2d14a): every
      # backward error stepped out, no time cut, no late touchdown (the push profile's of 2026-12-25 are
      # not measured with goal timelines under this overlay)
      backward_deadband: 0.0
      max_time_cut: 0.0
      hold_force: 0.0
# The push profile's tilt DCM (dcm_controller.estimation.step_dcm_tilt) stays on: with it 23 of 36 push
# cells instead of 15 (8 gained, none lost) and 24 of 24 goal timelines walked (seeds 0-5).
