"""dcm_walking.estimation: state estimation for the simplified-model layer, ROS-free.

- legged_odometry.py  floating base from the fixed stance foot (+ optional IMU roll/pitch)
- zmp.py              measured ZMP from the foot F/T wrenches (iCub convention), validity flags
- state_estimator.py  StateEstimator: validation, velocity filter, base, CoM, DCM, ZMP
- imu_heading.py      the robot's world heading from the IMU orientation (heading hold)
"""
