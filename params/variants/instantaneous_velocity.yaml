# Architecture variant: instantaneous DCM law, velocity-controlled robot (paper Table I row instantaneous/velocity).
# Applied after params/dcm_walking.yaml; only what differs between the four variants lives here.
/**:
  ros__parameters:
    mode: velocity
dcm_controller:
  ros__parameters:
    controller: instantaneous
