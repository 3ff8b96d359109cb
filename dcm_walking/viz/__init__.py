"""Visualization: /walking/markers (footsteps with their support polygons; DCM, ZMP and CoM paths,
desired and measured), built without ROS."""
