# Architecture variant: predictive DCM law, velocity-controlled robot (paper Table I row predictive/velocity).
# Applied after params/dcm_walking.yaml; only what differs between the four variants lives here.
/**:
  ros__parameters:
    mode: velocity
dcm_controller:
  ros__parameters:
    controller: predictive
# Its forward speed limit is the base file's 0.65 m/s: its 20 random goal timelines walk at it
# (2026-12-24, 688f867; Table I 0.70 over seeds 0 1 2).
