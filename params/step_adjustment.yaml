# DCM step adjustment on (planning/step_adjustment.py): walk.py --params params/step_adjustment.yaml
# The planner checks the measured DCM at every reference tick (0.05 s) in a swing and moves the
# landing when the predicted end-of-step DCM error is above the deadband; between replans it sends
# the moved plan, or 'unchanged'. The reference period is shared (/**): the planner and its consumers use the same.
# For pushes while walking straight at the goal's speed (benchmark.py push --at-forces 60 80 80 on 887a930:
# 29 / 23 / 20 of 36 cells at 60 N lateral / 80 N, seeds 0 / 1 / 2, walking 0.275-0.306 m/s without a push
# at the 0.3 m/s goal; 14 with step adjustment off, seed 0; docs/results.md#pushes). Until 2026-12-25 it
# stepped out backward errors from 0: 30 / 29 / 26 cells, but at 0.07-0.23 m/s, as it stepped out the
# walk's own DCM lag after each impact (add backward_deadband 0.0, max_time_cut 0.0, hold_force 0.0 for it).
# Not for changing goals alone: with it 5 of 8 random goal timelines fell (seeds 0 1, four architectures; 6 of 8
# with the profile of 3f2d14a). For goal changes add params/step_adjustment_goals.yaml (24 of 24 timelines walked).
/**:
  ros__parameters:
    reference_period: 0.05          # 0.1 until 2026-12-25: an early touchdown or a landing correction acts up to
                                    # 0.05 s sooner (with touchdown_at_measured: 31 / 29 cells of 36, 28 / 23 with 0.1)
planner:
  ros__parameters:
    step_adjustment:
      enabled: true
      # early touchdown (step timing; WalkingPlanner.touch_down): a swing foot measured off the ground and then
      # carrying more than this lands where it is, and the plan goes on from there. 14 of the 15 cells that fell
      # without it had a swing touch down 0.14 s or more early (of 0.36 s); probes: 25 of 36 cells with 60 or
      # 100 N (the same cells; 21 without, none lost), 22 with 30 N; no touchdown in the walks before the push
      touchdown_force: 100.0
      # ... and lands where the kinematics put it beside the stance sole, not at its swing reference's pose (a
      # foot loaded short of its reference was dragged on to it: 28 / 23 cells of 36 with it, 27 / 22 without)
      touchdown_at_measured: true
      # backward errors only beyond 3 cm: the walk's own lag behind the plan after each impact (2-4.6 cm,
      # low-passed, step adjustment off) is left to the DCM law. With 0 every swing's landing was pulled back
      # 13-16 cm and the walk went 0.07-0.23 m/s; with 3 cm 0.28-0.30 m/s, and 23 / 20 cells (seeds 0 / 1),
      # all the losses lateral
      backward_deadband: 0.03
      # step timing (SA-3): a landing clipped by the step limits may come up to 0.15 s earlier (a push towards
      # the stance side clips the swing foot at min_width): 25 / 22 cells, the lateral ones 5 / 5 of 12 (3 / 2)
      max_time_cut: 0.15
      # late touchdown: the stance foot does not lift while the landing foot has carried at most 30 N since its
      # impact and the measured ZMP is on the stance sole's outer edge (the robot rolled onto it, the landing
      # foot hangs above the floor; 6 of the 14 lateral falls had such a landing): 29 / 23 / 20 cells
      hold_force: 30.0
dcm_controller:
  ros__parameters:
    estimation:
      # the step adjustment's DCM sees the stance sole's tilt (estimation/tilt_dcm.py): a push that rolls the
      # robot onto a sole edge moves the landing; push cells, seeds 0 / 1: 27 / 22 of 36, 24 / 19 without (results.md#pushes)
      step_dcm_tilt:
        enabled: true
