# The gait of the paper's preset (and of dcm_walking before 2026-12-14): CoM 0.51 m over mid-foot,
# upright chest, 0.85 s (0.75-0.95) steps of up to 0.20 m with 30 % double support. Overlay on
# params/dcm_walking.yaml, e.g.
#   scripts/gait_reach.py --params params/gaits/paper_preset.yaml      # ankle pitch on its stop from 0.2 m/s
#   scripts/walk.py --params params/gaits/paper_preset.yaml --speed 0.2
# Measured with it (commit 2878cd9, Table I, realistic sensors): 0.219 / 0.168 / 0.237 / 0.213 m/s.
# Only the gait: gains (K_zmp of eq. 13 was 1.0 then), the heading hold and the simulator's contact
# (pyramidal friction cone then) stay as in params/dcm_walking.yaml.
/**:
  ros__parameters:
    posture: {com_height: 0.51, com_x_offset: 0.031, torso_pitch: 0.0}
planner:
  ros__parameters:
    plan:
      footsteps:
        nominal_step_duration: 0.85
        min_step_duration: 0.75
        max_step_duration: 0.95
        double_support_ratio: 0.3
        max_step_length: 0.20
        max_forward_speed: 0.267
        duration_candidates: 21
      dcm: {com_height: 0.51, zmp_offset_x: 0.031}
      swing: {torso_pitch: 0.0}
dcm_controller:
  ros__parameters:
    com_height: 0.51
