# Architecture variant: predictive DCM law, velocity-controlled robot (paper Table I row predictive/velocity).
# Applied after params/dcm_walking.yaml; only what differs between the four variants lives here.
/**:
  ros__parameters:
    mode: velocity
dcm_controller:
  ros__parameters:
    controller: predictive
