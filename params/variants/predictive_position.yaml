# Architecture variant: predictive DCM law, position-controlled robot (paper Table I row predictive/position).
# Applied after params/dcm_walking.yaml; only what differs between the four variants lives here.
/**:
  ros__parameters:
    mode: position
dcm_controller:
  ros__parameters:
    controller: predictive
