name: push_standing
duration: 6.0
events:
  - {t: 2.0, push: {body: root_link, force: [0.0, 50.0, 0.0], torque: [0.0, 0.0, 0.0], duration: 0.2}}
