# DCM step adjustment on (planning/step_adjustment.py): walk.py --params params/step_adjustment.yaml
# The planner checks the measured DCM at every reference tick (0.05 s) in a swing and moves the
# landing when the predicted end-of-step DCM error is above the deadband; between replans it sends
# the moved plan, or 'unchanged'. The reference period is shared (/**): the planner and its consumers use the same.
# For pushes while walking straight (benchmark.py push --at-forces 60 80 80 on 3f2d14a: 30 of 36 cells at
# 60 N lateral / 80 N, seed 0, 29 seed 1; 27 / 22 with the 0.1 s ticks and the reference landing of before;
# 11 with step adjustment off; docs/results.md#pushes). It walks slower than asked: at a 0.3 m/s goal
# 0.12-0.23 m/s without a push (0.28-0.30 with it off), as it steps out the walk's own DCM lag after
# each impact (backward deadband 0, forward 6 cm); docs/limitations.md.
# Not for changing goals alone: with it 6 of 8 random goal timelines fell (seeds 0 1, four architectures;
# 0 of 8 with the 6 cm deadband of before, which never acted in them); docs/limitations.md. For goal
# changes add params/step_adjustment_goals.yaml (24 of 24 timelines walked).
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
dcm_controller:
  ros__parameters:
    estimation:
      # the step adjustment's DCM sees the stance sole's tilt (estimation/tilt_dcm.py): a push that rolls the
      # robot onto a sole edge moves the landing; push cells, seeds 0 / 1: 27 / 22 of 36, 24 / 19 without (results.md#pushes)
      step_dcm_tilt:
        enabled: true
