sim_bridge:
  ros__parameters:
    position_kp: {legs: 3000.0, torso: 2000.0, arms: 300.0, head: 100.0}
    position_kv: {legs: 30.0, torso: 20.0, arms: 5.0, head: 5.0}
    contact_solref: [0.005, 1.0]
    foot_condim: 4
wbc:
  ros__parameters:
    postural_weights: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 10.0, 10.0, 10.0, 100.0, 100.0, 100.0, 100.0, 100.0, 100.0, 100.0, 100.0]
